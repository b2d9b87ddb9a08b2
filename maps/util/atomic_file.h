// Atomic file replacement: write a temporary file beside the target, fsync it,
// rename it over the target, fsync the directory. A crash leaves either the old
// file or the new one, never half of one.
#ifndef VLOC_UTIL_ATOMIC_FILE_H_
#define VLOC_UTIL_ATOMIC_FILE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"

namespace vloc {

// Writes the concatenation of `parts` (pointer, size pairs) to `path` atomically.
struct ByteSpan {
  const void* data;
  size_t size;
};
Status WriteFileAtomic(const std::string& path, const ByteSpan* parts, size_t num_parts);

}  // namespace vloc

#endif  // VLOC_UTIL_ATOMIC_FILE_H_
