// Stage 5: a camera pose from one candidate's 2D-3D correspondences. The
// solver is P3P, the gravity-aligned 2-point solver, or one of the
// vanishing-point solvers of Liang et al., IPIN 2013 (pitch and roll from
// gravity, yaw candidates from vanishing points aligned with the map's
// building directions); each runs in LO-RANSAC and is refined. AUTO starts
// with upright when gravity is known and falls back to P3P, then to
// vanishing-point yaw, when the first choice finds too little support.
#ifndef VLOC_LOCALIZE_POSE_ESTIMATION_H_
#define VLOC_LOCALIZE_POSE_ESTIMATION_H_

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/image.h"
#include "common/pose.h"
#include "common/status.h"
#include "geometry/absolute_pose.h"
#include "geometry/vanishing.h"
#include "geometry/yaw_from_vp.h"
#include "localize/correspondences.h"
#include "localize/keypoint_cache.h"
#include "localize/refinement.h"
#include "localize/types.h"
#include "localize/verification.h"
#include "map/map_reader.h"

namespace vloc {

// Rotation hypotheses from gravity and vanishing points, computed on first
// use: line detection costs 10-30 ms, and most queries never need them. The
// grey image is made from the query image only then too, so the query does not
// hold a full-size grey copy through extraction, its memory peak.
class LazyYawCandidates {
 public:
  // `image` (already checked by ImageToGray), `camera` and `building` are
  // borrowed and must outlive this object.
  LazyYawCandidates(const ImageView& image, const Camera& camera,
                    const Eigen::Vector3d& gravity_cam, const DominantDirections& building,
                    const Eigen::Vector3d& gravity_world)
      : image_(image), camera_(camera), gravity_cam_(gravity_cam), building_(building),
        gravity_world_(gravity_world) {}
  const std::vector<YawCandidate>& Get();

 private:
  const ImageView& image_;
  const Camera& camera_;
  const Eigen::Vector3d gravity_cam_;
  const DominantDirections& building_;
  const Eigen::Vector3d gravity_world_;
  bool done_ = false;
  std::vector<YawCandidate> yaws_;
};

struct PoseProblem {
  AbsolutePoseOptions ransac;  // threshold, iterations, seed, gravity when usable
  Camera K;                  // query intrinsics, working pixels
  Solver requested = Solver::kAuto;
  Solver first_choice = Solver::kPnp;  // what `requested` is for this query
  bool can_use_gravity = false;        // query gravity and map gravity both known
  bool has_building = false;           // the map has building directions
  uint32_t min_inliers = 20;           // below this AUTO tries the fallbacks
  LazyYawCandidates* yaws = nullptr;   // for the vanishing-point solvers
};

struct CandidatePose {
  bool solved = false;
  Pose pose;
  AbsolutePoseStats stats;
  Solver solver = Solver::kAuto;  // the one that produced `pose`
};

// Pose of the query from `c`, which came from database image `db_image`.
CandidatePose EstimateCandidatePose(const MapView& map, const PoseProblem& problem,
                                    const Correspondences& c, uint32_t db_image);

// The best-supported pose over the verified candidates, and the pool of
// correspondences it is re-scored on (refinement.h).
struct CandidatesPose {
  bool solved = false;
  RefinedPose best;               // num_matches: correspondences of its own candidate
  Solver solver = Solver::kAuto;  // the one that produced `best`
  Correspondences pool;           // every candidate walked, see AddToPool
};

// Walks `candidates` in rank order while they have kMinVerified verified
// matches: builds each one's correspondences and pools them; the first
// `max_tried` are tried for a pose, the pose with the most inliers kept (the
// better-ranked on a tie), and each tried candidate that gives a pose gets
// its pose_inliers in its report. Errors: a keypoint block that does not decode.
Status EstimatePoseOverCandidates(const MapView& map, const PoseProblem& problem,
                                  const std::vector<Eigen::Vector2d>& query_px, uint32_t max_tried,
                                  KeypointCache* keypoints,
                                  std::vector<VerifiedCandidate>* candidates, CandidatesPose* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_POSE_ESTIMATION_H_
