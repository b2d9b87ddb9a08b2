#include "mapping/confidence_training.h"

#include <Eigen/Dense>
#include <cmath>

namespace vloc {
namespace {

struct Standardiser {
  Eigen::VectorXd mean, scale;
  Standardiser(const std::vector<std::vector<double>>& x, size_t d) : mean(Eigen::VectorXd::Zero(d)), scale(Eigen::VectorXd::Ones(d)) {
    if (x.empty()) return;
    for (const auto& r : x) for (size_t j = 0; j < d; ++j) mean[j] += r[j];
    mean /= double(x.size());
    Eigen::VectorXd var = Eigen::VectorXd::Zero(d);
    for (const auto& r : x) for (size_t j = 0; j < d; ++j) var[j] += (r[j] - mean[j]) * (r[j] - mean[j]);
    for (size_t j = 0; j < d; ++j) {
      const double s = std::sqrt(var[j] / double(x.size()));
      scale[j] = s > 1e-9 ? s : 1.0;
    }
  }
  Eigen::MatrixXd Design(const std::vector<std::vector<double>>& x, size_t d) const {
    Eigen::MatrixXd A(x.size(), d + 1);
    for (size_t i = 0; i < x.size(); ++i) {
      A(i, 0) = 1.0;
      for (size_t j = 0; j < d; ++j) A(i, j + 1) = (x[i][j] - mean[j]) / scale[j];
    }
    return A;
  }
  // Folds the standardisation into raw-feature weights.
  LinearModel Fold(const Eigen::VectorXd& beta, size_t d) const {
    LinearModel m;
    m.bias = beta[0];
    m.weights.resize(d);
    for (size_t j = 0; j < d; ++j) {
      m.weights[j] = beta[j + 1] / scale[j];
      m.bias -= beta[j + 1] * mean[j] / scale[j];
    }
    return m;
  }
};

}  // namespace

LinearModel FitLogistic(const std::vector<std::vector<double>>& x, const std::vector<int>& y,
                        double l2) {
  const size_t d = x.empty() ? 0 : x[0].size();
  const Standardiser st(x, d);
  const Eigen::MatrixXd A = st.Design(x, d);
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(Eigen::Index(d + 1));
  Eigen::VectorXd t(x.size());
  for (size_t i = 0; i < x.size(); ++i) t[Eigen::Index(i)] = y[i] ? 1.0 : 0.0;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd z = A * beta;
    Eigen::VectorXd p(z.size()), w(z.size());
    for (Eigen::Index i = 0; i < z.size(); ++i) {
      p[i] = 1.0 / (1.0 + std::exp(-std::clamp(z[i], -40.0, 40.0)));
      w[i] = std::max(p[i] * (1 - p[i]), 1e-9);
    }
    Eigen::MatrixXd H = A.transpose() * w.asDiagonal() * A;
    Eigen::VectorXd g = A.transpose() * (p - t);
    for (Eigen::Index j = 1; j < H.rows(); ++j) {  // no penalty on the bias
      H(j, j) += l2;
      g[j] += l2 * beta[j];
    }
    const Eigen::VectorXd step = H.ldlt().solve(g);
    if (!step.allFinite()) break;
    beta -= step;
    if (step.norm() < 1e-8) break;
  }
  return st.Fold(beta, d);
}

LinearModel FitLinear(const std::vector<std::vector<double>>& x, const std::vector<double>& y,
                      double l2) {
  const size_t d = x.empty() ? 0 : x[0].size();
  const Standardiser st(x, d);
  const Eigen::MatrixXd A = st.Design(x, d);
  Eigen::VectorXd t(x.size());
  for (size_t i = 0; i < x.size(); ++i) t[Eigen::Index(i)] = y[i];
  Eigen::MatrixXd H = A.transpose() * A;
  for (Eigen::Index j = 1; j < H.rows(); ++j) H(j, j) += l2;
  const Eigen::VectorXd beta = H.ldlt().solve(A.transpose() * t);
  return st.Fold(beta, d);
}

}  // namespace vloc
