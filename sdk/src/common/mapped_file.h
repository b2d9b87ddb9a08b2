// A file memory-mapped read-only for the lifetime of the object.
#ifndef VLOC_COMMON_MAPPED_FILE_H_
#define VLOC_COMMON_MAPPED_FILE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"

namespace vloc {

class MappedFile {
 public:
  MappedFile() = default;
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  // Maps `path`; on failure returns StatusCode::kIo with the reason.
  Status Open(const std::string& path);
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace vloc

#endif  // VLOC_COMMON_MAPPED_FILE_H_
