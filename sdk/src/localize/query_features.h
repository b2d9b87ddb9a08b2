// Stage 1: the query's SIFT features, undistorted, in working pixels, with
// their codes in the map's descriptor space.
#ifndef VLOC_LOCALIZE_QUERY_FEATURES_H_
#define VLOC_LOCALIZE_QUERY_FEATURES_H_

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "features/sift.h"
#include "geometry/absolute_pose.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

struct QueryFeatures {
  double scale = 1;                          // working pixels per original pixel
  std::vector<cv::Point2f> original_px;      // as passed (distorted), for overlays
  std::vector<Eigen::Vector2d> work_px;      // undistorted, working pixels
  std::vector<float> angle_deg;              // SIFT orientation
  std::vector<int8_t> codes;                 // size() x map descriptor_dim
  Camera K;                                // intrinsics in working pixels
  size_t size() const { return work_px.size(); }
};

// Extracts from the grey query image `*gray`, which it releases as soon as the
// working image is made: the full-size grey frame (2 MB at 1080p when it was
// converted from colour) is not alive while the SIFT pyramid is, the query's
// memory peak (bench_memory). The features equal ExtractSift's on `*gray`.
void ExtractQueryFeatures(cv::Mat* gray, const Camera& camera, const MapView& map,
                          const SiftOptions& sift, QueryFeatures* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_QUERY_FEATURES_H_
