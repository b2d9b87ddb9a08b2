// Minimal absolute pose from three 2D-3D correspondences (P3P).
//
// Method: Lambda Twist (Persson & Nordberg, ECCV 2018). The depths l_i of the
// three points satisfy |l_i y_i - l_j y_j|^2 = |x_i - x_j|^2, three quadrics in
// (l1, l2, l3); two homogeneous combinations of them span a pencil of conics
// whose degenerate member (a real root of a cubic) splits into two planes, on
// each of which the problem is one quadratic. Depths are polished by
// Gauss-Newton; the pose maps the world triangle onto the camera one. The full
// derivation is in p3p.cc.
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
