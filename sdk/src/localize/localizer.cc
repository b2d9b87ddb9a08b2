#include "localize/localizer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "common/timer.h"
#include "localize/confidence_features.h"
#include "localize/correspondences.h"
#include "localize/pose_estimation.h"
#include "localize/query_features.h"
#include "localize/refinement.h"
#include "localize/retrieval.h"
#include "localize/warm_up.h"

namespace vloc {
namespace {

bool Finite(double v) { return std::isfinite(v); }

// A pose with fewer inliers than this many times min_inliers is weakly
// supported: AUTO checks it against the vanishing points. The shared
// datasets' poses have 84 and more (min_inliers 20), the sim mall's 85 and
// more; the hard frames that went wrong without the check, 25 to 57.
constexpr double kWeakSupport = 3.0;

Status Invalid(const std::string& why) { return {StatusCode::kInvalidArgument, why}; }

Status OutOfRange(const char* name, uint64_t value, const char* range) {
  return Invalid(std::string(name) + " must be " + range + " (got " + std::to_string(value) + ")");
}

}  // namespace

Solver Localizer::AutoSolver(bool can_use_gravity) {
  return can_use_gravity ? Solver::kUpright : Solver::kPnp;
}

Localizer::Localizer(const MapView* map, const LocalizerOptions& options)
    : map_(map), opt_(options), searcher_(map->index()), keypoints_(map) {
  place_.min_inliers = options.min_inliers;
  {
    std::vector<Eigen::Vector3d> dirs;
    std::vector<double> weights;
    bool manhattan = false;
    if (map->building_directions(&dirs, &weights, &manhattan)) {
      for (size_t i = 0; i < dirs.size(); ++i) building_.directions.push_back({dirs[i], weights[i]});
      building_.manhattan = manhattan;
      has_building_ = true;
    }
  }
  model_ = map->confidence_model();  // checked at open; empty when uncalibrated
  // The database cameras' spacing: the unit of the retrieval-proximity
  // feature, of the prior path's candidate selection and of the places told
  // apart against look-alikes.
  std::vector<Eigen::Vector3d> centres(map->num_images());
  for (uint32_t i = 0; i < map->num_images(); ++i) centres[i] = map->image_pose(i).Centre();
  const double spacing = MedianCameraSpacing(centres);
  if (spacing > 0) camera_spacing_ = spacing;
}

void Localizer::WarmUp() {
  // A synthetic query at the working size (twice on a map of OpenCV's
  // extractor, warm_up.h says why), with gravity where the map has it: its
  // extraction grows the heap to the pyramid's size and initialises OpenCV's
  // filters and thread pool; its search, votes and whatever it verifies warm
  // the rest.
  WarmUpQuery w;
  MakeWarmUpQuery(opt_.max_image_size, &w);
  LocalizeResult result;
  for (int i = 0; i < WarmUpRuns(*map_); ++i) {
    (void)Localize(w.image, w.camera, map_->gravity_known() ? &w.down : nullptr, &result);
  }
  // What a synthetic query rarely reaches.
  WarmUpVerification();
  WarmUpKeypointDecoding(*map_);
}

Status Localizer::ValidateOptions(const LocalizerOptions& o) {
  if (o.max_image_size < 64 || o.max_image_size > 8192) {
    return OutOfRange("max_image_size", o.max_image_size, "64 to 8192");
  }
  if (o.max_features < 16 || o.max_features > 65536) {
    return OutOfRange("max_features", o.max_features, "16 to 65536");
  }
  if (o.prior_max_image_size < 64 || o.prior_max_image_size > 8192) {
    return OutOfRange("prior_max_image_size", o.prior_max_image_size, "64 to 8192");
  }
  if (o.prior_max_features < 16 || o.prior_max_features > 65536) {
    return OutOfRange("prior_max_features", o.prior_max_features, "16 to 65536");
  }
  if (o.num_candidates < 1 || o.num_candidates > 1000) {
    return OutOfRange("num_candidates", o.num_candidates, "1 to 1000");
  }
  if (o.num_pose_candidates < 1) return OutOfRange("num_pose_candidates", 0, ">= 1");
  if (o.kd_max_checks < 1) return OutOfRange("kd_max_checks", 0, ">= 1");
  if (o.min_inliers < 4) return OutOfRange("min_inliers", o.min_inliers, ">= 4");
  if (o.ransac_max_iterations < 1) return OutOfRange("ransac_max_iterations", 0, ">= 1");
  if (!(o.candidate_group_spacings >= 0) || !Finite(o.candidate_group_spacings)) {
    return Invalid("candidate_group_spacings must be finite and >= 0");
  }
  if (!(o.reprojection_error_px > 0) || !Finite(o.reprojection_error_px)) {
    return Invalid("reprojection_error_px must be a positive number");
  }
  if (uint32_t(o.solver) >= kNumSolvers) return Invalid("solver is not a known solver");
  return Status::Ok();
}

namespace {

// OpenCV's radial model r_d = r (1 + k1 r^2 + k2 r^4) must grow with r out to
// the image's corners, or distinct rays land on one pixel and undistortion has
// no answer (k1 = 1e30 gave uninitialised values inside cv::undistortPoints).
// Nor may it scale a radius by more than 5 or less than 0.2 there (k1 = 1e30,
// which grows monotonically, broke the same solver). Real lenses, barrel or
// pincushion, pass easily; |p1|, |p2| <= 1 likewise.
Status CheckDistortion(const Camera& k, uint32_t width, uint32_t height) {
  const auto describe = [&] {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "k1=%g k2=%g p1=%g p2=%g", k.k1, k.k2, k.p1, k.p2);
    return std::string(buf);
  };
  if (!(Finite(k.k1) && Finite(k.k2) && Finite(k.p1) && Finite(k.p2))) {
    return Invalid("camera distortion coefficients must be finite (" + describe() + ")");
  }
  const double dx = std::max(k.cx + 0.5, double(width) - 0.5 - k.cx) / k.fx;
  const double dy = std::max(k.cy + 0.5, double(height) - 0.5 - k.cy) / k.fy;
  const double r_max = std::sqrt(dx * dx + dy * dy);
  bool plausible = std::abs(k.p1) <= 1 && std::abs(k.p2) <= 1;
  for (int i = 1; i <= 32 && plausible; ++i) {
    const double r2 = std::pow(r_max * i / 32, 2);
    const double factor = 1 + k.k1 * r2 + k.k2 * r2 * r2;  // r_d / r
    plausible = 1 + 3 * k.k1 * r2 + 5 * k.k2 * r2 * r2 > 0 &&  // d r_d / d r
                factor >= 0.2 && factor <= 5;
  }
  if (!plausible) {
    return Invalid("camera distortion (" + describe() +
                   ") folds or stretches the image more than a lens can within its corners: "
                   "check the coefficients (OpenCV's model, normalised coordinates) or pass "
                   "the camera without them");
  }
  return Status::Ok();
}

}  // namespace

