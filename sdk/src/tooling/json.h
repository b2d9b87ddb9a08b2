// The few JSON writers the tools and samples share (they print JSON lines).
#ifndef VLOC_TOOLING_JSON_H_
#define VLOC_TOOLING_JSON_H_

#include <cmath>
#include <cstdio>
#include <string>

namespace vloc {

// A quoted JSON string with ", \ and control characters escaped.
inline std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (u < 0x20) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\u%04x", u);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

// A number, or null when it is not finite (JSON has no NaN).
inline std::string JsonNumber(double v, const char* fmt = "%.9g") {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

}  // namespace vloc

#endif  // VLOC_TOOLING_JSON_H_
