// libFuzzer target: vloc_localize, vloc_localize_with_prior and
// vloc_tracker_push on a small synthetic map (tests/support/synthetic_map.h,
// made once per process), with the input decoded into the arguments: image
// size, stride, pixel format (known or any 32-bit value), NV12 plane layout,
// struct sizes, intrinsics and distortion, gravity, the prior, the motion and
// the timestamps, and pixels (a texture XORed with input bytes, so SIFT keeps
// features); odd-length inputs run with the fine octave on. Buffers always
// hold what vloc.h says a caller must pass for the given width, height, stride
// and format, so that a crash is the SDK's bug, never the harness's.
#ifdef VLOC_FUZZED_DATA_PROVIDER_H  // the replay build (tests/fuzz/replay.cmake), e.g. with gcc
#include VLOC_FUZZED_DATA_PROVIDER_H
#else
#include <fuzzer/FuzzedDataProvider.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "mapping/map_writer.h"
#include "support/synthetic_map.h"
#include "vloc/vloc.h"

namespace {

struct Fixture {
  std::vector<uint64_t> map_bytes;  // 8-byte aligned, as the API requires
  vloc_map* map = nullptr;
  vloc_localizer* localizer = nullptr;
  vloc_localizer* fine = nullptr;  // the same options with the fine octave on
  vloc_tracker* tracker = nullptr;

