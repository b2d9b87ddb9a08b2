// Serialises a MapData to a .vloc file (atomically) or to bytes.
#ifndef VLOC_MAPPING_MAP_WRITER_H_
#define VLOC_MAPPING_MAP_WRITER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "map/map_data.h"

namespace vloc {

struct MapWriteStats {
  uint64_t file_bytes = 0;
  uint64_t descriptor_bytes = 0;
  uint64_t keypoint_raw_bytes = 0;         // before zstd
  uint64_t keypoint_compressed_bytes = 0;  // after
  uint64_t index_bytes = 0;
  uint64_t points_bytes = 0;
};

// A map file in memory: one allocation (16-byte aligned, as operator new
// gives; MapView needs 8), never zeroed.
struct MapBytes {
  std::unique_ptr<uint8_t[]> data;
  size_t size = 0;
};

// Returns the complete file contents (header + FlatBuffer). Throws vloc::Error
// on data that cannot be stored (e.g. a keypoint out of range).
std::vector<uint8_t> SerializeMap(const MapData& map, MapWriteStats* stats = nullptr);

// The same bytes, for a map too big to hold twice: `map` is emptied as it is
// serialised (each image's keypoints once compressed, its descriptors once
// copied, the index once copied), so the peak is about the larger of the two
// instead of their sum. Throws like SerializeMap, leaving `map` partly freed.
MapBytes SerializeMapFile(MapData&& map, MapWriteStats* stats = nullptr);

// Writes the block hashes, the section checksums, the Meta checksum and the
// preamble of a map file of `size` bytes whose payload (a verified Map
// FlatBuffer with a checksum vector of one entry per section plus Meta) is in
// place after the preamble; a payload without that checksum vector is left
// as it is. SerializeMap ends with it; the fuzz harness re-seals mutated maps.
void SealMapFile(uint8_t* file, size_t size);

// A valid confidence model of this library's shape (feature set, weight
// counts) whose weights are all zero: a map serialised with it has a slot that
// PatchConfidenceModel fills in place once calibration has run on the file.
ConfidenceModel ConfidenceModelSlot();

// Replaces, in place, the confidence model of the sealed map file `file` (a
// map serialised with a model of the same shape: ConfidenceModelSlot or any
// calibrated one) by `model`, and seals the file again. The bytes are those
// SerializeMap gives for the map with `model`. kInvalidArgument when the file
// has no model of that shape, or `model` is not one this library can use;
// the file is then unchanged.
Status PatchConfidenceModel(uint8_t* file, size_t size, const ConfidenceModel& model);

// Writes via a temporary file, fsync and rename: never a half-written map.
Status WriteMap(const MapData& map, const std::string& path, MapWriteStats* stats = nullptr);

}  // namespace vloc

#endif  // VLOC_MAPPING_MAP_WRITER_H_
