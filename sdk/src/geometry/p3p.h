// Minimal absolute pose from three 2D-3D correspondences (P3P).
#ifndef VLOC_GEOMETRY_P3P_H_
#define VLOC_GEOMETRY_P3P_H_

#include <Eigen/Core>
#include <vector>

#include "common/pose.h"

namespace vloc {

// `bearings` are unit rays in the camera frame; `points` the world points.
// Appends up to four world-to-camera poses to `solutions` (cleared first) and
// returns their number.
int P3P(const Eigen::Vector3d bearings[3], const Eigen::Vector3d points[3],
        std::vector<Pose>* solutions);

}  // namespace vloc

#endif  // VLOC_GEOMETRY_P3P_H_
