// vloc-eval: scores benchmark-format poses against kapture ground truth.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/pose.h"
#include "common/mapped_file.h"
#include "map/map_reader.h"
#include "mapping/kapture.h"
#include "tooling/map_plot.h"
#include "tooling/api_glue.h"
#include "tooling/args.h"

namespace vloc {
namespace {

const char* kUsage =
    "usage: vloc-eval --gt QUERY_DIR_OR_TRAJECTORIES --query QUERY_DIR --est POSES.txt [--json]\n"
    "                 [--plot OUT.png --map MAP.vloc] [--details DETAILS.jsonl]\n"
    "  --details: vloc-localize's per-query JSON lines; adds the confidence evaluation:\n"
    "          label accuracy, a reliability table (predicted confidence against the observed\n"
    "          share within (1 m, 10 deg)), and the rate of false 'localised' answers\n"
    "  --plot: top-down map, true and estimated query positions joined by lines coloured by\n"
    "          error (green < 0.25 m, yellow < 1 m, red otherwise; a red cross: no pose)\n"
    "  POSES.txt: 'image_path qw qx qy qz tx ty tz' per line, world to camera.\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "vloc-eval: %s\n", msg.c_str());
  return 1;
}

std::string Basename(const std::string& p) {
  const size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

struct Err { double m, deg; };

// Reads a number field `"key": value` from one JSON line written by vloc-localize.
bool JsonNumber(const std::string& line, const std::string& key, double* out) {
  const size_t k = line.find("\"" + key + "\": ");
  if (k == std::string::npos) return false;
  char* end = nullptr;
  *out = std::strtod(line.c_str() + k + key.size() + 4, &end);
  return end != line.c_str() + k + key.size() + 4;
}
bool JsonString(const std::string& line, const std::string& key, std::string* out) {
  const size_t k = line.find("\"" + key + "\": \"");
  if (k == std::string::npos) return false;
  const size_t b = k + key.size() + 5, e = line.find('"', b);
  if (e == std::string::npos) return false;
  *out = line.substr(b, e - b);
  return true;
}

// Confidence against truth: is "localised" right, and does a confidence of p
// mean right p of the time? "Right" is within (1 m, 10 deg).
int ConfidenceReport(const std::string& path, const ImageDataset& ds,
                     const std::map<std::string, Err>& errs) {
  std::ifstream in(path);
  if (!in) return Fail("cannot read " + path);
  struct Row { double conf; bool localised, right; };
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::string name, status;
    double conf = 0;
    if (!JsonString(line, "image", &name) || !JsonString(line, "status", &status) ||
        !JsonNumber(line, "confidence", &conf)) {
      continue;
    }
    auto it = errs.find(name);
    const bool right = it != errs.end() && it->second.m <= 1.0 && it->second.deg <= 10.0;
    rows.push_back({conf, status == "ok", right});
  }
  if (rows.empty()) return Fail(path + " has no vloc-localize lines");
  size_t agree = 0, false_loc = 0, localised = 0, right = 0;
  for (const Row& r : rows) {
    agree += r.localised == r.right;
    false_loc += r.localised && !r.right;
    localised += r.localised;
    right += r.right;
  }
  std::printf("confidence over %zu queries (%zu right within (1m, 10deg), %zu localised)\n",
              rows.size(), right, localised);
  std::printf("  label accuracy (localised == right)  %.1f%%\n", 100.0 * agree / rows.size());
  std::printf("  false 'localised' answers            %zu (%.1f%% of queries)\n", false_loc,
              100.0 * false_loc / rows.size());
  std::printf("  reliability: confidence bin | queries | mean confidence | observed right\n");
  for (int b = 0; b < 5; ++b) {
    const double lo = 0.2 * b, hi = b == 4 ? 1.0001 : 0.2 * (b + 1);
    size_t n = 0, ok = 0;
    double sum = 0;
    for (const Row& r : rows) {
      if (r.conf < lo || r.conf >= hi) continue;
      ++n;
      ok += r.right;
      sum += r.conf;
    }
    if (n == 0) {
      std::printf("    [%.1f, %.1f)  %6zu |       - |       -\n", lo, std::min(hi, 1.0), n);
    } else {
      std::printf("    [%.1f, %.1f)  %6zu |   %5.3f |   %5.3f\n", lo, std::min(hi, 1.0), n, sum / n,
                  double(ok) / n);
    }
  }
  return 0;
}

int Run(int argc, char** argv) {
  Args args(argc, argv, 1, {"--gt", "--query", "--est", "--plot", "--map", "--details"}, {"--json", "--help"});
  if (!args.ok()) return Fail(args.error() + "\n" + kUsage);
  if (args.Has("--help")) { std::fputs(kUsage, stdout); return 0; }
  if (!args.Has("--est") || (!args.Has("--gt") && !args.Has("--query"))) {
    return Fail(std::string("--est and --gt (or --query) are required\n") + kUsage);
  }
  std::string gt = args.Get("--gt", args.Get("--query"));
  const std::string qdir = ResolveKaptureSplit(args.Get("--query", gt), "query");
  if (IsDirectory(gt)) gt = ResolveKaptureSplit(gt, "query");
  ImageDataset ds;
  const std::string traj = IsRegularFile(gt) ? gt : "";
  Status st = ReadKapture(qdir, /*require_poses=*/true, &ds, traj);
  if (!st.ok()) return Fail(st.message);

  std::map<std::string, Pose> est;
  std::ifstream in(args.Get("--est"));
  if (!in) return Fail("cannot read " + args.Get("--est"));
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    std::string name;
    if (!(ss >> name) || name[0] == '#') continue;
    double v[7];
    for (double& x : v) {
      if (!(ss >> x) || !std::isfinite(x)) {
        return Fail(args.Get("--est") + ":" + std::to_string(lineno) +
                    ": expected 'image_path qw qx qy qz tx ty tz'");
      }
    }
    if (std::hypot(std::hypot(v[0], v[1]), std::hypot(v[2], v[3])) < 1e-12) {
      return Fail(args.Get("--est") + ":" + std::to_string(lineno) + ": zero quaternion");
    }
    est[name] = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
  }

