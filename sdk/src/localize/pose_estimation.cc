#include "localize/pose_estimation.h"

#include <utility>

#include "features/image_convert.h"
#include "geometry/translation_known_rotation.h"

#include <algorithm>
#include <cmath>

namespace vloc {
namespace {

constexpr size_t kMaxYawCandidates = 8;

// One solver's attempt; keeps it in *best when it has more inliers.
void Attempt(const MapView& map, const PoseProblem& pp, const Correspondences& c,
             uint32_t db_image, Solver which, CandidatePose* best) {
  const std::vector<Eigen::Vector2d>& p2 = c.p2;
  const std::vector<Eigen::Vector3d>& p3 = c.p3;
  const AbsolutePoseOptions& po = pp.ransac;
  const Camera& Kq = pp.K;
  if (p2.size() < 4) return;
  Pose cp;
  AbsolutePoseStats cs;
  bool ok = false;
  if (which == Solver::kPnp || which == Solver::kUpright) {
    AbsolutePoseOptions o = po;
    o.use_gravity = which == Solver::kUpright;
    ok = EstimateAbsolutePose(p2, p3, Kq, o, &cp, &cs);
  } else {
    // Each yaw candidate fixes the rotation; the feature matches pick one.
    const Pose db_pose = map.image_pose(db_image);
    const Camera Kdb = map.image_camera(db_image);
    std::vector<Eigen::Vector2d> db2(c.db_px.size());
    for (size_t k = 0; k < db2.size(); ++k) db2[k] = c.db_px[k].cast<double>();
    for (const YawCandidate& y : pp.yaws->Get()) {
      Pose yp;
      AbsolutePoseStats ys;
      const bool yok = which == Solver::kVpHomography
                           ? EstimateTranslationConstrainedHomography(p2, db2, c.db_depth, Kq, Kdb,
                                                                      y.R, db_pose, po, &yp, &ys)
                           : EstimateTranslationKnownRotation(p2, p3, Kq, y.R, po, &yp, &ys);
      if (yok && (!ok || ys.num_inliers > cs.num_inliers)) {
        cp = yp;
        cs = ys;
        ok = true;
      }
    }
  }
  if (ok && (!best->solved || cs.num_inliers > best->stats.num_inliers)) {
    best->pose = cp;
    best->stats = cs;
    best->solver = which;
    best->solved = true;
  }
}

}  // namespace

const std::vector<YawCandidate>& LazyYawCandidates::Get() {
  if (done_) return yaws_;
  done_ = true;
  cv::Mat gray;
  if (!ImageToGray(*image_, &gray).ok()) return yaws_;  // checked before; none then
  // Moved in: the grey frame is freed once line detection has its copy.
  const VanishingPoints vps = DetectVanishingPoints(std::move(gray), *camera_, gravity_cam_);
  const Eigen::Vector3d down = vps.vertical.refined ? vps.down : gravity_cam_;
  YawFromVpOptions yo;
  yo.manhattan = building_->manhattan;
  yaws_ = YawCandidatesFromVanishingPoints(down, vps, *building_, gravity_world_, yo);
  if (yaws_.size() > kMaxYawCandidates) yaws_.resize(kMaxYawCandidates);
  return yaws_;
}

CandidatePose EstimateCandidatePose(const MapView& map, const PoseProblem& pp,
                                    const Correspondences& c, uint32_t db_image) {
  CandidatePose best;
  Attempt(map, pp, c, db_image, pp.first_choice, &best);
  // AUTO falls back when the first choice finds too little support: a bad
  // accelerometer reading (a phone in motion) can mislead the upright
  // solver, and vanishing points can rescue a query with very few matches.
  if (pp.requested == Solver::kAuto && (!best.solved || best.stats.num_inliers < pp.min_inliers)) {
    if (pp.first_choice == Solver::kUpright) Attempt(map, pp, c, db_image, Solver::kPnp, &best);
    if ((!best.solved || best.stats.num_inliers < pp.min_inliers) && pp.can_use_gravity &&
        pp.has_building) {
      Attempt(map, pp, c, db_image, Solver::kVpTranslation, &best);
    }
  }
  return best;
}

VpCheckOutcome CheckPoseWithVanishingPoints(const MapView& map, const PoseProblem& pp,
                                            const VpCheck& check, CandidatesPose* poses,
                                            double* disagreement_deg) {
  const std::vector<YawCandidate>& yaws = pp.yaws->Get();
  if (yaws.empty()) return VpCheckOutcome::kNoVanishingPoints;
  double nearest = 180;
  for (const YawCandidate& y : yaws) {
    Pose p;
    p.R = y.R;
    nearest = std::min(nearest, RotationErrorDeg(p, poses->best.pose));
  }
  if (disagreement_deg) *disagreement_deg = nearest;
  if (nearest <= check.agree_deg) return VpCheckOutcome::kAgrees;
  CandidatePose vp;
  Attempt(map, pp, poses->pool, poses->pool.db_image.empty() ? 0 : poses->pool.db_image[0],
          Solver::kVpTranslation, &vp);
  const uint32_t have = poses->best.stats.num_inliers;
  if (!vp.solved || vp.stats.num_inliers < pp.min_inliers ||
      double(vp.stats.num_inliers) < check.min_share * double(have)) {
    return VpCheckOutcome::kKept;
  }
  // The vanishing-point rotation carries the accelerometer's tilt error and
  // the yaw's (1 to 3 degrees on few lines), the matches a bias of their
  // own: the pose is refined on the vanishing-point pose's inliers with that
  // rotation as a prior, and kept if it loses no inlier.
  const Correspondences& pool = poses->pool;
  const double thr = pp.ransac.max_reprojection_error_px, thr2 = thr * thr;
  std::vector<char> mask(pool.size(), 0);
  for (size_t i = 0; i < pool.size(); ++i) mask[i] = IsInlier(vp.pose, pp.K, pool, i, thr2);
  Pose refined = vp.pose;
  if (check.prior_sigma_deg > 0 &&
      RefineAbsolutePoseWithRotationPrior(pool.p2, pool.p3, mask, pp.K, thr, vp.pose.R,
                                          check.prior_sigma_deg * M_PI / 180.0, &refined)) {
    uint32_t n = 0;
    double err = 0;
    for (size_t i = 0; i < pool.size(); ++i) {
      if (!IsInlier(refined, pp.K, pool, i, thr2)) continue;
      ++n;
      err += (pp.K.Project(refined.Transform(pool.p3[i])) - pool.p2[i]).norm();
    }
    if (n >= vp.stats.num_inliers) {
      vp.pose = refined;
      vp.stats.num_inliers = n;
      vp.stats.mean_reprojection_error_px = n ? err / n : 0;
    }
  }
  poses->best.pose = vp.pose;
  poses->best.stats = vp.stats;
  poses->best.num_matches = uint32_t(pool.size());
  poses->solver = Solver::kVpTranslation;
  return VpCheckOutcome::kReplaced;
}

Status EstimatePoseOverCandidates(const MapView& map, const PoseProblem& problem,
                                  uint32_t max_tried, CandidateCorrespondences* correspondences,
                                  std::vector<VerifiedCandidate>* candidates, CandidatesPose* out) {
  *out = CandidatesPose();
  uint32_t tried = 0;
  std::vector<char> in_pool(correspondences->num_query_features(), 0);
  std::vector<Correspondences> groups;  // tried, to join the pool after the verified ones
  bool past_verified = false;
  for (size_t i = 0; i < candidates->size(); ++i) {
    VerifiedCandidate& v = (*candidates)[i];
    // The walk over the verified candidates ends at the first one with too
    // few; the ones after are only tried when no verified one gave a pose.
    past_verified |= v.report.verified < kMinVerified;
    const bool verified = !past_verified;
    if (!verified && (out->solved || v.consistent.empty())) continue;
    if (verified) {
      const Correspondences* own = nullptr;
      const Status st = correspondences->Own(i, &own);
      if (!st.ok()) return st;
      AddToPool(*own, &in_pool, &out->pool);
    }
    if (tried >= max_tried) continue;  // still pooled
    Correspondences c;
    uint32_t members = 0;
    const Status st = correspondences->Group(i, &c, &members);
    if (!st.ok()) return st;
    if (!verified && (members < 2 || c.size() < kMinVerified)) continue;
    ++tried;
    const CandidatePose cp = EstimateCandidatePose(map, problem, c, v.report.image);
    groups.push_back(std::move(c));
    if (!cp.solved) continue;
    v.report.pose_inliers = cp.stats.num_inliers;
    CandidatesPose::Tried t;
    t.candidate = uint32_t(i);
    t.pose.pose = cp.pose;
    t.pose.stats = cp.stats;
    t.pose.num_matches = uint32_t(groups.back().size());
    t.solver = cp.solver;
    t.members = members;
    out->tried.push_back(t);
    if (!out->solved || cp.stats.num_inliers > out->best.stats.num_inliers) {
      out->best = t.pose;
      out->solver = cp.solver;
      out->solved = true;
    }
  }
  for (const Correspondences& g : groups) AddToPool(g, &in_pool, &out->pool);
  return Status::Ok();
}

}  // namespace vloc
