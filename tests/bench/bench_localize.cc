// bench_localize: single-threaded per-stage timing of the query path on real
// data, and the accuracy/time trade-off of the working resolution.
//
//   bench_localize --map FILE --kapture QUERY_DIR [--sizes 640,800,1024,1600]
//                  [--repeats 3] [--no-gravity] [--checks 64]
//
// One table row per working resolution: recall at (0.25 m, 2 deg), median
// position/rotation error, and the median and p90 of each stage over every
// query x repeat. Then the process's peak resident memory.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/pose.h"
#include "mapping/kapture.h"
#include "mapping/api_glue.h"
#include "tool_main.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

std::string ProcStatus(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key, 0) == 0) {
      std::istringstream ss(line.substr(std::strlen(key)));
      std::string kb;
      ss >> kb;
      return kb;
    }
  }
  return "?";
}

struct BenchArgs {
  std::string map, kapture;
  std::vector<unsigned> sizes{640, 800, 1024, 1600};
  unsigned repeats = 3;
  uint32_t checks = 0, features = 0;
  bool no_gravity = false;
};

int Run(const BenchArgs& args) {
  cv::setNumThreads(1);  // one core: OpenCV's SIFT would otherwise use them all
  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  const Status st = ReadKapture(qdir, true, &ds);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message.c_str());
    return 1;
  }
  std::vector<cv::Mat> images;
  for (const PosedImage& im : ds.images) images.push_back(cv::imread(im.path, cv::IMREAD_COLOR));
  vloc_map* map = nullptr;
  char msg[512];
  if (vloc_map_open(args.map.c_str(), &map, msg, sizeof(msg)) != VLOC_OK) {
    std::fprintf(stderr, "%s\n", msg);
    return 1;
  }
  const unsigned repeats = args.repeats;
  const std::vector<unsigned>& sizes = args.sizes;
  vloc_localizer_options base{};
  vloc_localizer_options_default(&base);
  if (args.checks) base.kd_max_checks = args.checks;
  if (args.features) base.max_features = args.features;
  const bool gravity = !args.no_gravity;

  std::printf("map %s, %zu queries x %u repeats, single thread, kd checks %u, features %u, "
              "gravity %s\n\n",
              args.map.c_str(), images.size(), repeats, base.kd_max_checks,
              base.max_features, gravity ? "on" : "off");
  std::printf("%6s %8s %9s %9s | %-17s %-17s %-17s %-17s %-17s %-17s | %-17s\n", "size",
              "recall", "med m", "med deg", "extract ms", "search ms", "vote ms", "verify ms",
              "pose ms", "other ms", "total ms");
  std::printf("%6s %8s %9s %9s | %-17s %-17s %-17s %-17s %-17s %-17s | %-17s\n", "", "", "", "",
              "median   p90", "median   p90", "median   p90", "median   p90", "median   p90",
              "median   p90", "median   p90");
  for (unsigned size : sizes) {
    vloc_localizer_options o = base;
    o.max_image_size = size;
    vloc_localizer* loc = nullptr;
    if (vloc_localizer_create(map, &o, &loc, nullptr, 0) != VLOC_OK) return 1;
    std::vector<double> t_ext, t_search, t_vote, t_verify, t_pose, t_other, t_total, em, ed;
    size_t good = 0;
    for (size_t i = 0; i < images.size(); ++i) {
      const PosedImage& im = ds.images[i];
      const vloc_image vi = ToVlocImage(images[i]);
      const vloc_camera cam = ToVlocCamera(im.camera, images[i].cols, images[i].rows);
      vloc_gravity g{};
      const vloc_gravity* gp = nullptr;
      auto it = ds.accelerometer.find(im.timestamp);
      if (gravity && it != ds.accelerometer.end()) {
        g = ToVlocGravity(it->second);
        gp = &g;
      }
      for (unsigned r = 0; r < repeats; ++r) {
        vloc_result res{};
        res.struct_size = sizeof(res);
        const vloc_status s = vloc_localize(loc, &vi, &cam, gp, &res);
        const vloc_stage_times& t = res.times;
        t_ext.push_back(t.extract_ms);
        t_search.push_back(t.search_ms);
        t_vote.push_back(t.vote_ms);
        t_verify.push_back(t.verify_ms);
        t_pose.push_back(t.pose_ms);
        t_other.push_back(t.total_ms - t.extract_ms - t.search_ms - t.vote_ms - t.verify_ms - t.pose_ms);
        t_total.push_back(t.total_ms);
        if (r > 0) continue;
        if (s == VLOC_OK) {
          const Pose est = Pose::FromQuaternion(res.qw, res.qx, res.qy, res.qz,
                                                Eigen::Vector3d(res.tx, res.ty, res.tz));
          const double m = PositionError(est, im.pose), d = RotationErrorDeg(est, im.pose);
          em.push_back(m);
          ed.push_back(d);
          good += m <= 0.25 && d <= 2.0;
        } else {
          em.push_back(1e9);
          ed.push_back(180);
        }
      }
    }
    vloc_localizer_destroy(loc);
    auto col = [](const std::vector<double>& v) {
      char b[32];
      std::snprintf(b, sizeof(b), "%7.1f %7.1f", Quantile(v, 0.5), Quantile(v, 0.9));
      return std::string(b);
    };
    std::printf("%6u %7.0f%% %9.4f %9.3f | %-17s %-17s %-17s %-17s %-17s %-17s | %-17s\n", size,
                100.0 * double(good) / double(images.size()), Quantile(em, 0.5), Quantile(ed, 0.5),
                col(t_ext).c_str(), col(t_search).c_str(), col(t_vote).c_str(),
                col(t_verify).c_str(), col(t_pose).c_str(), col(t_other).c_str(),
                col(t_total).c_str());
  }
  std::printf("\npeak resident memory %s kB (VmHWM; includes decoded query images)\n",
              ProcStatus("VmHWM:").c_str());
  vloc_map_close(map);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Per-stage time of vloc_localize, one thread, median over queries and repeats, "
               "at several working sizes.",
               "bench_localize");
  vloc::tools::ConfigureApp(&app);
  vloc::BenchArgs a;
  app.add_option("--map", a.map, "The .vloc map")->required();
  app.add_option("--kapture", a.kapture, "kapture query folder")->required();
  app.add_option("--sizes", a.sizes, "Working sizes (longer side), comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(64u, 8192u));
  app.add_option("--repeats", a.repeats, "Runs per query")->check(CLI::Range(1u, 1000u));
  app.add_option("--checks", a.checks, "kd-forest leaves visited (default: the library's)");
  app.add_option("--features", a.features, "SIFT features per query (default: the library's)");
  app.add_flag("--no-gravity", a.no_gravity, "Ignore records_accelerometer.txt");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
