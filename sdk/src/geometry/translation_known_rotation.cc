#include "geometry/translation_known_rotation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/ransac.h"

namespace vloc {

namespace {

// Solves (sum P_i) t = -sum P_i R X_i given the accumulated A = sum P_i and
// b = sum P_i R X_i; false when A is (nearly) singular (parallel rays).
bool SolveNormal(const Eigen::Matrix3d& A, const Eigen::Vector3d& b, size_t count,
                 Eigen::Vector3d* t) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(A, Eigen::EigenvaluesOnly);
  // Eigenvalues of sum_i P_i lie in [0, count]; the smallest is ~ count * angle^2 / 2
  // for rays spread by `angle`.
  if (!(eig.eigenvalues()(0) > 1e-10 * static_cast<double>(count))) return false;
  const Eigen::Vector3d sol = A.ldlt().solve(-b);
  if (!sol.allFinite()) return false;
  *t = sol;
  return true;
}

inline void Accumulate(const Eigen::Vector3d& bearing, const Eigen::Vector3d& RX,
                       Eigen::Matrix3d* A, Eigen::Vector3d* b) {
  const Eigen::Vector3d f = bearing.normalized();
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - f * f.transpose();
  *A += P;
  *b += P * RX;
}

inline double SquaredError(const Eigen::Vector3d& RX, const Eigen::Vector3d& t,
                           const Camera& camera, const Eigen::Vector2d& px) {
  const Eigen::Vector3d X = RX + t;
  if (!(X.z() > 0.0)) return std::numeric_limits<double>::infinity();
  const double inv_z = 1.0 / X.z();
  const double du = camera.fx * X.x() * inv_z + camera.cx - px.x();
  const double dv = camera.fy * X.y() * inv_z + camera.cy - px.y();
  return du * du + dv * dv;
}

inline double HuberCost(double e, double delta) {
  return e <= delta ? 0.5 * e * e : delta * (e - 0.5 * delta);
}
inline double HuberWeight(double e, double delta) { return e <= delta ? 1.0 : delta / e; }

// Robust cost over the masked points with t; points behind the camera are
// counted apart (a step may not push points behind to "win").
struct Cost {
  double cost = 0;
  size_t in_front = 0;
};
Cost EvaluateCost(const std::vector<Eigen::Vector3d>& RX, const std::vector<Eigen::Vector2d>& px,
                  const std::vector<char>& mask, const Camera& camera, double delta,
                  const Eigen::Vector3d& t) {
  Cost c;
  for (size_t i = 0; i < RX.size(); ++i) {
    if (!mask[i]) continue;
    const double e2 = SquaredError(RX[i], t, camera, px[i]);
    if (!std::isfinite(e2)) continue;
    c.cost += HuberCost(std::sqrt(e2), delta);
    ++c.in_front;
  }
  return c;
}

bool RefineTranslationRotated(const std::vector<Eigen::Vector2d>& px,
                              const std::vector<Eigen::Vector3d>& RX,
                              const std::vector<char>& mask, const Camera& camera,
                              double huber_px, Eigen::Vector3d* t) {
  size_t masked = 0;
  for (char m : mask) masked += (m != 0);
  if (masked < 2 || !t->allFinite()) return false;
  const double delta = huber_px > 0 ? huber_px : std::numeric_limits<double>::infinity();
  Eigen::Vector3d cur = *t;
  Cost cur_cost = EvaluateCost(RX, px, mask, camera, delta, cur);
  if (cur_cost.in_front < 2) return false;
  double lambda = 1e-6;
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < RX.size(); ++i) {
      if (!mask[i]) continue;
      const Eigen::Vector3d X = RX[i] + cur;
      if (!(X.z() > 0.0)) continue;
      const double iz = 1.0 / X.z();
      const Eigen::Vector2d r(camera.fx * X.x() * iz + camera.cx - px[i].x(),
                              camera.fy * X.y() * iz + camera.cy - px[i].y());
      Eigen::Matrix<double, 2, 3> J;
      J << camera.fx * iz, 0, -camera.fx * X.x() * iz * iz, 0, camera.fy * iz,
          -camera.fy * X.y() * iz * iz;
      const double w = HuberWeight(r.norm(), delta);
      H += w * J.transpose() * J;
      g += w * J.transpose() * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix3d Hd = H;
      Hd.diagonal() *= (1.0 + lambda);
      const Eigen::Vector3d step = Hd.ldlt().solve(-g);
      if (!step.allFinite()) return false;
      const Eigen::Vector3d next = cur + step;
      const Cost next_cost = EvaluateCost(RX, px, mask, camera, delta, next);
      if (next_cost.in_front >= cur_cost.in_front && next_cost.cost <= cur_cost.cost) {
        const double rel = step.norm() / std::max(1e-12, cur.norm() + 1e-6);
        cur = next;
        const bool converged = cur_cost.cost - next_cost.cost <= 1e-12 * (1 + cur_cost.cost) ||
                               rel < 1e-12;
        cur_cost = next_cost;
        lambda = std::max(1e-9, lambda * 0.1);
        improved = true;
        if (converged) {
          *t = cur;
          return true;
        }
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  *t = cur;
  return true;
}

// ransac.h estimator: model t, 2-point samples, MSAC in pixels.
class TranslationEstimator {
 public:
  using Model = Eigen::Vector3d;
  static constexpr int kSampleSize = 2;

  TranslationEstimator(const std::vector<Eigen::Vector2d>& px,
                       const std::vector<Eigen::Vector3d>& RX,
                       const std::vector<Eigen::Vector3d>& bearings, const Camera& camera,
                       double tau, double huber_px)
      : px_(px),
        RX_(RX),
        bearings_(bearings),
        camera_(camera),
        tau2_(tau * tau),
        huber_px_(huber_px),
        mask_(px.size(), 0) {}

  size_t NumData() const { return px_.size(); }

  void GenerateModels(const size_t* sample, std::vector<Model>* models) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int k = 0; k < kSampleSize; ++k) Accumulate(bearings_[sample[k]], RX_[sample[k]], &A, &b);
    Eigen::Vector3d t;
    if (SolveNormal(A, b, kSampleSize, &t)) models->push_back(t);
  }

