#include "localize/localizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/timer.h"
#include "features/image_convert.h"
#include "localize/confidence_features.h"
#include "localize/correspondences.h"
#include "localize/pose_estimation.h"
#include "localize/query_features.h"
#include "localize/refinement.h"
#include "localize/retrieval.h"

namespace vloc {
namespace {

bool Finite(double v) { return std::isfinite(v); }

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
  // Median nearest-neighbour spacing of the database cameras (a sample of at
  // most 256 images), the unit of the retrieval-proximity feature.
  const uint32_t n = map->num_images();
  std::vector<double> nn;
  const uint32_t step = std::max<uint32_t>(1, n / 256);
  for (uint32_t i = 0; i < n; i += step) {
    const Eigen::Vector3d ci = map->image_pose(i).Centre();
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t j = 0; j < n; ++j) {
      if (j != i) best = std::min(best, (map->image_pose(j).Centre() - ci).norm());
    }
    if (std::isfinite(best) && best > 0) nn.push_back(best);
  }
  if (!nn.empty()) {
    std::nth_element(nn.begin(), nn.begin() + long(nn.size() / 2), nn.end());
    camera_spacing_ = nn[nn.size() / 2];
  }
}

Status Localizer::ValidateOptions(const LocalizerOptions& o) {
  if (o.max_image_size < 64 || o.max_image_size > 8192) {
    return OutOfRange("max_image_size", o.max_image_size, "64 to 8192");
  }
  if (o.max_features < 16 || o.max_features > 65536) {
    return OutOfRange("max_features", o.max_features, "16 to 65536");
  }
  if (o.num_candidates < 1 || o.num_candidates > 1000) {
    return OutOfRange("num_candidates", o.num_candidates, "1 to 1000");
  }
  if (o.num_pose_candidates < 1) return OutOfRange("num_pose_candidates", 0, ">= 1");
  if (o.kd_max_checks < 1) return OutOfRange("kd_max_checks", 0, ">= 1");
  if (o.min_inliers < 4) return OutOfRange("min_inliers", o.min_inliers, ">= 4");
  if (o.ransac_max_iterations < 1) return OutOfRange("ransac_max_iterations", 0, ">= 1");
  if (!(o.reprojection_error_px > 0) || !Finite(o.reprojection_error_px)) {
    return Invalid("reprojection_error_px must be a positive number");
  }
  if (uint32_t(o.solver) >= kNumSolvers) return Invalid("solver is not a known solver");
  return Status::Ok();
}

