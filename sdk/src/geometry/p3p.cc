// P3P after Lambda Twist (Persson & Nordberg, "Lambda Twist: An Accurate Fast
// Robust Perspective Three Point (P3P) Solver", ECCV 2018), written from the
// paper's equations.
//
// Unknown depths Lambda = (l1, l2, l3) put the camera-frame points at l_i y_i
// (y_i unit bearings). Rigidity keeps the world distances:
//
//   |l_i y_i - l_j y_j|^2 = a_ij = |x_i - x_j|^2
//   <=>  Lambda^T M_ij Lambda = a_ij,   b_ij = y_i . y_j,
//   M_12 = [1 -b12 0; -b12 1 0; 0 0 0], M_13 = [1 0 -b13; 0 0 0; -b13 0 1],
//   M_23 = [0 0 0; 0 1 -b23; 0 -b23 1].
//
// Eliminating the right-hand sides leaves two homogeneous conics
//
//   D1 = a23 M12 - a12 M23,  D2 = a23 M13 - a13 M23,  Lambda^T D_k Lambda = 0,
//
// whose (up to four) common points all lie on every member of the pencil
// D1 + gamma D2. The degenerate members, det(D1 + gamma D2) = 0, a cubic in
// gamma, are pairs of planes through the origin; for a real root with
// eigenvalues of opposite sign the pair is real, and intersecting each plane
// with D1 (or D2) is a homogeneous quadratic in two unknowns. The scale follows
// from the sum of the three distance equations, the depths are polished with
// Gauss-Newton on the three equations, and (R, t) follows from the two
// congruent triangles.
#include "geometry/p3p.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace vloc {

