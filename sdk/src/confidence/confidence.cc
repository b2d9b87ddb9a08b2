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
      "log(1+inliers)", "reprojection mrad", "log(1+2D-3D matches)", "inlier ratio",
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
  if (feature_set < kOldestConfidenceFeatureSet || feature_set > kConfidenceFeatureSet) {
    return "feature set " + std::to_string(feature_set) + " is not one this library reads (" +
           std::to_string(kOldestConfidenceFeatureSet) + " to " + std::to_string(kConfidenceFeatureSet) +
           "); calibrate the map again with this version (vloc-map calibrate)";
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
  const std::array<double, kPoseFeatures> pv = p.Values(m.feature_set);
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

}  // namespace vloc
