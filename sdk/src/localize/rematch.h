// Stage 6b: a second look at a weakly supported pose. The retrieval's few
// candidates hold only the part of the map that looks like the query from
// where they were taken; a phone frame from elsewhere (another height, a
// longer view down the corridor) verifies against them with few inliers even
// when its pose is right. The map around the pose is then projected into the
// query at that pose, as the prior path does (guided.h: the database images
// whose view overlaps the pose's, their keypoints with depth matched within a
// window of the pose's small uncertainty), those matches join the pool, and the
// pose is re-scored and refined on it (refinement.h). A right pose gains the
// inliers the rest of its map explains, and is refined on them; a wrong one
// projects the map where the query shows something else and gains little.
// The confidence is calibrated on poses after this stage (feature set 3,
// confidence.h), so a model trained before it does not get it.
#ifndef VLOC_LOCALIZE_REMATCH_H_
#define VLOC_LOCALIZE_REMATCH_H_

#include <cstdint>
#include <vector>

#include "common/status.h"
#include "localize/guided.h"
#include "localize/keypoint_cache.h"
#include "localize/pose_estimation.h"
#include "map/map_reader.h"

namespace vloc {

struct RematchStats {
  bool ran = false;
  uint32_t inliers_before = 0, inliers_after = 0;
  uint32_t guided_matches = 0;  // correspondences the map's projection gave
};

// When poses->solved: poses->pool gains the guided matches of the map around
// poses->best (one correspondence per query feature; the pool's own stay), and
// poses->best is re-scored and refined on it (RescoreAndRefine keeps it
// unchanged unless that gains inliers). `views` is the map's DatabaseViews.
// The localizer passes place verification's `o`. The poses this is for, right
// but refused with under 100 inliers on the 10,000-image generated mall, were
// 1 to 19 cm and 0.1 to 1.4 degrees off before it.
// Errors: a keypoint block that does not decode (kMapCorrupt).
Status RematchAroundPose(const MapView& map, const std::vector<DatabaseView>& views,
                         double camera_spacing, const GuidedQuery& q,
                         const std::vector<char>& excluded, const NeighbourhoodOptions& o,
                         double threshold_px, KeypointCache* keypoints, CandidatesPose* poses,
                         RematchStats* stats);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_REMATCH_H_
