// Internal error type. C++ code throws vloc::Error; the C layer (capi/) catches
// every exception and turns it into a vloc_status plus message.
#ifndef VLOC_COMMON_STATUS_H_
#define VLOC_COMMON_STATUS_H_

#include <stdexcept>
#include <string>

#include "vloc/vloc.h"

namespace vloc {

class Error : public std::runtime_error {
 public:
  Error(vloc_status code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  vloc_status code() const { return code_; }

 private:
  vloc_status code_;
};

// A status with its message, for functions that report rather than throw.
struct Status {
  vloc_status code = VLOC_OK;
  std::string message;
  bool ok() const { return code == VLOC_OK; }
  static Status Ok() { return {}; }
};

}  // namespace vloc

#endif  // VLOC_COMMON_STATUS_H_
