// A caller's ImageView (any format, any stride) as an 8-bit grey cv::Mat.
#ifndef VLOC_FEATURES_IMAGE_CONVERT_H_
#define VLOC_FEATURES_IMAGE_CONVERT_H_

#include <opencv2/core.hpp>

#include "common/status.h"
#include "common/image.h"

namespace vloc {

constexpr uint32_t kMaxImageSide = 16384;
// Below this a side holds no SIFT octave (about 8 px at the coarsest): such an
// image (a 1920x1 strip, a 1x1 pixel) is refused, not localised from nothing.
constexpr uint32_t kMinImageSide = 16;

// Validates `image` and converts it to grey. GRAY8 and NV12 (its Y plane) are
// wrapped without a copy; the others are converted. `gray` may then borrow the
// caller's memory, valid only as long as the image is.
Status ImageToGray(const ImageView& image, cv::Mat* gray);

// 8-bit BGR or BGRA (RGB or RGBA when `rgb_order`) to grey, with the arithmetic
// of cv::cvtColor's BGR2GRAY, called through OpenCV's HAL entry point so that
// libvloc does not link cvtColor's dispatch over every colour space (about
// 300 KB of an embedded libvloc).
void ColorToGray(const cv::Mat& src, bool rgb_order, cv::Mat* gray);

}  // namespace vloc

#endif  // VLOC_FEATURES_IMAGE_CONVERT_H_