Status Localizer::CheckInputs(const Camera& camera, uint32_t width, uint32_t height,
                              const GravityReading* gravity, Eigen::Vector3d* g_cam) const {
  if (!(camera.fx > 0) || !(camera.fy > 0) || !Finite(camera.fx) || !Finite(camera.fy) ||
      !Finite(camera.cx) || !Finite(camera.cy)) {
    return Invalid("camera intrinsics must be finite with fx, fy > 0 (pixels of the image passed)");
  }
  if (camera.has_distortion) {
    const Status st = CheckDistortion(camera, width, height);
    if (!st.ok()) return st;
  }
  *g_cam = Eigen::Vector3d::Zero();
  const bool have_gravity = gravity != nullptr;
  if (have_gravity) {
    const Eigen::Vector3d v(gravity->v[0], gravity->v[1], gravity->v[2]);
    if (!v.allFinite() || v.norm() < 1e-6) {
      return Invalid("gravity must be a finite, non-zero vector (pass NULL when there is none)");
    }
    if (gravity->kind == GravityKind::kDirection) {
      *g_cam = v.normalized();
    } else if (gravity->kind == GravityKind::kAccelerometer) {
      *g_cam = -v.normalized();  // specific force points away from the ground
    } else {
      return Invalid("unknown gravity kind");
    }
  }
  const bool vp_solver =
      opt_.solver == Solver::kVpHomography || opt_.solver == Solver::kVpTranslation;
  if ((opt_.solver == Solver::kUpright || vp_solver) && (!have_gravity || !map_->gravity_known())) {
    return Invalid(have_gravity ? "this solver needs a map built with --gravity"
                                : "this solver needs a gravity vector");
  }
  if (vp_solver && !has_building_) {
    return Invalid("the vanishing-point solvers need a map with building directions "
                   "(build it with --gravity)");
  }
  return Status::Ok();
}

