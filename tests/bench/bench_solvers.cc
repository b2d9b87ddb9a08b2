// bench_solvers: the solver ablation of the IMU-aided pose (Liang et al., IPIN 2013's
// gravity + vanishing points + constrained homography against P3P and
// upright P2P). For each solver and gravity condition it localises every query
// single-threaded and prints recall at the standard thresholds, the median
// errors and the median time per query.
//
//   bench_solvers --map MAP.vloc --kapture QUERY_DIR [--map ... --kapture ...]
//
// Gravity conditions: none; the dataset's accelerometer as recorded; and the
// true down direction (from the ground-truth pose) tilted by 0, 1 and 3
// degrees in a random direction (fixed seed per query).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "common/pose.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "mapping/api_glue.h"
#include "vloc/vloc.h"
#include "tool_main.h"

namespace vloc {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Eigen::Vector3d Tilt(const Eigen::Vector3d& down, double deg, std::mt19937_64* rng) {
  if (deg <= 0) return down;
  std::uniform_real_distribution<double> u(0, 2 * M_PI);
  const Eigen::Vector3d a = down.unitOrthogonal();
  const Eigen::Vector3d axis = Eigen::AngleAxisd(u(*rng), down) * a;
  return Eigen::AngleAxisd(deg * M_PI / 180.0, axis) * down;
}

struct Dataset {
  std::string map_path;
  ImageDataset ds;
  std::vector<cv::Mat> images;
  Eigen::Vector3d g_world;
  bool has_gravity_map = false;
};

int Run(const std::vector<std::string>& maps, const std::vector<std::string>& queries) {
  if (maps.size() != queries.size()) {
    return tools::Fail("give one --kapture QUERY_DIR per --map MAP, in the same order");
  }
  std::vector<Dataset> sets(maps.size());
  for (size_t i = 0; i < maps.size(); ++i) {
    sets[i].map_path = maps[i];
    const Status st = ReadKapture(ResolveKaptureSplit(queries[i], "query"), true, &sets[i].ds);
    if (!st.ok()) return tools::Fail(st.message);
  }
  cv::setNumThreads(1);
  const char* solver_names[] = {"auto", "pnp", "upright", "vp-homography", "vp-translation"};
  const vloc_solver solvers[] = {VLOC_SOLVER_AUTO, VLOC_SOLVER_PNP, VLOC_SOLVER_UPRIGHT,
                                 VLOC_SOLVER_VP_HOMOGRAPHY, VLOC_SOLVER_VP_TRANSLATION};
  struct Condition {
    const char* name;
    int kind;  // 0 none, 1 recorded, 2 truth + tilt
    double deg;
  };
  const Condition conditions[] = {{"none", 0, 0},       {"recorded", 1, 0}, {"true+0deg", 2, 0},
                                  {"true+1deg", 2, 1.0}, {"true+3deg", 2, 3.0}};
  for (Dataset& d : sets) {
    for (const PosedImage& im : d.ds.images) d.images.push_back(vloc::ReadImagePixels(im.path));
    vloc_map* map = nullptr;
    char msg[512];
    if (vloc_map_open(d.map_path.c_str(), &map, msg, sizeof(msg)) != VLOC_OK) {
      std::fprintf(stderr, "%s\n", msg);
      return 1;
    }
    vloc_map_info info;
    info.struct_size = sizeof(info);
    vloc_map_get_info(map, &info);
    d.has_gravity_map = info.has_gravity;
    d.g_world = Eigen::Vector3d(info.gravity_world[0], info.gravity_world[1], info.gravity_world[2]);
    std::printf("\n%s: %zu queries (map gravity %s)\n", d.map_path.c_str(), d.images.size(),
                d.has_gravity_map ? "known" : "unknown");
    std::printf("%-15s %-10s %9s %9s %9s %9s %9s %9s %9s %8s %8s\n", "solver", "gravity",
                "(.25,2)", "(.5,5)", "(5,10)", "(.25,10)", "(1,10)", "med m", "med deg",
                "ms", "no pose");
    for (size_t si = 0; si < 5; ++si) {
      for (const Condition& c : conditions) {
        const bool needs_gravity = solvers[si] != VLOC_SOLVER_PNP && solvers[si] != VLOC_SOLVER_AUTO;
        if (needs_gravity && (c.kind == 0 || !d.has_gravity_map)) continue;
        if (c.kind == 1 && d.ds.accelerometer.empty()) continue;
        vloc_localizer_options o{};
        vloc_localizer_options_default(&o);
        o.solver = solvers[si];
        vloc_localizer* loc = nullptr;
        if (vloc_localizer_create(map, &o, &loc, nullptr, 0) != VLOC_OK) return 1;
        std::vector<double> em, ed, ms;
        size_t within[5] = {0, 0, 0, 0, 0}, missing = 0;
        const double th[5][2] = {{0.25, 2}, {0.5, 5}, {5, 10}, {0.25, 10}, {1, 10}};
        for (size_t i = 0; i < d.images.size(); ++i) {
          const PosedImage& im = d.ds.images[i];
          const vloc_image vi = ToVlocImage(d.images[i]);
          const vloc_camera cam = ToVlocCamera(im.camera);
          vloc_gravity g{};
          const vloc_gravity* gp = nullptr;
          if (c.kind == 1) {
            auto it = d.ds.accelerometer.find(im.timestamp);
            if (it != d.ds.accelerometer.end()) {
              g = ToVlocGravity(it->second);
              gp = &g;
            }
          } else if (c.kind == 2) {
            std::mt19937_64 rng(1000 + i);
            const Eigen::Vector3d down = Tilt(im.pose.R * d.g_world, c.deg, &rng);
            g.struct_size = sizeof(g);
            g.kind = VLOC_GRAVITY_DIRECTION;
            for (int k = 0; k < 3; ++k) g.v[k] = down[k];
            gp = &g;
          }
          vloc_result r{};
          r.struct_size = sizeof(r);
          const vloc_status s = vloc_localize(loc, &vi, &cam, gp, &r);
          ms.push_back(r.times.total_ms);
          if (s != VLOC_OK) {
            ++missing;
            em.push_back(1e9);
            ed.push_back(180);
            continue;
          }
          const Pose est = Pose::FromQuaternion(r.qw, r.qx, r.qy, r.qz, Eigen::Vector3d(r.tx, r.ty, r.tz));
          const double m = PositionError(est, im.pose), deg = RotationErrorDeg(est, im.pose);
          em.push_back(m);
          ed.push_back(deg);
          for (int k = 0; k < 5; ++k) within[k] += m <= th[k][0] && deg <= th[k][1];
        }
        vloc_localizer_destroy(loc);
        const double n = double(d.images.size());
        std::printf("%-15s %-10s %8.0f%% %8.0f%% %8.0f%% %8.0f%% %8.0f%% %9.4f %9.3f %8.1f %8zu\n",
                    solver_names[si], c.name, 100 * within[0] / n, 100 * within[1] / n,
                    100 * within[2] / n, 100 * within[3] / n, 100 * within[4] / n, Median(em),
                    Median(ed), Median(ms), missing);
      }
    }
    vloc_map_close(map);
  }
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("The solver ablation: each solver and gravity condition on every query, one "
               "thread; recall at the standard thresholds, median errors and time.",
               "bench_solvers");
  vloc::tools::ConfigureApp(&app);
  std::vector<std::string> maps, queries;
  app.add_option("--map", maps, "A map (repeat for several datasets)")->required();
  app.add_option("--kapture", queries, "Its kapture query folder (one per --map)")->required();
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(maps, queries); });
}
