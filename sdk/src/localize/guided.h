// The prior path (issue 11): when the app, or the tracker, already knows
// roughly where the camera is, global retrieval and verification are skipped.
//   SelectPriorCandidates  the database images whose view overlaps the
//                          predicted view (near the predicted centre, looking
//                          the same way)
//   GuidedMatch            each of their keypoints with depth is projected
//                          into the predicted query image and matched to the
//                          query features within a window that the prior's
//                          uncertainty sizes (Lowe's ratio test among the
//                          features in the window); one correspondence per
//                          query feature, the closest descriptor
// The 2D-3D correspondences then go to the same LO-RANSAC solvers as the
// global path's (pose_estimation.h).
#ifndef VLOC_LOCALIZE_GUIDED_H_
#define VLOC_LOCALIZE_GUIDED_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "common/status.h"
#include "localize/correspondences.h"
#include "localize/database_views.h"
#include "localize/keypoint_cache.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

struct GuidedOptions {
  // Database images matched against: the best-overlapping ones.
  uint32_t max_candidates = 5;
  // Images looking more than this away from the predicted optical axis (plus
  // three rotation sigmas) are not candidates.
  double max_axis_angle_deg = 70.0;
  // The window is this many sigmas of the prior, in pixels at the point's
  // depth, plus `base_px` for the keypoints' own noise; clamped to
  // [min_window_px, max_window_frac * the longer side].
  double sigmas = 3.0;
  double base_px = 4.0;
  double min_window_px = 8.0;
  double max_window_frac = 0.2;
  // Lowe's ratio among the query features in the window (on distances).
  double ratio = 0.85;
  // The prior path's pose is kept only within this many sigmas of the prior
  // (plus the floors): a pose farther off means the prior was wrong (a
  // kidnap) or the matches locked onto a look-alike, and the global path runs.
  double gate_sigmas = 4.0;
  double gate_floor_position = 0.05;  // map units
  double gate_floor_rotation_deg = 2.0;
};

// Up to `o.max_candidates` database images (indices into `views`), best
// overlap first: those whose optical axis is within the angle limit of the
// predicted one, ranked by centre distance (in units of the map's camera
// spacing) plus the axis angle (10 degrees weigh as one spacing). Excluded
// images and images without depth are skipped.
std::vector<uint32_t> SelectPriorCandidates(const std::vector<DatabaseView>& views,
                                            const PosePrior& prior, double camera_spacing,
                                            const GuidedOptions& o,
                                            const std::vector<char>& excluded);

// Query features, their working pixels and codes (size x descriptor_dim).
struct GuidedQuery {
  const std::vector<Eigen::Vector2d>* work_px = nullptr;
  const int8_t* codes = nullptr;
  Camera K;                       // working pixels
  double width = 0, height = 0;   // working image size
};

struct GuidedStats {
  uint32_t projected = 0;  // database keypoints that fell in the predicted image
  uint32_t matched = 0;    // of those, matched (before one per query feature)
  // Where they fell (working pixels, the window's margin included), filled
  // only when the caller set keep_projected before the call (place
  // verification's contradicted cells).
  bool keep_projected = false;
  std::vector<Eigen::Vector2f> projected_px;
};

// Appends to `out` one correspondence per matched query feature. Errors: a
// keypoint block that does not decode (kMapCorrupt).
Status GuidedMatch(const MapView& map, const std::vector<uint32_t>& candidates,
                   const PosePrior& prior, const GuidedQuery& q, const GuidedOptions& o,
                   KeypointCache* keypoints, Correspondences* out, GuidedStats* stats = nullptr);

// The map around a pose matched into the query: the database images whose
// view overlaps the pose's (SelectPriorCandidates, `max_images` of them,
// optical axes within `max_axis_angle_deg`), their keypoints with depth
// matched within windows of the pose's small uncertainty (GuidedMatch). Place
// verification and the second look (rematch.h) use it; `images` (optional)
// receives the images, best overlap first.
struct NeighbourhoodOptions {
  // The pose's uncertainty that sizes the windows.
  double position_sigma_spacings = 0.05;  // camera spacings
  double rotation_sigma_deg = 0.5;
  uint32_t max_images = 16;        // database images around the pose projected
  double max_axis_angle_deg = 90;  // their optical axes within this of the pose's
};
Status MatchMapAroundPose(const MapView& map, const std::vector<DatabaseView>& views,
                          double camera_spacing, const Pose& pose, const NeighbourhoodOptions& o,
                          const GuidedQuery& q, const std::vector<char>& excluded,
                          KeypointCache* keypoints, Correspondences* out,
                          std::vector<uint32_t>* images = nullptr, GuidedStats* stats = nullptr);

// Whether `pose` is within the gate of `prior` (GuidedOptions::gate_*).
bool WithinPriorGate(const Pose& pose, const PosePrior& prior, const GuidedOptions& o);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_GUIDED_H_
