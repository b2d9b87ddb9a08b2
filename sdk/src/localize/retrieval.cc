#include "localize/retrieval.h"

#include <algorithm>

namespace vloc {
namespace {

constexpr float kRatio2 = 0.8f * 0.8f;  // Lowe's ratio, on squared distances

}  // namespace

Status SearchNeighbours(const MapView& map, KdSearcher* searcher, const int8_t* codes, size_t nq,
                        uint32_t kd_max_checks, std::vector<std::vector<Neighbour>>* nn_out) {
  const uint32_t dim = map.descriptor_dim();
  std::vector<std::vector<Neighbour>>& nn = *nn_out;
  nn.assign(nq, {});
  if (map.has_index()) {
    const KdSearchOptions so{kRetrievalNeighbours, kd_max_checks};
    for (size_t i = 0; i < nq; ++i) {
      if (!searcher->Search(&codes[i * dim], so, &nn[i])) {
        nn.assign(nq, {});
        return searcher->failure();
      }
    }
    return Status::Ok();
  }
  // The linear scan reads every descriptor.
  const Status st = map.CheckRange(BlockRegion::kDescriptors, 0,
                                   uint64_t(map.num_keypoints()) * dim);
  if (!st.ok()) return st;
  for (size_t i = 0; i < nq; ++i) {
    LinearSearch(map.descriptor_set(), &codes[i * dim], kRetrievalNeighbours, &nn[i]);
  }
  return Status::Ok();
}

void VoteForImages(const MapView& map, const std::vector<std::vector<Neighbour>>& nn,
                   const std::vector<char>& excluded, uint32_t num_candidates,
                   RetrievalVotes* out) {
  std::unordered_map<uint32_t, std::vector<Match>>& tentative = out->tentative;
  tentative.clear();
  for (size_t i = 0; i < nn.size(); ++i) {
    const std::vector<Neighbour>& n = nn[i];
    if (n.empty()) continue;
    const float far = float(n.back().distance2);
    for (size_t a = 0; a < n.size(); ++a) {
      const uint32_t img = map.image_of_keypoint(n[a].index);
      bool first_in_image = true;
      for (size_t b = 0; b < a && first_in_image; ++b) {
        first_in_image = map.image_of_keypoint(n[b].index) != img;
      }
      if (!first_in_image) continue;
      float second = far;
      bool found_second = false;
      for (size_t b = a + 1; b < n.size(); ++b) {
        if (map.image_of_keypoint(n[b].index) == img) {
          second = float(n[b].distance2);
          found_second = true;
          break;
        }
      }
      const float d1 = float(n[a].distance2);
      const bool pass = found_second || n.size() >= kRetrievalNeighbours ? d1 < kRatio2 * second
                                                                         : a == 0;
      if (pass) {
        tentative[img].push_back({uint32_t(i), n[a].index - map.image_keypoint_begin(img)});
      }
    }
  }
  std::vector<std::pair<uint32_t, uint32_t>>& ranked = out->ranked;
  ranked.clear();
  out->total_votes = 0;
  for (const auto& [img, m] : tentative) {
    if (img < excluded.size() && excluded[img]) continue;
    ranked.emplace_back(uint32_t(m.size()), img);
    out->total_votes += uint32_t(m.size());
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  if (ranked.size() > num_candidates) ranked.resize(num_candidates);
}

}  // namespace vloc
