// Section checksums: XXH3-64 (xxHash, header-only). Fast enough (>10 GB/s) that
// checking every section at open costs milliseconds per hundred megabytes.
#ifndef VLOC_COMMON_HASH_H_
#define VLOC_COMMON_HASH_H_

#include <cstddef>
#include <cstdint>

namespace vloc {

uint64_t Hash64(const void* data, size_t size);

}  // namespace vloc

#endif  // VLOC_COMMON_HASH_H_