  std::vector<Err> errs;
  std::map<std::string, Err> errs_by_name;
  std::vector<PlotQuery> plot;
  for (const PosedImage& im : ds.images) {
    auto it = est.find(im.name);
    if (it == est.end()) it = est.find(Basename(im.name));
    plot.push_back({im.pose, it != est.end(), it != est.end() ? it->second : Pose()});
    if (it == est.end()) {
      errs.push_back({std::numeric_limits<double>::infinity(), 180.0});
      continue;
    }
    errs.push_back({PositionError(it->second, im.pose), RotationErrorDeg(it->second, im.pose)});
    errs_by_name[im.name] = errs.back();
  }
  const size_t n = errs.size();
  if (n == 0) return Fail("no query images in " + qdir);
  if (args.Has("--plot")) {
    if (!args.Has("--map")) return Fail("--plot needs --map MAP.vloc");
    MappedFile file;
    MapView view;
    Status ps = file.Open(args.Get("--map"));
    if (ps.ok()) ps = MapView::Open(file.data(), file.size(), &view);
    if (ps.ok()) ps = PlotMapTopDown(view, plot, args.Get("--plot"));
    if (!ps.ok()) return Fail(ps.message);
  }
  const std::pair<double, double> th[] = {{0.25, 2}, {0.5, 5}, {5, 10}, {0.25, 10}, {1, 10}};
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t k = v.size();
    return k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
  };
  std::vector<double> em, ed;
  size_t missing = 0;
  for (const Err& e : errs) {
    em.push_back(e.m);
    ed.push_back(e.deg);
    missing += !std::isfinite(e.m);
  }
  const double med_m = median(em), med_deg = median(ed);
  double share[5];
  for (int k = 0; k < 5; ++k) {
    size_t c = 0;
    for (const Err& e : errs) c += e.m <= th[k].first && e.deg <= th[k].second;
    share[k] = double(c) / double(n);
  }
  if (args.Has("--details")) {
    const int rc = ConfidenceReport(args.Get("--details"), ds, errs_by_name);
    if (rc) return rc;
  }
  if (args.Has("--json")) {
    std::printf("{\"0.25m,2deg\": %.4f, \"0.5m,5deg\": %.4f, \"5m,10deg\": %.4f, "
                "\"0.25m,10deg\": %.4f, \"1m,10deg\": %.4f, \"n\": %zu, \"missing\": %zu, ",
                share[0], share[1], share[2], share[3], share[4], n, missing);
    if (std::isfinite(med_m)) std::printf("\"median_m\": %.6f, ", med_m);
    else std::printf("\"median_m\": null, ");
    std::printf("\"median_deg\": %.6f}\n", med_deg);
    return 0;
  }
  std::printf("queries            %zu (%zu with no pose)\n", n, missing);
  for (int k = 0; k < 5; ++k) {
    char label[32];
    std::snprintf(label, sizeof(label), "(%gm, %gdeg)", th[k].first, th[k].second);
    std::printf("%-18s %5.1f%%  (%zu/%zu)\n", label, 100 * share[k],
                size_t(std::lround(share[k] * n)), n);
  }
  if (std::isfinite(med_m)) std::printf("median position    %.4f m\n", med_m);
  else std::printf("median position    inf (most queries have no pose)\n");
  std::printf("median rotation    %.3f deg\n", med_deg);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  try {
    return vloc::Run(argc, argv);
  } catch (const std::exception& e) {
    return vloc::Fail(std::string("internal error: ") + e.what());
  }
}
