// vloc-eval: scores benchmark-format poses against kapture ground truth.
#include <nlohmann/json.hpp>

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
#include "plot/map_plot.h"
#include "eval_sequence.h"
#include "mapping/api_glue.h"
#include "tool_main.h"

namespace vloc {
namespace {

using tools::Fail;

std::string Basename(const std::string& p) {
  const size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

struct Err { double m, deg; };

// Confidence against truth: is "localised" right, and does a confidence of p
// mean right p of the time? "Right" is within (1 m, 10 deg).
int ConfidenceReport(const std::string& path, const ImageDataset& ds,
                     const std::map<std::string, Err>& errs) {
  std::ifstream in(path);
  if (!in) return Fail("cannot read " + path);
  struct Row { double conf; bool localised, right; };
  std::vector<Row> rows;
  size_t calibrated_lines = 0;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      return Fail(path + ":" + std::to_string(lineno) + ": not a JSON object (expected vloc-localize --jsonl lines)");
    }
    const auto image = j.find("image"), status_it = j.find("status"), conf_it = j.find("confidence");
    if (image == j.end() || !image->is_string() || status_it == j.end() || !status_it->is_string() ||
        conf_it == j.end() || !conf_it->is_number()) {
      continue;  // not a query line
    }
    const std::string name = *image, status = *status_it;
    const double conf = *conf_it;
    auto it = errs.find(name);
    const bool right = it != errs.end() && it->second.m <= 1.0 && it->second.deg <= 10.0;
    rows.push_back({conf, status == "ok", right});
    const auto cal = j.find("confidence_calibrated"), cal_old = j.find("calibrated");
    calibrated_lines += (cal != j.end() && cal->is_boolean() && cal->get<bool>()) ||
                        (cal == j.end() && cal_old != j.end() && cal_old->is_boolean() &&
                         cal_old->get<bool>());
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
  // A reliability table compares confidence with the observed share of right
  // answers: it says something only when the confidence is meant as a
  // probability, i.e. the map was calibrated (vloc-map build does by default).
  if (calibrated_lines == 0) {
    std::printf("  reliability: none; the map's confidence is not calibrated (vloc-map build "
                "--no-calibrate, or too small a dataset), so it is not a probability\n");
    return 0;
  }
  std::printf("  reliability: confidence bin | queries | mean confidence | observed right%s\n",
              calibrated_lines < rows.size() ? " (some lines uncalibrated: prior-path answers)" : "");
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

struct EvalArgs {
  std::string gt, query, est, plot, map, details, jsonl;
  bool json = false, sequence = false;
};

int Run(const EvalArgs& args) {
  if (args.gt.empty() && args.query.empty()) {
    return Fail("--gt (or --query) is required (see --help)");
  }
  std::string gt = args.gt.empty() ? args.query : args.gt;
  const std::string qdir = ResolveKaptureSplit(args.query.empty() ? gt : args.query, "query");
  if (IsDirectory(gt)) gt = ResolveKaptureSplit(gt, "query");
  ImageDataset ds;
  const std::string traj = IsRegularFile(gt) ? gt : "";
  Status st = ReadKapture(qdir, /*require_poses=*/true, &ds, traj);
  if (!st.ok()) return Fail(st.message);

  std::map<std::string, Pose> est;
  if (IsDirectory(args.est)) {
    return Fail("--est " + args.est + " is a folder; give the pose file vloc-localize --out wrote");
  }
  if (args.sequence && !IsRegularFile(args.est)) {
    return Fail("--est " + args.est + " does not exist; give the pose file vloc-localize --out wrote");
  }
  std::ifstream in(args.est);
  if (!in) return Fail("cannot read " + args.est);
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
        return Fail(args.est + ":" + std::to_string(lineno) +
                    ": expected 'image_path qw qx qy qz tx ty tz'");
      }
    }
    if (std::hypot(std::hypot(v[0], v[1]), std::hypot(v[2], v[3])) < 1e-12) {
      return Fail(args.est + ":" + std::to_string(lineno) + ": zero quaternion");
    }
    est[name] = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
  }

