#include "localize/refinement.h"

#include <cmath>

namespace vloc {

void AddToPool(const Correspondences& c, std::vector<char>* in_pool, Correspondences* pool) {
  for (size_t k = 0; k < c.size(); ++k) {
    if ((*in_pool)[c.query[k]]) continue;
    (*in_pool)[c.query[k]] = 1;
    pool->AddFrom(c, k);
  }
}

RefinedPose RescoreAndRefine(const RefinedPose& in, const Correspondences& pool, const Camera& Kq,
                             double threshold_px) {
  RefinedPose out = in;
  const std::vector<Eigen::Vector2d>& pool2 = pool.p2;
  const std::vector<Eigen::Vector3d>& pool3 = pool.p3;
  if (pool2.size() <= in.num_matches) return out;
  const double thr2 = threshold_px * threshold_px;
  std::vector<char> mask(pool2.size(), 0);
  uint32_t count = 0;
  for (size_t i = 0; i < pool2.size(); ++i) {
    if (IsInlier(in.pose, Kq, pool, i, thr2)) { mask[i] = 1; ++count; }
  }
  Pose refined = in.pose;
  if (count > in.stats.num_inliers &&
      RefineAbsolutePose(pool2, pool3, mask, Kq, threshold_px, &refined)) {
    uint32_t n2 = 0;
    double err = 0;
    for (size_t i = 0; i < pool2.size(); ++i) {
      const Eigen::Vector3d xc = refined.Transform(pool3[i]);
      if (xc.z() <= 0) continue;
      const double e2 = (Kq.Project(xc) - pool2[i]).squaredNorm();
      if (e2 < thr2) { ++n2; err += std::sqrt(e2); }
    }
    if (n2 >= count) {
      out.pose = refined;
      out.stats.num_inliers = n2;
      out.stats.mean_reprojection_error_px = n2 ? err / n2 : 0;
      out.num_matches = uint32_t(pool2.size());
    }
  }
  return out;
}

}  // namespace vloc