  Fixture() {
    const std::vector<uint8_t> file = vloc::SerializeMap(vloc::MakeSyntheticMap(6, 40, 32, true, 11));
    map_bytes.resize(file.size() / 8 + 1);
    std::memcpy(map_bytes.data(), file.data(), file.size());
    char message[256];
    if (vloc_map_open_buffer(map_bytes.data(), file.size(), &map, message, sizeof(message)) != VLOC_OK) {
      std::abort();
    }
    vloc_localizer_options o;
    o.struct_size = sizeof(o);
    vloc_localizer_options_default(&o);
    o.max_image_size = 128;
    o.prior_max_image_size = 128;
    o.max_features = 128;
    o.prior_max_features = 128;
    o.ransac_max_iterations = 100;
    if (vloc_localizer_create(map, &o, &localizer, message, sizeof(message)) != VLOC_OK ||
        vloc_tracker_create(map, &o, nullptr, &tracker, message, sizeof(message)) != VLOC_OK) {
      std::abort();
    }
    o.fine_octave = 1;
    if (vloc_localizer_create(map, &o, &fine, message, sizeof(message)) != VLOC_OK) std::abort();
  }
};

// A double that is often sane (in [lo, hi]) and sometimes anything: 0,
// negative, NaN, infinite, denormal, huge.
double PickDouble(FuzzedDataProvider& p, double lo, double hi) {
  switch (p.ConsumeIntegralInRange(0, 7)) {
    case 0: return p.ConsumeFloatingPoint<double>();
    case 1: {
      const uint64_t bits = p.ConsumeIntegral<uint64_t>();
      double d;
      std::memcpy(&d, &bits, sizeof(d));
      return d;
    }
    case 2: return 0.0;
    default: return p.ConsumeFloatingPointInRange(lo, hi);
  }
}

uint32_t PickStructSize(FuzzedDataProvider& p, size_t size) {
  return p.ConsumeIntegralInRange(0, 15) == 0 ? p.ConsumeIntegral<uint32_t>() : uint32_t(size);
}

// Writes the 32-bit integer `v` into an enum field without forming an
// out-of-range enum value in the harness itself.
template <typename T, typename E>
void SetEnum(T* s, E T::*field, uint32_t v) {
  static_assert(sizeof(E) == sizeof(uint32_t), "C enums are 4 bytes here");
  std::memcpy(&(s->*field), &v, sizeof(v));
}

// A texture for the frames' pixels: blocks and a product pattern, with rows as
// long as the longest image row a frame can have (2048 px x 4 bytes, plus the
// largest extra stride); a frame's row y is the texture's row y mod kTextureRows.
constexpr size_t kTexturePitch = 2048 * 4 + 64, kTextureRows = 2048;
const std::vector<uint8_t>& Texture() {
  static const std::vector<uint8_t> t = [] {
    std::vector<uint8_t> v(kTexturePitch * kTextureRows);
    for (size_t y = 0; y < kTextureRows; ++y) {
      for (size_t x = 0; x < kTexturePitch; ++x) {
        v[y * kTexturePitch + x] = uint8_t(((x / 7 + y / 5) % 2) * 120 + (x * y) % 61);
      }
    }
    return v;
  }();
  return t;
}

struct Frame {
  vloc_image image;
  std::vector<uint8_t> pixels, uv;
  vloc_camera camera;
  vloc_gravity gravity;
  bool has_gravity = false;
};

void MakeFrame(FuzzedDataProvider& p, Frame* f) {
  std::memset(&f->image, 0, sizeof(f->image));
  f->image.struct_size = PickStructSize(p, sizeof(vloc_image));
  const bool known_format = p.ConsumeIntegralInRange(0, 7) != 0;
  const uint32_t format = known_format ? p.ConsumeIntegralInRange<uint32_t>(0, VLOC_PIXEL_YUYV)
                                       : p.ConsumeIntegral<uint32_t>();
  SetEnum(&f->image, &vloc_image::format, format);
  // Sizes up to 2048 a side (1xN and Nx1 included), at most about 2^18 pixels.
  uint32_t w = p.ConsumeIntegralInRange<uint32_t>(0, 2048);
  uint32_t h = p.ConsumeIntegralInRange<uint32_t>(0, 2048);
  if (w > 0 && uint64_t(w) * h > (1u << 18)) h = std::max<uint32_t>(1, (1u << 18) / w);
  f->image.width = w;
  f->image.height = h;
  static const uint32_t kBytesPerPixel[] = {1, 3, 3, 4, 1, 2};
  const uint32_t bpp = format <= VLOC_PIXEL_YUYV ? kBytesPerPixel[format] : 4;
  const uint32_t row = w * bpp;
  // A stride below a row is the caller's error the SDK must refuse; the buffer
  // still holds full rows.
  const uint32_t stride = p.ConsumeBool() ? 0 : p.ConsumeIntegralInRange<uint32_t>(0, row + 64);
  f->image.stride = stride;
  const size_t plane = size_t(h) * std::max(stride, row);
  const bool nv12 = format == VLOC_PIXEL_NV12;
  const bool separate_uv = nv12 && p.ConsumeBool();
  const uint32_t uv_stride = nv12 && p.ConsumeBool() ? p.ConsumeIntegralInRange<uint32_t>(0, row + 64) : 0;
  f->image.uv_stride = uv_stride;
  const size_t uv_plane = size_t((h + 1) / 2) * std::max({uv_stride, stride, row});
  f->pixels.assign(plane + (nv12 && !separate_uv ? uv_plane : 0) + 1, 0);
  // Rows of the texture, copied: a loop over every byte here, instrumented
  // for coverage, took 90% of each execution.
  const uint32_t pitch = std::max(stride, row);
  const std::vector<uint8_t>& texture = Texture();
  for (size_t at = 0, y = 0; pitch && at + 1 < f->pixels.size(); at += pitch, ++y) {
    const size_t n = std::min<size_t>(pitch, f->pixels.size() - 1 - at);
    std::memcpy(f->pixels.data() + at, texture.data() + (y % kTextureRows) * kTexturePitch, n);
  }
  const std::vector<uint8_t> noise = p.ConsumeBytes<uint8_t>(p.ConsumeIntegralInRange<size_t>(0, 4096));
  for (size_t i = 0; i < noise.size() && i < f->pixels.size(); ++i) f->pixels[i * 131 % f->pixels.size()] ^= noise[i];
  f->image.data = p.ConsumeIntegralInRange(0, 31) == 0 ? nullptr : f->pixels.data();
  if (separate_uv) {
    f->uv.assign(uv_plane + 1, 128);
    f->image.uv_data = f->uv.data();
  }

  std::memset(&f->camera, 0, sizeof(f->camera));
  f->camera.struct_size = PickStructSize(p, sizeof(vloc_camera));
  const double size = std::max<double>(1, std::max(w, h));
  f->camera.fx = PickDouble(p, 0.2 * size, 3 * size);
  f->camera.fy = p.ConsumeBool() ? f->camera.fx : PickDouble(p, 0.2 * size, 3 * size);
  f->camera.cx = PickDouble(p, -0.5 * w, 1.5 * w);
  f->camera.cy = PickDouble(p, -0.5 * h, 1.5 * h);
  f->camera.has_distortion = p.ConsumeIntegralInRange<uint32_t>(0, 3) == 0 ? p.ConsumeIntegral<uint32_t>() : 0;
  if (f->camera.has_distortion) {
    f->camera.k1 = PickDouble(p, -0.5, 0.5);
    f->camera.k2 = PickDouble(p, -0.5, 0.5);
    f->camera.p1 = PickDouble(p, -0.01, 0.01);
    f->camera.p2 = PickDouble(p, -0.01, 0.01);
  }

  f->has_gravity = p.ConsumeBool();
  std::memset(&f->gravity, 0, sizeof(f->gravity));
  f->gravity.struct_size = PickStructSize(p, sizeof(vloc_gravity));
  SetEnum(&f->gravity, &vloc_gravity::kind,
          p.ConsumeIntegralInRange(0, 7) ? p.ConsumeIntegralInRange<uint32_t>(0, 1) : p.ConsumeIntegral<uint32_t>());
  for (double& v : f->gravity.v) v = PickDouble(p, -10, 10);
}

void PickRotation(FuzzedDataProvider& p, double* q) {
  for (int k = 0; k < 4; ++k) q[k] = PickDouble(p, -1, 1);
  if (p.ConsumeIntegralInRange(0, 3) != 0) {  // mostly a unit quaternion
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::isfinite(n) && n > 1e-6) {
      for (int k = 0; k < 4; ++k) q[k] /= n;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Fixture fixture;
  FuzzedDataProvider p(data, size);
  const int mode = p.ConsumeIntegralInRange(0, 2);
  // Odd-length inputs go through the localizer with the fine octave (an
  // extra octave at the working size, global path only). Chosen by the
  // length, not by a byte, so that the corpus decodes as it did before.
  vloc_localizer* localizer = (size & 1) ? fixture.fine : fixture.localizer;
  vloc_result result;
  std::memset(&result, 0, sizeof(result));
  result.struct_size = sizeof(result);
  Frame frame;
  if (mode == 0) {
    MakeFrame(p, &frame);
    (void)vloc_localize(localizer, &frame.image, &frame.camera,
                        frame.has_gravity ? &frame.gravity : nullptr, &result);
  } else if (mode == 1) {
    MakeFrame(p, &frame);
    vloc_pose_prior prior;
    std::memset(&prior, 0, sizeof(prior));
    prior.struct_size = PickStructSize(p, sizeof(prior));
    PickRotation(p, &prior.qw);
    prior.tx = PickDouble(p, -3, 3);
    prior.ty = PickDouble(p, -3, 3);
    prior.tz = PickDouble(p, -3, 3);
    prior.position_sigma = PickDouble(p, 0, 5);
    prior.rotation_sigma_deg = PickDouble(p, 0, 90);
    (void)vloc_localize_with_prior(localizer, &frame.image, &frame.camera,
                                   frame.has_gravity ? &frame.gravity : nullptr,
                                   p.ConsumeIntegralInRange(0, 7) ? &prior : nullptr, &result);
  } else {
    vloc_tracker_reset(fixture.tracker);
    const int frames = p.ConsumeIntegralInRange(1, 3);
    double t = PickDouble(p, 0, 1000);
    for (int i = 0; i < frames; ++i) {
      MakeFrame(p, &frame);
      vloc_motion motion;
      std::memset(&motion, 0, sizeof(motion));
      motion.struct_size = PickStructSize(p, sizeof(motion));
      PickRotation(p, &motion.qw);
      motion.tx = PickDouble(p, -1, 1);
      motion.ty = PickDouble(p, -1, 1);
      motion.tz = PickDouble(p, -1, 1);
      vloc_track_result track;
      std::memset(&track, 0, sizeof(track));
      track.struct_size = PickStructSize(p, sizeof(track));
      t += p.ConsumeIntegralInRange(0, 7) ? PickDouble(p, 0.01, 1) : PickDouble(p, -1, 1);
      (void)vloc_tracker_push(fixture.tracker, t, &frame.image, &frame.camera,
                              frame.has_gravity ? &frame.gravity : nullptr,
                              p.ConsumeBool() ? &motion : nullptr, &track,
                              p.ConsumeBool() ? &result : nullptr);
    }
  }
  return 0;
}
