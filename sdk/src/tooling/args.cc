#include "tooling/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace vloc {

Args::Args(int argc, char** argv, int first, const std::set<std::string>& valued,
           const std::set<std::string>& switches) {
  for (int i = first; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    if (switches.count(a)) {
      switches_set_.insert(a);
    } else if (valued.count(a)) {
      if (i + 1 >= argc) {
        error_ = a + " needs a value";
        return;
      }
      values_[a] = argv[++i];
    } else {
      error_ = "unknown option " + a;
      return;
    }
  }
}

bool Args::Has(const std::string& flag) const {
  return values_.count(flag) || switches_set_.count(flag);
}

std::string Args::Get(const std::string& flag, const std::string& fallback) const {
  auto it = values_.find(flag);
  return it == values_.end() ? fallback : it->second;
}

unsigned long Args::GetUint(const std::string& flag, unsigned long fallback) {
  auto it = values_.find(flag);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const unsigned long v = std::strtoul(it->second.c_str(), &end, 10);
  if (errno || end == it->second.c_str() || *end || it->second[0] == '-') {
    error_ = flag + " takes a non-negative whole number, not '" + it->second + "'";
    return fallback;
  }
  return v;
}

double Args::GetDouble(const std::string& flag, double fallback) {
  auto it = values_.find(flag);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end || !std::isfinite(v)) {
    error_ = flag + " takes a number, not '" + it->second + "'";
    return fallback;
  }
  return v;
}

bool Args::GetVec3(const std::string& flag, double out[3]) {
  auto it = values_.find(flag);
  if (it == values_.end()) return false;
  const char* s = it->second.c_str();
  for (int k = 0; k < 3; ++k) {
    char* end = nullptr;
    out[k] = std::strtod(s, &end);
    if (end == s || !std::isfinite(out[k])) {
      error_ = flag + " takes x,y,z, not '" + it->second + "'";
      return false;
    }
    s = end;
    if (k < 2) {
      if (*s != ',') {
        error_ = flag + " takes x,y,z, not '" + it->second + "'";
        return false;
      }
      ++s;
    }
  }
  if (*s) {
    error_ = flag + " takes x,y,z, not '" + it->second + "'";
    return false;
  }
  return true;
}

}  // namespace vloc
