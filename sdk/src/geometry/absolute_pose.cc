#include "geometry/absolute_pose.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/p3p.h"
#include "geometry/ransac.h"
#include "geometry/up2p.h"

namespace vloc {

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Huber loss on the reprojection error norm e (pixels):
//   rho(e) = e^2 / 2 for e <= delta, delta (e - delta / 2) beyond,
// and the IRLS weight rho'(e) / e.
inline double HuberCost(double e, double delta) {
  return e <= delta ? 0.5 * e * e : delta * (e - 0.5 * delta);
}
inline double HuberWeight(double e, double delta) { return e <= delta ? 1.0 : delta / e; }

// exp([w]x) by Rodrigues, with the second-order series near zero.
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  if (theta2 < 1e-16) return Eigen::Matrix3d::Identity() + W + 0.5 * W * W;
  const double theta = std::sqrt(theta2);
  return Eigen::Matrix3d::Identity() + (std::sin(theta) / theta) * W +
         ((1.0 - std::cos(theta)) / theta2) * W * W;
}

// Robust cost of `pose` over the masked points; points on or behind the image
// plane are left out and counted apart so a step cannot "win" by pushing
// points behind the camera.
struct CostEval {
  double cost = 0;
  size_t in_front = 0;
};
CostEval EvaluateCost(const std::vector<Eigen::Vector2d>& points2d,
                      const std::vector<Eigen::Vector3d>& points3d, const std::vector<char>& mask,
                      const Camera& camera, double delta, const Pose& pose) {
  CostEval out;
  for (size_t i = 0; i < points3d.size(); ++i) {
    if (!mask[i]) continue;
    const Eigen::Vector3d X = pose.R * points3d[i] + pose.t;
    if (!(X.z() > 0.0)) continue;
    const double e = (camera.Project(X) - points2d[i]).norm();
    out.cost += HuberCost(e, delta);
    ++out.in_front;
  }
  return out;
}

// Squared pixel error of one correspondence, +inf when behind the camera.
inline double SquaredReprojectionError(const Pose& pose, const Camera& camera,
                                       const Eigen::Vector3d& X_world, const Eigen::Vector2d& px) {
  const Eigen::Vector3d X = pose.R * X_world + pose.t;
  if (!(X.z() > 0.0)) return std::numeric_limits<double>::infinity();
  const double inv_z = 1.0 / X.z();
  const double du = camera.fx * X.x() * inv_z + camera.cx - px.x();
  const double dv = camera.fy * X.y() * inv_z + camera.cy - px.y();
  return du * du + dv * dv;
}

// The RANSAC estimator (ransac.h concept) for 2D-3D correspondences: P3P
// (kSampleSize 3) or upright P2P (kSampleSize 2) hypotheses, MSAC scored in
// pixels, locally optimised with the 6-DoF refinement.
template <int kSize>
class AbsolutePoseEstimator {
 public:
  using Model = Pose;
  static constexpr int kSampleSize = kSize;

  AbsolutePoseEstimator(const std::vector<Eigen::Vector2d>& points2d,
                        const std::vector<Eigen::Vector3d>& points3d,
                        const std::vector<Eigen::Vector3d>& bearings, const Camera& camera,
                        const AbsolutePoseOptions& options, double huber_px)
      : points2d_(points2d),
        points3d_(points3d),
        bearings_(bearings),
        camera_(camera),
        options_(options),
        tau2_(options.max_reprojection_error_px * options.max_reprojection_error_px),
        huber_px_(huber_px),
        mask_(points3d.size(), 0) {}

  size_t NumData() const { return points3d_.size(); }

  void GenerateModels(const size_t* sample, std::vector<Model>* models) {
    Eigen::Vector3d y[kSize], x[kSize];
    for (int i = 0; i < kSize; ++i) {
      y[i] = bearings_[sample[i]];
      x[i] = points3d_[sample[i]];
    }
    // The solvers clear and fill `solutions`; a member keeps its capacity.
    if constexpr (kSize == 3) {
      P3P(y, x, &solutions_);
    } else {
      UprightP2P(y, x, options_.gravity_cam, options_.gravity_world, &solutions_);
    }
    models->insert(models->end(), solutions_.begin(), solutions_.end());
  }

