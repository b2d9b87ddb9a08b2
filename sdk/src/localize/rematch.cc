#include "localize/rematch.h"

#include <utility>

#include "localize/correspondences.h"
#include "localize/refinement.h"

namespace vloc {

Status RematchAroundPose(const MapView& map, const std::vector<DatabaseView>& views,
                         double camera_spacing, const GuidedQuery& q,
                         const std::vector<char>& excluded, const NeighbourhoodOptions& o,
                         double threshold_px, KeypointCache* keypoints, CandidatesPose* poses,
                         RematchStats* stats) {
  *stats = RematchStats();
  if (!poses->solved) return Status::Ok();
  Correspondences guided;
  const Status st = MatchMapAroundPose(map, views, camera_spacing, poses->best.pose, o, q,
                                       excluded, keypoints, &guided);
  if (!st.ok()) return st;
  // The pool's correspondences first: each query feature keeps the one its
  // pose was found on, and only features the pool lacks take a guided match.
  Correspondences merged;
  std::vector<char> in_pool(q.work_px->size(), 0);
  AddToPool(poses->pool, &in_pool, &merged);
  AddToPool(guided, &in_pool, &merged);
  stats->ran = true;
  stats->inliers_before = poses->best.stats.num_inliers;
  stats->guided_matches = uint32_t(guided.size());
  poses->best = RescoreAndRefine(poses->best, merged, q.K, threshold_px);
  poses->pool = std::move(merged);
  stats->inliers_after = poses->best.stats.num_inliers;
  return Status::Ok();
}

}  // namespace vloc