  // An empty or foreign pose file would score 0% and exit 0, which reads as a
  // result; it is almost always the wrong file.
  if (est.empty()) {
    return Fail("--est " + args.est + " has no pose lines ('image_path qw qx qy qz tx ty tz'); "
                "check it is vloc-localize's --out file of this run");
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
  if (errs_by_name.empty() && !args.sequence) {  // --sequence names each stray line itself
    return Fail("none of the " + std::to_string(est.size()) + " poses in --est " + args.est +
                " names a query image of " + qdir + " (e.g. '" + est.begin()->first +
                "'); is it from another query set?");
  }
  if (!args.plot.empty()) {
    MappedFile file;
    MapView view;
    Status ps = file.Open(args.map);
    if (ps.ok()) ps = MapView::Open(file.data(), file.size(), &view);
    if (ps.ok()) ps = PlotMapTopDown(view, plot, args.plot);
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
  if (!args.details.empty()) {
    const int rc = ConfidenceReport(args.details, ds, errs_by_name);
    if (rc) return rc;
  }
  nlohmann::ordered_json sequence;
  if (args.sequence) {
    try {
      sequence = EvaluateSequence(qdir, ds, est, args.jsonl);
    } catch (const tools::ToolError& e) {
      return Fail(e.what());
    }
  }
  if (args.json) {
    auto round = [](double v, double scale) { return std::round(v * scale) / scale; };
    nlohmann::ordered_json j;
    const char* keys[5] = {"0.25m,2deg", "0.5m,5deg", "5m,10deg", "0.25m,10deg", "1m,10deg"};
    for (int k = 0; k < 5; ++k) j[keys[k]] = round(share[k], 1e4);
    j["n"] = n;
    j["missing"] = missing;
    j["median_m"] = std::isfinite(med_m) ? nlohmann::ordered_json(round(med_m, 1e6)) : nlohmann::ordered_json(nullptr);
    j["median_deg"] = round(med_deg, 1e6);
    if (args.sequence) j["sequence"] = sequence;
    std::printf("%s\n", tools::JsonText(j).c_str());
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
  if (args.sequence) PrintSequenceReport(sequence);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Scores benchmark-format poses against kapture ground truth: the share within "
               "(0.25 m, 2 deg), (0.5 m, 5 deg), (5 m, 10 deg), (0.25 m, 10 deg), (1 m, 10 deg) "
               "and the median errors.",
               "vloc-eval");
  vloc::tools::ConfigureApp(&app);
  vloc::EvalArgs a;
  app.add_option("--gt", a.gt, "kapture query folder, or a trajectories.txt, with the ground truth");
  app.add_option("--query", a.query, "kapture query folder (default: --gt)");
  app.add_option("--est", a.est, "Poses: 'image_path qw qx qy qz tx ty tz' per line, world to camera")
      ->required();
  CLI::Option* map = app.add_option("--map", a.map, "The map, for --plot");
  app.add_option("--plot", a.plot,
                 "Top-down map, true and estimated query positions joined by lines coloured by "
                 "error (green < 0.25 m, yellow < 1 m, red otherwise; a red cross: no pose)")
      ->needs(map);
  app.add_option("--details", a.details,
                 "vloc-localize's --jsonl lines: adds the confidence evaluation (label accuracy, "
                 "the rate of false 'localised' answers, and, when the map is calibrated, a "
                 "reliability table)");
  CLI::Option* seq = app.add_flag(
      "--sequence", a.sequence,
      "Score a tracked sequence (vloc-localize --sequence) in timestamp order: the share of all "
      "frames within (0.25 m, 2 deg), (0.5 m, 5 deg), (5 m, 10 deg), median errors of the posed "
      "frames, frame-to-frame jitter, the worst error per tracker state, the frames to recover "
      "from each kidnap, and per sequence_details.txt kind; JSON: the \"sequence\" object");
  app.add_option("--jsonl", a.jsonl,
                 "vloc-localize --jsonl lines of the run: the tracker state of each frame and its "
                 "time (frame-by-frame lines: status ok = \"localised\", else \"lost\")")
      ->needs(seq);
  app.add_flag("--json", a.json, "One JSON object instead of text");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