  // MSAC: sum_i min(e_i^2, tau^2); points behind the camera cost tau^2.
  // The squared reprojection error of datum i under `pose`.
  auto ErrorOf(const Pose& pose) const {
    return [this, &pose](size_t i) {
      return SquaredReprojectionError(pose, camera_, points3d_[i], points2d_[i]);
    };
  }

  double ScoreModel(const Model& pose, double bound, size_t* num_inliers) const {
    return MsacScore(points3d_.size(), tau2_, bound, ErrorOf(pose), num_inliers);
  }

  // Inlier mask of `pose` into mask_; returns the count.
  size_t ComputeInliers(const Pose& pose) {
    return InlierMask(points3d_.size(), tau2_, ErrorOf(pose), &mask_);
  }


  // LO step: full 6-DoF refinement on the model's own inliers. Needs more
  // inliers than the minimal sample, or there is nothing to average.
  bool RefineModel(Model* pose) {
    const size_t count = ComputeInliers(*pose);
    if (count < static_cast<size_t>(std::max(4, kSize + 1))) return false;
    return RefineAbsolutePose(points2d_, points3d_, mask_, camera_, huber_px_, pose);
  }

  const std::vector<char>& mask() const { return mask_; }

 private:
  const std::vector<Eigen::Vector2d>& points2d_;
  const std::vector<Eigen::Vector3d>& points3d_;
  const std::vector<Eigen::Vector3d>& bearings_;
  const Camera& camera_;
  const AbsolutePoseOptions& options_;
  const double tau2_;
  const double huber_px_;
  std::vector<char> mask_;
  std::vector<Pose> solutions_;
};

template <int kSize>
bool RunEstimator(const std::vector<Eigen::Vector2d>& points2d,
                  const std::vector<Eigen::Vector3d>& points3d, const Camera& camera,
                  const AbsolutePoseOptions& options, Pose* pose, AbsolutePoseStats* stats) {
  const size_t n = points3d.size();
  std::vector<Eigen::Vector3d> bearings(n);
  for (size_t i = 0; i < n; ++i) bearings[i] = camera.Bearing(points2d[i]);

  // Huber scale at half the inlier threshold: noise-level inliers stay in the
  // quadratic zone, borderline ones (likely wrong matches that slipped in) get
  // linear influence.
  const double huber_px = 0.5 * options.max_reprojection_error_px;
  AbsolutePoseEstimator<kSize> estimator(points2d, points3d, bearings, camera, options, huber_px);

  RansacOptions ransac_options;
  ransac_options.max_iterations = options.max_iterations;
  ransac_options.min_iterations = options.min_iterations;
  ransac_options.confidence = options.confidence;
  ransac_options.seed = options.seed;
  ransac_options.lo_rounds = options.refine ? 3 : 0;

  Pose best;
  const RansacResult result = Ransac(estimator, ransac_options, &best);
  stats->iterations = result.iterations;
  if (!result.found || result.num_inliers < static_cast<size_t>(kSize)) return false;
  double best_score = result.score;

  // Final 6-DoF refinement on the inliers; repeat while the inlier set moves.
  // A refined pose is kept only if it does not worsen the MSAC score.
  if (options.refine) {
    std::vector<char> previous_mask;
    for (int round = 0; round < 3; ++round) {
      const size_t count = estimator.ComputeInliers(best);
      if (count < 3 || estimator.mask() == previous_mask) break;
      previous_mask = estimator.mask();
      Pose refined = best;
      if (!RefineAbsolutePose(points2d, points3d, estimator.mask(), camera, huber_px, &refined)) {
        break;
      }
      size_t unused = 0;
      const double score = estimator.ScoreModel(refined, std::numeric_limits<double>::infinity(),
                                                &unused);
      if (!(score <= best_score)) break;
      best = refined;
      best_score = score;
    }
  }

  // Final inliers and their mean reprojection error.
  const double tau2 = options.max_reprojection_error_px * options.max_reprojection_error_px;
  stats->inlier_mask.assign(n, 0);
  double sum_error = 0;
  uint32_t num_inliers = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e2 = SquaredReprojectionError(best, camera, points3d[i], points2d[i]);
    if (e2 < tau2) {
      stats->inlier_mask[i] = 1;
      sum_error += std::sqrt(e2);
      ++num_inliers;
    }
  }
  size_t unused = 0;
  stats->score =
      estimator.ScoreModel(best, std::numeric_limits<double>::infinity(), &unused);
  stats->num_inliers = num_inliers;
  stats->mean_reprojection_error_px = num_inliers > 0 ? sum_error / num_inliers : 0.0;
  if (num_inliers < static_cast<uint32_t>(kSize)) return false;
  *pose = best;
  return true;
}

}  // namespace

