// Rigid poses, always world-to-camera: x_cam = R * x_world + t (COLMAP, kapture).
#ifndef VLOC_COMMON_POSE_H_
#define VLOC_COMMON_POSE_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vloc {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  // Quaternion (w, x, y, z), normalised on the way in.
  static Pose FromQuaternion(double qw, double qx, double qy, double qz, const Eigen::Vector3d& t) {
    Pose p;
    p.R = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    p.t = t;
    return p;
  }
  // Unit quaternion with w >= 0, the benchmark format's convention.
  Eigen::Quaterniond Quaternion() const {
    Eigen::Quaterniond q(R);
    q.normalize();
    if (q.w() < 0) q.coeffs() *= -1.0;
    return q;
  }
  Eigen::Vector3d Centre() const { return -R.transpose() * t; }
  Eigen::Vector3d Transform(const Eigen::Vector3d& x_world) const { return R * x_world + t; }
  Pose Inverse() const {
    Pose p;
    p.R = R.transpose();
    p.t = -p.R * t;
    return p;
  }
  // (a * b)(x) = a(b(x)).
  friend Pose operator*(const Pose& a, const Pose& b) {
    Pose p;
    p.R = a.R * b.R;
    p.t = a.R * b.t + a.t;
    return p;
  }
};

// Finite, with R a rotation (orthonormal to 1e-6, determinant +1): what the
// C API's unit quaternions give, checked again for C++ callers.
inline bool IsRigid(const Pose& p) {
  return p.R.allFinite() && p.t.allFinite() &&
         (p.R * p.R.transpose() - Eigen::Matrix3d::Identity()).norm() <= 1e-6 &&
         p.R.determinant() > 0;
}

// Angle of R_a * R_b^T in degrees, and the distance between camera centres.
double RotationErrorDeg(const Pose& a, const Pose& b);
double PositionError(const Pose& a, const Pose& b);

// Median nearest-neighbour distance among camera centres (a sample of at most
// 256 of them, each against all): the unit of "near" for a map's cameras.
// Centres closer than rounding (a panorama's cutouts) count as one camera,
// since their zero distance would make the unit vanish. 0 when there is none.
double MedianCameraSpacing(const std::vector<Eigen::Vector3d>& centres);

}  // namespace vloc

#endif  // VLOC_COMMON_POSE_H_
