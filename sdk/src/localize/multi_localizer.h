// Localisation against several maps at once (floors, wings, buildings; issue
// 13, after the SPRING D2.1 report's aim of many environments). The query is
// extracted once per feature extractor the maps use (one, normally), encoded
// into each map's own descriptor space, and run through each map's own
// retrieval, verification and pose (Localizer::LocalizeExtracted). The answer
// is the localised result with the highest confidence (then the most
// inliers); a query that localises in none of the maps is NOT_LOCALISED,
// after the oblique retry (LocalizerOptions::oblique_retry) in each of them,
// the oblique view's features extracted once and appended to the first
// try's.
//
// Each map's Localizer is made the first time that map is searched, so a set
// whose queries a hint keeps to one map never touches the others' pages or
// allocates their state.
#ifndef VLOC_LOCALIZE_MULTI_LOCALIZER_H_
#define VLOC_LOCALIZE_MULTI_LOCALIZER_H_

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "features/vloc_sift.h"
#include "localize/localizer.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

// Where to look first (the app's last map, or a coarse WiFi or GNSS guess
// turned into a map).
struct MapHint {
  uint32_t map = 0;   // index into the set's maps
  bool only = false;  // true: that map alone; false: it first, the others when it does not localise
};

// What each map answered (tests, vloc-localize --verbose).
struct MapAnswer {
  bool searched = false;
  LocalizeResult result;
};

class MultiLocalizer {
 public:
  // The maps must outlive the localizer; there is at least one, none twice.
  // Options must already be validated.
  MultiLocalizer(std::vector<const MapView*> maps, const LocalizerOptions& options);

  // Localises in the maps (all of them, or as `hint` says; nullptr: no
  // hint). result->map_index is the map whose answer *result is (localised,
  // or the best hint when not), UINT32_MAX when no map gave even a hint; the
  // stage times are the set's (extraction once, each searched map's
  // search, votes, verification and pose added up). Errors are
  // returned as Localizer::Localize returns them, a map's own (a corrupt
  // block) with the map's index in the message. `answers` (optional) gets
  // one entry per map.
  Status Localize(const ImageView& image, const Camera& camera, const GravityReading* gravity,
                  const MapHint* hint, LocalizeResult* result,
                  std::vector<MapAnswer>* answers = nullptr);

  // The first query's lazy costs, paid now (Localizer::WarmUp) on the first
  // map only: the others are made when first searched.
  void WarmUp();

  size_t num_maps() const { return maps_.size(); }
  // Whether map i has been searched (its Localizer exists).
  bool touched(size_t i) const { return locs_[i] != nullptr; }

  // Is `a` a better answer than `b`? Localised beats not; then confidence,
  // then inliers, then verified matches (for the hint of a query that
  // localised nowhere).
  static bool Better(const LocalizeResult& a, const LocalizeResult& b);

 private:
  Localizer& MapLocalizer(size_t i);

  std::vector<const MapView*> maps_;
  LocalizerOptions opt_;
  std::vector<std::unique_ptr<Localizer>> locs_;
  SiftScratchPtr scratch_ = MakeSiftScratch();
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_MULTI_LOCALIZER_H_