namespace {

// log of a rotation: the axis times the angle, in radians.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// RefineAbsolutePose, and with `R_prior` its prior term (see the header).
bool Refine(const std::vector<Eigen::Vector2d>& points2d,
            const std::vector<Eigen::Vector3d>& points3d, const std::vector<char>& mask,
            const Camera& camera, double huber_px, const Eigen::Matrix3d* R_prior,
            double prior_weight, Pose* pose) {
  if (pose == nullptr || points2d.size() != points3d.size() || mask.size() != points3d.size()) {
    return false;
  }
  size_t num_masked = 0;
  for (char m : mask) num_masked += (m != 0);
  if (num_masked < 3) return false;
  if (!pose->R.allFinite() || !pose->t.allFinite()) return false;
  const double delta = huber_px > 0 ? huber_px : std::numeric_limits<double>::infinity();

  // Levenberg-Marquardt over the left perturbation of the camera-frame point,
  //   X_cam(w, dt) = exp([w]x) (R X + t) + dt,  i.e. R <- exp(w) R, t <- exp(w) t + dt,
  // whose Jacobian at zero is dX_cam / d(w, dt) = [ -[X_cam]x | I ]. The pixel
  // Jacobian of (fx X/Z + cx, fy Y/Z + cy) is
  //   [fx/Z 0 -fx X/Z^2; 0 fy/Z -fy Y/Z^2].
  // The Huber loss enters as IRLS weights; steps are accepted only when they
  // lower the robust cost without losing points in front of the camera.
  constexpr int kMaxIterations = 20;
  // The prior's cost, 0.5 * weight * |log(R R_prior^T)|^2; under the left
  // perturbation R <- exp(w) R its residual is log(R R_prior^T) + w to first
  // order, so it adds weight * I to the rotation block and weight * residual
  // to the gradient.
  auto prior_cost = [&](const Pose& p) {
    return R_prior ? 0.5 * prior_weight * LogSO3(p.R * R_prior->transpose()).squaredNorm() : 0.0;
  };
  Pose current = *pose;
  CostEval current_cost = EvaluateCost(points2d, points3d, mask, camera, delta, current);
  if (current_cost.in_front < 3) return false;
  current_cost.cost += prior_cost(current);
  double lm_lambda = 1e-4;

  for (int iter = 0; iter < kMaxIterations; ++iter) {
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    for (size_t i = 0; i < points3d.size(); ++i) {
      if (!mask[i]) continue;
      const Eigen::Vector3d X = current.R * points3d[i] + current.t;
      if (!(X.z() > 0.0)) continue;
      const double inv_z = 1.0 / X.z();
      const double u = X.x() * inv_z, v = X.y() * inv_z;
      const Eigen::Vector2d r(camera.fx * u + camera.cx - points2d[i].x(),
                              camera.fy * v + camera.cy - points2d[i].y());
      const double w = HuberWeight(r.norm(), delta);
      // d(u, v)/dX_cam times [ -[X]x | I ], with u = X/Z, v = Y/Z, written out:
      //   du/dw = (-u v, 1 + u^2, -v),  dv/dw = (-(1 + v^2), u v, u),
      //   du/dt = (1/Z, 0, -u/Z),       dv/dt = (0, 1/Z, -v/Z);
      // the pixel rows are these times fx and fy.
      Eigen::Matrix<double, 2, 6> J;
      J << -u * v, 1.0 + u * u, -v, inv_z, 0.0, -u * inv_z,  //
          -(1.0 + v * v), u * v, u, 0.0, inv_z, -v * inv_z;
      J.row(0) *= camera.fx;
      J.row(1) *= camera.fy;
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
    }
    if (R_prior) {
      H.topLeftCorner<3, 3>().diagonal().array() += prior_weight;
      g.head<3>() += prior_weight * LogSO3(current.R * R_prior->transpose());
    }

    bool accepted = false;
    bool converged = false;
    while (lm_lambda < 1e10) {
      Matrix6d A = H;
      A.diagonal() += lm_lambda * H.diagonal().cwiseMax(1e-12);
      const Vector6d step = A.ldlt().solve(-g);
      if (!step.allFinite()) {
        lm_lambda *= 10.0;
        continue;
      }
      const Eigen::Vector3d w = step.head<3>();
      const Eigen::Matrix3d dR = ExpSO3(w);
      Pose candidate;
      candidate.R = dR * current.R;
      candidate.t = dR * current.t + step.tail<3>();
      CostEval cost = EvaluateCost(points2d, points3d, mask, camera, delta, candidate);
      cost.cost += prior_cost(candidate);
      // Relative update size: rotation in radians, translation against the
      // scene depth scale |t|.
      converged = w.norm() < 1e-10 && step.tail<3>().norm() < 1e-10 * (1.0 + current.t.norm());
      if (cost.in_front >= current_cost.in_front && cost.cost <= current_cost.cost) {
        current = candidate;
        current_cost = cost;
        lm_lambda = std::max(lm_lambda * 0.1, 1e-10);
        accepted = true;
        break;
      }
      if (converged) break;
      lm_lambda *= 10.0;
    }
    if (!accepted || converged) break;
  }

  if (!current.R.allFinite() || !current.t.allFinite()) return false;
  // Re-orthonormalise: products of exp() updates drift off SO(3) by rounding.
  current.R = Eigen::Quaterniond(current.R).normalized().toRotationMatrix();
  *pose = current;
  return true;
}

}  // namespace