PoseProblem Localizer::MakePoseProblem(const Camera& K, bool can_use_gravity,
                                       const Eigen::Vector3d& g_cam,
                                       LazyYawCandidates* yaws) const {
  PoseProblem problem;
  problem.ransac.max_reprojection_error_px = opt_.reprojection_error_px;
  problem.ransac.max_iterations = opt_.ransac_max_iterations;
  problem.ransac.seed = opt_.random_seed;
  if (can_use_gravity) {
    problem.ransac.gravity_cam = g_cam;
    problem.ransac.gravity_world = map_->gravity_world();
  }
  problem.K = K;
  problem.requested = opt_.solver;
  problem.first_choice = opt_.solver == Solver::kAuto ? AutoSolver(can_use_gravity) : opt_.solver;
  problem.can_use_gravity = can_use_gravity;
  problem.has_building = has_building_;
  problem.min_inliers = opt_.min_inliers;
  problem.yaws = yaws;
  return problem;
}

PoseFeatures Localizer::PoseEvidenceOf(const CandidatesPose& poses, const QueryFeatures& q,
                                       const ImageView& image, bool can_use_gravity,
                                       const Eigen::Vector3d& g_cam) const {
  if (!poses.solved) return PoseFeatures();
  PoseEvidence e;
  e.pose = &poses.best;
  e.pool = &poses.pool;
  e.K = q.K;
  e.threshold_px = opt_.reprojection_error_px;
  e.image_width = double(image.width) * q.scale;
  e.image_height = double(image.height) * q.scale;
  e.gravity = can_use_gravity;
  e.gravity_cam = g_cam;
  e.gravity_world = map_->gravity_world();
  return ComputePoseFeatures(e);
}

void Localizer::FillDetails(const std::vector<VerifiedCandidate>& cands, uint32_t total_votes,
                            const QueryFeatures& q, const CandidatesPose& poses,
                            const RetrievalFeatures& rf, const PoseFeatures& pf,
                            LocalizeDetails* details) const {
  details->candidates.clear();
  for (const VerifiedCandidate& v : cands) details->candidates.push_back(v.report);
  details->total_votes = total_votes;
  // The final inliers, in original query pixels, for match overlays.
  const double thr2 = opt_.reprojection_error_px * opt_.reprojection_error_px;
  const Correspondences& pool = poses.pool;
  details->inliers.clear();
  for (size_t i = 0; poses.solved && i < pool.size(); ++i) {
    if (!IsInlier(poses.best.pose, q.K, pool, i, thr2)) continue;
    const cv::Point2f& qo = q.original_px[pool.query[i]];
    details->inliers.push_back({Eigen::Vector2f(qo.x, qo.y), pool.db_image[i], pool.db_px[i],
                                pool.p3[i].cast<float>()});
  }
  details->retrieval_features = rf;
  details->pose_features = pf;
  details->have_pose = poses.solved;
  details->pose = poses.best.pose;
}

