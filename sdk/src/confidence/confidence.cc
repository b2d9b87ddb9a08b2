#include "confidence/confidence.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace vloc {

const char* RetrievalFeatureName(size_t i) {
  static const char* names[kRetrievalFeatures] = {
      "log(1+votes)",       "log(1+verified)",         "verified/votes",
      "vote share",         "verified margin over #2", "log(1+#1-#2 distance/spacing)"};
  return i < kRetrievalFeatures ? names[i] : "?";
}

const char* PoseFeatureName(size_t i) {
  static const char* names[kPoseFeatures] = {
      "log(1+inliers)", "reprojection px", "log(1+2D-3D matches)", "inlier ratio",
      "log(1+iterations)", "gravity disagreement deg", "has gravity", "inlier coverage"};
  return i < kPoseFeatures ? names[i] : "?";
}

double LinearModel::Linear(const double* x, size_t n) const {
  double s = bias;
  for (size_t i = 0; i < n && i < weights.size(); ++i) s += weights[i] * x[i];
  return s;
}

double LinearModel::Probability(const double* x, size_t n) const {
  const double z = std::clamp(Linear(x, n), -40.0, 40.0);
  return 1.0 / (1.0 + std::exp(-z));
}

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

std::string LinearProblem(const LinearModel& m, size_t expect, const char* name) {
  if (m.weights.size() != expect) {
    return std::string(name) + " model has " + std::to_string(m.weights.size()) +
           " weights, expected " + std::to_string(expect);
  }
  if (!std::isfinite(m.bias)) return std::string(name) + " model bias is not finite";
  for (size_t i = 0; i < m.weights.size(); ++i) {
    if (!std::isfinite(m.weights[i])) {
      return std::string(name) + " model weight " + std::to_string(i) + " is not finite";
    }
  }
  return {};
}

}  // namespace

std::string ConfidenceModel::Problem() const {
  if (feature_set != kConfidenceFeatureSet) {
    return "feature set " + std::to_string(feature_set) + " is not this library's (" +
           std::to_string(kConfidenceFeatureSet) + "); calibrate the map again";
  }
  std::string p = LinearProblem(retrieval, kRetrievalFeatures, "retrieval");
  if (p.empty()) p = LinearProblem(pose, kPoseFeatures, "pose");
  if (p.empty()) p = LinearProblem(log_error, kPoseFeatures, "error");
  if (!p.empty()) return p;
  if (combination != Combination::kMean && combination != Combination::kProduct &&
      combination != Combination::kPose) {
    return "unknown combination " + std::to_string(int(combination));
  }
  if (!(threshold > 0 && threshold < 1)) return "threshold is not in (0, 1)";
  return {};
}

ConfidenceOutput Evaluate(const ConfidenceModel& m, const RetrievalFeatures& r,
                          const PoseFeatures& p) {
  ConfidenceOutput o;
  const std::array<double, kRetrievalFeatures> rv = r.Values();
  const std::array<double, kPoseFeatures> pv = p.Values();
  o.retrieval = m.retrieval.Probability(rv.data(), rv.size());
  o.pose = m.pose.Probability(pv.data(), pv.size());
  switch (m.combination) {
    case Combination::kMean: o.overall = 0.5 * (o.retrieval + o.pose); break;  // Liang et al.'s
    case Combination::kProduct: o.overall = o.retrieval * o.pose; break;
    case Combination::kPose: o.overall = o.pose; break;
  }
  o.predicted_error = std::exp(std::clamp(m.log_error.Linear(pv.data(), pv.size()), -20.0, 20.0));
  return o;
}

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
