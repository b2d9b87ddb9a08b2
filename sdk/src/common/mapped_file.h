// A file memory-mapped read-only for the lifetime of the object, or read into
// memory (an 8-byte-aligned heap copy) when the caller cannot promise that the
// file is never truncated or overwritten in place while it is open.
#ifndef VLOC_COMMON_MAPPED_FILE_H_
#define VLOC_COMMON_MAPPED_FILE_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/status.h"

namespace vloc {

class MappedFile {
 public:
  MappedFile() = default;
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  // Maps `path` (copy = false) or reads it into memory (copy = true); on
  // failure returns StatusCode::kIo with the reason. Only a regular file is
  // opened: a FIFO or a device is refused without blocking.
  Status Open(const std::string& path, bool copy = false);
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  // A hint for a mapped file (no-op for a copy): true while its reads are a few
  // scattered pages, as when a map opens, so that a page fault reads that page
  // and not the kernel's readahead window around it; false restores the
  // default.
  void AdviseScattered(bool scattered) const;

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  std::unique_ptr<uint64_t[]> copy_;  // the contents when read, not mapped
};

}  // namespace vloc

#endif  // VLOC_COMMON_MAPPED_FILE_H_
