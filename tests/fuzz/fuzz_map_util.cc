// FixMapChecksums (fuzz_util.h), apart from the other helpers so that a
// harness that never touches a map (the text readers) links none of the map
// writer: a fuzzer's speed falls with the size of its coverage map.
#include <flatbuffers/flatbuffers.h>

#include "fuzz_util.h"
#include "map/map_format.h"
#include "map/sections.h"
#include "map/vloc_map_generated.h"
#include "mapping/map_writer.h"

namespace vloc {
namespace fuzz {

bool FixMapChecksums(uint8_t* file, size_t size) {
  if (size < kMapHeaderSize) return false;
  uint8_t* payload = file + kMapHeaderSize;
  const size_t payload_size = size - kMapHeaderSize;
  if (payload_size > FLATBUFFERS_MAX_BUFFER_SIZE || !fb::MapBufferHasIdentifier(payload)) return false;
  flatbuffers::Verifier verifier(payload, payload_size, 64, 1000000);
  if (!fb::VerifyMapBuffer(verifier)) return false;
  const fb::Map* root = fb::GetMap(payload);
  if (root->checksums() == nullptr ||
      root->checksums()->size() != EnumerateSections(root).size() + 1) {
    return false;
  }
  SealMapFile(file, size);
  return true;
}

}  // namespace fuzz
}  // namespace vloc
