// The evidence the confidence model reads (confidence/confidence.h), computed
// on the query path from what the stages already hold; no extra cost.
// Features after Liang et al., IPIN 2013 (section IV), plus a few that
// measured useful (see confidence.h).
#ifndef VLOC_LOCALIZE_CONFIDENCE_FEATURES_H_
#define VLOC_LOCALIZE_CONFIDENCE_FEATURES_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "confidence/confidence.h"
#include "localize/correspondences.h"
#include "localize/refinement.h"
#include "localize/verification.h"
#include "map/map_reader.h"

namespace vloc {

// From the verified candidates, in their final order (all zero when none).
// `camera_spacing` is the map's median nearest-neighbour camera distance.
RetrievalFeatures ComputeRetrievalFeatures(const MapView& map,
                                           const std::vector<VerifiedCandidate>& candidates,
                                           uint32_t total_votes, double camera_spacing);

struct PoseEvidence {
  const RefinedPose* pose = nullptr;     // the final pose
  const Correspondences* pool = nullptr; // what it was scored on
  Camera K;                            // working pixels
  double threshold_px = 0;               // RANSAC inlier threshold
  double image_width = 0, image_height = 0;  // working pixels
  bool gravity = false;                  // both the query and the map have gravity
  Eigen::Vector3d gravity_cam = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_world = Eigen::Vector3d::Zero();
};

PoseFeatures ComputePoseFeatures(const PoseEvidence& e);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_CONFIDENCE_FEATURES_H_
