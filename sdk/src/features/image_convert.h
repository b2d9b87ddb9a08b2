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

// Area-averaging downscale of an 8-bit grey image to `size` (each output pixel
// the mean of the input area it covers, as cv::INTER_AREA), in fixed point
// (12-bit weights per axis, rounded once), so that it gives the same bytes on
// every machine: OpenCV's fractional INTER_AREA accumulates in floating point
// through per-architecture vector code, and x86-64 and aarch64 differ in the
// last bit of some pixels, which changes the keypoints of a map built on board.
// Meant for downscaling; an axis that grows (a pixel of rounding after an
// integer-factor step) gets the same box filter, which then picks the nearest
// one or two input pixels.
void ResizeAreaExact(const cv::Mat& src, cv::Size size, cv::Mat* dst);

}  // namespace vloc

#endif  // VLOC_FEATURES_IMAGE_CONVERT_H_
