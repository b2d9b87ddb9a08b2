// LO-RANSAC with MSAC scoring, as one template over a problem-specific
// estimator (the structure of PoseLib's ransac_impl.h: the loop knows nothing
// of poses, the estimator knows nothing of sampling or stopping).
//
// Estimator concept:
//
//   struct MyEstimator {
//     using Model = ...;                      // copyable
//     static constexpr int kSampleSize = s;   // minimal sample
//     size_t NumData() const;
//     // Appends the models of one minimal sample (indices are distinct) to
//     // *models, which the caller clears; it may add none (degenerate sample).
//     void GenerateModels(const size_t* sample, std::vector<Model>* models);
//     // MSAC cost sum_i min(e_i^2, tau^2). It may stop early and return any
//     // value >= `bound` once the partial sum reaches it; otherwise it also
//     // stores the inlier count (e_i^2 < tau^2).
//     double ScoreModel(const Model& model, double bound, size_t* num_inliers);
//     // Local optimisation: improves *model from its own inliers (non-minimal
//     // fit, e.g. non-linear least squares). Returns false when it cannot.
//     bool RefineModel(Model* model);
//   };
//
// Loop (Chum, Matas & Kittler, "Locally optimized RANSAC", DAGM 2003; MSAC from
// Torr & Zisserman, CVIU 2000): draw a minimal sample, score each of its models;
// when one beats the best so far, run up to `lo_rounds` of refine-and-rescore on
// it, keeping each round only if the score improves. Stop after
//
//   k = log(1 - confidence) / log(1 - w^s)
//
// samples, w the best model's inlier ratio (the probability that at least one
// all-inlier sample has been drawn is then `confidence`), clamped to
// [min_iterations, max_iterations].
//
// Sampling is deterministic given the seed on every platform: std::mt19937_64
// is fully specified by the standard, and the bounded draw below (modulo with
// rejection) replaces std::uniform_int_distribution, whose algorithm is
// implementation-defined.
#ifndef VLOC_GEOMETRY_RANSAC_H_
#define VLOC_GEOMETRY_RANSAC_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace vloc {

// What every estimator's ScoreModel computes: the MSAC cost sum_i
// min(e2(i), tau2) over data 0..n-1 in that order, returning early once the
// partial sum reaches `bound` (then *num_inliers is left alone), else storing
// the inlier count (e2(i) < tau2).
template <class SquaredError>
double MsacScore(size_t n, double tau2, double bound, const SquaredError& e2_of,
                 size_t* num_inliers) {
  double score = 0;
  size_t inliers = 0;
  for (size_t i = 0; i < n; ++i) {
    const double e2 = e2_of(i);
    if (e2 < tau2) {
      score += e2;
      ++inliers;
    } else {
      score += tau2;
    }
    if (score >= bound) return score;  // cannot beat the best any more
  }
  *num_inliers = inliers;
  return score;
}

// The inlier mask of a model (e2(i) < tau2) into (*mask)[0..n-1], which must
// have n entries; returns the inlier count.
template <class SquaredError>
size_t InlierMask(size_t n, double tau2, const SquaredError& e2_of, std::vector<char>* mask) {
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    (*mask)[i] = e2_of(i) < tau2;
    count += (*mask)[i];
  }
  return count;
}

struct RansacOptions {
  uint32_t max_iterations = 1000;
  uint32_t min_iterations = 10;
  double confidence = 0.9999;
  uint64_t seed = 1;
  uint32_t lo_rounds = 3;  // 0 disables local optimisation
};

struct RansacResult {
  uint32_t iterations = 0;  // minimal samples drawn
  size_t num_inliers = 0;
  double score = std::numeric_limits<double>::infinity();
  bool found = false;
};

// Draws k distinct indices out of [0, n) uniformly.
class UniformSampler {
 public:
  explicit UniformSampler(uint64_t seed) : rng_(seed) {}