bool RefineAbsolutePose(const std::vector<Eigen::Vector2d>& points2d,
                        const std::vector<Eigen::Vector3d>& points3d,
                        const std::vector<char>& mask, const Camera& camera, double huber_px,
                        Pose* pose) {
  return Refine(points2d, points3d, mask, camera, huber_px, nullptr, 0.0, pose);
}

bool RefineAbsolutePoseWithRotationPrior(const std::vector<Eigen::Vector2d>& points2d,
                                         const std::vector<Eigen::Vector3d>& points3d,
                                         const std::vector<char>& mask, const Camera& camera,
                                         double huber_px, const Eigen::Matrix3d& R_prior,
                                         double prior_sigma_rad, Pose* pose) {
  if (!(prior_sigma_rad > 0) || !R_prior.allFinite()) return false;
  return Refine(points2d, points3d, mask, camera, huber_px, &R_prior,
                1.0 / (prior_sigma_rad * prior_sigma_rad), pose);
}

bool EstimateAbsolutePose(const std::vector<Eigen::Vector2d>& points2d,
                          const std::vector<Eigen::Vector3d>& points3d, const Camera& camera,
                          const AbsolutePoseOptions& options, Pose* pose,
                          AbsolutePoseStats* stats) {
  AbsolutePoseStats local_stats;
  if (stats == nullptr) stats = &local_stats;
  *stats = AbsolutePoseStats();
  stats->inlier_mask.assign(points3d.size(), 0);
  if (pose == nullptr || points2d.size() != points3d.size()) return false;
  if (!(options.max_reprojection_error_px > 0.0)) return false;
  const size_t needed = options.use_gravity ? 2 : 3;
  if (points3d.size() < needed) return false;
  if (options.use_gravity) {
    return RunEstimator<2>(points2d, points3d, camera, options, pose, stats);
  }
  return RunEstimator<3>(points2d, points3d, camera, options, pose, stats);
}

}  // namespace vloc
