// The confidence models: fitting recovers known models, serialisation round
// trips, malformed blobs are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "confidence/confidence.h"

namespace vloc {
namespace {

TEST(Logistic, RecoversAKnownModelAndIsCalibrated) {
  // y ~ Bernoulli(sigmoid(-1 + 2 x0 - 0.5 x1)), x on different scales.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n0(3, 2), n1(100, 30);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::vector<double>> x;
  std::vector<int> y;
  auto truth = [](double a, double b) { return 1 / (1 + std::exp(-(-1 + 2 * (a - 3) - 0.05 * (b - 100)))); };
  for (int i = 0; i < 20000; ++i) {
    const double a = n0(rng), b = n1(rng);
    x.push_back({a, b});
    y.push_back(u(rng) < truth(a, b));
  }
  const LinearModel m = FitLogistic(x, y, 1e-3);
  ASSERT_EQ(m.weights.size(), 2u);
  EXPECT_NEAR(m.weights[0], 2.0, 0.1);
  EXPECT_NEAR(m.weights[1], -0.05, 0.005);
  // Reliability: in each predicted-probability decile the observed rate agrees.
  for (double lo = 0.1; lo < 0.9; lo += 0.2) {
    size_t n = 0, pos = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double p = m.Probability(x[i].data(), 2);
      if (p >= lo && p < lo + 0.1) { ++n; pos += y[i]; }
    }
    ASSERT_GT(n, 100u);
    EXPECT_NEAR(double(pos) / n, lo + 0.05, 0.05) << "bin " << lo;
  }
}

TEST(Linear, RecoversAKnownLine) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (int i = 0; i < 5000; ++i) {
    const double a = g(rng), b = 10 * g(rng);
    x.push_back({a, b});
    y.push_back(0.5 + 3 * a - 0.2 * b + 0.01 * g(rng));
  }
  const LinearModel m = FitLinear(x, y, 1e-6);
  EXPECT_NEAR(m.bias, 0.5, 1e-2);
  EXPECT_NEAR(m.weights[0], 3.0, 1e-2);
  EXPECT_NEAR(m.weights[1], -0.2, 1e-3);
}

TEST(ConfidenceModel, BlobsRoundTripAndMalformedOnesAreRefused) {
  ConfidenceModel m;
  m.retrieval.bias = 0.5;
  m.retrieval.weights.assign(kRetrievalFeatures, 0.25);
  m.pose.bias = -1;
  m.pose.weights.assign(kPoseFeatures, 0.125);
  m.log_error.bias = 2;
  m.log_error.weights.assign(kPoseFeatures, -0.5);
  m.threshold = 0.6;
  m.combination = Combination::kMean;
  const std::vector<float> r = m.RetrievalBlob(), p = m.PoseBlob();
  ConfidenceModel back;
  ASSERT_TRUE(ConfidenceModel::Parse(r.data(), r.size(), p.data(), p.size(), &back));
  EXPECT_EQ(back.retrieval.weights, m.retrieval.weights);
  EXPECT_FLOAT_EQ(float(back.threshold), 0.6f);
  EXPECT_EQ(back.combination, Combination::kMean);
  RetrievalFeatures rf{};
  PoseFeatures pf{};
  rf = {1, 1, 1, 1, 1, 1};
  pf = {1, 1, 1, 1, 1, 1, 1, 1};
  const ConfidenceOutput o = Evaluate(back, rf, pf);
  EXPECT_NEAR(o.retrieval, 1 / (1 + std::exp(-(0.5 + 0.25 * kRetrievalFeatures))), 1e-6);
  EXPECT_NEAR(o.overall, 0.5 * (o.retrieval + o.pose), 1e-12);
  EXPECT_NEAR(o.predicted_error, std::exp(2 - 0.5 * kPoseFeatures), 1e-5);
  // Truncated, wrong counts, NaN weights, bad threshold: refused.
  EXPECT_FALSE(ConfidenceModel::Parse(r.data(), r.size() - 1, p.data(), p.size(), &back));
  EXPECT_FALSE(ConfidenceModel::Parse(r.data(), r.size(), p.data(), p.size() - 1, &back));
  std::vector<float> bad = r;
  bad[0] = 3;
  EXPECT_FALSE(ConfidenceModel::Parse(bad.data(), bad.size(), p.data(), p.size(), &back));
  bad = r;
  bad[3] = std::nanf("");
  EXPECT_FALSE(ConfidenceModel::Parse(bad.data(), bad.size(), p.data(), p.size(), &back));
  std::vector<float> badp = p;
  badp[badp.size() - 2] = 1.5f;
  EXPECT_FALSE(ConfidenceModel::Parse(r.data(), r.size(), badp.data(), badp.size(), &back));
  EXPECT_FALSE(ConfidenceModel::Parse(nullptr, 0, p.data(), p.size(), &back));
}

}  // namespace
}  // namespace vloc
