#include "eval_sequence.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>

#include "mapping/api_glue.h"
#include "tool_main.h"

namespace vloc {

using Json = nlohmann::ordered_json;
using tools::ToolError;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double h = (v.size() - 1) * q;
  const size_t i = size_t(std::floor(h));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (h - double(i)) * (v[i + 1] - v[i]);
}

namespace {

// The thresholds the sequence report gives, as (m, deg); the first is the one
// recovery, the per-kind rows and "within" in the text mean.
constexpr double kThresholds[3][2] = {{0.25, 2}, {0.5, 5}, {5, 10}};
const char* const kThresholdKeys[3] = {"0.25m,2deg", "0.5m,5deg", "5m,10deg"};
// A consecutive pair of true centres farther apart than this is a kidnap.
constexpr double kKidnapJumpM = 1.0;
// Tracking frames farther off than this are counted as wrong answers.
constexpr double kWrongM = 0.5;

// States a frame can have. "localised" and "lost" are given to frame-by-frame
// runs (no "state" field); "no_line" to a frame --jsonl has no line for.
const char* const kStates[] = {"tracking", "relocalised", "predicted", "localised", "lost", "no_line"};
const char* const kPaths[] = {"prior", "global", "prior+global", "none"};
const char* const kFixes[] = {"fused", "rejected", "none"};

template <size_t N>
bool OneOf(const std::string& s, const char* const (&list)[N]) {
  return std::find_if(std::begin(list), std::end(list), [&](const char* x) { return s == x; }) !=
         std::end(list);
}

std::string Basename(const std::string& p) {
  const size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

double Round(double v, double scale) { return std::round(v * scale) / scale; }
Json Num(double v, double scale) { return std::isfinite(v) ? Json(Round(v, scale)) : Json(nullptr); }

struct Frame {
  const PosedImage* gt = nullptr;
  bool has_pose = false;
  Pose est;
  double err_m = std::numeric_limits<double>::infinity(), err_deg = 180.0;
  bool has_line = false;
  std::string state, path, fix, kind;
  double total_ms = std::numeric_limits<double>::quiet_NaN();
  bool Within(int k) const { return err_m <= kThresholds[k][0] && err_deg <= kThresholds[k][1]; }
};

// Frame names as the ground truth has them, and their basenames where those
// are unique (vloc-eval accepts either in --est).
class NameIndex {
 public:
  explicit NameIndex(const std::vector<Frame>& frames) {
    std::map<std::string, int> base_count;
    for (const Frame& f : frames) ++base_count[Basename(f.gt->name)];
    for (size_t i = 0; i < frames.size(); ++i) {
      full_[frames[i].gt->name] = i;
      const std::string b = Basename(frames[i].gt->name);
      if (base_count[b] == 1) base_[b] = i;
    }
  }
  // The frame `name` is, or -1.
  long Find(const std::string& name) const {
    auto it = full_.find(name);
    if (it != full_.end()) return long(it->second);
    it = base_.find(name);
    return it != base_.end() ? long(it->second) : -1;
  }

 private:
  std::map<std::string, size_t> full_, base_;
};

void ReadJsonl(const std::string& path, const NameIndex& index, std::vector<Frame>* frames) {
  std::ifstream in(path);
  if (!in || IsDirectory(path)) {
    throw ToolError("cannot read --jsonl " + path + " (give vloc-localize's --jsonl file)");
  }
  std::string line;
  int lineno = 0;
  size_t used = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (Trim(line).empty()) continue;
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      throw ToolError(where + "not a JSON object (expected vloc-localize --jsonl lines)");
    }
    const auto image = j.find("image");
    if (image == j.end() || !image->is_string()) continue;  // not a frame line
    const long i = index.Find(*image);
    if (i < 0) {
      throw ToolError(where + "frame '" + image->get<std::string>() +
                      "' is not in the ground truth (is --jsonl from another query split?)");
    }
    Frame& f = (*frames)[size_t(i)];
    if (f.has_line) throw ToolError(where + "a second line for frame '" + f.gt->name + "'");
    f.has_line = true;
    ++used;
    const auto ts = j.find("timestamp");
    if (ts != j.end()) {
      if (!ts->is_number_integer() || ts->get<int64_t>() != f.gt->timestamp) {
        throw ToolError(where + "timestamp " + ts->dump() + " of '" + f.gt->name +
                        "' differs from the ground truth's " + std::to_string(f.gt->timestamp));
      }
    }
    auto text = [&](const char* key, std::string* out) {
      const auto it = j.find(key);
      if (it == j.end()) return false;
      if (!it->is_string()) throw ToolError(where + "\"" + key + "\" is not a string");
      *out = it->get<std::string>();
      return true;
    };
    std::string status;
    if (text("state", &f.state)) {
      if (!OneOf(f.state, kStates) || f.state == "no_line" || f.state == "localised") {
        throw ToolError(where + "state '" + f.state +
                        "' is not one of tracking, relocalised, predicted, lost");
      }
    } else if (text("status", &status)) {
      f.state = status == "ok" ? "localised" : "lost";  // a frame-by-frame run
    } else {
      throw ToolError(where + "neither \"state\" nor \"status\"");
    }
    if (text("path", &f.path) && !OneOf(f.path, kPaths)) {
      throw ToolError(where + "path '" + f.path + "' is not one of prior, global, prior+global, none");
    }
    if (text("fix", &f.fix) && !OneOf(f.fix, kFixes)) {
      throw ToolError(where + "fix '" + f.fix + "' is not one of fused, rejected, none");
    }
    const auto times = j.find("times_ms");
    if (times != j.end() && times->is_object()) {
      const auto total = times->find("total");
      if (total != times->end() && total->is_number()) f.total_ms = total->get<double>();
    }
  }
  if (used == 0) throw ToolError("--jsonl " + path + " has no frame lines (\"image\": ...)");
}

