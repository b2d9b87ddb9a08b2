// The checksummed sections of a map payload, enumerated once for the writer
// (which computes the checksums) and the reader (which checks them).
#ifndef VLOC_MAP_SECTIONS_H_
#define VLOC_MAP_SECTIONS_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vloc {
namespace fb {
struct Map;
}

struct SectionRange {
  uint8_t section;     // vloc.fb.Section
  const uint8_t* data; // vector data, inside the payload
  size_t bytes;
};

// The data ranges of every section present in a verified `root` (vectors only;
// not Meta).
std::vector<SectionRange> EnumerateSections(const fb::Map* root);

// The Meta checksum: XXH3 over every payload byte not inside `sections` nor the
// checksum vector's own data, in file order.
uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size, const fb::Map* root,
                      const std::vector<SectionRange>& sections);

}  // namespace vloc

#endif  // VLOC_MAP_SECTIONS_H_
