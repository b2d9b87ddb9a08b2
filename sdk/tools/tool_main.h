// The one `main` of every vloc program (vloc-map, vloc-localize, vloc-eval,
// vloc-sim): CLI11 parsing, --version, and the documented exit codes:
//   0  success
//   1  failure (bad input data, I/O, a query that errored; the message says what)
//   2  usage (an unknown option, a missing or malformed argument)
// An exception that reaches it is reported as "PROGRAM: internal error: ..."
// with exit 1, so no program dies with an uncaught exception.
#ifndef VLOC_TOOLS_TOOL_MAIN_H_
#define VLOC_TOOLS_TOOL_MAIN_H_

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "features/sift.h"

namespace vloc {
namespace tools {

constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// A failure a program reports and exits 1 on: throw it from anywhere below
// RunMain, e.g. throw ToolError("cannot write " + path).
class ToolError : public std::runtime_error {
 public:
  explicit ToolError(const std::string& message) : std::runtime_error(message) {}
};

// Sets `app` up the vloc way: --version, --opt=value accepted, the exit-code
// table in the footer. Call before adding options.
void ConfigureApp(CLI::App* app);

// Parses argv into `app`, then runs `run` and returns its exit code: 0 for
// -h/--help and --version, 2 for a usage error (printed with a pointer to
// --help), 1 for a ToolError or any other exception (printed on one line).
int RunMain(CLI::App* app, int argc, char** argv, const std::function<int()>& run);

// Prints "PROGRAM: message" on stderr and returns kExitFailure (PROGRAM is the
// name RunMain's app was given).
int Fail(const std::string& message);

// CLI11 validators for the vloc options: "x,y,z" with finite numbers.
bool ParseVec3(const std::string& text, double out[3]);
extern const CLI::Validator kVec3;

// A whole number in [lo, hi], parsed as a 64-bit decimal (so 4294967296 or -1
// is out of range instead of wrapping in an unsigned option); the message gives
// the allowed range. It rewrites the value in plain decimal, so CLI11's own
// conversion (which would read 010 as octal) sees the number checked.
CLI::Validator IntRange(int64_t lo, int64_t hi);

// A finite real number in [lo, hi]. CLI::Range lets "nan" through (every
// comparison with NaN is false); this does not. The message gives the range.
CLI::Validator RealRange(double lo, double hi);
// A finite real number > 0, or >= 0: CLI::PositiveNumber and
// CLI::NonNegativeNumber without NaN and infinity.
CLI::Validator PositiveReal();
CLI::Validator NonNegativeReal();

// add_option(name, *value, help)->check(IntRange(lo, hi)) for any integer type.
template <typename T>
CLI::Option* AddCountOption(CLI::App* app, const std::string& name, T* value, int64_t lo,
                            int64_t hi, const std::string& help) {
  return app->add_option(name, *value, help)->check(IntRange(lo, hi));
}

// Text for JSON output: nlohmann's dump with invalid UTF-8 (an image name
// from a Latin-1 file system) replaced by U+FFFD, never an exception or raw bytes.
template <typename Json>
std::string JsonText(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

// --sift opencv|vloc (features/sift.h's SiftImpl); the default stays what `impl`
// holds. The name of an implementation, for tables.
CLI::Option* AddSiftImplOption(CLI::App* app, SiftImpl* impl, const std::string& what);
const char* SiftImplName(SiftImpl impl);

// The --jsonl spellings of vloc_path, vloc_track_state and vloc_fix_use values
// ("none", "lost", "none" for a value out of range).
const char* PathName(uint32_t path);
const char* TrackStateName(uint32_t state);
const char* FixUseName(uint32_t fix);

}  // namespace tools
}  // namespace vloc

#endif  // VLOC_TOOLS_TOOL_MAIN_H_
