// Upright P2P (known vertical; Kukelova, Bujnak & Pajdla, ACCV 2010).
//
// Rotate both frames so that gravity is +z: Qc g_cam = z, Qw g_world = z. Then
// R = Qc^T Rz(theta) Qw with Rz a rotation about z, since
// R g_world = Qc^T Rz z = Qc^T z = g_cam. In the aligned frames
// (y'_i = Qc y_i, x'_i = Qw x_i, t' = Qc t) the projection equations read
//
//   l_i y'_i = Rz x'_i + t',   i = 1, 2.
//
// Subtracting them removes t': l1 y'_1 - l2 y'_2 = Rz w, w = x'_1 - x'_2. Rz
// keeps the z component and the horizontal length, hence
//
//   l1 y'_1z - l2 y'_2z = w_z                      (a line in (l1, l2))
//   |l1 h_1 - l2 h_2|^2 = |w_h|^2,  h_i = (y'_ix, y'_iy)   (a conic)
//
// and along the line the conic is a quadratic: at most two solutions. The yaw
// follows from the horizontal parts, Rz w_h = (l1 y'_1 - l2 y'_2)_h, and t' from
// either point. This is the paper's 4 DoF problem eliminated differently (depths
// rather than the tan(theta/2) rotation parameter); both lead to one quadratic.
#include "geometry/up2p.h"

#include <Eigen/Geometry>
#include <cmath>

namespace vloc {

int UprightP2P(const Eigen::Vector3d bearings[2], const Eigen::Vector3d points[2],
               const Eigen::Vector3d& gravity_cam, const Eigen::Vector3d& gravity_world,
               std::vector<Pose>* solutions) {
  solutions->clear();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  if (!(gravity_cam.squaredNorm() > 0.0) || !(gravity_world.squaredNorm() > 0.0)) return 0;
  const Eigen::Matrix3d Qc = Eigen::Quaterniond::FromTwoVectors(gravity_cam, z).toRotationMatrix();
  const Eigen::Matrix3d Qw =
      Eigen::Quaterniond::FromTwoVectors(gravity_world, z).toRotationMatrix();

  const Eigen::Vector3d y1 = Qc * bearings[0].normalized();
  const Eigen::Vector3d y2 = Qc * bearings[1].normalized();
  const Eigen::Vector3d x1 = Qw * points[0];
  const Eigen::Vector3d x2 = Qw * points[1];
  const Eigen::Vector3d w = x1 - x2;
  const double w_h2 = w.x() * w.x() + w.y() * w.y();
  // Both points on one vertical line: the yaw is unobservable.
  if (!(w_h2 > 1e-24 * w.squaredNorm()) || !std::isfinite(w_h2)) return 0;

  // Line a . l = w_z, a = (y1z, -y2z). When both rays are (near) horizontal the
  // vertical constraint vanishes and the horizontal 2-D problem alone is the
  // underdetermined P2P of the inscribed-angle circle: no finite solution set.
  const Eigen::Vector2d a(y1.z(), -y2.z());
  const double a2 = a.squaredNorm();
  if (!(a2 > 1e-12)) return 0;
  const Eigen::Vector2d l0 = a * (w.z() / a2);
  const Eigen::Vector2d n = Eigen::Vector2d(-a.y(), a.x()) / std::sqrt(a2);

  // v_h(l) = l1 h1 - l2 h2 is linear in l: v_h(l0 + mu n) = p + mu q.
  const Eigen::Vector2d h1(y1.x(), y1.y()), h2(y2.x(), y2.y());
  const Eigen::Vector2d p = l0.x() * h1 - l0.y() * h2;
  const Eigen::Vector2d q = n.x() * h1 - n.y() * h2;
  // |p + mu q|^2 = |w_h|^2  <=>  A mu^2 + 2 B mu + C = 0.
  const double A = q.squaredNorm(), B = p.dot(q), C = p.squaredNorm() - w_h2;
  double mus[2];
  int num_mu = 0;
  const double disc = B * B - A * C;
  if (disc < 0.0) return 0;
  const double root = -(B + std::copysign(std::sqrt(disc), B));  // stable form
  if (std::abs(A) > 1e-14 * (std::abs(B) + std::abs(C))) {
    mus[num_mu++] = root / A;
    if (disc > 0.0 && root != 0.0) mus[num_mu++] = C / root;
  } else if (B != 0.0) {
    mus[num_mu++] = -C / (2.0 * B);  // the conic degenerates to a line
  }

  for (int k = 0; k < num_mu; ++k) {
    const Eigen::Vector2d l = l0 + mus[k] * n;
    if (!(l.x() > 0.0) || !(l.y() > 0.0)) continue;  // behind the camera
    const Eigen::Vector3d v = l.x() * y1 - l.y() * y2;
    // Rz w_h = v_h: cos = w_h . v_h / |w_h|^2, sin = (w_h x v_h) / |w_h|^2.
    double c = w.x() * v.x() + w.y() * v.y();
    double s = w.x() * v.y() - w.y() * v.x();
    const double norm = std::hypot(c, s);
    if (!(norm > 0.0)) continue;
    c /= norm;
    s /= norm;
    Eigen::Matrix3d Rz;
    Rz << c, -s, 0, s, c, 0, 0, 0, 1;
    const Eigen::Vector3d t_aligned = 0.5 * (l.x() * y1 + l.y() * y2 - Rz * (x1 + x2));
    Pose pose;
    pose.R = Qc.transpose() * Rz * Qw;
    pose.t = Qc.transpose() * t_aligned;
    if (!pose.R.allFinite() || !pose.t.allFinite()) continue;
    solutions->push_back(pose);
  }
  return static_cast<int>(solutions->size());
}

}  // namespace vloc
