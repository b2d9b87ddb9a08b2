// Stage 5: a camera pose from one candidate's 2D-3D correspondences. The
// solver is P3P, the gravity-aligned 2-point solver, or one of the
// vanishing-point solvers of Liang et al., IPIN 2013 (pitch and roll from
// gravity, yaw candidates from vanishing points aligned with the map's
// building directions); each runs in LO-RANSAC and is refined. AUTO starts
// with upright when gravity is known and falls back to P3P, then to
// vanishing-point yaw, when the first choice finds too little support; after
// refinement it checks a weakly supported pose against the vanishing points
// (CheckPoseWithVanishingPoints).
#ifndef VLOC_LOCALIZE_POSE_ESTIMATION_H_
#define VLOC_LOCALIZE_POSE_ESTIMATION_H_

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <utility>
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
      : image_(&image), camera_(&camera), gravity_cam_(gravity_cam), building_(&building),
        gravity_world_(gravity_world) {}
  // Candidates known already (tests; a caller with vanishing points of its own).
  explicit LazyYawCandidates(std::vector<YawCandidate> yaws)
      : done_(true), yaws_(std::move(yaws)) {}
  const std::vector<YawCandidate>& Get();

 private:
  const ImageView* image_ = nullptr;
  const Camera* camera_ = nullptr;
  const Eigen::Vector3d gravity_cam_ = Eigen::Vector3d::Zero();
  const DominantDirections* building_ = nullptr;
  const Eigen::Vector3d gravity_world_ = Eigen::Vector3d::Zero();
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
  // Every tried candidate that gave a pose, in rank order (place_verification.h).
  struct Tried {
    uint32_t candidate = 0;  // index into the candidates
    RefinedPose pose;        // on its group's correspondences
    Solver solver = Solver::kAuto;
    uint32_t members = 1;    // candidates whose correspondences it used (its group)
    // Moved to a copy of its place by a look-alike link of the map
    // (place_verification.h): a pose to score there, with no correspondences
    // of its own there.
    bool linked = false;
  };
  std::vector<Tried> tried;
  // The poses fell at places that explain the query about equally well
  // (place_verification.h): the answer is NOT_LOCALISED.
  bool ambiguous_place = false;
};

// Walks `candidates` in rank order while they have kMinVerified verified
// matches: pools each one's correspondences; the first `max_tried` are tried
// for a pose on their group's correspondences (CandidateGroupOptions), the
// pose with the most inliers kept (the better-ranked on a tie), and each
// tried candidate that gives a pose gets its pose_inliers in its report.
// When none gives a pose, the candidates too weak to verify are tried the
// same way, in vote order, until one gives a pose (and at most `max_tried`),
// where their group holds at least two candidates and kMinVerified
// correspondences. The groups tried join the pool after the verified
// candidates' own correspondences.
// `correspondences` is over `candidates`. Errors: a keypoint block that does
// not decode.
Status EstimatePoseOverCandidates(const MapView& map, const PoseProblem& problem,
                                  uint32_t max_tried, CandidateCorrespondences* correspondences,
                                  std::vector<VerifiedCandidate>* candidates, CandidatesPose* out);

// AUTO's check of a weakly supported pose against the rotation that gravity
// and the vanishing points give, for frames with little to hold on to. On a
// blurred frame, or one that is mostly a blank wall, the inliers crowd into a
// strip of the image and the 2D-3D matches hardly constrain the rotation: the
// refined pose can turn several degrees, its translation following, and
// still explain as many matches (or more, when lent depths are off). The
// vanishing points fix the rotation independently of the matches; the
// translation with that rotation (translation_known_rotation.h) is then
// well posed even on a strip.
//
// The defaults, measured on vloc-sim's hard frames (seeds 3, 5, 7): the best
// vanishing-point rotation is usually within 0.1 to 0.6 degrees of the truth,
// at times 2 to 4 (the accelerometer's tilt error is up to 2); agree_deg
// 1.0 to 2.5, min_share 0.3 or 0.5 and a prior of 0.5 to 2 degrees all gave
// no pose more than 1 m off, 1 degree the most within (0.25 m, 2 deg).
struct VpCheck {
  // A pose within this of the nearest vanishing-point rotation is kept as it is.
  double agree_deg = 1.5;
  // Otherwise the vanishing-point pose replaces it when it has at least
  // min_inliers inliers and this share of the pose's.
  double min_share = 0.5;
  // The replacement is then refined with the vanishing-point rotation as a
  // prior of this standard deviation (RefineAbsolutePoseWithRotationPrior;
  // 0: not refined).
  double prior_sigma_deg = 1.0;
};

enum class VpCheckOutcome : uint8_t {
  kNoVanishingPoints,  // no yaw candidate: the pose stays
  kAgrees,             // the pose stays
  kReplaced,           // the vanishing-point pose replaced it
  kKept,               // they disagree and the vanishing-point pose has too little support
};

// `poses` holds the refined pose and its pool (refinement.h); on kReplaced
// its best pose, stats and solver (kVpTranslation) are the vanishing-point
// pose's, scored on the pool.
VpCheckOutcome CheckPoseWithVanishingPoints(const MapView& map, const PoseProblem& problem,
                                            const VpCheck& check, CandidatesPose* poses,
                                            double* disagreement_deg = nullptr);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_POSE_ESTIMATION_H_
