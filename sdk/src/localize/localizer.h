// The per-query pipeline, one stage per file (after Liang et al., IPIN 2013,
// section III, and InLoc, Taira et al., CVPR 2018, as the SPRING D2.1 report
// applies it):
//   query_features   SIFT at the working resolution, codes in the map's space;
//                    again at lower contrast on a frame poor in features
//   retrieval        kd-forest k-NN, votes per database image, top-K
//   verification     orientation consistency (0.2 rad), fundamental-matrix RANSAC,
//                    re-rank by verified matches
//   correspondences  2D-3D from the sparse depth (lent by the nearest keypoint);
//                    a candidate's group: the candidates at its place
//   pose_estimation  P3P / upright P2P / vanishing-point yaw in LO-RANSAC, AUTO's
//                    fallbacks; the best-supported pose over the best few candidates,
//                    each on its group's correspondences
//   refinement       re-scored on every candidate's matches, pooled, and refined;
//                    a weak pose checked against the vanishing points (AUTO)
//   confidence_features  the evidence the calibrated confidence model reads
// A query refused on the global path runs these stages once more, its
// features joined by an oblique view's (query_features.h,
// AppendTiltedFeatures; LocalizerOptions::oblique_retry).
// When nothing verifies the answer is NOT_LOCALISED, never a fallback pose.
#ifndef VLOC_LOCALIZE_LOCALIZER_H_
#define VLOC_LOCALIZE_LOCALIZER_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/pose.h"
#include "common/status.h"
#include "confidence/confidence.h"
#include "features/vloc_sift.h"
#include "geometry/vanishing.h"
#include "index/kd_forest.h"
#include "localize/guided.h"
#include "localize/keypoint_cache.h"
#include "localize/place_verification.h"
#include "localize/rematch.h"
#include "localize/pose_estimation.h"
#include "localize/query_features.h"
#include "localize/types.h"
#include "localize/verification.h"
#include "map/map_reader.h"

namespace vloc {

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
  // Whether AUTO checked a weak pose against the vanishing points, and how
  // that came out (CheckPoseWithVanishingPoints).
  bool vp_checked = false;
  VpCheckOutcome vp_check = VpCheckOutcome::kNoVanishingPoints;
  // The second look at a weakly supported pose (rematch.h).
  RematchStats rematch;
};

class Localizer {
 public:
  // `map` must outlive the localizer. Options must already be validated.
  Localizer(const MapView* map, const LocalizerOptions& options);

  // Validates the inputs and localises. Errors (kInvalidArgument with the
  // reason; kMapCorrupt when a keypoint block does not decode) are returned;
  // otherwise the status is ok and result->status says kOk or kNotLocalised.
  // `image` and `gravity` (nullptr: none) are borrowed for the call.
  Status Localize(const ImageView& image, const Camera& camera,
                  const GravityReading* gravity, LocalizeResult* result,
                  LocalizeDetails* details = nullptr) {
    return Localize(image, camera, gravity, nullptr, result, details);
  }
  // The same with a pose prior (nullptr: none). With one, the database images
  // around the predicted view are matched by projection (localize/guided.h)
  // and global retrieval runs only when that finds no pose within the prior's
  // gate; result->path says which. A prior with a non-finite value or a
  // negative sigma is kInvalidArgument.
  Status Localize(const ImageView& image, const Camera& camera, const GravityReading* gravity,
                  const PosePrior* prior, LocalizeResult* result,
                  LocalizeDetails* details = nullptr);
  // A query another object extracted (MultiLocalizer: once for all its maps),
  // localised on the global path: `features` as ExtractQuery left them (no
  // codes), from `image` at this localizer's max_image_size and max_features
  // with this map's extractor, and their SIFT `descriptors`. The result has
  // no convert time, and extract_ms is the encoding into this map's codes.
  // `neighbours` (optional, in and out): this map's kd-forest neighbours of
  // the first features, from an earlier call on the same query whose
  // features these extend (MultiLocalizer's oblique retry); only the rest are
  // searched, and it ends with all of them.
  struct Extracted {
    const QueryFeatures* features = nullptr;
    const cv::Mat* descriptors = nullptr;
    std::vector<std::vector<Neighbour>>* neighbours = nullptr;
  };
  Status LocalizeExtracted(const ImageView& image, const Camera& camera,
                           const GravityReading* gravity, const Extracted& query,
                           LocalizeResult* result, LocalizeDetails* details = nullptr);
  const LocalizerOptions& options() const { return opt_; }
  const MapView& map() const { return *map_; }
  // The median nearest-neighbour distance of the database cameras, map units.
  double camera_spacing() const { return camera_spacing_; }

  // The prior path's settings (tests and benches change them).
  GuidedOptions& guided_options() { return guided_; }

  // The message names the option that is wrong.
  static Status ValidateOptions(const LocalizerOptions& options);

  // Runs the query path once on synthetic input (localize/warm_up.h), so the
  // first real query costs what the others do: vloc_localizer_create calls it.
  // It changes no result. Failures are left to the queries to report.
  void WarmUp();

