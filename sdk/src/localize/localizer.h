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
#include "localize/types.h"
#include "map/map_reader.h"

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
  Localizer(const MapView* map, const LocalizerOptions& options);

  // Validates the inputs and localises. Errors (kInvalidArgument with the
  // reason; kMapCorrupt when a keypoint block does not decode) are returned;
  // otherwise the status is ok and result->status says kOk or kNotLocalised.
  // `image` and `gravity` (nullptr: none) are borrowed for the call.
  Status Localize(const ImageView& image, const QueryIntrinsics& camera,
                  const GravityReading* gravity, LocalizeResult* result,
                  LocalizeDetails* details = nullptr);

  // The message names the option that is wrong.
  static Status ValidateOptions(const LocalizerOptions& options);

  // Calibration (vloc-map calibrate): database images that must not be
  // candidates, e.g. the held-out image itself. Empty: none.
  void SetExcludedImages(std::vector<char> excluded) { excluded_ = std::move(excluded); }
  // Replaces the map's confidence model (calibration evaluates candidates).
  void SetConfidenceModel(const ConfidenceModel& m) { model_ = m; }
  const ConfidenceModel& confidence_model() const { return model_; }

  // What VLOC_SOLVER_AUTO becomes for a query (bench_solvers measured it).
  static Solver AutoSolver(bool can_use_gravity);

 private:
  Status Keypoints(uint32_t image, const std::vector<DbKeypoint>** keypoints);

  const MapView* map_;
  LocalizerOptions opt_;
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
