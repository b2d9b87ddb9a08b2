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