  // Calibration (vloc-map calibrate): database images that must not be
  // candidates, e.g. the held-out image itself. Empty: none.
  void SetExcludedImages(std::vector<char> excluded) { excluded_ = std::move(excluded); }
  // Replaces the map's confidence model (calibration evaluates candidates).
  void SetConfidenceModel(const ConfidenceModel& m) { model_ = m; }
  const ConfidenceModel& confidence_model() const { return model_; }

  // What Solver::kAuto becomes for a query (bench_solvers measured it).
  static Solver AutoSolver(bool can_use_gravity);

  // Diagnostics (bench_memory attributes heap peaks to stages with it): as
  // each stage of Localize ends, `fn(user, stage)` is called with the stage's
  // name: "convert", "extract", "search", "vote", "verify", "pose",
  // "confidence". nullptr (the default): none.
  using StageObserver = void (*)(void* user, const char* stage);
  void SetStageObserver(StageObserver fn, void* user) {
    observer_ = fn;
    observer_user_ = user;
  }

 private:
  Status LocalizeImpl(const ImageView& image, const Camera& camera, const GravityReading* gravity,
                      const PosePrior* prior, const Extracted* pre, LocalizeResult* result,
                      LocalizeDetails* details);
  // The inputs checked; the gravity direction, camera frame (zero when none).
  Status CheckInputs(const Camera& camera, uint32_t width, uint32_t height,
                     const GravityReading* gravity,
                     Eigen::Vector3d* gravity_cam) const;
  // The pose stage's inputs for one query (options, gravity when usable).
  PoseProblem MakePoseProblem(const Camera& K, bool can_use_gravity,
                              const Eigen::Vector3d& gravity_cam, LazyYawCandidates* yaws) const;
  // The confidence model's pose evidence (all zero without a pose).
  PoseFeatures PoseEvidenceOf(const CandidatesPose& poses, const QueryFeatures& q,
                              const ImageView& image, bool can_use_gravity,
                              const Eigen::Vector3d& gravity_cam) const;
  void FillDetails(const std::vector<VerifiedCandidate>& candidates, uint32_t total_votes,
                   const QueryFeatures& q, const CandidatesPose& poses,
                   const RetrievalFeatures& rf, const PoseFeatures& pf,
                   LocalizeDetails* details) const;
  // The answer: counts, solver, and the localised decision with its confidence
  // (the calibrated model's, or monotone in the inliers on an uncalibrated map).
  // `calibrated`: the map's model applies (it was trained on the global
  // path's evidence; the prior path's confidence is the inlier count's).
  void FillResult(const CandidatesPose& poses, const RetrievalFeatures& rf, const PoseFeatures& pf,
                  bool calibrated, LocalizeResult* result) const;
  // What guided matching reads of a query (the prior path, the places).
  static GuidedQuery GuidedQueryOf(const QueryFeatures& q, double width, double height);
  // The prior path: candidates, guided matches, pose. *accepted when the pose
  // has min_inliers and lies within the prior's gate.
  Status PriorPath(const PosePrior& prior, const QueryFeatures& q, double width, double height,
                   const PoseProblem& problem, LocalizeResult* result, CandidatesPose* poses,
                   bool* accepted);
  // Global retrieval: search, votes, verification, pose over the candidates.
  // `width` x `height`: the working image; `places` receives the
  // verification against look-alikes, `rematch` the second look.
  // `neighbours` holds the kd-forest neighbours of q's first features from an
  // earlier pass on the same query (empty: none); only the rest are searched,
  // and it ends with all of q's.
  Status GlobalPath(const QueryFeatures& q, const PoseProblem& problem, double width,
                    double height, LocalizeResult* result, std::vector<VerifiedCandidate>* cands,
                    uint32_t* total_votes, CandidatesPose* poses, PlaceVerification* places,
                    RematchStats* rematch, std::vector<std::vector<Neighbour>>* neighbours);
  // Whether the second look runs: on, and the confidence model (if any) was
  // calibrated with it (feature set 3 on).
  bool RematchOn() const;
  void StageDone(const char* stage) const {
    if (observer_ != nullptr) observer_(observer_user_, stage);
  }

  const MapView* map_;
  LocalizerOptions opt_;
  KdSearcher searcher_;
  KeypointCache keypoints_;
  SiftScratchPtr sift_scratch_ = MakeSiftScratch();  // the query pyramid, kept between frames
  std::vector<char> excluded_;
  ConfidenceModel model_;          // empty when the map is not calibrated
  double camera_spacing_ = 1.0;    // median nearest-neighbour distance of database cameras
  DominantDirections building_;    // the map's building directions, for vanishing-point yaw
  bool has_building_ = false;
  GuidedOptions guided_;
  PlaceVerificationOptions place_;
  // Where the database images are and look, read on first use (Views()).
  const std::vector<DatabaseView>& Views() {
    if (views_.empty()) views_ = DatabaseViews(*map_);
    return views_;
  }
  std::vector<DatabaseView> views_;
  StageObserver observer_ = nullptr;
  void* observer_user_ = nullptr;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_LOCALIZER_H_