  // Uniform integer in [0, n), n >= 1: reject the top 2^64 mod n values so that
  // r % n is exactly uniform (plain 64-bit arithmetic, so 32-bit ABIs too).
  uint64_t Below(uint64_t n) {
    const uint64_t excess = (std::numeric_limits<uint64_t>::max() % n + 1) % n;  // 2^64 mod n
    const uint64_t limit = std::numeric_limits<uint64_t>::max() - excess;        // last accepted
    uint64_t r = rng_();
    while (r > limit) r = rng_();
    return r % n;
  }

  // Rejection of repeats: k is a minimal sample size (2-3), far below n.
  // Requires n >= k (Ransac() checks).
  void Sample(size_t n, int k, size_t* out) {
    for (int i = 0; i < k; ++i) {
      for (;;) {
        const size_t idx = static_cast<size_t>(Below(n));
        bool repeated = false;
        for (int j = 0; j < i; ++j) repeated |= (out[j] == idx);
        if (!repeated) {
          out[i] = idx;
          break;
        }
      }
    }
  }

 private:
  std::mt19937_64 rng_;
};

// Samples needed so that an all-inlier sample of size s has been drawn with
// probability `confidence` given inlier ratio w.
inline uint32_t RequiredRansacIterations(double inlier_ratio, int sample_size, double confidence,
                                         uint32_t min_iterations, uint32_t max_iterations) {
  const double p_good = std::pow(std::clamp(inlier_ratio, 0.0, 1.0), sample_size);
  double k;
  if (p_good >= 1.0 - 1e-12) {
    k = 0.0;
  } else if (p_good <= 0.0) {
    k = max_iterations;
  } else {
    const double fail = std::clamp(1.0 - confidence, 1e-300, 1.0);
    k = std::ceil(std::log(fail) / std::log1p(-p_good));
  }
  k = std::clamp(k, static_cast<double>(min_iterations), static_cast<double>(max_iterations));
  return static_cast<uint32_t>(k);
}

template <typename Estimator>
RansacResult Ransac(Estimator& estimator, const RansacOptions& options,
                    typename Estimator::Model* best_model) {
  using Model = typename Estimator::Model;
  constexpr int s = Estimator::kSampleSize;
  RansacResult result;
  const size_t n = estimator.NumData();
  if (n < static_cast<size_t>(s) || options.max_iterations == 0) return result;

  UniformSampler sampler(options.seed);
  size_t sample[s];
  std::vector<Model> models;
  models.reserve(4);
  uint32_t needed = options.max_iterations;

  for (uint32_t iter = 0; iter < options.max_iterations; ++iter) {
    if (iter >= options.min_iterations && iter >= needed) break;
    result.iterations = iter + 1;
    sampler.Sample(n, s, sample);
    models.clear();
    estimator.GenerateModels(sample, &models);

    for (const Model& model : models) {
      size_t num_inliers = 0;
      const double score = estimator.ScoreModel(model, result.score, &num_inliers);
      if (!(score < result.score)) continue;
      *best_model = model;
      result.score = score;
      result.num_inliers = num_inliers;
      result.found = true;

      // Local optimisation of the new best.
      for (uint32_t round = 0; round < options.lo_rounds; ++round) {
        Model refined = *best_model;
        if (!estimator.RefineModel(&refined)) break;
        size_t refined_inliers = 0;
        const double refined_score = estimator.ScoreModel(refined, result.score, &refined_inliers);
        if (!(refined_score < result.score)) break;
        *best_model = refined;
        result.score = refined_score;
        result.num_inliers = refined_inliers;
      }
      needed = RequiredRansacIterations(static_cast<double>(result.num_inliers) / n, s,
                                        options.confidence, options.min_iterations,
                                        options.max_iterations);
    }
  }
  return result;
}

}  // namespace vloc

#endif  // VLOC_GEOMETRY_RANSAC_H_
