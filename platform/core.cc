// The backend-independent part of vloc/platform.hpp: images, intrinsics, axis
// mappings and the frame/gravity pairing.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {
namespace {

// Parses numbers separated by one of `separators` (spaces around them
// allowed). False for an empty text, a trailing separator, a non-finite value
// or anything else that is not a number.
bool ParseNumberList(const std::string& text, const char* separators, std::vector<double>* v) {
  v->clear();
  const char* s = text.c_str();
  for (;;) {
    char* end = nullptr;
    const double x = std::strtod(s, &end);
    if (end == s || !std::isfinite(x)) return false;
    v->push_back(x);
    s = end;
    while (*s == ' ') ++s;
    if (*s == '\0') return true;
    if (!std::strchr(separators, *s)) return false;
    ++s;
  }
}

// The integer in a C enum, copied rather than loaded: a C caller may have
// stored any int there, and loading an out-of-range value as the enum is
// undefined behaviour in C++.
template <typename Enum>
uint32_t EnumValue(const Enum& e) {
  static_assert(sizeof(Enum) == sizeof(uint32_t));
  uint32_t v;
  std::memcpy(&v, &e, sizeof(v));
  return v;
}

uint32_t BytesPerPixelOf(uint32_t format) {
  switch (format) {
    case VLOC_PIXEL_GRAY8: return 1;
    case VLOC_PIXEL_NV12: return 1;
    case VLOC_PIXEL_YUYV: return 2;
    case VLOC_PIXEL_RGB8:
    case VLOC_PIXEL_BGR8: return 3;
    case VLOC_PIXEL_RGBA8: return 4;
    default: return 0;
  }
}

}  // namespace

const char* PixelFormatName(vloc_pixel_format format) {
  switch (EnumValue(format)) {
    case VLOC_PIXEL_GRAY8: return "GRAY8";
    case VLOC_PIXEL_RGB8: return "RGB8";
    case VLOC_PIXEL_BGR8: return "BGR8";
    case VLOC_PIXEL_RGBA8: return "RGBA8";
    case VLOC_PIXEL_NV12: return "NV12";
    case VLOC_PIXEL_YUYV: return "YUYV";
    default: return "unknown";
  }
}

uint32_t BytesPerPixel(vloc_pixel_format format) {
  return BytesPerPixelOf(EnumValue(format));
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
  const std::string usage = "intrinsics are fx,fy,cx,cy or fx,fy,cx,cy,k1,k2,p1,p2 (pixels), not '" +
                            text + "'";
  if (!ParseNumberList(text, ",", &v) || (v.size() != 4 && v.size() != 8)) {
    return {VLOC_ERROR_INVALID_ARGUMENT, usage};
  }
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
  const uint32_t format = EnumValue(im.format);
  const uint32_t bpp = BytesPerPixelOf(format);
  if (bpp == 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "unknown pixel format " + std::to_string(format)};
  }
  if (im.data == nullptr || im.width == 0 || im.height == 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "empty image"};
  }
  const size_t row = size_t(im.width) * bpp;
  const size_t stride = im.stride ? im.stride : row;
  if (stride < row) return {VLOC_ERROR_INVALID_ARGUMENT, "image stride is smaller than a row"};
  const size_t y_bytes = row * im.height;
  // NV12: the interleaved UV plane has ceil(height / 2) rows of `width` bytes.
  const size_t uv_rows = format == VLOC_PIXEL_NV12 ? (size_t(im.height) + 1) / 2 : 0;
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

// ------------------------------------------------------------------- axes

AxisMatrix AndroidDeviceToCamera() { return {1, 0, 0, 0, -1, 0, 0, 0, -1}; }

Status ValidateAxisMapping(const AxisMatrix& m) {
  for (double x : m) {
    if (!std::isfinite(x)) return {VLOC_ERROR_INVALID_ARGUMENT, "the axis mapping has a non-finite entry"};
  }
  double err = 0;  // max |M^T M - I|
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += m[size_t(3 * k + i)] * m[size_t(3 * k + j)];
      err = std::max(err, std::fabs(d - (i == j ? 1.0 : 0.0)));
    }
  }
  if (err > 1e-6) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "the axis mapping must be orthogonal (a rotation, possibly with a sign flip); "
            "M^T M differs from the identity by " + std::to_string(err)};
  }
  return Status::Ok();
}

Status ParseAxisMapping(const std::string& text, AxisMatrix* m) {
  std::vector<double> v;
  if (!ParseNumberList(text, ",;", &v) || v.size() != 9) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "an axis mapping is nine numbers, row-major, e.g. 1,0,0,0,-1,0,0,0,-1; not '" + text + "'"};
  }
  AxisMatrix r;
  std::copy(v.begin(), v.end(), r.begin());
  Status st = ValidateAxisMapping(r);
  if (!st.ok()) return st;
  *m = r;
  return Status::Ok();
}

// ---------------------------------------------------------------- pairing

GravityPairer::GravityPairer(int64_t tolerance_ns, size_t capacity)
    : tolerance_ns_(tolerance_ns), capacity_(std::max<size_t>(1, capacity)) {}

void GravityPairer::Add(const ImuSample& sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty() || samples_.back().timestamp_ns <= sample.timestamp_ns) {
    samples_.push_back(sample);
  } else {
    auto it = std::upper_bound(samples_.begin(), samples_.end(), sample.timestamp_ns,
                               [](int64_t t, const ImuSample& s) { return t < s.timestamp_ns; });
    samples_.insert(it, sample);
  }
  while (samples_.size() > capacity_) samples_.pop_front();
}

bool GravityPairer::Nearest(int64_t t, ImuSample* out, int64_t* dt_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty()) return false;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const ImuSample& s, int64_t v) { return s.timestamp_ns < v; });
  // Candidates: the first sample at or after t, and the one before it.
  const ImuSample* best = nullptr;
  int64_t best_dt = 0;
  if (it != samples_.begin()) {
    best = &*(it - 1);
    best_dt = best->timestamp_ns - t;
  }
  if (it != samples_.end()) {
    const int64_t dt = it->timestamp_ns - t;
    if (best == nullptr || std::llabs(dt) < std::llabs(best_dt)) {
      best = &*it;
      best_dt = dt;
    }
  }
  if (best == nullptr || std::llabs(best_dt) > tolerance_ns_) return false;
  if (out) *out = *best;
  if (dt_ns) *dt_ns = best_dt;
  return true;
}

bool GravityPairer::GravityFor(int64_t t, vloc_gravity* gravity, int64_t* dt_ns) const {
  ImuSample s;
  if (!Nearest(t, &s, dt_ns)) return false;
  double norm2 = 0;
  for (double a : s.accel) {
    if (!std::isfinite(a)) return false;
    norm2 += a * a;
  }
  if (norm2 <= 0) return false;
  *gravity = vloc_gravity{};
  gravity->struct_size = sizeof(*gravity);
  gravity->kind = VLOC_GRAVITY_ACCELEROMETER;
  for (int k = 0; k < 3; ++k) gravity->v[k] = s.accel[size_t(k)];
  return true;
}

size_t GravityPairer::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return samples_.size();
}

}  // namespace platform
}  // namespace vloc