void Localizer::FillResult(const CandidatesPose& poses, const RetrievalFeatures& rf,
                           const PoseFeatures& pf, bool calibrated, LocalizeResult* result) const {
  const RefinedPose& best = poses.best;
  const bool have_pose = poses.solved;
  result->num_matches = best.num_matches;
  result->ransac_iterations = best.stats.iterations;
  result->num_inliers = have_pose ? best.stats.num_inliers : 0;
  // The solver that produced the pose: AUTO's P3P fallback uses no gravity.
  result->solver = have_pose ? poses.solver : Solver::kAuto;
  result->used_gravity = have_pose && SolverUsesGravity(poses.solver);
  // The first reason there is no answer, in the order an app can act on it:
  // look-alike places the query cannot tell apart come before the inliers.
  Refusal refusal = !have_pose                                   ? Refusal::kNoPose
                    : poses.ambiguous_place                      ? Refusal::kAmbiguousPlace
                    : best.stats.num_inliers < opt_.min_inliers  ? Refusal::kFewInliers
                                                                 : Refusal::kNone;
  ConfidenceOutput conf;
  if (refusal == Refusal::kNone && calibrated) {
    conf = Evaluate(model_, rf, pf);
    if (conf.overall < model_.threshold) refusal = Refusal::kLowConfidence;
  } else if (refusal == Refusal::kNone) {
    // Uncalibrated map: monotone in the inlier count, 0.5 at twice the minimum.
    const double x = (double(best.stats.num_inliers) - 2.0 * opt_.min_inliers) / (0.5 * opt_.min_inliers);
    conf.overall = 1.0 / (1.0 + std::exp(-x));
  }
  const bool localised = refusal == Refusal::kNone;
  if (localised) {
    result->pose = best.pose;
    result->mean_reprojection_error_px = best.stats.mean_reprojection_error_px;
    result->confidence = conf.overall;
    if (calibrated) {
      result->retrieval_confidence = conf.retrieval;
      result->pose_confidence = conf.pose;
      result->predicted_position_error = conf.predicted_error;
      result->has_calibrated_confidence = true;
    }
  }
  result->status = localised ? StatusCode::kOk : StatusCode::kNotLocalised;
  result->refusal = refusal;
}

GuidedQuery Localizer::GuidedQueryOf(const QueryFeatures& q, double width, double height) {
  GuidedQuery gq;
  gq.work_px = &q.work_px;
  gq.codes = q.codes.data();
  gq.K = q.K;
  gq.width = width;
  gq.height = height;
  return gq;
}

Status Localizer::PriorPath(const PosePrior& prior, const QueryFeatures& q, double width,
                            double height, const PoseProblem& problem, LocalizeResult* result,
                            CandidatesPose* poses, bool* accepted) {
  Timer lap;
  *accepted = false;
  *poses = CandidatesPose();
  const std::vector<uint32_t> images =
      SelectPriorCandidates(Views(), prior, camera_spacing_, guided_, excluded_);
  result->times.vote_ms += lap.LapMs();
  StageDone("vote");
  const GuidedQuery gq = GuidedQueryOf(q, width, height);
  Correspondences& c = poses->pool;
  Status st = GuidedMatch(*map_, images, prior, gq, guided_, &keypoints_, &c);
  if (!st.ok()) return st;
  result->num_verified = uint32_t(c.size());
  if (!images.empty()) result->db_image_index = images[0];
  result->times.search_ms += lap.LapMs();
  StageDone("search");
  if (c.size() >= opt_.min_inliers) {
    const CandidatePose cp = EstimateCandidatePose(*map_, problem, c, images[0]);
    if (cp.solved) {
      poses->solved = true;
      poses->best.pose = cp.pose;
      poses->best.stats = cp.stats;
      poses->best.num_matches = uint32_t(c.size());
      poses->solver = cp.solver;
      // The image most inliers came from is the hint.
      std::vector<uint32_t> count(images.size(), 0);
      for (size_t i = 0; i < c.size(); ++i) {
        if (i >= cp.stats.inlier_mask.size() || !cp.stats.inlier_mask[i]) continue;
        for (size_t k = 0; k < images.size(); ++k) count[k] += c.db_image[i] == images[k];
      }
      result->db_image_index =
          images[size_t(std::max_element(count.begin(), count.end()) - count.begin())];
      *accepted = cp.stats.num_inliers >= opt_.min_inliers &&
                  WithinPriorGate(cp.pose, prior, guided_);
    }
  }
  result->times.pose_ms += lap.LapMs();
  return Status::Ok();
}

