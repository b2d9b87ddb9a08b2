// The localizer's own types: options, query camera, gravity, result. Plain C++
// structs; capi/ translates the C API's structs to and from them (struct
// sizes, enum range checks), so the core never sees vloc/vloc.h. Here rather
// than in common/ because only the localizer and its callers use them; the
// image view, which features/ converts, is in common/image.h.
#ifndef VLOC_LOCALIZE_TYPES_H_
#define VLOC_LOCALIZE_TYPES_H_

#include <cstdint>

#include "common/camera.h"
#include "common/image.h"
#include "common/pose.h"
#include "common/status.h"
#include "features/sift.h"

namespace vloc {

// Values mirror vloc_solver (capi/ checks them with static_asserts).
enum class Solver : uint32_t {
  kAuto = 0,    // per query, from the evidence; in a result: no pose
  kPnp = 1,     // P3P in LO-RANSAC; gravity ignored for hypotheses
  kUpright = 2, // gravity-aligned 2-point solver
  // Liang et al., IPIN 2013: pitch and roll from gravity, yaw from vanishing
  // points aligned with the map's building directions, translation by the
  // constrained homography with scale from the sparse depth.
  kVpHomography = 3,
  kVpTranslation = 4,  // the same rotation, translation from 2D-3D matches
};
constexpr uint32_t kNumSolvers = 5;

// Whether `s` uses the gravity direction to make its hypotheses.
inline bool SolverUsesGravity(Solver s) {
  return s == Solver::kUpright || s == Solver::kVpHomography || s == Solver::kVpTranslation;
}
inline bool SolverUsesVanishingPoints(Solver s) {
  return s == Solver::kVpHomography || s == Solver::kVpTranslation;
}

// LocalizerOptions::candidate_group_spacings' default (CandidateGroupOptions).
constexpr double kCandidateGroupSpacings = 5.0;

struct LocalizerOptions {
  uint32_t max_image_size = 960;  // chosen by the issue-10 sweep (README, "Working size")
  // vloc's SIFT extracts the query with a fine octave below its first
  // (SiftOptions::fine_octave), on the global path only: on the prior path
  // (bench_tracker) it cost half again a tracked frame's time for no gain in
  // accuracy, so a tracked frame stays cheap. With max_image_size 640 it is
  // faster than the default on the shared real datasets and more accurate on
  // three of the four, but it is off by default: on the generated look-alike
  // malls it let two wrong places through as confident answers (README, "The
  // fine octave").
  bool fine_octave = false;
  uint32_t max_features = 1500;
  uint32_t num_candidates = 10;
  uint32_t num_pose_candidates = 3;
  uint32_t kd_max_checks = 64;
  uint32_t min_inliers = 20;
  double reprojection_error_px = 4.0;
  Solver solver = Solver::kAuto;
  uint32_t ransac_max_iterations = 1000;
  uint64_t random_seed = 1;
  // The prior path's extraction (issue 11): with a prior the guided matches
  // need fewer, coarser features, and extraction is most of a query's cost.
  // A fallback to global retrieval extracts again at the sizes above.
  uint32_t prior_max_image_size = 576;  // bench_tracker, seed 3: 640 px 0.39x, 576 px 0.34x the cold time
  uint32_t prior_max_features = 1000;
  // A global-path pose with fewer inliers than this gets a second look: the
  // map around it is projected into the query and the pose refined on what it
  // explains (localize/rematch.h). 0: never. 100 measured best for recall on
  // the generated malls and the shared datasets (README, "The second look");
  // every pose (UINT32_MAX) gives lower median errors for 1 to 2 ms a query,
  // but its recalibrated castle map answers one query fewer.
  uint32_t rematch_below_inliers = 100;
  // A candidate's pose is found on the correspondences of the candidates whose
  // cameras stand within this many camera spacings of its own, looking within
  // 45 degrees of it (localize/correspondences.h, CandidateGroupOptions).
  // 0: each candidate alone.
  double candidate_group_spacings = kCandidateGroupSpacings;
  // A global-path query that is not localised is tried once more with the
  // features of an oblique view of it added (AppendTiltedFeatures): the cost
  // of a second try falls on refused queries only. A frame the prior path
  // answers needs none (its fallback to global retrieval retries like any
  // query). A query extracted for several maps (LocalizeExtracted) does not
  // retry inside one map: MultiLocalizer retries it in every map when all of
  // them refused, with the oblique view extracted once.
  bool oblique_retry = true;
};

enum class GravityKind : uint32_t {
  kDirection = 0,      // pointing down, camera frame, any non-zero length
  kAccelerometer = 1,  // specific force at rest, camera frame: points up
};
constexpr uint32_t kNumGravityKinds = 2;

struct GravityReading {
  GravityKind kind = GravityKind::kDirection;
  double v[3] = {0, 0, 0};
};

// Where the camera is believed to be (issue 11): from the previous fix, the
// app's own visual-inertial odometry, or the tracker's prediction. With a
// prior the localizer matches against the map around the predicted view
// instead of retrieving globally (localize/guided.h).
struct PosePrior {
  Pose pose;                      // world to camera
  double position_sigma = 0.1;    // one standard deviation, map units, >= 0
  double rotation_sigma_deg = 2;  // one standard deviation, degrees, >= 0
};

// Which path produced a result. Values mirror vloc_path.
enum class LocalizePath : uint32_t {
  kNone = 0,            // the inputs were refused
  kGlobal = 1,          // global retrieval (no prior given)
  kPrior = 2,           // guided by the prior
  kPriorThenGlobal = 3, // the prior path found no pose within the prior; global retrieval ran
};
constexpr uint32_t kNumLocalizePaths = 4;

// Why a query has no pose (vloc_refusal; the values are the C API's).
enum class Refusal : uint32_t {
  kNone = 0,            // localised
  kNoPose = 1,          // no candidate verified, or no pose from the matches
  kFewInliers = 2,      // a pose with fewer than min_inliers inliers
  kAmbiguousPlace = 3,  // look-alike places explain the query about equally
  kLowConfidence = 4,   // a pose below the calibrated confidence's threshold
};

// Milliseconds per stage of one Localize call. On the prior path, vote_ms is
// the candidate selection and search_ms the guided matching.
struct StageTimes {
  double convert_ms = 0, extract_ms = 0, search_ms = 0, vote_ms = 0, verify_ms = 0, pose_ms = 0,
         total_ms = 0;
};

struct LocalizeResult {
  StatusCode status = StatusCode::kNotLocalised;  // kOk or kNotLocalised
  Pose pose;                                      // world to camera; valid when kOk
  uint32_t db_image_index = UINT32_MAX;           // a hint even when not localised
  uint32_t num_features = 0;
  // The SIFT contrast threshold the features were extracted at (lower than
  // the default 0.04 when the frame was poor in features, see
  // AdaptiveContrast) and the extractions that took; 0 and 0 when the
  // inputs were refused before extraction.
  double contrast_threshold = 0;
  uint32_t extractions = 0;
  uint32_t num_matches = 0;
  uint32_t num_verified = 0;
  uint32_t num_inliers = 0;
  uint32_t ransac_iterations = 0;
  double mean_reprojection_error_px = 0;  // when kOk
  double confidence = 0;                  // when kOk
  // The solver that produced the pose (kAuto when there is none), and whether
  // it used gravity: AUTO's P3P fallback does not.
  Solver solver = Solver::kAuto;
  bool used_gravity = false;
  StageTimes times;
  LocalizePath path = LocalizePath::kNone;
  bool has_calibrated_confidence = false;  // when kOk and the map is calibrated
  double retrieval_confidence = 0, pose_confidence = 0, predicted_position_error = 0;
  // The map the pose and db_image_index are in, by its index in a
  // MultiLocalizer's set (0 on one map); UINT32_MAX when no map gave even a
  // hint (db_image_index is UINT32_MAX too).
  uint32_t map_index = 0;
  Refusal refusal = Refusal::kNone;  // why not kOk, once localisation ran
  // The answer is the oblique retry's (LocalizerOptions::oblique_retry): the
  // first try was refused. Its counts and times include both tries.
  bool retried = false;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_TYPES_H_
