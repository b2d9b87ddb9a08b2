#include "geometry/gravity.h"

#include <Eigen/Geometry>
#include <cmath>

namespace vloc {

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d Rx(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}
Eigen::Matrix3d Ry(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}
Eigen::Matrix3d Rz(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Vector3d SafeUnit(const Eigen::Vector3d& v) {
  const double n = v.norm();
  if (!(n > 0) || !std::isfinite(n)) return Eigen::Vector3d(0, 1, 0);
  return v / n;
}

}  // namespace

double WrapAngle(double a) {
  if (!std::isfinite(a)) return a;
  a = std::fmod(a, 2.0 * kPi);  // (-2pi, 2pi)
  if (a <= -kPi) a += 2.0 * kPi;
  if (a > kPi) a -= 2.0 * kPi;
  return a;
}

Eigen::Vector3d GravityFromAccelerometer(const Eigen::Vector3d& specific_force) {
  return SafeUnit(-specific_force);
}

Eigen::Vector3d GravityFromPitchRoll(double pitch, double roll) {
  return Eigen::Vector3d(-std::sin(roll) * std::cos(pitch), std::cos(roll) * std::cos(pitch),
                         std::sin(pitch));
}

PitchRoll PitchRollFromGravity(const Eigen::Vector3d& g_cam) {
  const Eigen::Vector3d g = SafeUnit(g_cam);
  PitchRoll out;
  out.pitch = std::atan2(g.z(), std::hypot(g.x(), g.y()));
  // At |pitch| = pi/2 both arguments vanish; atan2(0, 0) = 0 by IEEE rules,
  // but -0.0 arguments could give +-pi: map exact zeros to roll 0.
  out.roll = (g.x() == 0.0 && g.y() == 0.0) ? 0.0 : std::atan2(-g.x(), g.y());
  return out;
}

PitchRoll PitchRollFromAccelerometer(const Eigen::Vector3d& specific_force) {
  return PitchRollFromGravity(GravityFromAccelerometer(specific_force));
}

Eigen::Matrix3d TiltRotation(double pitch, double roll) { return Rx(-pitch) * Rz(-roll); }

Eigen::Matrix3d TiltRotationFromGravity(const Eigen::Vector3d& g_cam) {
  const PitchRoll pr = PitchRollFromGravity(g_cam);
  return TiltRotation(pr.pitch, pr.roll);
}

Eigen::Vector3d WorldYawReference(const Eigen::Vector3d& g_world) {
  const Eigen::Vector3d g = SafeUnit(g_world);
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(),
                                   Eigen::Vector3d::UnitY()};
  for (const Eigen::Vector3d& a : axes) {
    if (std::abs(a.dot(g)) < 0.9) return (a - a.dot(g) * g).normalized();
  }
  return Eigen::Vector3d::UnitX();  // unreachable for a unit g
}

Eigen::Matrix3d WorldLevelRotation(const Eigen::Vector3d& g_world) {
  const Eigen::Vector3d g = SafeUnit(g_world);
  const Eigen::Vector3d f0 = WorldYawReference(g);
  Eigen::Matrix3d A;
  A.row(0) = g.cross(f0).normalized().transpose();
  A.row(1) = g.transpose();
  A.row(2) = f0.transpose();
  return A;
}

double WorldAzimuth(const Eigen::Vector3d& direction_world, const Eigen::Vector3d& g_world) {
  const Eigen::Vector3d v = WorldLevelRotation(g_world) * direction_world;
  return std::atan2(v.x(), v.z());
}

Eigen::Vector3d WorldDirectionFromAzimuth(double phi, const Eigen::Vector3d& g_world) {
  return WorldLevelRotation(g_world).transpose() *
         Eigen::Vector3d(std::sin(phi), 0.0, std::cos(phi));
}

Eigen::Matrix3d RotationFromGravityAndYaw(const Eigen::Vector3d& g_cam,
                                          const Eigen::Vector3d& g_world, double yaw) {
  return TiltRotationFromGravity(g_cam).transpose() * Ry(-yaw) * WorldLevelRotation(g_world);
}

double YawOf(const Eigen::Matrix3d& R, const Eigen::Vector3d& g_world) {
  const Eigen::Vector3d g = SafeUnit(g_world);
  const Eigen::Matrix3d M =
      TiltRotationFromGravity(R * g) * R * WorldLevelRotation(g).transpose();
  // M = Ry(-yaw) = [c 0 -s; 0 1 0; s 0 c]; average the two estimates of each.
  const double s = 0.5 * (M(2, 0) - M(0, 2));
  const double c = 0.5 * (M(0, 0) + M(2, 2));
  return std::atan2(s, c);
}

}  // namespace vloc