Status Localizer::GlobalPath(const QueryFeatures& q, const PoseProblem& problem, double width,
                             double height, LocalizeResult* result,
                             std::vector<VerifiedCandidate>* cands, uint32_t* total_votes,
                             CandidatesPose* poses, PlaceVerification* places,
                             RematchStats* rematch,
                             std::vector<std::vector<Neighbour>>* neighbours) {
  Timer lap;
  // Only the features not searched yet (the retry's added ones): a feature's
  // neighbours depend on its code alone.
  const size_t searched = std::min(neighbours->size(), q.size());
  neighbours->resize(searched);
  std::vector<std::vector<Neighbour>> added;
  Status st = SearchNeighbours(*map_, &searcher_, q.codes.data() + searched * map_->descriptor_dim(),
                               q.size() - searched, opt_.kd_max_checks, &added);
  if (!st.ok()) return st;
  for (std::vector<Neighbour>& n : added) neighbours->push_back(std::move(n));
  result->times.search_ms += lap.LapMs();
  StageDone("search");

  RetrievalVotes votes;
  VoteForImages(*map_, *neighbours, excluded_, opt_.num_candidates, &votes);
  result->db_image_index = votes.ranked.empty() ? UINT32_MAX : votes.ranked[0].second;
  *total_votes = votes.total_votes;
  result->times.vote_ms += lap.LapMs();
  StageDone("vote");

  st = VerifyCandidates(votes, q.work_px, q.angle_deg, &keypoints_, cands);
  if (!st.ok()) return st;
  if (!cands->empty() && (*cands)[0].report.verified > 0) {
    result->db_image_index = (*cands)[0].report.image;
  }
  result->num_verified = cands->empty() ? 0 : (*cands)[0].report.verified;
  result->times.verify_ms += lap.LapMs();
  StageDone("verify");

  CandidateGroupOptions group;
  group.radius_spacings = opt_.candidate_group_spacings;
  CandidateCorrespondences correspondences(*map_, *cands, q.work_px, &keypoints_, Views(),
                                           camera_spacing_, group);
  st = EstimatePoseOverCandidates(*map_, problem, opt_.num_pose_candidates, &correspondences, cands,
                                  poses);
  if (!st.ok()) return st;
  // Candidates at different places: the map around each explains the query.
  PlaceQuery pq;
  pq.features = GuidedQueryOf(q, width, height);
  pq.threshold_px = opt_.reprojection_error_px;
  st = VerifyPlaces(*map_, pq, problem, camera_spacing_, place_, excluded_, Views(), &keypoints_,
                    *cands, &correspondences, poses, places);
  if (!st.ok()) return st;
  if (poses->solved) {
    poses->best = RescoreAndRefine(poses->best, poses->pool, q.K, opt_.reprojection_error_px);
  }
  // A weakly supported pose: the map around it explains the query too. Not
  // when its place is ambiguous: the answer is no pose whatever it gains.
  if (poses->solved && !poses->ambiguous_place && RematchOn() &&
      poses->best.stats.num_inliers < opt_.rematch_below_inliers) {
    st = RematchAroundPose(*map_, Views(), camera_spacing_, pq.features, excluded_, place_.around,
                           opt_.reprojection_error_px, &keypoints_, poses, rematch);
    if (!st.ok()) return st;
  }
  result->times.pose_ms += lap.LapMs();
  return Status::Ok();
}

