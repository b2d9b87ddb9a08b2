// The checksummed sections of a map payload, enumerated once for the writer
// (which computes the checksums) and the reader (which checks them).
#ifndef VLOC_MAP_SECTIONS_H_
#define VLOC_MAP_SECTIONS_H_

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "common/block_checks.h"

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

// The regions that schema 5 checks by blocks (block_checks.h), in a verified
// `root`, cut into blocks of 1 << block_shift bytes.
BlockLayout BlockLayoutOf(const fb::Map* root, uint32_t block_shift);
// Whether section s (vloc.fb.Section) is one of BlockLayoutOf's regions, which
// schema 5's open leaves to its blocks.
bool IsBlockedSection(uint8_t section);

// The Meta checksum: XXH3 over every payload byte not inside `sections`, the
// checksum vector's own data nor the block hashes' data, in file order.
uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size, const fb::Map* root,
                      const std::vector<SectionRange>& sections);

// The ranges that Meta skips, and Meta over a payload given them: for a writer
// that patches the payload, which must read every table before it writes a
// byte (in a fuzzed file vectors may overlap tables, so a table read after a
// write could follow a pointer the write changed).
std::vector<std::pair<const uint8_t*, size_t>> MetaSkips(const fb::Map* root,
                                                         const std::vector<SectionRange>& sections);
uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size,
                      std::vector<std::pair<const uint8_t*, size_t>> skip);

}  // namespace vloc

#endif  // VLOC_MAP_SECTIONS_H_
