#include "localize/multi_localizer.h"

#include <algorithm>
#include <string>
#include <utility>

#include "common/timer.h"
#include "features/sift.h"
#include "localize/query_features.h"
#include "localize/warm_up.h"

namespace vloc {
namespace {

// The stage times a map's answer adds to the set's: its search, votes,
// verification and pose, and its encoding (counted as extraction).
void AddMapTimes(const StageTimes& t, StageTimes* sum) {
  sum->extract_ms += t.extract_ms;
  sum->search_ms += t.search_ms;
  sum->vote_ms += t.vote_ms;
  sum->verify_ms += t.verify_ms;
  sum->pose_ms += t.pose_ms;
}

}  // namespace

MultiLocalizer::MultiLocalizer(std::vector<const MapView*> maps, const LocalizerOptions& options)
    : maps_(std::move(maps)), opt_(options), locs_(maps_.size()) {}

Localizer& MultiLocalizer::MapLocalizer(size_t i) {
  if (locs_[i] == nullptr) locs_[i].reset(new Localizer(maps_[i], opt_));
  return *locs_[i];
}

bool MultiLocalizer::Better(const LocalizeResult& a, const LocalizeResult& b) {
  const bool la = a.status == StatusCode::kOk, lb = b.status == StatusCode::kOk;
  if (la != lb) return la;
  if (a.confidence != b.confidence) return a.confidence > b.confidence;
  if (a.num_inliers != b.num_inliers) return a.num_inliers > b.num_inliers;
  return a.num_verified > b.num_verified;
}

void MultiLocalizer::WarmUp() {
  // Localizer::WarmUp's synthetic query, through the set's own extraction,
  // on the first map alone.
  WarmUpQuery w;
  MakeWarmUpQuery(opt_.max_image_size, &w);
  const MapHint first{0, true};
  LocalizeResult result;
  for (int i = 0; i < WarmUpRuns(*maps_[0]); ++i) {
    (void)Localize(w.image, w.camera, maps_[0]->gravity_known() ? &w.down : nullptr, &first,
                   &result);
  }
  WarmUpVerification();
  WarmUpKeypointDecoding(*maps_[0]);
}

Status MultiLocalizer::Localize(const ImageView& image, const Camera& camera,
                                const GravityReading* gravity, const MapHint* hint,
                                LocalizeResult* result, std::vector<MapAnswer>* answers) {
  Timer total;
  *result = LocalizeResult();
  result->map_index = UINT32_MAX;
  if (answers != nullptr) answers->assign(maps_.size(), MapAnswer());
  if (hint != nullptr && hint->map >= maps_.size()) {
    return {StatusCode::kInvalidArgument, "the map hint names map " + std::to_string(hint->map) +
                                              " of a set of " + std::to_string(maps_.size())};
  }
  // The order maps are searched in: the hinted one first.
  std::vector<uint32_t> order;
  if (hint != nullptr) order.push_back(hint->map);
  if (hint == nullptr || !hint->only) {
    for (uint32_t i = 0; i < maps_.size(); ++i) {
      if (hint == nullptr || i != hint->map) order.push_back(i);
    }
  }
  // One extraction per extractor the searched maps use (kVloc, kOpenCv).
  struct Extraction {
    bool done = false, tilted = false;
    QueryFeatures features;
    cv::Mat descriptors;
  };
  Extraction extracted[2];
  StageTimes times;
  LocalizeResult best;
  uint32_t best_map = UINT32_MAX;
  // Each map's kd-forest neighbours of the first try's features: the retry
  // searches only the features it adds.
  std::vector<std::vector<std::vector<Neighbour>>> neighbours(maps_.size());
  const auto sift_for = [&](SiftImpl impl) {
    return QuerySiftOptions(opt_, /*for_prior=*/false, impl, scratch_.get());
  };
  // Each map in `order` on its extraction's features; stops at a hinted map
  // that localises, which answers for the set.
  const auto search = [&](bool retry) -> Status {
    for (const uint32_t m : order) {
      const MapView& map = *maps_[m];
      const SiftImpl impl = SiftImpl(map.feature_extractor());
      Extraction& x = extracted[impl == SiftImpl::kOpenCv ? 1 : 0];
      LocalizeResult er;
      if (!x.done) {
        const Status st =
            ExtractQuery(image, camera, sift_for(impl), &x.features, &x.descriptors, &er);
        if (!st.ok()) return st;
        x.done = true;
      }
      if (retry && !x.tilted) {
        // The oblique view's features join the first try's, once for every
        // map that uses this extractor.
        cv::Mat added;
        const Status st = ExtractTiltedKeypoints(image, camera, sift_for(impl),
                                                 TiltAxisFor(gravity), &x.features, &added, &er);
        if (!st.ok()) return st;
        x.descriptors.push_back(added);
        x.tilted = true;
      }
      times.convert_ms += er.times.convert_ms;
      times.extract_ms += er.times.extract_ms;
      LocalizeResult r;
      const Localizer::Extracted query{&x.features, &x.descriptors, &neighbours[m]};
      const Status st = MapLocalizer(m).LocalizeExtracted(image, camera, gravity, query, &r);
      if (!st.ok()) {
        if (st.code == StatusCode::kInvalidArgument) return st;  // the inputs, for every map
        return {st.code, "map " + std::to_string(m) + ": " + st.message};
      }
      r.map_index = m;
      if (retry) {
        r.retried = true;
        r.extractions += 1;  // the oblique view's
      }
      AddMapTimes(r.times, &times);
      if (answers != nullptr) (*answers)[m] = MapAnswer{true, r};
      if (best_map == UINT32_MAX || Better(r, best)) {
        best = r;
        best_map = m;
      }
      if (hint != nullptr && m == hint->map && r.status == StatusCode::kOk) break;
    }
    return Status::Ok();
  };
  Status st = search(false);
  if (!st.ok()) return st;
  // Refused by every map searched: once more, with an oblique view's features
  // added, as a single map's localizer does (LocalizerOptions::oblique_retry).
  const bool retry = opt_.oblique_retry && best_map != UINT32_MAX &&
                     best.status != StatusCode::kOk;
  if (retry) {
    st = search(true);
    if (!st.ok()) return st;
  }
  if (best_map == UINT32_MAX) return Status::Ok();  // not reached: order is never empty
  *result = best;
  result->map_index = best_map;
  // A hint only when the map offered one.
  if (best.status != StatusCode::kOk && best.db_image_index == UINT32_MAX) {
    result->map_index = UINT32_MAX;
  }
  result->retried = retry;
  result->times = times;
  result->times.total_ms = total.ElapsedMs();
  return Status::Ok();
}

}  // namespace vloc
