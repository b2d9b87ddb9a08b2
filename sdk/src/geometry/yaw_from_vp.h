// Query yaw hypotheses from horizontal vanishing directions, given gravity:
// the yaw step of Liang et al.'s pose recovery (IPIN 2013, after Hallquist & Zakhor, WACV 2013,
// section III: "pitch and roll estimates from cell phone sensors are used in
// vanishing point analysis to compute yaw"; after Zhang & Zakhor's indoor
// image-based localisation).
//
// Derivation (conventions of gravity.h). The world-to-camera rotation with
// gravity fixed is R(yaw) = R_tilt(g_cam)^T Ry(-yaw) A_w. A horizontal world
// direction w has azimuth phi (w = cos(phi) f0 + sin(phi) (g_world x f0)), so
// A_w w = (sin phi, 0, cos phi). A horizontal query direction d_cam
// (d_cam . g_cam = 0) levelled is R_tilt d_cam = (sin a, 0, cos a), a its
// azimuth relative to the camera heading (vanishing.h). R(yaw) w = d_cam
// means Ry(-yaw) (sin phi, 0, cos phi) = (sin a, 0, cos a), and since
// Ry(b) (sin phi, 0, cos phi) = (sin(phi + b), 0, cos(phi + b)):
//
//   yaw = phi - a   (mod 2 pi).
//
// Ambiguities: a vanishing point fixes a direction only up to sign, so w and
// w + 180 deg give yaw and yaw + pi; nor does it say WHICH world direction it
// is: every (query direction, world direction) pair is a hypothesis, and in a
// Manhattan world w + 90 and w + 270 are world directions too (four yaws per
// pair). The world directions are therefore first folded modulo 180 deg (90
// for Manhattan) and merged within merge_deg, so that the two axes of one
// Manhattan frame count once. Hypotheses from different pairs that agree
// within merge_deg are merged (weighted circular mean); a candidate's support
// is the sum over its pairs of (query weight share) x (world weight share), so
// a yaw explained by both Manhattan axes of the query scores about twice one
// explained by one. The members of one family (yaw + k 90 deg, or yaw + 180)
// have EQUAL support: vanishing points cannot tell them apart, and their order
// is arbitrary. The caller resolves the ambiguity with feature matches (e.g.
// the number of 2D-3D inliers of each candidate rotation, translation from
// translation_known_rotation.h).
//
// A query direction that is not exactly horizontal (it came from a different
// g, e.g. the VP-refined vertical) is levelled and its horizontal part used.
#ifndef VLOC_GEOMETRY_YAW_FROM_VP_H_
#define VLOC_GEOMETRY_YAW_FROM_VP_H_

#include <Eigen/Core>
#include <vector>

#include "geometry/vanishing.h"

namespace vloc {

struct YawFromVpOptions {
  // World directions are Manhattan: each also stands for +90, +180, +270 deg.
  // Otherwise only +180 deg. Set it from DominantDirections::manhattan, or
  // from what is known of the building (a map with one dominant direction
  // reports manhattan = false).
  bool manhattan = true;
  double merge_deg = 2.0;  // hypotheses closer than this are one candidate
};

struct YawCandidate {
  double yaw = 0;  // radians, (-pi, pi]
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // RotationFromGravityAndYaw(g_cam, g_world, yaw)
  double support = 0;
  int num_pairs = 0;  // (query direction, world direction) pairs behind it
};

// All yaw candidates, strongest support first. query_directions: camera-frame
// horizontal directions (vanishing.h) with weights; world_directions: the
// map's dominant horizontal directions (DominantWorldDirections) with weights.
// g_cam from the accelerometer (unit, down), g_world the world's down.
std::vector<YawCandidate> YawCandidatesFromVanishingPoints(
    const Eigen::Vector3d& g_cam, const std::vector<WeightedDirection>& query_directions,
    const std::vector<WeightedDirection>& world_directions, const Eigen::Vector3d& g_world,
    const YawFromVpOptions& options = {});

// The same from the detector's outputs (weights: total segment length; world
// weights: DominantDirections::directions' weights).
std::vector<YawCandidate> YawCandidatesFromVanishingPoints(const Eigen::Vector3d& g_cam,
                                                           const VanishingPoints& query,
                                                           const DominantDirections& world,
                                                           const Eigen::Vector3d& g_world,
                                                           const YawFromVpOptions& options = {});

}  // namespace vloc

#endif  // VLOC_GEOMETRY_YAW_FROM_VP_H_
