// The library's status: a code and a message a user can act on. Library code
// returns Status; it does not throw (an exception is a bug, or std::bad_alloc,
// which the C layer in capi/ catches). The core does not include vloc/vloc.h:
// capi/ maps StatusCode to vloc_status, and pins the values with static_asserts.
#ifndef VLOC_COMMON_STATUS_H_
#define VLOC_COMMON_STATUS_H_

#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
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

namespace status_internal {
// Another enum whose values mirror StatusCode (vloc_status).
template <typename E>
constexpr bool kMirrorsStatusCode = std::is_enum_v<E> && !std::is_same_v<E, StatusCode>;
}  // namespace status_internal

struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;

  Status() = default;
  Status(StatusCode c, std::string m) : code(c), message(std::move(m)) {}
  // Transitional: code outside the core that still speaks vloc_status
  // (platform/, the programs and their tests) builds unchanged until it moves
  // to StatusCode or to its own status type. Same values, see StatusCode.
  template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
  Status(E c, std::string m) : code(static_cast<StatusCode>(c)), message(std::move(m)) {}

  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
};

// Transitional, as above: `st.code == VLOC_ERROR_IO` outside the core.
template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
constexpr bool operator==(StatusCode a, E b) { return uint32_t(a) == uint32_t(b); }
template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
constexpr bool operator==(E a, StatusCode b) { return uint32_t(a) == uint32_t(b); }
template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
constexpr bool operator!=(StatusCode a, E b) { return !(a == b); }
template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
constexpr bool operator!=(E a, StatusCode b) { return !(a == b); }

// For programs only (vloc-map, calibration's worker threads): an exception that
// carries a Status to the program's boundary, where main() reports it. Library
// code returns Status instead.
class Error : public std::runtime_error {
 public:
  Error(StatusCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  template <typename E, std::enable_if_t<status_internal::kMirrorsStatusCode<E>, int> = 0>
  Error(E code, const std::string& message)
      : std::runtime_error(message), code_(static_cast<StatusCode>(code)) {}
  StatusCode code() const { return code_; }

 private:
  StatusCode code_;
};

}  // namespace vloc

#endif  // VLOC_COMMON_STATUS_H_
