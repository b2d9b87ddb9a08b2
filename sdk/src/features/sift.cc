#include "features/sift.h"

#include "features/image_convert.h"
#include "features/vloc_sift.h"

#include <opencv2/imgproc.hpp>
#include <algorithm>

namespace vloc {

double ResizeToWorking(const cv::Mat& gray, uint32_t max_image_size, cv::Mat* working) {
  const int longer = std::max(gray.cols, gray.rows);
  if (max_image_size == 0 || longer <= int(max_image_size)) {
    *working = gray;
    return 1.0;
  }
  const double s = double(max_image_size) / double(longer);
  const cv::Size size(std::max(1, int(std::lround(gray.cols * s))),
                      std::max(1, int(std::lround(gray.rows * s))));
  // INTER_AREA is twice as fast on an integer factor: take that first (a 6 MP
  // frame to 640 px: 3.6 ms instead of 7.6 ms), then the fractional rest.
  const int factor = int(1.0 / s);
  if (factor >= 2) {
    cv::Mat coarse;
    // At least one pixel a side: a long thin image (16384x16 to 960 px) would
    // otherwise round its rows to 0, which cv::resize refuses.
    cv::resize(gray, coarse, cv::Size(std::max(1, gray.cols / factor), std::max(1, gray.rows / factor)),
               0, 0, cv::INTER_AREA);
    if (coarse.size() == size) {
      *working = coarse;  // an exact factor (1920 -> 960): no second pass, no copy
    } else {
      ResizeAreaExact(coarse, size, working);
    }
  } else {
    // The fractional rest in fixed point: OpenCV's fractional INTER_AREA is
    // floating point and differs in the last bit between x86-64 and aarch64
    // (its integer-factor path above is exact on both).
    ResizeAreaExact(gray, size, working);
  }
  // The exact scale of the resampling, per axis equal up to rounding.
  return double(size.width) / double(gray.cols);
}

namespace {

VlocSiftParams ParamsOf(const SiftOptions& opt) {
  VlocSiftParams p;
  p.max_features = opt.max_features;
  p.contrast_threshold = opt.contrast_threshold;
  p.scan_contrast_threshold = opt.scan_contrast_threshold;
  p.threads = opt.threads;
  p.fine_octave = opt.fine_octave;
  return p;
}

// Keypoints of the working image to the original's pixels.
void ToOriginal(SiftFeatures* out) {
  for (cv::KeyPoint& k : out->keypoints) {
    k.pt = WorkingToOriginal(k.pt, out->scale);
    k.size = float(k.size / out->scale);
  }
}

}  // namespace

void DetectAndDescribe(const cv::Mat& working, const SiftOptions& opt,
                       std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors) {
  keypoints->clear();
  if (opt.impl == SiftImpl::kVloc) {
    VlocSift(working, ParamsOf(opt), opt.scratch, keypoints, descriptors);
    return;
  }
  // One detector per call: cv::SIFT holds no state worth keeping, and a fresh one
  // is thread-safe without locks.
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(int(opt.max_features), 3, opt.contrast_threshold);
  sift->detectAndCompute(working, cv::noArray(), *keypoints, *descriptors);
  if (descriptors->type() != CV_32F) descriptors->convertTo(*descriptors, CV_32F);
  // OpenCV can return slightly more than nfeatures when responses tie.
  if (opt.max_features > 0 && keypoints->size() > opt.max_features) {
    keypoints->resize(opt.max_features);
    *descriptors = descriptors->rowRange(0, int(opt.max_features)).clone();
  }
}

void ExtractSift(const cv::Mat& gray, const SiftOptions& opt, SiftFeatures* out) {
  cv::Mat working;
  out->scale = ResizeToWorking(gray, opt.max_image_size, &working);
  DetectAndDescribe(working, opt, &out->keypoints, &out->descriptors);
  ToOriginal(out);
}

bool ReselectSift(const SiftOptions& opt, SiftFeatures* out) {
  if (opt.impl != SiftImpl::kVloc) return false;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  if (!VlocSiftReselect(ParamsOf(opt), opt.scratch, &keypoints, &descriptors)) return false;
  out->keypoints = std::move(keypoints);
  out->descriptors = descriptors;
  ToOriginal(out);
  return true;
}

}  // namespace vloc
