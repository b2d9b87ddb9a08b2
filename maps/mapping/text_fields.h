// Helpers shared by the text readers of map making (kapture.cc for kapture and
// COLMAP, trajectory_input.cc for TUM and KITTI): fields, numbers and one-line
// error messages of the form "<file>:<line>: <what is wrong>; <what to do>".
#ifndef VLOC_MAPPING_TEXT_FIELDS_H_
#define VLOC_MAPPING_TEXT_FIELDS_H_

#include <cstdint>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "common/pose.h"
#include "common/status.h"
#include "platform/kapture_text.h"

namespace vloc {
namespace text_fields {

using Line = kapture::TextLine;  // 1-based line number and text

// A field made printable on one line in an error message, quoted.
std::string Quote(const std::string& s);
// A status whose message is one line, whatever went into it.
Status MakeError(StatusCode code, const std::string& message);
// A "file:line: " prefix for messages.
std::string Where(const std::string& file, int line);
bool FileExists(const std::string& path);
std::string Join(const std::string& a, const std::string& b);

// Reads the file's lines, with '\r' and a leading UTF-8 BOM removed. Blank lines
// are kept (the COLMAP reader needs them); `skip_blank_and_comments` drops blank
// lines and lines whose first non-space character is '#'.
Status ReadLines(const std::string& path, bool skip_blank_and_comments, std::vector<Line>* lines);
// Kapture fields: comma separated. COLMAP, TUM and KITTI fields: runs of white space.
std::vector<std::string> SplitCommas(const std::string& text);
std::vector<std::string> SplitSpaces(const std::string& text);

// Parsers of one field; on failure `error` says why (without location).
bool ParseDouble(const std::string& field, double* value, std::string* error);  // finite
bool ParseInt64(const std::string& field, int64_t* value, std::string* error);
bool ParseDimension(const std::string& field, uint32_t* value, std::string* error);  // image size
// `n` doubles from fields[first ...]; errors name the field's column.
bool ParseDoubles(const std::vector<std::string>& fields, size_t first, size_t n,
                  std::vector<double>* out, std::string* error);
// v = (qw, qx, qy, qz, tx, ty, tz); a zero quaternion is an error.
bool MakePose(const std::vector<double>& v, Pose* pose, std::string* error);

// Runs `f` (returning Status); exceptions become kOutOfMemory or kInternal
// statuses naming `what`, so that nothing throws out of a reader.
template <typename F>
Status Guarded(const char* what, F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return MakeError(StatusCode::kOutOfMemory, std::string(what) + ": out of memory");
  } catch (const std::exception& e) {
    return MakeError(StatusCode::kInternal, std::string(what) + ": unexpected error (" + e.what() +
                                              "); please report it");
  } catch (...) {
    return MakeError(StatusCode::kInternal, std::string(what) + ": unexpected error; please report it");
  }
}

}  // namespace text_fields
}  // namespace vloc

#endif  // VLOC_MAPPING_TEXT_FIELDS_H_
