#include "localize/confidence_features.h"

#include <algorithm>
#include <cmath>

namespace vloc {

RetrievalFeatures ComputeRetrievalFeatures(const MapView& map,
                                           const std::vector<VerifiedCandidate>& cands,
                                           uint32_t total_votes, double camera_spacing) {
  RetrievalFeatures rf;
  if (cands.empty()) return rf;
  const CandidateReport& a = cands[0].report;
  rf.log_votes = std::log1p(double(a.votes));
  rf.log_verified = std::log1p(double(a.verified));
  rf.verified_per_vote = double(a.verified) / std::max(1.0, double(a.votes));
  rf.vote_share = double(a.votes) / std::max(1.0, double(total_votes));
  const double second = cands.size() > 1 ? double(cands[1].report.verified) : 0.0;
  rf.verified_margin = (double(a.verified) - second) / std::max(1.0, double(a.verified));
  if (cands.size() > 1) {
    const double d = (map.image_pose(a.image).Centre() -
                      map.image_pose(cands[1].report.image).Centre()).norm();
    rf.log_runner_up_distance = std::log1p(d / camera_spacing);
  }
  return rf;
}

PoseFeatures ComputePoseFeatures(const PoseEvidence& e) {
  PoseFeatures pf;
  const RefinedPose& best = *e.pose;
  pf.log_inliers = std::log1p(double(best.stats.num_inliers));
  pf.reprojection_px = best.stats.mean_reprojection_error_px;
  pf.focal_px = 0.5 * (e.K.fx + e.K.fy);
  pf.log_matches = std::log1p(double(best.num_matches));
  pf.inlier_ratio = double(best.stats.num_inliers) / std::max(1.0, double(best.num_matches));
  pf.log_iterations = std::log1p(double(best.stats.iterations));
  if (e.gravity) {
    const Eigen::Vector3d g_est = best.pose.R * e.gravity_world;
    pf.gravity_disagreement_deg =
        std::acos(std::clamp(g_est.normalized().dot(e.gravity_cam), -1.0, 1.0)) * 180.0 / M_PI;
    pf.has_gravity = 1.0;
  }
  const double thr2 = e.threshold_px * e.threshold_px;
  const double W = e.image_width, H = e.image_height;
  bool cell[16] = {};
  const Correspondences& pool = *e.pool;
  for (size_t i = 0; i < pool.size(); ++i) {
    if (!IsInlier(best.pose, e.K, pool, i, thr2)) continue;
    const int cx = std::clamp(int(4 * pool.p2[i].x() / W), 0, 3);
    const int cy = std::clamp(int(4 * pool.p2[i].y() / H), 0, 3);
    cell[cy * 4 + cx] = true;
  }
  pf.inlier_coverage = double(std::count(cell, cell + 16, true)) / 16.0;
  return pf;
}

}  // namespace vloc
