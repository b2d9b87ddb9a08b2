#include "mapping/triangulation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace vloc {

namespace {

// Smallest accepted ratio lambda_min / lambda_max of A = sum_i (I - v_i v_i^T).
// For two rays at angle theta the eigenvalues of A are {2, 1 + cos, 1 - cos}, so
// the ratio is ~theta^2 / 4: 1e-10 rejects rays closer than ~2e-5 rad (~0.001
// degree), where the midpoint is dominated by rounding rather than geometry.
constexpr double kMinEigenRatio = 1e-10;

}  // namespace

bool TriangulateMidpoint(const std::vector<Eigen::Vector3d>& origins,
                         const std::vector<Eigen::Vector3d>& directions, Eigen::Vector3d* point) {
  if (point == nullptr || origins.size() != directions.size() || origins.size() < 2) return false;

  // Normal equations of min_x sum_i |(I - v_i v_i^T)(x - p_i)|^2 (seed eq. 1):
  //   A x = b,  A = sum_i (I - v_i v_i^T),  b = sum_i (I - v_i v_i^T) p_i.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < origins.size(); ++i) {
    const double norm = directions[i].norm();
    if (!(norm > 0.0) || !std::isfinite(norm) || !origins[i].allFinite()) return false;
    const Eigen::Vector3d v = directions[i] / norm;
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - v * v.transpose();
    A += P;
    b += P * origins[i];
  }

  // A is symmetric positive semi-definite; it is singular exactly when all rays
  // are parallel (the common direction is its null vector). Judge the
  // conditioning on its eigenvalues rather than on the determinant, which
  // scales with the number of rays.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::Vector3d& lambda = eig.eigenvalues();  // ascending
  if (!(lambda(0) > kMinEigenRatio * lambda(2))) return false;

  // x = V diag(1/lambda) V^T b, reusing the decomposition.
  const Eigen::Matrix3d& V = eig.eigenvectors();
  const Eigen::Vector3d x = V * (V.transpose() * b).cwiseQuotient(lambda);
  if (!x.allFinite()) return false;
  *point = x;
  return true;
}

double MaxTriangulationAngleDeg(const std::vector<Eigen::Vector3d>& origins,
                                const Eigen::Vector3d& point) {
  // atan2(|a x b|, a . b) stays accurate for the small angles that matter here,
  // where acos of the normalised dot product loses half the digits.
  double max_angle = 0.0;
  for (size_t i = 0; i < origins.size(); ++i) {
    const Eigen::Vector3d a = point - origins[i];
    for (size_t j = i + 1; j < origins.size(); ++j) {
      const Eigen::Vector3d b = point - origins[j];
      max_angle = std::max(max_angle, std::atan2(a.cross(b).norm(), a.dot(b)));
    }
  }
  return max_angle * 180.0 / M_PI;
}

}  // namespace vloc
