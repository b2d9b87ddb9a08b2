#include "tool_main.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include "vloc/vloc.h"

namespace vloc {
namespace tools {
namespace {

std::string g_program = "vloc";

}  // namespace

void ConfigureApp(CLI::App* app) {
  g_program = app->get_name();
  app->set_version_flag("--version", std::to_string(VLOC_VERSION_MAJOR) + "." +
                                         std::to_string(VLOC_VERSION_MINOR) + "." +
                                         std::to_string(VLOC_VERSION_PATCH));
  app->footer("Exit codes: 0 success, 1 failure (the message says what), 2 usage.");
  app->option_defaults()->always_capture_default();
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", g_program.c_str(), message.c_str());
  return kExitFailure;
}

int RunMain(CLI::App* app, int argc, char** argv, const std::function<int()>& run) {
  g_program = app->get_name();
  // A word where a command is expected: say which commands there are (CLI11
  // would only say that one is required).
  const auto subcommands = app->get_subcommands([](const CLI::App*) { return true; });
  if (!subcommands.empty() && argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* c : subcommands) {
      known = known || c->check_name(argv[1]);
      names += (names.empty() ? "" : ", ") + c->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "%s: unknown command '%s' (commands: %s; see --help)\n",
                   g_program.c_str(), argv[1], names.c_str());
      return kExitUsage;
    }
  }
  try {
    app->parse(argc, argv);
  } catch (const CLI::Success& e) {  // -h/--help, --version
    return app->exit(e) == 0 ? kExitSuccess : kExitUsage;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", g_program.c_str(),
                 e.what());
    return kExitUsage;
  }
  try {
    return run();
  } catch (const ToolError& e) {
    return Fail(e.what());
  } catch (const std::exception& e) {
    return Fail(std::string("internal error: ") + e.what());
  }
}

bool ParseVec3(const std::string& text, double out[3]) {
  const char* s = text.c_str();
  for (int k = 0; k < 3; ++k) {
    char* end = nullptr;
    out[k] = std::strtod(s, &end);
    if (end == s || !std::isfinite(out[k])) return false;
    s = end;
    if (k < 2) {
      if (*s != ',') return false;
      ++s;
    }
  }
  return *s == '\0';
}

const CLI::Validator kVec3(
    [](std::string& value) -> std::string {
      double v[3];
      return ParseVec3(value, v) ? std::string() : "takes x,y,z (three finite numbers), not '" + value + "'";
    },
    "X,Y,Z");

CLI::Validator IntRange(int64_t lo, int64_t hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& value) -> std::string {
        const char* s = value.c_str();
        while (*s == ' ') ++s;
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(s, &end, 10);
        const bool number = end != s && *end == '\0' && errno != ERANGE;
        if (!number || v < lo || v > hi) {
          return "value " + value + " not in range " + range + " (a whole number)";
        }
        value = std::to_string(v);
        return std::string();
      },
      "INT in " + range);
}

namespace {
// The whole of `value` (after leading spaces) as a real number; NaN and
// infinity parse, for the caller's range check to refuse.
bool ParseReal(const std::string& value, double* v) {
  const char* s = value.c_str();
  while (*s == ' ') ++s;
  char* end = nullptr;
  *v = std::strtod(s, &end);
  return end != s && *end == '\0';
}

CLI::Validator FiniteReal(bool zero_ok) {
  return CLI::Validator(
      [zero_ok](std::string& value) -> std::string {
        double v;
        if (!ParseReal(value, &v) || !std::isfinite(v) || v < 0 || (v == 0 && !zero_ok)) {
          return "value " + value + " is not a finite number " + (zero_ok ? ">= 0" : "> 0");
        }
        return std::string();
      },
      zero_ok ? "FLOAT >= 0" : "FLOAT > 0");
}
}  // namespace

CLI::Validator RealRange(double lo, double hi) {
  std::ostringstream r;
  r << "[" << lo << ", " << hi << "]";
  const std::string range = r.str();
  return CLI::Validator(
      [lo, hi, range](std::string& value) -> std::string {
        double v;
        if (!ParseReal(value, &v) || !(v >= lo && v <= hi)) return "value " + value + " not in range " + range;
        return std::string();
      },
      "FLOAT in " + range);
}

CLI::Validator PositiveReal() { return FiniteReal(false); }
CLI::Validator NonNegativeReal() { return FiniteReal(true); }

CLI::Option* AddSiftImplOption(CLI::App* app, SiftImpl* impl, const std::string& what) {
  // A string option: SiftImpl's uint8_t would print as a character in CLI11's messages.
  return app
      ->add_option_function<std::string>(
          "--sift",
          [impl](const std::string& v) {
            std::string lower = v;
            for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
            *impl = lower == "opencv" ? SiftImpl::kOpenCv : SiftImpl::kVloc;
          },
          what + ": vloc (features/vloc_sift) or opencv (cv::SIFT)")
      ->check(CLI::IsMember({"vloc", "opencv"}, CLI::ignore_case))
      ->default_str(SiftImplName(*impl));
}

const char* SiftImplName(SiftImpl impl) { return impl == SiftImpl::kOpenCv ? "opencv" : "vloc"; }

const char* PathName(uint32_t path) {
  switch (path) {
    case VLOC_PATH_GLOBAL:
      return "global";
    case VLOC_PATH_PRIOR:
      return "prior";
    case VLOC_PATH_PRIOR_THEN_GLOBAL:
      return "prior+global";
    default:
      return "none";
  }
}

const char* TrackStateName(uint32_t state) {
  switch (state) {
    case VLOC_TRACK_TRACKING:
      return "tracking";
    case VLOC_TRACK_RELOCALISED:
      return "relocalised";
    case VLOC_TRACK_PREDICTED:
      return "predicted";
    default:
      return "lost";
  }
}

const char* FixUseName(uint32_t fix) {
  return fix == VLOC_FIX_FUSED ? "fused" : fix == VLOC_FIX_REJECTED ? "rejected" : "none";
}

}  // namespace tools
}  // namespace vloc
