#include "map/keypoint_block.h"

#include <zstd.h>

#include <Eigen/Core>
#include <cmath>
#include <cstring>
#include <string>

#include "map/map_format.h"

namespace vloc {
namespace {

int16_t EncodeCoord(float v) { return static_cast<int16_t>(std::lround(v * kKeypointCoordScale)); }
float DecodeCoord(int16_t v) { return float(v) / kKeypointCoordScale; }

uint8_t EncodeSize(float size) {
  const float code = std::round(kKeypointSizeCodeScale * std::log2(std::max(size, 1.0f)));
  return static_cast<uint8_t>(std::clamp(code, 0.0f, 255.0f));
}
float DecodeSize(uint8_t code) { return std::exp2(float(code) / kKeypointSizeCodeScale); }

uint8_t EncodeAngle(float deg) {
  float a = std::fmod(deg, 360.0f);
  if (a < 0) a += 360.0f;
  return static_cast<uint8_t>(static_cast<int>(std::lround(a * 256.0f / 360.0f)) & 255);
}
float DecodeAngle(uint8_t code) { return float(code) * 360.0f / 256.0f; }

uint16_t EncodeDepth(float depth) {
  if (!(depth > 0)) return 0;
  return Eigen::numext::bit_cast<uint16_t>(Eigen::half(depth));
}
float DecodeDepth(uint16_t bits) {
  if (bits == 0) return 0;
  return static_cast<float>(Eigen::numext::bit_cast<Eigen::half>(bits));
}

template <typename T>
void Put(std::vector<uint8_t>* raw, size_t offset, T v) {
  std::memcpy(raw->data() + offset, &v, sizeof(T));
}
template <typename T>
T Get(const uint8_t* raw, size_t offset) {
  T v;
  std::memcpy(&v, raw + offset, sizeof(T));
  return v;
}

}  // namespace

DbKeypoint QuantiseKeypoint(const DbKeypoint& k) {
  DbKeypoint q = k;
  q.x = DecodeCoord(EncodeCoord(k.x));
  q.y = DecodeCoord(EncodeCoord(k.y));
  q.size = DecodeSize(EncodeSize(k.size));
  q.angle_deg = DecodeAngle(EncodeAngle(k.angle_deg));
  q.depth = DecodeDepth(EncodeDepth(k.depth));
  return q;
}

Status EncodeKeypointBlock(const DbKeypoint* kp, size_t n, int zstd_level,
                           std::vector<uint8_t>* out) {
  std::vector<uint8_t> raw(n * kKeypointRawBytes);
  const size_t ox = 0, oy = 2 * n, os = 4 * n, oa = 5 * n, od = 6 * n, op = 8 * n;
  for (size_t i = 0; i < n; ++i) {
    const DbKeypoint& k = kp[i];
    if (!(std::fabs(k.x) < kKeypointCoordLimit && std::fabs(k.y) < kKeypointCoordLimit)) {
      return {StatusCode::kInvalidArgument,
              "keypoint position out of the encodable range (|x|,|y| < 4095 px)"};
    }
    const uint16_t depth = EncodeDepth(k.depth);
    if (k.depth > 0 && !std::isfinite(DecodeDepth(depth))) {
      return {StatusCode::kInvalidArgument, "depth too large for a half float (> 65504)"};
    }
    Put<int16_t>(&raw, ox + 2 * i, EncodeCoord(k.x));
    Put<int16_t>(&raw, oy + 2 * i, EncodeCoord(k.y));
    raw[os + i] = EncodeSize(k.size);
    raw[oa + i] = EncodeAngle(k.angle_deg);
    Put<uint16_t>(&raw, od + 2 * i, depth);
    Put<uint32_t>(&raw, op + 4 * i, k.point_id);
  }
  const size_t bound = ZSTD_compressBound(raw.size());
  const size_t start = out->size();
  out->resize(start + bound);
  const size_t written = ZSTD_compress(out->data() + start, bound, raw.data(), raw.size(), zstd_level);
  if (ZSTD_isError(written)) {
    out->resize(start);
    return {StatusCode::kInternal, std::string("zstd: ") + ZSTD_getErrorName(written)};
  }
  out->resize(start + written);
  return Status::Ok();
}

Status DecodeKeypointBlock(const uint8_t* frame, size_t frame_size, size_t n, uint32_t num_points,
                           std::vector<DbKeypoint>* out) {
  const size_t expected = n * kKeypointRawBytes;
  const unsigned long long content = ZSTD_getFrameContentSize(frame, frame_size);
  if (content == ZSTD_CONTENTSIZE_ERROR || content == ZSTD_CONTENTSIZE_UNKNOWN ||
      content != expected) {
    return {StatusCode::kMapCorrupt, "keypoint block: bad zstd frame header or size"};
  }
  std::vector<uint8_t> raw(expected);
  const size_t got = ZSTD_decompress(raw.data(), raw.size(), frame, frame_size);
  if (ZSTD_isError(got) || got != expected) {
    return {StatusCode::kMapCorrupt, "keypoint block: zstd frame does not decode"};
  }
  const uint8_t* r = raw.data();
  const size_t ox = 0, oy = 2 * n, os = 4 * n, oa = 5 * n, od = 6 * n, op = 8 * n;
  out->resize(n);
  for (size_t i = 0; i < n; ++i) {
    DbKeypoint& k = (*out)[i];
    k.x = DecodeCoord(Get<int16_t>(r, ox + 2 * i));
    k.y = DecodeCoord(Get<int16_t>(r, oy + 2 * i));
    k.size = DecodeSize(r[os + i]);
    k.angle_deg = DecodeAngle(r[oa + i]);
    k.depth = DecodeDepth(Get<uint16_t>(r, od + 2 * i));
    k.point_id = Get<uint32_t>(r, op + 4 * i);
    if (!std::isfinite(k.depth) || k.depth < 0) {
      return {StatusCode::kMapCorrupt, "keypoint block: invalid depth value"};
    }
    if (k.point_id != kNoPoint && k.point_id >= num_points) {
      return {StatusCode::kMapCorrupt, "keypoint block: 3D point id out of range"};
    }
  }
  return Status::Ok();
}

}  // namespace vloc
