// An in-memory map, as the builder produces it and the writer serialises it.
#ifndef VLOC_MAP_MAP_DATA_H_
#define VLOC_MAP_MAP_DATA_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "confidence/confidence.h"
#include "features/descriptor_codec.h"
#include "index/kd_forest.h"
#include "map/keypoint_block.h"

namespace vloc {

struct MapImageData {
  std::string name;
  Pose pose;  // world to camera
  Camera camera;
  std::vector<DbKeypoint> keypoints;
  std::vector<int8_t> descriptors;  // keypoints.size() x descriptor_dim
};

// A copy of what database image `from` shows, near image `to`: the rigid
// world-to-world transform takes a point X near `from` to R X + t near `to`
// (the schema's LookAlike; maps/mapping/look_alikes.h finds them).
struct LookAlikeLink {
  uint32_t from = 0;
  uint32_t to = 0;
  uint32_t inliers = 0;
  Pose transform;  // R and t of X' = R X + t
};

struct MapData {
  std::string tool = "vloc-map";
  std::string source;
  std::string units = "m";
  int64_t created_unix_s = 0;
  bool gravity_known = false;
  Eigen::Vector3d gravity_world = Eigen::Vector3d(0, 1, 0);  // unit, pointing down
  uint32_t max_image_size = 0;
  uint32_t max_features = 0;
  uint8_t feature_extractor = 0;  // SiftImpl (features/sift.h)
  double contrast_threshold = 0.04;  // SIFT's, of the map's images (SiftOptions)

  uint32_t descriptor_dim = 0;
  DescriptorCodecData codec;
  std::vector<MapImageData> images;
  std::vector<Eigen::Vector3f> points;
  KdForestData index;  // empty when num_trees == 0
  // Dominant horizontal world directions (unit) and their weights; empty when unknown.
  std::vector<Eigen::Vector3d> building_directions;
  std::vector<double> building_weights;
  bool building_manhattan = false;
  ConfidenceModel confidence;  // empty until calibrated; written as floats
  std::vector<LookAlikeLink> look_alikes;  // sorted by from, then to; written as floats
};

}  // namespace vloc

#endif  // VLOC_MAP_MAP_DATA_H_
