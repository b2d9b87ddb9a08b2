// The library's status: a code and a message a user can act on. Library code
// returns Status; it does not throw (an exception is a bug, or std::bad_alloc,
// which the C layer in capi/ catches). The core does not include vloc/vloc.h:
// capi/ maps StatusCode to vloc_status, and pins the values with static_asserts.
#ifndef VLOC_COMMON_STATUS_H_
#define VLOC_COMMON_STATUS_H_

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace vloc {

// Mirrors vloc_status value for value (the C API's codes are pinned: never
// renumbered, only appended), so the C layer can convert by value.
enum class StatusCode : uint32_t {
  kOk = 0,
  kNotLocalised = 1,
  kInvalidArgument = 2,
  kIo = 3,
  kOutOfMemory = 4,
  kMapBadIdentifier = 5,
  kMapUnsupportedVersion = 6,
  kMapTruncated = 7,
  kMapCorrupt = 8,
  kMapChecksum = 9,
  kUnsupported = 10,
  kInternal = 11,
};

struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;

  Status() = default;
  Status(StatusCode c, std::string m) : code(c), message(std::move(m)) {}
  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
};

// For programs only (vloc-map, calibration's worker threads): an exception that
// carries a Status to the program's boundary, where main() reports it. Library
// code returns Status instead.
class Error : public std::runtime_error {
 public:
  Error(StatusCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  StatusCode code() const { return code_; }

 private:
  StatusCode code_;
};

}  // namespace vloc

#endif  // VLOC_COMMON_STATUS_H_