// sequence_details.txt, in the split folder beside sensors/, in one of two
// layouts: vloc-sim's, a header line naming whitespace-separated columns
// ("index timestamp kind people mapped_fraction"; frames matched by
// timestamp), or query_details.txt's "timestamp, image_path, kind[, ...]"
// (frames matched by image path).
bool ReadDetails(const std::string& path, const NameIndex& index, std::vector<Frame>* frames) {
  std::ifstream in(path);
  if (!in) return false;
  std::map<int64_t, size_t> by_timestamp;
  for (size_t i = 0; i < frames->size(); ++i) by_timestamp[(*frames)[i].gt->timestamp] = i;
  std::string line;
  int lineno = 0;
  long ts_col = -1, kind_col = -1;  // set by a header line
  while (std::getline(in, line)) {
    ++lineno;
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    std::vector<std::string> fields;
    if (line.find(',') == std::string::npos) {
      std::stringstream ss(line);
      for (std::string x; ss >> x;) fields.push_back(x);
      if (ts_col < 0) {  // the header
        for (size_t k = 0; k < fields.size(); ++k) {
          if (fields[k] == "timestamp") ts_col = long(k);
          if (fields[k] == "kind") kind_col = long(k);
        }
        if (ts_col < 0 || kind_col < 0) {
          throw ToolError(where + "expected a header naming the 'timestamp' and 'kind' columns");
        }
        continue;
      }
      if (long(fields.size()) <= std::max(ts_col, kind_col)) {
        throw ToolError(where + "fewer columns than the header names");
      }
      char* end = nullptr;
      const long long ts = std::strtoll(fields[size_t(ts_col)].c_str(), &end, 10);
      auto it = by_timestamp.find(ts);
      if (*end != '\0' || it == by_timestamp.end()) {
        throw ToolError(where + "timestamp '" + fields[size_t(ts_col)] +
                        "' is not in the ground truth");
      }
      (*frames)[it->second].kind = fields[size_t(kind_col)];
      continue;
    }
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) fields.push_back(Trim(x));
    if (fields.size() < 3 || fields[2].empty()) {
      throw ToolError(where + "expected 'timestamp, image_path, kind'");
    }
    const long i = index.Find(fields[1]);
    if (i < 0) throw ToolError(where + "frame '" + fields[1] + "' is not in the ground truth");
    (*frames)[size_t(i)].kind = fields[2];
  }
  return true;
}

Json Stats(const std::vector<double>& ms) {
  return Json{{"frames", ms.size()}, {"median", Num(Percentile(ms, 0.5), 1e2)},
              {"p95", Num(Percentile(ms, 0.95), 1e2)}};
}

}  // namespace