  auto ErrorOf(const Model& t) const {
    return [this, &t](size_t i) { return SquaredError(RX_[i], t, camera_, px_[i]); };
  }

  double ScoreModel(const Model& t, double bound, size_t* num_inliers) const {
    return MsacScore(px_.size(), tau2_, bound, ErrorOf(t), num_inliers);
  }

  size_t ComputeInliers(const Model& t) { return InlierMask(px_.size(), tau2_, ErrorOf(t), &mask_); }


  // Linear least squares on the inliers, then Gauss-Newton on t.
  bool RefineModel(Model* t) {
    if (ComputeInliers(*t) < 3) return false;
    return FitInliers(t);
  }

  bool FitInliers(Model* t) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    size_t count = 0;
    for (size_t i = 0; i < px_.size(); ++i) {
      if (!mask_[i]) continue;
      Accumulate(bearings_[i], RX_[i], &A, &b);
      ++count;
    }
    Eigen::Vector3d lin;
    if (count < 2 || !SolveNormal(A, b, count, &lin)) return false;
    // The linear (object-space) fit is a starting point; the pixel error decides.
    size_t unused = 0;
    if (ScoreModel(lin, std::numeric_limits<double>::infinity(), &unused) >
        ScoreModel(*t, std::numeric_limits<double>::infinity(), &unused)) {
      lin = *t;
    }
    if (!RefineTranslationRotated(px_, RX_, mask_, camera_, huber_px_, &lin)) return false;
    *t = lin;
    return true;
  }

  const std::vector<char>& mask() const { return mask_; }

 private:
  const std::vector<Eigen::Vector2d>& px_;
  const std::vector<Eigen::Vector3d>& RX_;
  const std::vector<Eigen::Vector3d>& bearings_;
  const Camera& camera_;
  const double tau2_;
  const double huber_px_;
  std::vector<char> mask_;
};

}  // namespace

bool TranslationFrom1Point(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point,
                           const Eigen::Matrix3d& R, double depth, Eigen::Vector3d* t) {
  if (!(depth > 0) || !std::isfinite(depth) || !(bearing.z() > 0)) return false;
  const Eigen::Vector3d X_cam = (depth / bearing.z()) * bearing;
  *t = X_cam - R * point;
  return t->allFinite();
}

bool TranslationFrom2Points(const Eigen::Vector3d bearings[2], const Eigen::Vector3d points[2],
                            const Eigen::Matrix3d& R, Eigen::Vector3d* t) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int k = 0; k < 2; ++k) Accumulate(bearings[k], R * points[k], &A, &b);
  return SolveNormal(A, b, 2, t);
}

bool TranslationFromPoints(const std::vector<Eigen::Vector3d>& bearings,
                           const std::vector<Eigen::Vector3d>& points,
                           const std::vector<char>* mask, const Eigen::Matrix3d& R,
                           Eigen::Vector3d* t) {
  if (bearings.size() != points.size() || (mask != nullptr && mask->size() != points.size())) {
    return false;
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  size_t count = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (mask != nullptr && !(*mask)[i]) continue;
    Accumulate(bearings[i], R * points[i], &A, &b);
    ++count;
  }
  if (count < 2) return false;
  return SolveNormal(A, b, count, t);
}

bool RefineTranslation(const std::vector<Eigen::Vector2d>& points2d,
                       const std::vector<Eigen::Vector3d>& points3d,
                       const std::vector<char>& mask, const Camera& camera,
                       const Eigen::Matrix3d& R, double huber_px, Eigen::Vector3d* t) {
  if (t == nullptr || points2d.size() != points3d.size() || mask.size() != points3d.size()) {
    return false;
  }
  std::vector<Eigen::Vector3d> RX(points3d.size());
  for (size_t i = 0; i < points3d.size(); ++i) RX[i] = R * points3d[i];
  return RefineTranslationRotated(points2d, RX, mask, camera, huber_px, t);
}

