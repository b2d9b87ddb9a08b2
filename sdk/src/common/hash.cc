#include "common/hash.h"

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace vloc {

uint64_t Hash64(const void* data, size_t size) { return XXH3_64bits(data, size); }

}  // namespace vloc
