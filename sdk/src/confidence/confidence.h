// Confidence that means what it says (Liang et al., IPIN 2013, section IV): two
// logistic regressions, one on retrieval evidence and one on pose evidence,
// trained per map by `vloc-map calibrate`, and a linear regression of the log
// position error (the paper uses an SVR). The features are the paper's lists
// (a)-(e) plus a few that measured useful, all computed on the query path at no
// extra cost.
#ifndef VLOC_CONFIDENCE_CONFIDENCE_H_
#define VLOC_CONFIDENCE_CONFIDENCE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vloc {

// Which features, in which order: the map's confidence model names the set it
// was trained on. Calibration writes kConfidenceFeatureSet; a library reads a
// model of any set from kOldestConfidenceFeatureSet on and evaluates it on the
// features as that set computes them (PoseFeatures::Values). Bump it when a
// feature is added, removed, reordered or computed differently.
//   1: the first set.
//   2: the reprojection error as an angle (milliradians), not working pixels.
//   3: the pose features are read after the second look at a weakly supported
//      pose (localize/rematch.h), which adds the map's guided matches to the
//      pool: more inliers and matches for the same evidence. A model of set 1
//      or 2 was fitted without it, so a localizer with such a model skips it.
constexpr uint32_t kConfidenceFeatureSet = 3;
constexpr uint32_t kRematchConfidenceFeatureSet = 3;
constexpr uint32_t kOldestConfidenceFeatureSet = 1;

// Retrieval: (a) tentative matches of the best candidate before the geometric
// check, (b) after it, their ratio, (c) the vote distribution (the best
// candidate's share of all votes; its margin over the runner-up after
// verification), (e) the physical proximity of the two best candidates.
constexpr size_t kRetrievalFeatures = 6;
// Pose: (a) inliers, (b) mean reprojection error, (c) matches before RANSAC,
// the inlier ratio, (d) RANSAC iterations, the disagreement with the measured
// gravity when there is one, and how much of the image the inliers cover (a
// pose held up by one small patch is weak however many inliers it has).
constexpr size_t kPoseFeatures = 8;

// The retrieval evidence, by name; Values() is the model's order (the order of
// RetrievalFeatureName and of LinearModel::weights).
struct RetrievalFeatures {
  double log_votes = 0;                  // log(1 + votes of the best candidate)
  double log_verified = 0;               // log(1 + its verified matches)
  double verified_per_vote = 0;          // verified / max(1, votes)
  double vote_share = 0;                 // its votes / max(1, all votes)
  double verified_margin = 0;            // (verified - runner-up's) / max(1, verified)
  double log_runner_up_distance = 0;     // log(1 + #1-#2 camera distance / camera spacing)
  std::array<double, kRetrievalFeatures> Values() const {
    return {log_votes, log_verified, verified_per_vote, vote_share, verified_margin,
            log_runner_up_distance};
  }
};

// The pose evidence, by name; Values() is the model's order.
struct PoseFeatures {
  double log_inliers = 0;                // log(1 + inliers)
  double reprojection_px = 0;            // mean reprojection error of the inliers, working pixels
  double focal_px = 0;                   // the query's focal length, working pixels (not a feature)
  double log_matches = 0;                // log(1 + 2D-3D correspondences scored)
  double inlier_ratio = 0;               // inliers / max(1, correspondences)
  double log_iterations = 0;             // log(1 + RANSAC iterations)
  double gravity_disagreement_deg = 0;   // between the pose's down and the measured one
  double has_gravity = 0;                // 1 when the query and the map have gravity
  double inlier_coverage = 0;            // share of a 4x4 image grid holding an inlier
  // Feature set 1 took the reprojection error in working pixels, so a query
  // from a camera whose working image resolves finer than the mapping images'
  // (a 960 px phone frame against 640 px robot frames) looked worse by the
  // ratio of their focal lengths; since set 2 it is an angle, in milliradians.
  double ReprojectionFeature(uint32_t feature_set) const {
    if (feature_set < 2) return reprojection_px;
    return focal_px > 0 ? 1000.0 * reprojection_px / focal_px : 0.0;
  }
  std::array<double, kPoseFeatures> Values(uint32_t feature_set = kConfidenceFeatureSet) const {
    return {log_inliers,    ReprojectionFeature(feature_set), log_matches, inlier_ratio,
            log_iterations, gravity_disagreement_deg,         has_gravity, inlier_coverage};
  }
};

const char* RetrievalFeatureName(size_t i);
const char* PoseFeatureName(size_t i);

// A logistic model on standardised features, folded into plain weights:
// p = sigmoid(bias + sum w_i x_i).
struct LinearModel {
  double bias = 0;
  std::vector<double> weights;
  bool empty() const { return weights.empty(); }
  double Linear(const double* x, size_t n) const;
  double Probability(const double* x, size_t n) const;  // sigmoid(Linear)
};

// How the two probabilities make the overall confidence: Liang et al.'s mean,
// their product (both must hold), or the pose probability alone (a right pose
// implies a right retrieval). Calibration keeps the one with the lowest
// cross-validated Brier score against "the pose is right".
enum class Combination : int { kMean = 0, kProduct = 1, kPose = 2 };

// Stored in the map as its ConfidenceModel table (maps/schema/vloc_map.fbs), in
// floats: a model read from a map holds float-rounded values.
struct ConfidenceModel {
  uint32_t feature_set = kConfidenceFeatureSet;
  LinearModel retrieval;   // P(best database image overlaps the query)
  LinearModel pose;        // P(pose within the calibration threshold)
  LinearModel log_error;   // log(position error), map units
  double threshold = 0.5;  // on the overall confidence, for the localised label
  Combination combination = Combination::kProduct;
  bool empty() const { return retrieval.empty() || pose.empty(); }

  // Empty when the model is one this library can use: its feature set, weight
  // counts equal to the feature counts, finite values, a known combination and
  // a threshold in (0, 1). Otherwise what is wrong, in words.
  std::string Problem() const;
};

struct ConfidenceOutput {
  double retrieval = 0, pose = 0, overall = 0;
  double predicted_error = 0;
};

ConfidenceOutput Evaluate(const ConfidenceModel& m, const RetrievalFeatures& r,
                          const PoseFeatures& p);

}  // namespace vloc

#endif  // VLOC_CONFIDENCE_CONFIDENCE_H_
