#include "platform/capture.h"

#include <time.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

namespace vloc {
namespace platform {

const char* PixelFormatName(vloc_pixel_format format) {
  switch (format) {
    case VLOC_PIXEL_GRAY8: return "GRAY8";
    case VLOC_PIXEL_RGB8: return "RGB8";
    case VLOC_PIXEL_BGR8: return "BGR8";
    case VLOC_PIXEL_RGBA8: return "RGBA8";
    case VLOC_PIXEL_NV12: return "NV12";
    case VLOC_PIXEL_YUYV: return "YUYV";
  }
  return "unknown";
}

uint32_t BytesPerPixel(vloc_pixel_format format) {
  switch (format) {
    case VLOC_PIXEL_GRAY8: return 1;
    case VLOC_PIXEL_NV12: return 1;
    case VLOC_PIXEL_YUYV: return 2;
    case VLOC_PIXEL_RGB8:
    case VLOC_PIXEL_BGR8: return 3;
    case VLOC_PIXEL_RGBA8: return 4;
  }
  return 0;
}

vloc_camera MakeCamera(double fx, double fy, double cx, double cy) {
  vloc_camera c{};
  c.struct_size = sizeof(c);
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  return c;
}

vloc_camera ScaleCamera(const vloc_camera& c, uint32_t from_w, uint32_t from_h, uint32_t to_w,
                        uint32_t to_h) {
  if (from_w == 0 || from_h == 0 || (from_w == to_w && from_h == to_h)) return c;
  const double sx = double(to_w) / from_w, sy = double(to_h) / from_h;
  vloc_camera s = c;
  s.fx = c.fx * sx;
  s.fy = c.fy * sy;
  s.cx = (c.cx + 0.5) * sx - 0.5;
  s.cy = (c.cy + 0.5) * sy - 0.5;
  return s;
}

Status ParseIntrinsics(const std::string& text, vloc_camera* camera) {
  std::vector<double> v;
  const char* s = text.c_str();
  bool want_number = true;  // at the start and after each comma
  while (*s && want_number) {
    char* end = nullptr;
    const double x = std::strtod(s, &end);
    if (end == s || !std::isfinite(x)) break;
    v.push_back(x);
    s = end;
    want_number = *s == ',';
    if (want_number) ++s;
  }
  if (want_number) v.clear();  // empty, or a trailing comma
  const std::string usage = "intrinsics are fx,fy,cx,cy or fx,fy,cx,cy,k1,k2,p1,p2 (pixels), not '" +
                            text + "'";
  if (*s != '\0' || (v.size() != 4 && v.size() != 8)) return {VLOC_ERROR_INVALID_ARGUMENT, usage};
  if (!(v[0] > 0) || !(v[1] > 0)) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "focal lengths must be positive: " + usage};
  }
  *camera = MakeCamera(v[0], v[1], v[2], v[3]);
  if (v.size() == 8) {
    camera->has_distortion = 1;
    camera->k1 = v[4];
    camera->k2 = v[5];
    camera->p1 = v[6];
    camera->p2 = v[7];
  }
  return Status::Ok();
}

Status ImageBuffer::CopyFrom(const vloc_image& im) {
  const uint32_t bpp = BytesPerPixel(im.format);
  if (bpp == 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "unknown pixel format " + std::to_string(int(im.format))};
  }
  if (im.data == nullptr || im.width == 0 || im.height == 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "empty image"};
  }
  const size_t row = size_t(im.width) * bpp;
  const size_t stride = im.stride ? im.stride : row;
  if (stride < row) return {VLOC_ERROR_INVALID_ARGUMENT, "image stride is smaller than a row"};
  const size_t y_bytes = row * im.height;
  // NV12: the interleaved UV plane has ceil(height / 2) rows of `width` bytes.
  const size_t uv_rows = im.format == VLOC_PIXEL_NV12 ? (size_t(im.height) + 1) / 2 : 0;
  bytes_.resize(y_bytes + uv_rows * row);
  for (uint32_t y = 0; y < im.height; ++y) {
    std::memcpy(bytes_.data() + y * row, im.data + y * stride, row);
  }
  if (uv_rows) {
    const uint8_t* uv = im.uv_data ? im.uv_data : im.data + stride * im.height;
    const size_t uv_stride = im.uv_stride ? im.uv_stride : stride;
    for (size_t y = 0; y < uv_rows; ++y) {
      std::memcpy(bytes_.data() + y_bytes + y * row, uv + y * uv_stride, row);
    }
  }
  view_ = im;
  view_.struct_size = sizeof(view_);
  view_.stride = uint32_t(row);
  view_.data = bytes_.data();
  view_.uv_data = uv_rows ? bytes_.data() + y_bytes : nullptr;
  view_.uv_stride = uv_rows ? uint32_t(row) : 0;
  return Status::Ok();
}

int64_t MonotonicNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return int64_t(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

}  // namespace platform
}  // namespace vloc
