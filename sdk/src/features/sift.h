// SIFT (OpenCV) at a bounded working resolution.
#ifndef VLOC_FEATURES_SIFT_H_
#define VLOC_FEATURES_SIFT_H_

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <cstdint>
#include <vector>

namespace vloc {

struct SiftFeatures {
  std::vector<cv::KeyPoint> keypoints;  // pixels of the ORIGINAL image (see below)
  cv::Mat descriptors;                  // CV_32F, one 128-float row per keypoint
  double scale = 1.0;                   // working size / original size
};

// The working image: `gray` (CV_8UC1) resized with INTER_AREA so its longer side
// is at most `max_image_size` (never enlarged). Returns the scale used.
double ResizeToWorking(const cv::Mat& gray, uint32_t max_image_size, cv::Mat* working);

// Maps a working-image pixel to the original image (pixel centres at integers):
// x_orig = (x_work + 0.5) / scale - 0.5.
inline cv::Point2f WorkingToOriginal(const cv::Point2f& p, double scale) {
  return {float((p.x + 0.5) / scale - 0.5), float((p.y + 0.5) / scale - 0.5)};
}

// Extracts up to `max_features` SIFT features (the strongest by response) from
// `gray` at the working resolution; keypoint positions and sizes are returned in
// ORIGINAL image pixels, so callers never juggle two frames.
void ExtractSift(const cv::Mat& gray, uint32_t max_image_size, uint32_t max_features,
                 SiftFeatures* out);

}  // namespace vloc

#endif  // VLOC_FEATURES_SIFT_H_