namespace {

// Adjugate of a symmetric 3x3 matrix (also symmetric).
Eigen::Matrix3d Adjugate(const Eigen::Matrix3d& A) {
  Eigen::Matrix3d C;
  C(0, 0) = A(1, 1) * A(2, 2) - A(1, 2) * A(2, 1);
  C(0, 1) = A(0, 2) * A(2, 1) - A(0, 1) * A(2, 2);
  C(0, 2) = A(0, 1) * A(1, 2) - A(0, 2) * A(1, 1);
  C(1, 0) = A(1, 2) * A(2, 0) - A(1, 0) * A(2, 2);
  C(1, 1) = A(0, 0) * A(2, 2) - A(0, 2) * A(2, 0);
  C(1, 2) = A(0, 2) * A(1, 0) - A(0, 0) * A(1, 2);
  C(2, 0) = A(1, 0) * A(2, 1) - A(1, 1) * A(2, 0);
  C(2, 1) = A(0, 1) * A(2, 0) - A(0, 0) * A(2, 1);
  C(2, 2) = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
  return C;
}

double Cubic(const double c[4], double x) { return ((c[3] * x + c[2]) * x + c[1]) * x + c[0]; }

// Real roots of c3 x^3 + c2 x^2 + c1 x + c0 (closed form, then Newton-polished
// on the original polynomial, which repairs Cardano's cancellation). Falls back
// to the quadratic when the leading coefficient vanishes. Returns the count.
int SolveCubicReal(const double c[4], double roots[3]) {
  const double scale = std::max({std::abs(c[0]), std::abs(c[1]), std::abs(c[2]), std::abs(c[3])});
  if (!(scale > 0.0)) return 0;
  int n = 0;
  if (std::abs(c[3]) <= 1e-12 * scale) {
    // c2 x^2 + c1 x + c0, stable form.
    if (std::abs(c[2]) <= 1e-12 * scale) {
      if (std::abs(c[1]) <= 1e-12 * scale) return 0;
      roots[n++] = -c[0] / c[1];
    } else {
      const double disc = c[1] * c[1] - 4.0 * c[2] * c[0];
      if (disc < 0.0) return 0;
      const double q = -0.5 * (c[1] + std::copysign(std::sqrt(disc), c[1]));
      roots[n++] = q / c[2];
      if (q != 0.0) roots[n++] = c[0] / q;
    }
  } else {
    // Monic x^3 + a x^2 + b x + d, depressed with x = s - a/3: s^3 + p s + q.
    const double a = c[2] / c[3], b = c[1] / c[3], d = c[0] / c[3];
    const double p = b - a * a / 3.0;
    const double q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + d;
    const double disc = 0.25 * q * q + p * p * p / 27.0;
    const double shift = -a / 3.0;
    if (disc > 0.0) {
      const double sq = std::sqrt(disc);
      roots[n++] = std::cbrt(-0.5 * q + sq) + std::cbrt(-0.5 * q - sq) + shift;
    } else if (p == 0.0) {
      roots[n++] = shift;  // triple root
    } else {
      // Three real roots, trigonometric form (p < 0 here).
      const double m = 2.0 * std::sqrt(-p / 3.0);
      const double arg = std::clamp(3.0 * q / (p * m), -1.0, 1.0);
      const double theta = std::acos(arg) / 3.0;
      for (int k = 0; k < 3; ++k) roots[n++] = m * std::cos(theta - 2.0 * M_PI * k / 3.0) + shift;
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int it = 0; it < 3; ++it) {
      const double x = roots[i];
      const double f = Cubic(c, x);
      const double df = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
      if (df == 0.0) break;
      const double step = f / df;
      roots[i] = x - step;
      if (std::abs(step) <= 1e-15 * (1.0 + std::abs(x))) break;
    }
  }
  return n;
}

// Gauss-Newton on the three distance equations f_ij(Lambda) = 0.
void RefineDepths(double b12, double b13, double b23, double a12, double a13, double a23,
                  Eigen::Vector3d* lambda) {
  Eigen::Vector3d L = *lambda;
  auto residual = [&](const Eigen::Vector3d& l) {
    return Eigen::Vector3d(l(0) * l(0) + l(1) * l(1) - 2.0 * b12 * l(0) * l(1) - a12,
                           l(0) * l(0) + l(2) * l(2) - 2.0 * b13 * l(0) * l(2) - a13,
                           l(1) * l(1) + l(2) * l(2) - 2.0 * b23 * l(1) * l(2) - a23);
  };
  Eigen::Vector3d f = residual(L);
  double best = f.squaredNorm();
  const double tol = 1e-30 * (a12 + a13 + a23) * (a12 + a13 + a23);
  for (int it = 0; it < 5 && best > tol; ++it) {
    Eigen::Matrix3d J;
    J << 2.0 * (L(0) - b12 * L(1)), 2.0 * (L(1) - b12 * L(0)), 0.0,  //
        2.0 * (L(0) - b13 * L(2)), 0.0, 2.0 * (L(2) - b13 * L(0)),   //
        0.0, 2.0 * (L(1) - b23 * L(2)), 2.0 * (L(2) - b23 * L(1));
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-300)) break;
    const Eigen::Vector3d next = L - Adjugate(J) * f / det;
    const Eigen::Vector3d f_next = residual(next);
    const double e = f_next.squaredNorm();
    if (!(e < best)) break;
    L = next;
    f = f_next;
    best = e;
  }
  *lambda = L;
}

}  // namespace

