// Shared helpers of the text readers (kapture.cc, trajectory_input.cc).
#include "mapping/text_fields.h"
#include "vloc/vloc.h"  // vloc_status codes of the platform readers

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace vloc {
namespace text_fields {

namespace fs = std::filesystem;

// Makes a field printable on one line in an error message.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s.substr(0, 80)) {
    const unsigned char u = static_cast<unsigned char>(c);
    out += (u < 0x20 || u == 0x7f) ? '?' : c;
  }
  if (s.size() > 80) out += "...";
  return out + "'";
}

Status MakeError(StatusCode code, const std::string& message) {
  Status s;
  s.code = code;
  s.message = message;
  // One line, whatever went into it.
  std::replace(s.message.begin(), s.message.end(), '\n', ' ');
  std::replace(s.message.begin(), s.message.end(), '\r', ' ');
  return s;
}

// A "file:line: " prefix for messages.
std::string Where(const std::string& file, int line) {
  return file + ":" + std::to_string(line) + ": ";
}

bool FileExists(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(path), ec);
}

std::string Join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  return (fs::path(a) / fs::path(b)).string();
}

// Reads the file's lines, with '\r' and a leading UTF-8 BOM removed. Blank lines
// are kept (the COLMAP reader needs them); `skip_blank_and_comments` drops blank
// lines and lines whose first non-space character is '#'.
Status ReadLines(const std::string& path, bool skip_blank_and_comments, std::vector<Line>* lines) {
  std::string error;
  const vloc_status code = kapture::ReadTextLines(path, skip_blank_and_comments, lines, &error);
  return code == VLOC_OK ? Status::Ok() : MakeError(StatusCode(code), error);
}

std::vector<std::string> SplitCommas(const std::string& text) { return kapture::SplitFields(text); }

// COLMAP fields: separated by runs of white space.
std::vector<std::string> SplitSpaces(const std::string& text) {
  std::vector<std::string> fields;
  std::istringstream ss(text);
  std::string field;
  while (ss >> field) fields.push_back(field);
  return fields;
}

// Parses a finite double; on failure `error` says why (without location).
bool ParseDouble(const std::string& field, double* value, std::string* error) {
  if (field.empty()) {
    *error = "empty field where a number was expected";
    return false;
  }
  const char* begin = field.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || end != begin + field.size() || std::isspace(static_cast<unsigned char>(*begin))) {
    *error = "cannot parse " + Quote(field) + " as a number";
    return false;
  }
  if (std::isnan(v)) {
    *error = "value " + Quote(field) + " is NaN";
    return false;
  }
  if (std::isinf(v) || (errno == ERANGE && std::fabs(v) > 1.0)) {
    *error = "value " + Quote(field) + " is infinite or out of range";
    return false;
  }
  *value = v;
  return true;
}

bool ParseInt64(const std::string& field, int64_t* value, std::string* error) {
  if (field.empty()) {
    *error = "empty field where an integer was expected";
    return false;
  }
  const char* begin = field.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(begin, &end, 10);
  if (end == begin || end != begin + field.size() || std::isspace(static_cast<unsigned char>(*begin))) {
    *error = "cannot parse " + Quote(field) + " as an integer";
    return false;
  }
  if (errno == ERANGE) {
    *error = "integer " + Quote(field) + " is out of range";
    return false;
  }
  *value = static_cast<int64_t>(v);
  return true;
}

bool ParseDimension(const std::string& field, uint32_t* value, std::string* error) {
  int64_t v = 0;
  if (!ParseInt64(field, &v, error)) return false;
  if (v <= 0 || v > 1000000) {
    *error = "image size " + Quote(field) + " must be a positive integer";
    return false;
  }
  *value = static_cast<uint32_t>(v);
  return true;
}

// Parses `n` doubles from fields[first ...]; errors name the field's column.
bool ParseDoubles(const std::vector<std::string>& fields, size_t first, size_t n,
                  std::vector<double>* out, std::string* error) {
  out->resize(n);
  for (size_t i = 0; i < n; ++i) {
    if (!ParseDouble(fields[first + i], &(*out)[i], error)) {
      *error = "field " + std::to_string(first + i + 1) + ": " + *error;
      return false;
    }
  }
  return true;
}

// q = (qw, qx, qy, qz), t; a zero quaternion is an error.
bool MakePose(const std::vector<double>& v, Pose* pose, std::string* error) {
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (!(norm > 1e-12)) {
    *error = "quaternion (qw, qx, qy, qz) has zero norm";
    return false;
  }
  *pose = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
  return true;
}

}  // namespace text_fields
}  // namespace vloc
