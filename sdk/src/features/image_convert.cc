#include "features/image_convert.h"

#include <opencv2/imgproc.hpp>
#include <string>

namespace vloc {

Status ImageToGray(const vloc_image& im, cv::Mat* gray) {
  if (im.data == nullptr) return {VLOC_ERROR_INVALID_ARGUMENT, "image data is NULL"};
  if (im.width == 0 || im.height == 0 || im.width > kMaxImageSide || im.height > kMaxImageSide) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "image size " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                " is out of range (1 to 16384 per side)"};
  }
  size_t bpp = 0;
  switch (im.format) {
    case VLOC_PIXEL_GRAY8: bpp = 1; break;
    case VLOC_PIXEL_NV12: bpp = 1; break;
    case VLOC_PIXEL_RGB8:
    case VLOC_PIXEL_BGR8: bpp = 3; break;
    case VLOC_PIXEL_RGBA8: bpp = 4; break;
    case VLOC_PIXEL_YUYV: bpp = 2; break;
    default:
      return {VLOC_ERROR_INVALID_ARGUMENT,
              "unknown pixel format " + std::to_string(int(im.format))};
  }
  const size_t row = size_t(im.width) * bpp;
  const size_t stride = im.stride ? im.stride : row;
  if (stride < row) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "image stride " + std::to_string(stride) +
                                             " is smaller than a row (" + std::to_string(row) +
                                             " bytes)"};
  }
  if ((im.format == VLOC_PIXEL_YUYV || im.format == VLOC_PIXEL_NV12) && (im.width % 2) != 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "YUYV and NV12 images need an even width"};
  }
  void* data = const_cast<uint8_t*>(im.data);  // cv::Mat wants non-const; never written
  switch (im.format) {
    case VLOC_PIXEL_GRAY8:
    case VLOC_PIXEL_NV12:  // the Y plane is the grey image
      *gray = cv::Mat(int(im.height), int(im.width), CV_8UC1, data, stride);
      return Status::Ok();
    case VLOC_PIXEL_RGB8:
      cv::cvtColor(cv::Mat(int(im.height), int(im.width), CV_8UC3, data, stride), *gray,
                   cv::COLOR_RGB2GRAY);
      return Status::Ok();
    case VLOC_PIXEL_BGR8:
      cv::cvtColor(cv::Mat(int(im.height), int(im.width), CV_8UC3, data, stride), *gray,
                   cv::COLOR_BGR2GRAY);
      return Status::Ok();
    case VLOC_PIXEL_RGBA8:
      cv::cvtColor(cv::Mat(int(im.height), int(im.width), CV_8UC4, data, stride), *gray,
                   cv::COLOR_RGBA2GRAY);
      return Status::Ok();
    case VLOC_PIXEL_YUYV:
      cv::cvtColor(cv::Mat(int(im.height), int(im.width), CV_8UC2, data, stride), *gray,
                   cv::COLOR_YUV2GRAY_YUYV);
      return Status::Ok();
  }
  return {VLOC_ERROR_INTERNAL, "unreachable pixel format"};
}

}  // namespace vloc
