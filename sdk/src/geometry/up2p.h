// Minimal absolute pose with known vertical direction from two 2D-3D
// correspondences (upright P2P; Kukelova, Bujnak & Pajdla, ACCV 2010).
#ifndef VLOC_GEOMETRY_UP2P_H_
#define VLOC_GEOMETRY_UP2P_H_

#include <Eigen/Core>
#include <vector>

#include "common/pose.h"

namespace vloc {

// Finds world-to-camera poses with R * gravity_world = gravity_cam (unit vectors,
// pointing down) consistent with two bearing/point pairs. Appends up to two
// solutions to `solutions` (cleared first) and returns their number.
int UprightP2P(const Eigen::Vector3d bearings[2], const Eigen::Vector3d points[2],
               const Eigen::Vector3d& gravity_cam, const Eigen::Vector3d& gravity_world,
               std::vector<Pose>* solutions);

}  // namespace vloc

#endif  // VLOC_GEOMETRY_UP2P_H_
