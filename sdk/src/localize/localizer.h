// The per-query pipeline (seed 000 section III, seed 001 section 2):
//   SIFT at the working resolution -> codes in the map's descriptor space ->
//   kd-forest k-NN -> votes per database image -> top-K -> per candidate: the
//   orientation-consistency test (0.2 rad) and fundamental-matrix RANSAC ->
//   re-rank by verified matches -> 2D-3D from the sparse depth -> P3P (or
//   upright P2P with gravity) in LO-RANSAC, refined -> the best-supported pose
//   over the best few candidates, pooled with the others' matches and refined.
// When nothing verifies the answer is NOT_LOCALISED, never a fallback pose.
#ifndef VLOC_LOCALIZE_LOCALIZER_H_
#define VLOC_LOCALIZE_LOCALIZER_H_

#include <opencv2/core.hpp>

#include <cstdint>
#include <list>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/pose.h"
#include "confidence/confidence.h"
#include "geometry/vanishing.h"
#include "common/status.h"
#include "index/kd_forest.h"
#include "map/map_reader.h"
#include "vloc/vloc.h"

namespace vloc {

struct CandidateReport {
  uint32_t image = 0;
  uint32_t votes = 0;
  uint32_t matches = 0;       // tentative matches to this image
  uint32_t orientation_ok = 0;// after the orientation-consistency test
  uint32_t verified = 0;      // fundamental-matrix inliers
  uint32_t pose_inliers = 0;  // 0 when no pose was tried
};

struct InlierMatch {
  Eigen::Vector2f query_px;  // original query image pixels (as passed, distorted)
  uint32_t db_image;
  Eigen::Vector2f db_px;     // database working pixels (undistorted)
  Eigen::Vector3f point;     // the world point used (from the sparse depth)
};

struct LocalizeDetails {
  std::vector<CandidateReport> candidates;  // in final (re-ranked) order
  uint32_t total_votes = 0;
  std::vector<InlierMatch> inliers;         // of the returned pose (empty if none)
  RetrievalFeatures retrieval_features{};
  PoseFeatures pose_features{};
  bool have_pose = false;  // a pose was estimated (it may still be NOT_LOCALISED)
  Pose pose;               // that pose, for calibration
};

class Localizer {
 public:
  // `map` must outlive the localizer. Options must already be validated.
  Localizer(const MapView* map, const vloc_localizer_options& options);

  // Validates the inputs (errors: VLOC_ERROR_INVALID_ARGUMENT with the reason in
  // *error) and localises. Returns VLOC_OK or VLOC_NOT_LOCALISED on success.
  vloc_status Localize(const vloc_image& image, const vloc_camera& camera,
                       const vloc_gravity* gravity, vloc_result* result, std::string* error,
                       LocalizeDetails* details = nullptr);

  static Status ValidateOptions(const vloc_localizer_options& options);

  // Calibration (vloc-map calibrate): database images that must not be
  // candidates, e.g. the held-out image itself. Empty: none.
  void SetExcludedImages(std::vector<char> excluded) { excluded_ = std::move(excluded); }
  // Replaces the map's confidence model (calibration evaluates candidates).
  void SetConfidenceModel(const ConfidenceModel& m) { model_ = m; }
  const ConfidenceModel& confidence_model() const { return model_; }

  // What VLOC_SOLVER_AUTO becomes for a query (bench_solvers measured it).
  static vloc_solver AutoSolver(bool can_use_gravity);

 private:
  const std::vector<DbKeypoint>& Keypoints(uint32_t image);

  const MapView* map_;
  vloc_localizer_options opt_;
  KdSearcher searcher_;
  // Decoded keypoint blocks, least recently used first out; bounded.
  std::list<std::pair<uint32_t, std::vector<DbKeypoint>>> cache_;
  std::unordered_map<uint32_t, decltype(cache_)::iterator> cache_index_;
  std::vector<char> excluded_;
  ConfidenceModel model_;          // empty when the map is not calibrated
  double camera_spacing_ = 1.0;    // median nearest-neighbour distance of database cameras
  DominantDirections building_;    // the map's building directions, for vanishing-point yaw
  bool has_building_ = false;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_LOCALIZER_H_
