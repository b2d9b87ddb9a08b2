// Multi-view midpoint triangulation.
//
// Liang et al., IPIN 2013, eq. 1, intersects two rays: the point x
// closest, in the least-squares sense, to every ray p_i + s v_i (v_i unit):
//
//   x = ( sum_i (I - v_i v_i^T) )^-1 ( sum_i (I - v_i v_i^T) p_i )
//
// The same formula holds for any number of rays n >= 2; Liang et al. list "more
// images" as future work and this is that extension.
#ifndef VLOC_MAPPING_TRIANGULATION_H_
#define VLOC_MAPPING_TRIANGULATION_H_

#include <Eigen/Core>
#include <vector>

namespace vloc {

// `origins[i]` is a point on ray i (the camera centre); `directions[i]` need not
// be unit. Returns false if fewer than two rays or they are (near) parallel.
bool TriangulateMidpoint(const std::vector<Eigen::Vector3d>& origins,
                         const std::vector<Eigen::Vector3d>& directions, Eigen::Vector3d* point);

// Largest angle, in degrees, between any two of the rays from `origins` to `point`.
double MaxTriangulationAngleDeg(const std::vector<Eigen::Vector3d>& origins,
                                const Eigen::Vector3d& point);

}  // namespace vloc

#endif  // VLOC_MAPPING_TRIANGULATION_H_
