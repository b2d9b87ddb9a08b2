// Stage 6: the best candidate's pose re-scored on the pooled correspondences
// of every verified candidate (one per query keypoint, from the best-ranked
// candidate that has it) and refined on the union of inliers, kept only when
// it holds at least as many inliers as it was refined on (the InLoc pose
// verification, Taira et al., CVPR 2018, as the SPRING D2.1 report applies it).
#ifndef VLOC_LOCALIZE_REFINEMENT_H_
#define VLOC_LOCALIZE_REFINEMENT_H_

#include <cstdint>
#include <vector>

#include "common/pose.h"
#include "geometry/absolute_pose.h"
#include "localize/correspondences.h"

namespace vloc {

// Whether correspondence `i` of `pool` is an inlier of `pose`: not behind the
// camera nor at or beyond the squared reprojection threshold (working pixels).
inline bool IsInlier(const Pose& pose, const Camera& K, const Correspondences& pool, size_t i,
                     double threshold2) {
  const Eigen::Vector3d xc = pose.Transform(pool.p3[i]);
  return xc.z() > 0 && (K.Project(xc) - pool.p2[i]).squaredNorm() < threshold2;
}

// Adds to `pool` each correspondence of `c` whose query keypoint it does not
// hold yet; `in_pool` has one flag per query keypoint. Called on the
// candidates in rank order, the pool holds one correspondence per query
// keypoint, from the best-ranked candidate that has it, so that no inlier is
// counted twice when a pose is re-scored on all of them.
void AddToPool(const Correspondences& c, std::vector<char>* in_pool, Correspondences* pool);

struct RefinedPose {
  Pose pose;
  AbsolutePoseStats stats;
  uint32_t num_matches = 0;  // correspondences the final pose was scored on
};

// `best` with `num_matches` correspondences on its own candidate; returns it
// re-scored and refined on `pool` when that gains inliers, else unchanged.
RefinedPose RescoreAndRefine(const RefinedPose& best, const Correspondences& pool,
                             const Camera& K, double threshold_px);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_REFINEMENT_H_