bool Localizer::RematchOn() const {
  return opt_.rematch_below_inliers > 0 &&
         (model_.empty() || model_.feature_set >= kRematchConfidenceFeatureSet);
}

static Status CheckPrior(const PosePrior& p) {
  if (!IsRigid(p.pose)) return Invalid("prior: the pose must be finite, its rotation a rotation");
  if (!Finite(p.position_sigma) || !Finite(p.rotation_sigma_deg) || p.position_sigma < 0 ||
      p.rotation_sigma_deg < 0) {
    return Invalid("prior: position_sigma and rotation_sigma_deg must be finite and >= 0");
  }
  return Status::Ok();
}

// The stages in order (localizer.h), each timed.
Status Localizer::Localize(const ImageView& image, const Camera& camera,
                           const GravityReading* gravity, const PosePrior* prior,
                           LocalizeResult* result, LocalizeDetails* details) {
  return LocalizeImpl(image, camera, gravity, prior, nullptr, result, details);
}

Status Localizer::LocalizeExtracted(const ImageView& image, const Camera& camera,
                                    const GravityReading* gravity, const Extracted& query,
                                    LocalizeResult* result, LocalizeDetails* details) {
  return LocalizeImpl(image, camera, gravity, nullptr, &query, result, details);
}

Status Localizer::LocalizeImpl(const ImageView& image, const Camera& camera,
                               const GravityReading* gravity, const PosePrior* prior,
                               const Extracted* pre, LocalizeResult* result,
                               LocalizeDetails* details) {
  Timer total, lap;
  *result = LocalizeResult();
  Eigen::Vector3d g_cam;
  // The map's image table passed its checks (once per map; a no-op after).
  Status st = map_->CheckImages();
  if (st.ok()) st = CheckInputs(camera, image.width, image.height, gravity, &g_cam);
  if (st.ok() && prior != nullptr) st = CheckPrior(*prior);
  if (!st.ok()) return st;
  // With a prior, the features are extracted at the prior path's sizes first;
  // a fallback to global retrieval extracts again at the full ones. A query
  // extracted elsewhere (LocalizeExtracted) only gets this map's codes.
  QueryFeatures q;
  const auto sift_for = [&](bool for_prior) {  // queries as the map was built
    return QuerySiftOptions(opt_, for_prior, SiftImpl(map_->feature_extractor()),
                            sift_scratch_.get());
  };
  const auto extract = [&](bool for_prior) -> Status {
    if (pre != nullptr) {
      Timer t;
      q = *pre->features;
      EncodeQueryCodes(*pre->descriptors, *map_, &q);
      result->num_features = uint32_t(q.size());
      result->contrast_threshold = q.contrast_threshold;
      result->extractions = q.extractions;
      result->times.extract_ms += t.LapMs();
      return Status::Ok();
    }
    const SiftOptions sift = sift_for(for_prior);
    cv::Mat descriptors;
    const Status es = ExtractQuery(image, camera, sift, &q, &descriptors, result, observer_,
                                   observer_user_);
    if (es.ok()) EncodeQueryCodes(descriptors, *map_, &q);
    return es;
  };
  st = extract(prior != nullptr);
  if (!st.ok()) return st;
  const bool can_use_gravity = map_->gravity_known() && gravity != nullptr;
  LazyYawCandidates yaws(image, camera, g_cam, building_, map_->gravity_world());
  PoseProblem problem = MakePoseProblem(q.K, can_use_gravity, g_cam, &yaws);
  CandidatesPose poses;
  std::vector<VerifiedCandidate> cands;
  uint32_t total_votes = 0;
  PlaceVerification places;
  RematchStats rematch;
  // The global path's kd-forest neighbours, kept for the retry (or the
  // caller's, from its earlier call on this query).
  std::vector<std::vector<Neighbour>> own_neighbours;
  std::vector<std::vector<Neighbour>>& neighbours =
      pre != nullptr && pre->neighbours != nullptr ? *pre->neighbours : own_neighbours;
  bool on_prior = false;
  if (prior != nullptr) {
    st = PriorPath(*prior, q, double(image.width) * q.scale, double(image.height) * q.scale,
                   problem, result, &poses, &on_prior);
    if (!st.ok()) return st;
  }
  if (on_prior) {
    result->path = LocalizePath::kPrior;
  } else {
    result->path = prior != nullptr ? LocalizePath::kPriorThenGlobal : LocalizePath::kGlobal;
    poses = CandidatesPose();
    if (prior != nullptr) {
      st = extract(false);
      if (!st.ok()) return st;
      problem.K = q.K;
    }
    st = GlobalPath(q, problem, double(image.width) * q.scale, double(image.height) * q.scale,
                    result, &cands, &total_votes, &poses, &places, &rematch, &neighbours);
    if (!st.ok()) return st;
  }
  // The pose's last checks and the answer, after either path.
  const auto conclude = [&] {
    lap.LapMs();
    // A frame with little to hold on to (its extraction adapted, or its pose
    // weakly supported): AUTO checks the rotation against the vanishing points
    // (pose_estimation.h). Normal frames never get here (kWeakSupport).
    const bool weak = q.extractions > 1 ||
                      poses.best.stats.num_inliers < kWeakSupport * opt_.min_inliers;
    bool vp_checked = false;
    VpCheckOutcome vp_outcome = VpCheckOutcome::kNoVanishingPoints;
    if (poses.solved && weak && opt_.solver == Solver::kAuto && can_use_gravity && has_building_ &&
        !SolverUsesVanishingPoints(poses.solver)) {
      vp_outcome = CheckPoseWithVanishingPoints(*map_, problem, VpCheck(), &poses);
      vp_checked = true;
    }
    result->times.pose_ms += lap.LapMs();
    StageDone("pose");

    // The confidence features feed the map's calibrated model and the
    // details; an uncalibrated map asked for no details needs neither. The
    // model was trained on the global path's evidence, so the prior path does
    // not use it.
    RetrievalFeatures rf;
    PoseFeatures pf;
    const bool use_model = !model_.empty() && !on_prior;
    if (use_model || details != nullptr) {
      rf = ComputeRetrievalFeatures(*map_, cands, total_votes, camera_spacing_);
      pf = PoseEvidenceOf(poses, q, image, can_use_gravity, g_cam);
    }
    if (details) {
      FillDetails(cands, total_votes, q, poses, rf, pf, details);
      details->rematch = rematch;
      details->vp_checked = vp_checked;
      details->vp_check = vp_outcome;
    }
    FillResult(poses, rf, pf, use_model, result);
    StageDone("confidence");
  };
  conclude();

  // Refused on the global path: once more, with an oblique view's features
  // added (query_features.h), squashed along the world's vertical in the
  // image (the image's rows unless gravity says the camera is on its side).
  if (result->refusal != Refusal::kNone && !on_prior && pre == nullptr && opt_.oblique_retry) {
    st = AppendTiltedFeatures(image, camera, sift_for(false), TiltAxisFor(gravity), *map_, &q,
                              result);
    if (!st.ok()) return st;
    cands.clear();
    total_votes = 0;
    poses = CandidatesPose();
    places = PlaceVerification();
    rematch = RematchStats();
    st = GlobalPath(q, problem, double(image.width) * q.scale, double(image.height) * q.scale,
                    result, &cands, &total_votes, &poses, &places, &rematch, &neighbours);
    if (!st.ok()) return st;
    conclude();
    result->retried = true;
  }
  result->times.total_ms = total.ElapsedMs();
  return Status::Ok();
}

}  // namespace vloc
