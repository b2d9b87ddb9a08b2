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

struct RematchOptions {
  // The pose's uncertainty that sizes the windows: a right weak pose is
  // centimetres and a fraction of a degree off (measured on the generated
  // mall: median 1 cm, 0.1 deg).
  double position_sigma_spacings = 0.05;  // camera spacings
  double rotation_sigma_deg = 0.5;
  uint32_t max_images = 16;         // database images around the pose projected
  double max_axis_angle_deg = 90;   // their optical axes within this of the pose's
};

struct RematchStats {
  bool ran = false;
  uint32_t inliers_before = 0, inliers_after = 0;
  uint32_t guided_matches = 0;  // correspondences the map's projection gave
};

// When poses->solved: poses->pool gains the guided matches of the map around
// poses->best (one correspondence per query feature; the pool's own stay), and
// poses->best is re-scored and refined on it (RescoreAndRefine keeps it
// unchanged unless that gains inliers). `views` is the map's DatabaseViews.
// Errors: a keypoint block that does not decode (kMapCorrupt).
Status RematchAroundPose(const MapView& map, const std::vector<DatabaseView>& views,
                         double camera_spacing, const GuidedQuery& q,
                         const std::vector<char>& excluded, const RematchOptions& o,
                         double threshold_px, KeypointCache* keypoints, CandidatesPose* poses,
                         RematchStats* stats);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_REMATCH_H_
