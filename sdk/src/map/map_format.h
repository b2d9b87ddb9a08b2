// The .vloc file layout around the FlatBuffer (maps/schema/vloc_map.fbs).
//
//   offset  size  field
//   0       8     magic "VLOCMAP\0"             (the file identifier)
//   8       4     schema version, little-endian (kSchemaVersion)
//   12      4     header size (32)
//   16      8     payload size in bytes
//   24      8     XXH3-64 of bytes 0..23
//   32      ...   FlatBuffer payload, root `vloc.fb.Map`, identifier "VLOC"
//
// The payload starts 8-byte aligned when the file is mapped at a page boundary,
// as FlatBuffers requires for its doubles and 64-bit integers.
#ifndef VLOC_MAP_MAP_FORMAT_H_
#define VLOC_MAP_MAP_FORMAT_H_

#include <cstdint>

namespace vloc {

constexpr char kMapMagic[8] = {'V', 'L', 'O', 'C', 'M', 'A', 'P', '\0'};
// 2: section checksums span whole vectors of structs (1 covered only their first
// 8 bytes per element on 64-bit hosts, so 1's maps did not open on 32-bit ones).
// 3: the confidence model is a typed table (Map.confidence_model), checked at
// open, instead of two float blobs.
// 4: descriptors from vloc's own SIFT, whose pyramid starts at the working
// image (OpenCV's doubles it first), and CreationInfo.feature_extractor says
// which SIFT a map was built with. Schema 3's OpenCV descriptors would not
// match vloc's queries, so those maps get "rebuild".
// 5: the large sections are also hashed in blocks (Map.blocks), checked when
// first used, so open reads a few pages whatever the map's size. Schema 4's
// maps still open, with every section checked at open; the Meta checksum of 5
// leaves out the block hashes' data, so a schema-4 reader must refuse 5's maps.
constexpr uint32_t kSchemaVersion = 5;
constexpr uint32_t kOldestSchemaVersion = 4;
constexpr uint32_t kMapHeaderSize = 32;
constexpr uint8_t kMaxFeatureExtractor = 1;  // SiftImpl::kOpenCv

struct MapHeader {
  char magic[8];
  uint32_t schema_version;
  uint32_t header_size;
  uint64_t payload_size;
  uint64_t header_hash;
};
static_assert(sizeof(MapHeader) == kMapHeaderSize, "header layout");

// Keypoint encoding inside a per-image block (see keypoint_block.h).
constexpr float kKeypointCoordScale = 8.0f;     // int16 in 1/8 pixel
constexpr float kKeypointCoordLimit = 4095.0f;  // |x|, |y| must stay below this
constexpr float kKeypointSizeCodeScale = 16.0f; // uint8 = round(16 * log2(size))
constexpr uint32_t kNoPoint = 0xFFFFFFFFu;

}  // namespace vloc

#endif  // VLOC_MAP_MAP_FORMAT_H_