Json EvaluateSequence(const std::string& split_dir, const ImageDataset& gt,
                      const std::map<std::string, Pose>& est, const std::string& jsonl) {
  // Timestamp order; records order between equal timestamps.
  std::vector<Frame> frames(gt.images.size());
  for (size_t i = 0; i < frames.size(); ++i) frames[i].gt = &gt.images[i];
  std::stable_sort(frames.begin(), frames.end(),
                   [](const Frame& a, const Frame& b) { return a.gt->timestamp < b.gt->timestamp; });
  const NameIndex index(frames);
  for (const auto& [name, pose] : est) {
    const long i = index.Find(name);
    if (i < 0) {
      throw ToolError("--est has a pose for '" + name +
                      "', which is not in the ground truth (is it from another query split?)");
    }
    Frame& f = frames[size_t(i)];
    f.has_pose = true;
    f.est = pose;
    f.err_m = PositionError(pose, f.gt->pose);
    f.err_deg = RotationErrorDeg(pose, f.gt->pose);
  }
  const bool have_jsonl = !jsonl.empty();
  if (have_jsonl) ReadJsonl(jsonl, index, &frames);
  size_t without_line = 0, lost_with_pose = 0, stateful_without_pose = 0;
  for (Frame& f : frames) {
    if (!have_jsonl) f.state = f.has_pose ? "localised" : "lost";
    if (!f.has_line && have_jsonl) {
      f.state = "no_line";
      without_line += 1;
    }
    lost_with_pose += f.state == "lost" && f.has_pose;
    stateful_without_pose += f.state != "lost" && f.state != "no_line" && !f.has_pose;
  }
  if (without_line) {
    std::fprintf(stderr, "vloc-eval: warning: %zu frames have no --jsonl line (state \"no_line\")\n",
                 without_line);
  }
  if (lost_with_pose) {
    std::fprintf(stderr, "vloc-eval: warning: %zu \"lost\" frames have a pose in --est\n",
                 lost_with_pose);
  }
  if (stateful_without_pose) {
    std::fprintf(stderr, "vloc-eval: warning: %zu frames with a pose state have no pose in --est\n",
                 stateful_without_pose);
  }
  const std::string details_path = split_dir + "/sequence_details.txt";
  const bool have_details = ReadDetails(details_path, index, &frames);

  const size_t n = frames.size();
  Json r;
  r["frames"] = n;
  size_t posed = 0;
  std::vector<double> em, ed;
  for (const Frame& f : frames) {
    if (!f.has_pose) continue;
    ++posed;
    em.push_back(f.err_m);
    ed.push_back(f.err_deg);
  }
  r["frames_with_pose"] = posed;
  Json within;
  for (int k = 0; k < 3; ++k) {
    size_t c = 0;
    for (const Frame& f : frames) c += f.Within(k);
    within[kThresholdKeys[k]] = Round(double(c) / double(n), 1e6);
  }
  r["within"] = within;  // share of ALL frames: one without a pose is not within
  r["median_m"] = Num(Percentile(em, 0.5), 1e6);  // over frames with a pose
  r["median_deg"] = Num(Percentile(ed, 0.5), 1e6);

  // Kidnaps: the frames sequence_details.txt calls "kidnap" (a run of them is
  // one kidnap, at its first frame), else the frames the truth jumps to.
  std::vector<size_t> kidnaps;
  if (have_details) {
    for (size_t k = 0; k < n; ++k) {
      if (frames[k].kind == "kidnap" && (k == 0 || frames[k - 1].kind != "kidnap")) kidnaps.push_back(k);
    }
  } else {
    for (size_t k = 1; k < n; ++k) {
      if ((frames[k].gt->pose.Centre() - frames[k - 1].gt->pose.Centre()).norm() > kKidnapJumpM) {
        kidnaps.push_back(k);
      }
    }
  }
  const std::set<size_t> kidnap_set(kidnaps.begin(), kidnaps.end());

  // Jitter: the error of the estimated step between consecutive posed frames.
  std::vector<double> jitter_mm;
  for (size_t k = 1; k < n; ++k) {
    const Frame &a = frames[k - 1], &b = frames[k];
    if (!a.has_pose || !b.has_pose || kidnap_set.count(k)) continue;
    const Eigen::Vector3d de = b.est.Centre() - a.est.Centre();
    const Eigen::Vector3d dt = b.gt->pose.Centre() - a.gt->pose.Centre();
    jitter_mm.push_back(1e3 * (de - dt).norm());
  }
  r["jitter_mm"] = {{"pairs", jitter_mm.size()},
                    {"p50", Num(Percentile(jitter_mm, 0.5), 1e4)},
                    {"p95", Num(Percentile(jitter_mm, 0.95), 1e4)},
                    {"p99", Num(Percentile(jitter_mm, 0.99), 1e4)},
                    {"max", Num(Percentile(jitter_mm, 1.0), 1e4)}};

  // Per state: how many, the worst error of those with a pose, and how many are
  // more than kWrongM off (for "tracking": confident wrong answers).
  Json states = Json::object();
  for (const char* s : kStates) {
    size_t count = 0, with_pose = 0, wrong = 0;
    double worst_m = -1, worst_deg = -1;
    for (const Frame& f : frames) {
      if (f.state != s) continue;
      ++count;
      if (!f.has_pose) continue;
      ++with_pose;
      worst_m = std::max(worst_m, f.err_m);
      worst_deg = std::max(worst_deg, f.err_deg);
      wrong += f.err_m > kWrongM;
    }
    if (count == 0) continue;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    states[s] = {{"frames", count},
                 {"with_pose", with_pose},
                 {"worst_m", Num(with_pose ? worst_m : nan, 1e6)},
                 {"worst_deg", Num(with_pose ? worst_deg : nan, 1e6)},
                 {"over_0.5m", wrong}};
  }
  r["states"] = states;

  // Recovery: frames from the kidnap to the first frame that is within
  // (0.25 m, 2 deg) and claims a fix, looked for up to the next kidnap.
  Json kid = Json::array();
  for (size_t i = 0; i < kidnaps.size(); ++i) {
    const size_t k0 = kidnaps[i], end = i + 1 < kidnaps.size() ? kidnaps[i + 1] : n;
    Json recovery = nullptr;
    for (size_t k = k0; k < end; ++k) {
      const Frame& f = frames[k];
      if (f.has_pose && f.Within(0) &&
          (f.state == "tracking" || f.state == "relocalised" || f.state == "localised")) {
        recovery = k - k0;
        break;
      }
    }
    kid.push_back({{"index", k0},
                   {"image", frames[k0].gt->name},
                   {"timestamp", frames[k0].gt->timestamp},
                   {"recovery_frames", recovery}});  // null: never recovered
  }
  r["kidnap_source"] = have_details ? "sequence_details" : "ground_truth";
  r["kidnaps"] = kid;

  // Time per frame (times_ms.total), by state and by path.
  if (have_jsonl) {
    Json by_state = Json::object(), by_path = Json::object();
    for (const char* s : kStates) {
      std::vector<double> ms;
      for (const Frame& f : frames) {
        if (f.state == s && std::isfinite(f.total_ms)) ms.push_back(f.total_ms);
      }
      if (!ms.empty()) by_state[s] = Stats(ms);
    }
    for (const char* p : kPaths) {
      std::vector<double> ms;
      for (const Frame& f : frames) {
        if (f.path == p && std::isfinite(f.total_ms)) ms.push_back(f.total_ms);
      }
      if (!ms.empty()) by_path[p] = Stats(ms);
    }
    Json fixes = Json::object();
    for (const char* x : kFixes) {
      const size_t c = std::count_if(frames.begin(), frames.end(), [&](const Frame& f) { return f.fix == x; });
      if (c) fixes[x] = c;
    }
    r["time_ms"] = {{"by_state", by_state}, {"by_path", by_path}};
    r["fix"] = fixes;
  }

  if (have_details) {
    std::vector<std::string> kinds;  // in order of first appearance
    for (const Frame& f : frames) {
      if (!f.kind.empty() && std::find(kinds.begin(), kinds.end(), f.kind) == kinds.end()) {
        kinds.push_back(f.kind);
      }
    }
    Json by_kind = Json::object();
    for (const std::string& kind : kinds) {
      size_t c = 0, ok = 0;
      for (const Frame& f : frames) {
        if (f.kind != kind) continue;
        ++c;
        ok += f.Within(0);
      }
      by_kind[kind] = {{"frames", c}, {"0.25m,2deg", Round(double(ok) / double(c), 1e6)}};
    }
    r["kinds"] = by_kind;
  }
  return r;
}

