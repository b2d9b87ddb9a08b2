// vloc's SIFT (Lowe, IJCV 2004): the scale space starts at the working image.
//
// OpenCV 4.6 always doubles the image before building its pyramid, which for a
// 640 px query means a 1280 px first octave: four times the pixels, and most of
// the time and memory of a query. Here the first octave is the working image
// (assumed blur 0.5 px, taken to sigma 1.6), so the smallest features OpenCV
// finds in its doubled octave are not found; the map is built with the same
// extractor, so query and map agree.
//
// Everything else follows Lowe and OpenCV's conventions, so descriptors and
// keypoints are interchangeable with cv::SIFT's: 3 layers per octave, DoG
// extrema with sub-pixel refinement (up to 5 steps), contrast test
// |D| * layers >= contrast_threshold and Lowe's edge test (r = 10), a 36-bin
// orientation histogram with peaks within 80% of the highest, and the 4x4x8
// descriptor clipped at 0.2 and scaled by 512. Angles are in degrees in
// OpenCV's convention, `octave` packs octave | layer << 8 | sub-layer << 16,
// sizes are diameters in working pixels. With VlocSiftParams::fine_octave,
// octave 0 is the fine octave, at the working image's size like octave 1, and
// octave o > 0 has a pixel of 2^(o - 1) working pixels.
//
// Speed: separable Gaussian blurs and the arithmetic run through OpenCV's SIMD
// kernels (cv::GaussianBlur, cv::hal::fastAtan32f/exp32f/magnitude32f), the
// extremum scan is written as plain loops that the compiler vectorises (SSE,
// AVX or NEON alike), orientations are computed only for the strongest
// candidates, and all scratch memory is sized once per call.
#ifndef VLOC_FEATURES_VLOC_SIFT_H_
#define VLOC_FEATURES_VLOC_SIFT_H_

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <cstdint>
#include <memory>
#include <vector>

namespace vloc {

struct VlocSiftParams {
  uint32_t max_features = 1500;    // 0: all
  double contrast_threshold = 0.04;
  // Candidates are kept down to this threshold (0: contrast_threshold), so
  // VlocSiftReselect can give the keypoints of any threshold between the two
  // without building the pyramid again.
  double scan_contrast_threshold = 0;
  double edge_threshold = 10;
  double sigma = 1.6;
  // An extra octave at the working image's own size below the first, of blur
  // sigma / 2 to sigma: the small features OpenCV finds in its doubled octave,
  // at a quarter of that octave's pixels.
  bool fine_octave = false;
  uint32_t threads = 1;            // orientation and descriptors; 1: the caller's thread only
};

// Buffers kept between calls (the six Gaussian layers of the octave being
// scanned, every octave's gradients, the candidate lists): with one per
// thread, a steady stream of same-sized frames allocates nothing and touches
// no new pages after the first.
struct SiftScratch;
struct SiftScratchDeleter {
  void operator()(SiftScratch* s) const;
};
using SiftScratchPtr = std::unique_ptr<SiftScratch, SiftScratchDeleter>;
SiftScratchPtr MakeSiftScratch();

// `working` is CV_8UC1. Keypoints come back strongest first (ties broken by
// position, so the output is deterministic), `descriptors` is CV_32F, one row of
// 128 per keypoint with integer values in [0, 255]. `scratch` may be null (a
// temporary one is used).
void VlocSift(const cv::Mat& working, const VlocSiftParams& params, SiftScratch* scratch,
              std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);

// The keypoints of the last VlocSift call on `scratch` at params.contrast_threshold,
// from its pyramid and candidates: identical to a new VlocSift call at that
// threshold. False (nothing done) when there is no such call or the threshold
// is below its scan threshold.
bool VlocSiftReselect(const VlocSiftParams& params, SiftScratch* scratch,
                      std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);

}  // namespace vloc

#endif  // VLOC_FEATURES_VLOC_SIFT_H_
