// Section and block checksums: XXH3-64 (xxHash, header-only). Fast enough
// (>10 GB/s) that checking a 16 KiB block on its first use is cheap beside
// reading it, and vloc-map verify costs milliseconds per hundred megabytes.
#ifndef VLOC_COMMON_HASH_H_
#define VLOC_COMMON_HASH_H_

#include <cstddef>
#include <cstdint>

namespace vloc {

uint64_t Hash64(const void* data, size_t size);

// Streaming XXH3-64 of several pieces: the same value as Hash64 of their concatenation.
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;
  void Update(const void* data, size_t size);
  uint64_t Digest() const;

 private:
  void* state_;
};

}  // namespace vloc

#endif  // VLOC_COMMON_HASH_H_