int P3P(const Eigen::Vector3d bearings[3], const Eigen::Vector3d points[3],
        std::vector<Pose>* solutions) {
  solutions->clear();
  const Eigen::Vector3d y1 = bearings[0].normalized();
  const Eigen::Vector3d y2 = bearings[1].normalized();
  const Eigen::Vector3d y3 = bearings[2].normalized();
  const Eigen::Vector3d& x1 = points[0];
  const Eigen::Vector3d& x2 = points[1];
  const Eigen::Vector3d& x3 = points[2];

  // World triangle frame [x1-x2, x1-x3, (x1-x2) x (x1-x3)]; singular exactly
  // when the world points are collinear (then P3P has a 1-D family of poses).
  const Eigen::Vector3d dx12 = x1 - x2, dx13 = x1 - x3;
  const Eigen::Vector3d nx = dx12.cross(dx13);
  const double a12 = dx12.squaredNorm(), a13 = dx13.squaredNorm(), a23 = (x2 - x3).squaredNorm();
  if (!(nx.squaredNorm() > 1e-20 * a12 * a13) || !std::isfinite(a12 + a13 + a23)) return 0;
  Eigen::Matrix3d X;
  X << dx12, dx13, nx;
  const Eigen::Matrix3d X_inv = X.inverse();

  const double b12 = y1.dot(y2), b13 = y1.dot(y3), b23 = y2.dot(y3);
  Eigen::Matrix3d M12, M13, M23;
  M12 << 1, -b12, 0, -b12, 1, 0, 0, 0, 0;
  M13 << 1, 0, -b13, 0, 0, 0, -b13, 0, 1;
  M23 << 0, 0, 0, 0, 1, -b23, 0, -b23, 1;
  const Eigen::Matrix3d D1 = a23 * M12 - a12 * M23;
  const Eigen::Matrix3d D2 = a23 * M13 - a13 * M23;

  // det(D1 + g D2) = det D1 + g tr(adj(D1) D2) + g^2 tr(adj(D2) D1) + g^3 det D2.
  const double c[4] = {D1.determinant(), (Adjugate(D1) * D2).trace(),
                       (Adjugate(D2) * D1).trace(), D2.determinant()};
  double gammas[3];
  int num_gammas = SolveCubicReal(c, gammas);
  // A vanishing leading coefficient means a root at infinity, i.e. D2 itself.
  const double c_scale = std::max({std::abs(c[0]), std::abs(c[1]), std::abs(c[2]), std::abs(c[3])});
  const bool root_at_infinity = std::abs(c[3]) <= 1e-12 * c_scale;

  // Among the degenerate members pick the best-conditioned real pair of planes:
  // with eigenvalues {s1, s2, ~0}, s1 s2 equals the sum of principal 2x2 minors;
  // it must be negative, and -s1 s2 / max(s1^2, s2^2) near 1 means the two
  // planes are far apart.
  Eigen::Matrix3d D0;
  double best_quality = 0.0;
  auto consider = [&](const Eigen::Matrix3d& D) {
    const double minors = D(0, 0) * D(1, 1) - D(0, 1) * D(0, 1) + D(0, 0) * D(2, 2) -
                          D(0, 2) * D(0, 2) + D(1, 1) * D(2, 2) - D(1, 2) * D(1, 2);
    if (!(minors < 0.0)) return;
    const double tr = D.trace();
    const double s_max = 0.5 * (std::abs(tr) + std::sqrt(tr * tr - 4.0 * minors));
    const double quality = -minors / (s_max * s_max);
    if (quality > best_quality) {
      best_quality = quality;
      D0 = D;
    }
  };
  for (int i = 0; i < num_gammas; ++i) consider(D1 + gammas[i] * D2);
  if (root_at_infinity) consider(D2);
  if (!(best_quality > 0.0)) return 0;

  // Null vector e of D0: the largest cross product of two of its rows.
  Eigen::Vector3d e = D0.row(0).cross(D0.row(1)).transpose();
  for (const Eigen::Vector3d& cand : {Eigen::Vector3d(D0.row(0).cross(D0.row(2)).transpose()),
                                      Eigen::Vector3d(D0.row(1).cross(D0.row(2)).transpose())}) {
    if (cand.squaredNorm() > e.squaredNorm()) e = cand;
  }
  if (!(e.squaredNorm() > 0.0)) return 0;
  e.normalize();
  // Orthonormal basis (f1, f2) of e's complement; there D0 is the 2x2 form C and
  // its zero set is two lines g = r f1 + f2 (or f1 + r f2), one per plane.
  Eigen::Vector3d f1 = e.unitOrthogonal();
  Eigen::Vector3d f2 = e.cross(f1);
  const double C11 = f1.dot(D0 * f1), C12 = f1.dot(D0 * f2), C22 = f2.dot(D0 * f2);
  const double disc_c = C12 * C12 - C11 * C22;  // > 0 since det C < 0
  if (!(disc_c > 0.0)) return 0;
  Eigen::Vector3d plane_dirs[2];
  {
    const double q = -(C12 + std::copysign(std::sqrt(disc_c), C12));  // stable roots
    if (std::abs(C11) >= std::abs(C22)) {
      // C11 r^2 + 2 C12 r + C22 = 0 in r = beta1 / beta2.
      plane_dirs[0] = (q / C11) * f1 + f2;
      plane_dirs[1] = (q != 0.0 ? C22 / q : 0.0) * f1 + f2;
    } else {
      // C22 r^2 + 2 C12 r + C11 = 0 in r = beta2 / beta1.
      plane_dirs[0] = f1 + (q / C22) * f2;
      plane_dirs[1] = f1 + (q != 0.0 ? C11 / q : 0.0) * f2;
    }
  }

  // Scale from the sum of the three distance equations: S is positive definite
  // for unit bearings that are not all equal.
  const Eigen::Matrix3d S = M12 + M13 + M23;
  const double a_sum = a12 + a13 + a23;

  for (const Eigen::Vector3d& g : plane_dirs) {
    // On the plane span(e, g) write Lambda = alpha e + beta g; Lambda^T D Lambda
    // = 0 with D the better-scaled of D1, D2 (they agree up to -gamma there).
    const Eigen::Vector3d D1e = D1 * e, D1g = D1 * g, D2e = D2 * e, D2g = D2 * g;
    double B11 = e.dot(D1e), B12 = e.dot(D1g), B22 = g.dot(D1g);
    const double E11 = e.dot(D2e), E12 = e.dot(D2g), E22 = g.dot(D2g);
    if (E11 * E11 + 2 * E12 * E12 + E22 * E22 > B11 * B11 + 2 * B12 * B12 + B22 * B22) {
      B11 = E11;
      B12 = E12;
      B22 = E22;
    }
    double disc = B12 * B12 - B11 * B22;
    const double disc_scale = B12 * B12 + std::abs(B11 * B22);
    if (disc < 0.0) {
      if (disc < -1e-10 * disc_scale) continue;  // complex pair: no real pose on this plane
      disc = 0.0;
    }
    const double q = -(B12 + std::copysign(std::sqrt(disc), B12));
    Eigen::Vector3d dirs[2];
    int num_dirs = 0;
    if (std::abs(B11) >= std::abs(B22)) {
      if (!(std::abs(B11) > 0.0)) continue;
      dirs[num_dirs++] = (q / B11) * e + g;  // r = alpha / beta
      if (disc > 0.0 && q != 0.0) dirs[num_dirs++] = (B22 / q) * e + g;
    } else {
      dirs[num_dirs++] = e + (q / B22) * g;  // r = beta / alpha
      if (disc > 0.0 && q != 0.0) dirs[num_dirs++] = e + (B11 / q) * g;
    }

    for (int k = 0; k < num_dirs; ++k) {
      const Eigen::Vector3d& d = dirs[k];
      const double dSd = d.dot(S * d);
      if (!(dSd > 0.0)) continue;
      Eigen::Vector3d lambda = std::sqrt(a_sum / dSd) * d;
      if (lambda.sum() < 0.0) lambda = -lambda;
      RefineDepths(b12, b13, b23, a12, a13, a23, &lambda);
      if (!(lambda.minCoeff() > 0.0) || !lambda.allFinite()) continue;  // behind the camera

      // The camera-frame triangle lambda_i y_i is congruent to the world one;
      // R maps the world triangle frame onto the camera one.
      const Eigen::Vector3d p1 = lambda(0) * y1, p2 = lambda(1) * y2, p3 = lambda(2) * y3;
      const Eigen::Vector3d dy12 = p1 - p2, dy13 = p1 - p3;
      Eigen::Matrix3d Y;
      Y << dy12, dy13, dy12.cross(dy13);
      const Eigen::Matrix3d R_raw = Y * X_inv;
      // Project onto SO(3) (removes the residual of finite-precision depths).
      const Eigen::Quaterniond quat(R_raw);
      if (!(quat.squaredNorm() > 0.0)) continue;
      Pose pose;
      pose.R = quat.normalized().toRotationMatrix();
      // Centroids rather than one vertex spread the depth residual evenly.
      pose.t = (p1 + p2 + p3 - pose.R * (x1 + x2 + x3)) / 3.0;
      if (!pose.R.allFinite() || !pose.t.allFinite()) continue;
      solutions->push_back(pose);
    }
  }
  return static_cast<int>(solutions->size());
}

}  // namespace vloc