bool EstimateTranslationKnownRotation(const std::vector<Eigen::Vector2d>& points2d,
                                      const std::vector<Eigen::Vector3d>& points3d,
                                      const Camera& camera, const Eigen::Matrix3d& R,
                                      const AbsolutePoseOptions& options, Pose* pose,
                                      AbsolutePoseStats* stats) {
  AbsolutePoseStats local_stats;
  if (stats == nullptr) stats = &local_stats;
  *stats = AbsolutePoseStats();
  const size_t n = points3d.size();
  if (pose == nullptr || points2d.size() != n) return false;
  stats->inlier_mask.assign(n, 0);
  if (n < 2) return false;

  std::vector<Eigen::Vector3d> RX(n), bearings(n);
  for (size_t i = 0; i < n; ++i) {
    RX[i] = R * points3d[i];
    bearings[i] = camera.Bearing(points2d[i]);
  }
  const double tau = options.max_reprojection_error_px;
  const double huber_px = 0.5 * tau;
  TranslationEstimator estimator(points2d, RX, bearings, camera, tau, huber_px);

  RansacOptions ransac_options;
  ransac_options.max_iterations = options.max_iterations;
  ransac_options.min_iterations = options.min_iterations;
  ransac_options.confidence = options.confidence;
  ransac_options.seed = options.seed;
  ransac_options.lo_rounds = options.refine ? 3 : 0;

  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  const RansacResult result = Ransac(estimator, ransac_options, &best);
  stats->iterations = result.iterations;
  if (!result.found || result.num_inliers < 2) return false;

  // Final fit on the inliers, repeated while the inlier set moves; kept only
  // when it does not worsen the MSAC score.
  if (options.refine) {
    size_t unused = 0;
    double best_score = estimator.ScoreModel(best, std::numeric_limits<double>::infinity(), &unused);
    std::vector<char> previous;
    for (int round = 0; round < 3; ++round) {
      if (estimator.ComputeInliers(best) < 2 || estimator.mask() == previous) break;
      previous = estimator.mask();
      Eigen::Vector3d refined = best;
      if (!estimator.FitInliers(&refined)) break;
      const double score =
          estimator.ScoreModel(refined, std::numeric_limits<double>::infinity(), &unused);
      if (!(score <= best_score)) break;
      best = refined;
      best_score = score;
    }
  }

  const double tau2 = tau * tau;
  double sum_error = 0;
  uint32_t num_inliers = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e2 = SquaredError(RX[i], best, camera, points2d[i]);
    if (e2 < tau2) {
      stats->inlier_mask[i] = 1;
      sum_error += std::sqrt(e2);
      ++num_inliers;
    }
  }
  size_t unused = 0;
  stats->score = estimator.ScoreModel(best, std::numeric_limits<double>::infinity(), &unused);
  stats->num_inliers = num_inliers;
  stats->mean_reprojection_error_px = num_inliers > 0 ? sum_error / num_inliers : 0.0;
  if (num_inliers < 2) return false;
  pose->R = R;
  pose->t = best;
  return true;
}

bool EstimateTranslationConstrainedHomography(const std::vector<Eigen::Vector2d>& query_px,
                                              const std::vector<Eigen::Vector2d>& db_px,
                                              const std::vector<double>& db_depth,
                                              const Camera& query_camera,
                                              const Camera& db_camera,
                                              const Eigen::Matrix3d& R_query,
                                              const Pose& db_pose,
                                              const AbsolutePoseOptions& options,
                                              Pose* query_pose, AbsolutePoseStats* stats) {
  AbsolutePoseStats local_stats;
  if (stats == nullptr) stats = &local_stats;
  *stats = AbsolutePoseStats();
  const size_t n = query_px.size();
  if (query_pose == nullptr || db_px.size() != n || db_depth.size() != n) return false;
  stats->inlier_mask.assign(n, 0);

  // X_db = z K_db^-1 (p, 1); X_world = R_db^T (X_db - t_db).
  const Pose db_to_world = db_pose.Inverse();
  std::vector<Eigen::Vector2d> px;
  std::vector<Eigen::Vector3d> X;
  std::vector<size_t> index;
  px.reserve(n);
  X.reserve(n);
  index.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double z = db_depth[i];
    if (!(z > 0) || !std::isfinite(z)) continue;
    const Eigen::Vector3d X_db(z * (db_px[i].x() - db_camera.cx) / db_camera.fx,
                               z * (db_px[i].y() - db_camera.cy) / db_camera.fy, z);
    px.push_back(query_px[i]);
    X.push_back(db_to_world.Transform(X_db));
    index.push_back(i);
  }
  AbsolutePoseStats inner;
  const bool ok =
      EstimateTranslationKnownRotation(px, X, query_camera, R_query, options, query_pose, &inner);
  stats->iterations = inner.iterations;
  stats->num_inliers = inner.num_inliers;
  stats->mean_reprojection_error_px = inner.mean_reprojection_error_px;
  stats->score = inner.score;
  for (size_t k = 0; k < index.size() && k < inner.inlier_mask.size(); ++k) {
    stats->inlier_mask[index[k]] = inner.inlier_mask[k];
  }
  return ok;
}

}  // namespace vloc
