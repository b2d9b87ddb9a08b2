// A database image's keypoints, as stored: one zstd frame per image holding, in
// structure-of-arrays order (which compresses better than records):
//   int16  x[n], y[n]        undistorted pixel position, 1/8 px fixed point
//   uint8  size[n]           round(16 * log2(SIFT size in px))
//   uint8  angle[n]          SIFT orientation, 256 steps per turn
//   uint16 depth[n]          sparse depth along the optical axis, IEEE half; 0 = none
//   uint32 point_id[n]       index of the 3D point; 0xFFFFFFFF = none
// 12 bytes a keypoint before compression.
#ifndef VLOC_MAP_KEYPOINT_BLOCK_H_
#define VLOC_MAP_KEYPOINT_BLOCK_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/status.h"

namespace vloc {

struct DbKeypoint {
  float x = 0, y = 0;    // pixels, undistorted, at the map's working resolution
  float size = 0;        // SIFT diameter, pixels
  float angle_deg = 0;   // SIFT orientation in [0, 360)
  float depth = 0;       // z in the camera frame, map units; 0 means no depth
  uint32_t point_id = 0xFFFFFFFFu;
  bool has_depth() const { return depth > 0; }
};

constexpr size_t kKeypointRawBytes = 12;

// Quantises as stored, so a writer and a reader agree exactly.
DbKeypoint QuantiseKeypoint(const DbKeypoint& k);

// Encodes `n` keypoints into a zstd frame appended to `out`. A keypoint out of
// the encodable range is StatusCode::kInvalidArgument, and `out` is unchanged.
Status EncodeKeypointBlock(const DbKeypoint* keypoints, size_t n, int zstd_level,
                           std::vector<uint8_t>* out);

// Decodes a frame that must hold exactly `n` keypoints. Corrupt input gives
// StatusCode::kMapCorrupt; point ids >= num_points are corrupt too.
Status DecodeKeypointBlock(const uint8_t* frame, size_t frame_size, size_t n, uint32_t num_points,
                           std::vector<DbKeypoint>* out);

}  // namespace vloc

#endif  // VLOC_MAP_KEYPOINT_BLOCK_H_
