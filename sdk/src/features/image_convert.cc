#include "features/image_convert.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc/hal/hal.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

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

namespace {

// Taps of one axis: output o averages input [o * inv, (o + 1) * inv), inv =
// in / out; weights are the overlaps in units of 1/4096 of the output pixel,
// rounded, the rounding remainder given to the largest so each sums to 4096.
struct AxisTaps {
  std::vector<int> first, count;  // per output
  std::vector<uint32_t> weight;   // concatenated
  std::vector<size_t> offset;     // per output, into weight
};

constexpr int kAreaBits = 12;

AxisTaps MakeTaps(int in, int out) {
  AxisTaps t;
  const double inv = double(in) / double(out);
  t.first.resize(size_t(out));
  t.count.resize(size_t(out));
  t.offset.resize(size_t(out));
  for (int o = 0; o < out; ++o) {
    const double lo = o * inv, hi = std::min(double(in), (o + 1) * inv);
    const int i0 = int(std::floor(lo)), i1 = std::min(in, int(std::ceil(hi)));
    t.first[size_t(o)] = i0;
    t.offset[size_t(o)] = t.weight.size();
    int64_t sum = 0;
    size_t largest = t.weight.size();
    uint32_t best = 0;
    for (int i = i0; i < i1; ++i) {
      const double overlap = std::min(hi, double(i + 1)) - std::max(lo, double(i));
      const uint32_t w = uint32_t(std::lround(overlap / inv * (1 << kAreaBits)));
      if (w > best) {
        best = w;
        largest = t.weight.size();
      }
      t.weight.push_back(w);
      sum += w;
    }
    t.count[size_t(o)] = i1 - i0;
    t.weight[largest] = uint32_t(int64_t(t.weight[largest]) + ((1 << kAreaBits) - sum));
  }
  return t;
}

}  // namespace

void ResizeAreaExact(const cv::Mat& src, cv::Size size, cv::Mat* dst) {
  CV_Assert(src.type() == CV_8UC1 && size.width >= 1 && size.height >= 1 && !src.empty());
  const AxisTaps tx = MakeTaps(src.cols, size.width), ty = MakeTaps(src.rows, size.height);
  cv::Mat out(size, CV_8UC1);
  const size_t w = size_t(size.width);
  // One input row filtered horizontally (sums of 12-bit weights times 8-bit
  // pixels: < 2^20), cached, since neighbouring output rows share a row.
  std::vector<uint32_t> hrow(w), acc(w);
  int cached = -1;
  for (int y = 0; y < size.height; ++y) {
    std::fill(acc.begin(), acc.end(), 0u);
    const size_t oy = ty.offset[size_t(y)];
    for (int k = 0; k < ty.count[size_t(y)]; ++k) {
      const int r = ty.first[size_t(y)] + k;
      if (r != cached) {
        const uint8_t* s = src.ptr<uint8_t>(r);
        for (size_t x = 0; x < w; ++x) {
          const uint32_t* wx = &tx.weight[tx.offset[x]];
          const uint8_t* p = s + tx.first[x];
          uint32_t v = 0;
          for (int j = 0; j < tx.count[x]; ++j) v += wx[j] * p[j];
          hrow[x] = v;
        }
        cached = r;
      }
      const uint32_t wy = ty.weight[oy + size_t(k)];
      for (size_t x = 0; x < w; ++x) acc[x] += wy * hrow[x];  // < 255 * 2^24 + 2^23 < 2^32
    }
    uint8_t* d = out.ptr<uint8_t>(y);
    for (size_t x = 0; x < w; ++x) d[x] = uint8_t((acc[x] + (1u << (2 * kAreaBits - 1))) >> (2 * kAreaBits));
  }
  *dst = out;
}

}  // namespace vloc
