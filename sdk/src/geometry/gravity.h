// Camera tilt from gravity, and rotations parametrised by gravity plus yaw.
//
// Frames and signs (common/pose.h): camera x right, y down, z forward; poses
// are world-to-camera, x_cam = R x_world + t. A gravity vector g is a UNIT
// vector pointing DOWN (towards the ground), in whatever frame it is given:
// g_cam in the camera frame, g_world in the world frame, and R g_world = g_cam.
// A phone accelerometer at rest measures the specific force, which points UP:
// g = -acc / |acc|.
//
// Pitch and roll. The "levelled" camera frame L has its y axis along gravity
// (down), its z axis along the horizontal projection of the optical axis (the
// heading) and x = y cross z (horizontal, to the right). The camera is the
// levelled frame tilted by pitch about x, then by roll about the optical axis:
//
//   x_cam = Rz(roll) Rx(pitch) x_L,   R_tilt := (Rz(roll) Rx(pitch))^T,  x_L = R_tilt x_cam,
//
//   Rx(a) = [1 0 0; 0 ca -sa; 0 sa ca],  Rz(a) = [ca -sa 0; sa ca 0; 0 0 1],
//
// so that gravity in the camera frame is
//
//   g_cam = Rz(roll) Rx(pitch) (0, 1, 0)^T
//         = (-sin(roll) cos(pitch), cos(roll) cos(pitch), sin(pitch)),
//   pitch = asin(g_z) = atan2(g_z, hypot(g_x, g_y)),   roll = atan2(-g_x, g_y).
//
//  * pitch > 0: the optical axis points BELOW the horizon (camera looks down);
//    pitch is the elevation of the optical axis below the horizontal plane,
//    in [-pi/2, pi/2].
//  * roll > 0: the camera's x (right) axis is raised above the horizon
//    (camera turned anticlockwise as seen from behind it), so the scene appears
//    turned clockwise in the image; roll in (-pi, pi], 0 for an upright camera,
//    pi for an upside-down one.
//  * Upright camera looking at the horizon: g_cam = (0, 1, 0), pitch = roll = 0,
//    R_tilt = I. At pitch = +-pi/2 (looking straight down/up) roll and heading
//    are undefined; the functions still return a valid R_tilt (roll = 0).
//
// This is a camera-axis yaw-pitch-roll split (x_cam = Rz(roll) Rx(pitch)
// Ry(-yaw) A_w x_world), the split of Liang et al., IPIN 2013 (after Hallquist & Zakhor, WACV 2013,
// section III): pitch and roll from the phone's accelerometer, yaw from
// vanishing points. Phone APIs use device axes and their own signs; convert the
// accelerometer vector into the camera frame first.
//
// Yaw. The world's levelled frame W has y = g_world (down), z = f0, the
// reference horizontal axis, and x = g_world cross f0 (so W is right-handed
// and x, y, z play the roles right, down, forward like a camera frame):
//
//   f0 = normalize(a - (a . g_world) g_world), a = the first of e_x, e_z, e_y
//        (world unit axes, in that order) with |a . g_world| < 0.9,
//   A_w = [ (g_world x f0)^T ; g_world^T ; f0^T ]   (world -> W),
//
// e.g. f0 = e_x for the common worlds whose down axis is +-e_y or +-e_z.
// A horizontal world direction w has the azimuth phi with
//   w = cos(phi) f0 + sin(phi) (g_world x f0),
// i.e. phi is the right-handed angle about the DOWN axis from f0 to w
// (clockwise seen from above). The camera's yaw is the azimuth of its heading
// (horizontal projection of the optical axis), and the rotation is
//
//   R(g_cam, g_world, yaw) = R_tilt(g_cam)^T Ry(-yaw) A_w,
//   Ry(a) = [ca 0 sa; 0 1 0; -sa 0 ca],
//
// which satisfies R g_world = g_cam and R^T R_tilt^T e_z = heading in the world
// = cos(yaw) f0 + sin(yaw) (g_world x f0). YawOf inverts it: with
// g_cam = R g_world, M = R_tilt(g_cam) R A_w^T is Ry(-yaw) (up to noise when
// R is only approximately of that form),
//   yaw = atan2(M(2,0) - M(0,2), M(0,0) + M(2,2)).
#ifndef VLOC_GEOMETRY_GRAVITY_H_
#define VLOC_GEOMETRY_GRAVITY_H_

#include <Eigen/Core>

namespace vloc {

struct PitchRoll {
  double pitch = 0;  // radians, > 0 looking down
  double roll = 0;   // radians, > 0 right side raised
};

// Gravity direction (unit, down) from an accelerometer reading at rest (the
// specific force, pointing up): -acc / |acc|. Returns (0, 1, 0) for a zero vector.
Eigen::Vector3d GravityFromAccelerometer(const Eigen::Vector3d& specific_force);

// g_cam from pitch and roll (formula above) and back. `g_cam` need not be unit.
Eigen::Vector3d GravityFromPitchRoll(double pitch, double roll);
PitchRoll PitchRollFromGravity(const Eigen::Vector3d& g_cam);
PitchRoll PitchRollFromAccelerometer(const Eigen::Vector3d& specific_force);

// R_tilt = Rx(-pitch) Rz(-roll): camera frame -> levelled frame (y down along
// gravity, z the heading, x right). R_tilt g_cam = (0, 1, 0).
Eigen::Matrix3d TiltRotation(double pitch, double roll);
Eigen::Matrix3d TiltRotationFromGravity(const Eigen::Vector3d& g_cam);

// The world's reference horizontal axis f0 and the levelling A_w (world -> W)
// defined above, for a unit g_world.
Eigen::Vector3d WorldYawReference(const Eigen::Vector3d& g_world);
Eigen::Matrix3d WorldLevelRotation(const Eigen::Vector3d& g_world);

// Azimuth phi of a world direction (its horizontal part) about the down axis,
// from f0, in (-pi, pi]; and the horizontal unit direction of azimuth phi.
double WorldAzimuth(const Eigen::Vector3d& direction_world, const Eigen::Vector3d& g_world);
Eigen::Vector3d WorldDirectionFromAzimuth(double phi, const Eigen::Vector3d& g_world);

// World-to-camera rotation with R g_world = g_cam whose heading has azimuth
// `yaw` (radians). g_cam, g_world: unit, pointing down.
Eigen::Matrix3d RotationFromGravityAndYaw(const Eigen::Vector3d& g_cam,
                                          const Eigen::Vector3d& g_world, double yaw);

// The yaw of a world-to-camera rotation, in (-pi, pi]; exact inverse of
// RotationFromGravityAndYaw(R g_world, g_world, .).
double YawOf(const Eigen::Matrix3d& R, const Eigen::Vector3d& g_world);

// Angle wrapped into (-pi, pi].
double WrapAngle(double a);

}  // namespace vloc

#endif  // VLOC_GEOMETRY_GRAVITY_H_
