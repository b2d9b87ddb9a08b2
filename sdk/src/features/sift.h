// SIFT at a bounded working resolution: vloc's own extractor (no doubled
// octave, see vloc_sift.h) or OpenCV's, behind one call.
#ifndef VLOC_FEATURES_SIFT_H_
#define VLOC_FEATURES_SIFT_H_

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <cstdint>
#include <vector>

namespace vloc {

struct SiftScratch;

enum class SiftImpl : uint8_t {
  kVloc = 0,    // pyramid starts at the working image (features/vloc_sift.h)
  kOpenCv = 1,  // cv::SIFT: doubles the working image first (4x the pixels)
};

struct SiftOptions {
  uint32_t max_image_size = 640;  // longer side of the working image; 0: as given
  uint32_t max_features = 1500;   // strongest by response; 0: all
  // Lowe's D_min in OpenCV's convention: a DoG extremum is kept when
  // |D| * layers_per_octave >= contrast_threshold (intensities in [0, 1]).
  double contrast_threshold = 0.04;
  // vloc's only: keep candidates down to this threshold (0: contrast_threshold)
  // so that ReselectSift can lower the threshold without a new pyramid.
  double scan_contrast_threshold = 0;
  SiftImpl impl = SiftImpl::kVloc;
  // vloc's only: one more octave at the working image's own size, of blur 0.8
  // to 1.6 px, below the first (VlocSiftParams::fine_octave). A query at 640 px
  // then finds the small features a map built at 1600 px holds in its first
  // octave, for half again the extraction time.
  bool fine_octave = false;
  uint32_t threads = 1;  // vloc's only: descriptors on this many threads
  // vloc's only: buffers reused between calls (features/vloc_sift.h); null: a
  // temporary one. One scratch per thread.
  SiftScratch* scratch = nullptr;
};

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

// Detects and describes on `working` as it is (no resizing): keypoints in its
// pixels, strongest first, at most opt.max_features of them.
void DetectAndDescribe(const cv::Mat& working, const SiftOptions& opt,
                       std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);

// Extracts SIFT features from `gray` at the working resolution; keypoint
// positions and sizes are returned in ORIGINAL image pixels, so callers never
// juggle two frames.
void ExtractSift(const cv::Mat& gray, const SiftOptions& opt, SiftFeatures* out);

// `out` holds the last ExtractSift result made with opt.scratch; replaces it
// with the features of the same image at opt.contrast_threshold, from the
// pyramid and candidates that call kept (vloc's SIFT, a scratch, and a
// threshold at or above that call's scan_contrast_threshold). Returns false,
// with `out` unchanged, when it cannot: then call ExtractSift again.
bool ReselectSift(const SiftOptions& opt, SiftFeatures* out);

}  // namespace vloc

#endif  // VLOC_FEATURES_SIFT_H_
