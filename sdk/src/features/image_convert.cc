#include "features/image_convert.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc/hal/hal.hpp>
#include <string>

namespace vloc {

void ColorToGray(const cv::Mat& src, bool rgb_order, cv::Mat* gray) {
  // Never write into pixels the caller lent (a Mat over borrowed data has no
  // allocation record): such a Mat is dropped, not reused.
  if (gray->u == nullptr) gray->release();
  gray->create(src.rows, src.cols, CV_8UC1);
  cv::hal::cvtBGRtoGray(src.data, src.step, gray->data, gray->step, src.cols, src.rows, CV_8U,
                        src.channels(), rgb_order);
}

Status ImageToGray(const ImageView& im, cv::Mat* gray) {
  if (im.data == nullptr) return {StatusCode::kInvalidArgument, "image data is NULL"};
  if (im.width < kMinImageSide || im.height < kMinImageSide || im.width > kMaxImageSide ||
      im.height > kMaxImageSide) {
    return {StatusCode::kInvalidArgument,
            "image size " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                " is out of range: each side must be " + std::to_string(kMinImageSide) + " to " +
                std::to_string(kMaxImageSide) + " pixels"};
  }
  size_t bpp = 0;
  switch (im.format) {
    case PixelFormat::kGray8: bpp = 1; break;
    case PixelFormat::kNv12: bpp = 1; break;
    case PixelFormat::kRgb8:
    case PixelFormat::kBgr8: bpp = 3; break;
    case PixelFormat::kRgba8: bpp = 4; break;
    case PixelFormat::kYuyv: bpp = 2; break;
    default:
      return {StatusCode::kInvalidArgument,
              "unknown pixel format " + std::to_string(uint32_t(im.format))};
  }
  const size_t row = size_t(im.width) * bpp;
  const size_t stride = im.stride ? im.stride : row;
  if (stride < row) {
    return {StatusCode::kInvalidArgument, "image stride " + std::to_string(stride) +
                                             " is smaller than a row (" + std::to_string(row) +
                                             " bytes)"};
  }
  if ((im.format == PixelFormat::kYuyv || im.format == PixelFormat::kNv12) && (im.width % 2) != 0) {
    return {StatusCode::kInvalidArgument, "YUYV and NV12 images need an even width"};
  }
  void* data = const_cast<uint8_t*>(im.data);  // cv::Mat wants non-const; never written
  switch (im.format) {
    case PixelFormat::kGray8:
    case PixelFormat::kNv12:  // the Y plane is the grey image
      *gray = cv::Mat(int(im.height), int(im.width), CV_8UC1, data, stride);
      return Status::Ok();
    case PixelFormat::kRgb8:
      ColorToGray(cv::Mat(int(im.height), int(im.width), CV_8UC3, data, stride), true, gray);
      return Status::Ok();
    case PixelFormat::kBgr8:
      ColorToGray(cv::Mat(int(im.height), int(im.width), CV_8UC3, data, stride), false, gray);
      return Status::Ok();
    case PixelFormat::kRgba8:
      ColorToGray(cv::Mat(int(im.height), int(im.width), CV_8UC4, data, stride), true, gray);
      return Status::Ok();
    case PixelFormat::kYuyv: {
      // Y is every other byte: cv::cvtColor's YUV2GRAY_YUYV is this same
      // channel extraction.
      if (gray->u == nullptr) gray->release();
      cv::extractChannel(cv::Mat(int(im.height), int(im.width), CV_8UC2, data, stride), *gray, 0);
      return Status::Ok();
    }
  }
  return {StatusCode::kInternal, "unreachable pixel format"};
}

}  // namespace vloc