Status Localizer::CheckInputs(const QueryIntrinsics& camera, const GravityReading* gravity,
                              Eigen::Vector3d* g_cam) const {
  if (!(camera.fx > 0) || !(camera.fy > 0) || !Finite(camera.fx) || !Finite(camera.fy) ||
      !Finite(camera.cx) || !Finite(camera.cy)) {
    return Invalid("camera intrinsics must be finite with fx, fy > 0 (pixels of the image passed)");
  }
  if (camera.has_distortion &&
      !(Finite(camera.k1) && Finite(camera.k2) && Finite(camera.p1) && Finite(camera.p2))) {
    return Invalid("camera distortion coefficients must be finite");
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

Status Localizer::Localize(const ImageView& image, const QueryIntrinsics& camera,
                           const GravityReading* gravity, LocalizeResult* result,
                           LocalizeDetails* details) {
  Timer total, lap;
  *result = LocalizeResult();
  Eigen::Vector3d g_cam;
  Status st = CheckInputs(camera, gravity, &g_cam);
  if (!st.ok()) return st;
  cv::Mat gray;
  st = ImageToGray(image, &gray);
  if (!st.ok()) return Invalid(st.message);
  result->times.convert_ms = lap.LapMs();

  QueryFeatures q;
  ExtractQueryFeatures(gray, camera, *map_, opt_.max_image_size, opt_.max_features, &q);
  result->num_features = uint32_t(q.size());
  result->times.extract_ms = lap.LapMs();

  std::vector<std::vector<Neighbour>> neighbours;
  SearchNeighbours(*map_, &searcher_, q.codes.data(), q.size(), opt_.kd_max_checks, &neighbours);
  result->times.search_ms = lap.LapMs();

  RetrievalVotes votes;
  VoteForImages(*map_, neighbours, excluded_, opt_.num_candidates, &votes);
  if (!votes.ranked.empty()) result->db_image_index = votes.ranked[0].second;
  result->times.vote_ms = lap.LapMs();

  std::vector<VerifiedCandidate> cands;
  st = VerifyCandidates(votes, q.work_px, q.angle_deg, &keypoints_, &cands);
  if (!st.ok()) return st;
  if (!cands.empty() && cands[0].report.verified > 0) result->db_image_index = cands[0].report.image;
  result->num_verified = cands.empty() ? 0 : cands[0].report.verified;
  result->times.verify_ms = lap.LapMs();

  const bool can_use_gravity = map_->gravity_known() && gravity != nullptr;
  LazyYawCandidates yaws(gray, camera, g_cam, building_, map_->gravity_world());
  PoseProblem problem;
  problem.ransac.max_reprojection_error_px = opt_.reprojection_error_px;
  problem.ransac.max_iterations = opt_.ransac_max_iterations;
  problem.ransac.seed = opt_.random_seed;
  if (can_use_gravity) {
    problem.ransac.gravity_cam = g_cam;
    problem.ransac.gravity_world = map_->gravity_world();
  }
  problem.K = q.K;
  problem.requested = opt_.solver;
  problem.first_choice = opt_.solver == Solver::kAuto ? AutoSolver(can_use_gravity) : opt_.solver;
  problem.can_use_gravity = can_use_gravity;
  problem.has_building = has_building_;
  problem.min_inliers = opt_.min_inliers;
  problem.yaws = &yaws;
  // The best-supported pose over the first num_pose_candidates candidates with
  // enough verified matches. The pool holds one correspondence per query
  // keypoint, from the best-ranked candidate that has it, so that no inlier
  // is counted twice when the pose is re-scored on all of them.
  RefinedPose best;
  Solver best_solver = Solver::kAuto;
  bool have_pose = false;
  uint32_t tried = 0;
  Correspondences pool;
  std::vector<char> in_pool(q.size(), 0);
  for (VerifiedCandidate& v : cands) {
    if (v.report.verified < kMinVerified) break;
    Correspondences c;
    st = BuildCorrespondences(*map_, v, q.work_px, &keypoints_, &c);
    if (!st.ok()) return st;
    for (size_t k = 0; k < c.size(); ++k) {
      if (in_pool[c.query[k]]) continue;
      in_pool[c.query[k]] = 1;
      pool.AddFrom(c, k);
    }
    if (tried >= opt_.num_pose_candidates) continue;  // still pooled
    ++tried;
    const CandidatePose cp = EstimateCandidatePose(*map_, problem, c, v.report.image);
    if (!cp.solved) continue;
    v.report.pose_inliers = cp.stats.num_inliers;
    if (!have_pose || cp.stats.num_inliers > best.stats.num_inliers) {
      best.pose = cp.pose;
      best.stats = cp.stats;
      best.num_matches = uint32_t(c.size());
      best_solver = cp.solver;
      have_pose = true;
    }
  }
  if (have_pose) best = RescoreAndRefine(best, pool, q.K, opt_.reprojection_error_px);
  result->num_matches = best.num_matches;
  result->times.pose_ms = lap.LapMs();

  const double thr2 = opt_.reprojection_error_px * opt_.reprojection_error_px;
  if (details) {
    details->candidates.clear();
    for (const VerifiedCandidate& v : cands) details->candidates.push_back(v.report);
    details->total_votes = votes.total_votes;
    // The final inliers, in original query pixels, for match overlays.
    details->inliers.clear();
    for (size_t i = 0; have_pose && i < pool.size(); ++i) {
      if (!IsInlier(best.pose, q.K, pool, i, thr2)) continue;
      const cv::Point2f& qo = q.original_px[pool.query[i]];
      details->inliers.push_back({Eigen::Vector2f(qo.x, qo.y), pool.db_image[i], pool.db_px[i],
                                  pool.p3[i].cast<float>()});
    }
  }

  const RetrievalFeatures rf =
      ComputeRetrievalFeatures(*map_, cands, votes.total_votes, camera_spacing_);
  PoseFeatures pf;
  if (have_pose) {
    PoseEvidence e;
    e.pose = &best;
    e.pool = &pool;
    e.K = q.K;
    e.threshold_px = opt_.reprojection_error_px;
    e.image_width = gray.cols * q.scale;
    e.image_height = gray.rows * q.scale;
    e.gravity = can_use_gravity;
    e.gravity_cam = g_cam;
    e.gravity_world = map_->gravity_world();
    pf = ComputePoseFeatures(e);
  }
  if (details) {
    details->retrieval_features = rf;
    details->pose_features = pf;
    details->have_pose = have_pose;
    details->pose = best.pose;
  }

  result->ransac_iterations = best.stats.iterations;
  result->num_inliers = have_pose ? best.stats.num_inliers : 0;
  // The solver that produced the pose: AUTO's P3P fallback uses no gravity.
  result->solver = have_pose ? best_solver : Solver::kAuto;
  result->used_gravity = have_pose && SolverUsesGravity(best_solver);
  bool localised = have_pose && best.stats.num_inliers >= opt_.min_inliers;
  ConfidenceOutput conf;
  const bool calibrated = !model_.empty();
  if (localised && calibrated) {
    conf = Evaluate(model_, rf, pf);
    localised = conf.overall >= model_.threshold;
  } else if (localised) {
    // Uncalibrated map: monotone in the inlier count, 0.5 at twice the minimum.
    const double x = (double(best.stats.num_inliers) - 2.0 * opt_.min_inliers) / (0.5 * opt_.min_inliers);
    conf.overall = 1.0 / (1.0 + std::exp(-x));
  }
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
  result->times.total_ms = total.ElapsedMs();
  return Status::Ok();
}

}  // namespace vloc