void PrintSequenceReport(const Json& r) {
  auto num = [](const Json& v, const char* fmt) {
    if (v.is_null()) return std::string("-");
    char b[64];
    std::snprintf(b, sizeof(b), fmt, v.get<double>());
    return std::string(b);
  };
  const size_t n = r["frames"];
  std::printf("sequence: %zu frames in timestamp order, %zu with a pose\n", n,
              r["frames_with_pose"].get<size_t>());
  for (int k = 0; k < 3; ++k) {
    char label[32];
    std::snprintf(label, sizeof(label), "(%gm, %gdeg)", kThresholds[k][0], kThresholds[k][1]);
    const double s = r["within"][kThresholdKeys[k]];
    std::printf("  %-18s %5.1f%% of all frames (%zu/%zu)\n", label, 100 * s,
                size_t(std::lround(s * n)), n);
  }
  std::printf("  median error       %s m, %s deg (frames with a pose)\n",
              num(r["median_m"], "%.4f").c_str(), num(r["median_deg"], "%.3f").c_str());
  const Json& j = r["jitter_mm"];
  std::printf("  jitter (mm)        p50 %s  p95 %s  p99 %s  max %s  over %zu consecutive pairs\n",
              num(j["p50"], "%.1f").c_str(), num(j["p95"], "%.1f").c_str(),
              num(j["p99"], "%.1f").c_str(), num(j["max"], "%.1f").c_str(),
              j["pairs"].get<size_t>());
  std::printf("  %-12s %7s %7s %10s %10s %7s\n", "state", "frames", "posed", "worst m",
              "worst deg", ">0.5 m");
  for (const auto& [s, v] : r["states"].items()) {
    std::printf("  %-12s %7zu %7zu %10s %10s %7zu\n", s.c_str(), v["frames"].get<size_t>(),
                v["with_pose"].get<size_t>(), num(v["worst_m"], "%.4f").c_str(),
                num(v["worst_deg"], "%.3f").c_str(), v["over_0.5m"].get<size_t>());
  }
  if (r["kidnaps"].empty()) {
    std::printf("  kidnaps            none (from %s)\n", r["kidnap_source"].get<std::string>().c_str());
  }
  for (const Json& k : r["kidnaps"]) {
    const std::string rec = k["recovery_frames"].is_null()
                                ? "never recovered"
                                : "recovered after " + k["recovery_frames"].dump() + " frames";
    std::printf("  kidnap at frame %zu (%s, t=%s, from %s): %s\n", k["index"].get<size_t>(),
                k["image"].get<std::string>().c_str(), k["timestamp"].dump().c_str(),
                r["kidnap_source"].get<std::string>().c_str(), rec.c_str());
  }
  if (r.contains("time_ms")) {
    std::printf("  time per frame (times_ms.total)  %7s %9s %9s\n", "frames", "median", "p95");
    for (const char* group : {"by_state", "by_path"}) {
      for (const auto& [s, v] : r["time_ms"][group].items()) {
        std::printf("    %-5s %-24s %7zu %9s %9s\n", group[3] == 's' ? "state" : "path", s.c_str(),
                    v["frames"].get<size_t>(), num(v["median"], "%.2f").c_str(),
                    num(v["p95"], "%.2f").c_str());
      }
    }
    std::string fixes;
    for (const auto& [x, c] : r["fix"].items()) fixes += " " + x + " " + c.dump();
    std::printf("  fix               %s\n", fixes.empty() ? " (no \"fix\" fields)" : fixes.c_str());
  }
  if (r.contains("kinds")) {
    std::printf("  %-12s %7s %14s\n", "kind", "frames", "(0.25m, 2deg)");
    for (const auto& [kind, v] : r["kinds"].items()) {
      std::printf("  %-12s %7zu %13.1f%%\n", kind.c_str(), v["frames"].get<size_t>(),
                  100 * v["0.25m,2deg"].get<double>());
    }
  }
}

}  // namespace vloc
