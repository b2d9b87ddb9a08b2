// bench_localize: single-threaded per-stage timing of the query path on real
// data, and the accuracy/time trade-off of the working size and feature count.
//
//   bench_localize --map FILE --kapture DIR [--sizes 640,800,1024,1600]
//                  [--features 1000,1500,2000] [--sift vloc|opencv] [--repeats 3]
//                  [--no-gravity] [--checks 64] [--fine-octave] [--poses-dir DIR] [--json]
//
// One row per (working size, feature count): recall at (0.25 m, 2 deg),
// (0.5 m, 5 deg) and (5 m, 10 deg), median position/rotation error (and its
// ratio to COLMAP's, ../shared/datasets/colmap_reference.json, where the dataset
// is there), median pose inliers, and the median of each stage over every
// query x repeat, with the p90 of the total. In the same run, before and after
// the rows, OpenCV's SIFT alone at 640 px on the same queries (the working
// image, resize excluded, --baseline-features) is timed: the last column is the
// median total over that median, so issue 10's "end to end at most 0.6x OpenCV
// SIFT at 640 px" reads off the table; the same in thread CPU time, which other
// load on a shared machine does not inflate; and the median minor page faults
// per query (an extractor that reallocates its pyramid per query pays them
// whenever glibc has handed the memory back: at 1024 px that tripled the
// extraction time here; MALLOC_TRIM_THRESHOLD_=2147483647 separates the two).
// Then the process's peak resident memory.
//
// The localizer is the C++ one behind the C API (capi::Localize, the same
// translation of the C structs), so the SIFT implementation can be chosen; the
// map must have been built with the same one (vloc-map build --sift).
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <time.h>
#include <vector>

#include "capi/translate.h"
#include "common/mapped_file.h"
#include "common/pose.h"
#include "common/timer.h"
#include "features/sift.h"
#include "localize/localizer.h"
#include "map/map_reader.h"
#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "thread_usage.h"
#include "tool_main.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

// The median as vloc-eval and eval_poses.py take it: the mean of the middle two
// of an even count.
double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t k = v.size();
  return k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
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

std::string Parent(std::string p) {
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  const size_t k = p.find_last_of('/');
  return k == std::string::npos ? "." : k == 0 ? "/" : p.substr(0, k);
}

std::string Basename(std::string p) {
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  const size_t k = p.find_last_of('/');
  return k == std::string::npos ? p : p.substr(k + 1);
}

struct BenchArgs {
  std::string map, kapture, colmap_reference, dataset, poses_dir;
  std::vector<unsigned> sizes{640, 800, 1024, 1600};
  std::vector<unsigned> features;  // empty: the library's default
  std::vector<unsigned> rematch;   // rematch_below_inliers; empty: the library's default
  std::vector<double> group;       // candidate_group_spacings; empty: the library's default
  bool fine_octave = false;        // LocalizerOptions::fine_octave, every row
  unsigned repeats = 3, baseline_size = 640, baseline_features = 0;
  uint32_t checks = 0;
  SiftImpl sift = SiftImpl::kVloc;
  bool no_gravity = false, json = false;
};

// COLMAP's median position error for `dataset`, or a negative number.
double ColmapMedian(const std::string& path, const std::string& dataset) {
  std::ifstream in(path);
  if (!in) return -1;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains(dataset) || !j[dataset].contains("median_m")) return -1;
  return j[dataset]["median_m"].get<double>();
}

using bench::ThreadCpuMs;
using bench::ThreadMinorFaults;

// OpenCV's SIFT alone on each query's working image at `size` (grey, resized
// outside the timer), `repeats` times; the wall and CPU times are appended.
void TimeOpenCvSift(const std::vector<cv::Mat>& gray, unsigned size, unsigned features,
                    unsigned repeats, std::vector<double>* ms, std::vector<double>* cpu_ms) {
  SiftOptions o;
  o.max_image_size = 0;
  o.max_features = features;
  o.impl = SiftImpl::kOpenCv;
  for (const cv::Mat& g : gray) {
    cv::Mat working;
    ResizeToWorking(g, size, &working);
    for (unsigned r = 0; r < repeats; ++r) {
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      const double c0 = ThreadCpuMs();
      Timer t;
      DetectAndDescribe(working, o, &kps, &desc);
      ms->push_back(t.ElapsedMs());
      cpu_ms->push_back(ThreadCpuMs() - c0);
    }
  }
}

int Run(const BenchArgs& args) {
  cv::setNumThreads(1);  // one core: OpenCV's SIFT would otherwise use them all
  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  Status st = ReadKapture(qdir, true, &ds);
  if (!st.ok()) return tools::Fail(st.message);
  std::vector<cv::Mat> images, gray;
  for (const PosedImage& im : ds.images) {
    images.push_back(vloc::ReadImagePixels(im.path));
    if (images.back().empty()) return tools::Fail("cannot read " + im.path);
    gray.emplace_back();
    cv::cvtColor(images.back(), gray.back(), cv::COLOR_BGR2GRAY);
  }
  MappedFile file;
  MapView view;
  st = file.Open(args.map);
  if (st.ok()) st = MapView::Open(file.data(), file.size(), &view);
  if (!st.ok()) return tools::Fail(args.map + ": " + st.message);

  vloc_localizer_options c_defaults{};
  vloc_localizer_options_default(&c_defaults);
  LocalizerOptions base;
  st = capi::ToLocalizerOptions(c_defaults, &base);
  if (!st.ok()) return tools::Fail(st.message);
  if (args.checks) base.kd_max_checks = args.checks;
  // Queries use the map's extractor (the map records it): --sift only checks.
  if (SiftImpl(view.feature_extractor()) != args.sift) {
    return tools::Fail(args.map + " was built with " +
                       tools::SiftImplName(SiftImpl(view.feature_extractor())) +
                       "'s SIFT; pass --sift " + tools::SiftImplName(SiftImpl(view.feature_extractor())) +
                       " or rebuild it with vloc-map build --sift " + tools::SiftImplName(args.sift));
  }
  const std::vector<unsigned> features =
      args.features.empty() ? std::vector<unsigned>{base.max_features} : args.features;
  const std::vector<unsigned> rematch =
      args.rematch.empty() ? std::vector<unsigned>{base.rematch_below_inliers} : args.rematch;
  const std::vector<double> group =
      args.group.empty() ? std::vector<double>{base.candidate_group_spacings} : args.group;
  const unsigned baseline_features = args.baseline_features ? args.baseline_features : base.max_features;
  const bool gravity = !args.no_gravity;

  // The dataset (for COLMAP's figure): the folder above query/, or as given.
  const std::string root = qdir == args.kapture ? Parent(qdir) : args.kapture;
  const std::string dataset = args.dataset.empty() ? Basename(root) : args.dataset;
  const std::string ref_path =
      args.colmap_reference.empty() ? Parent(root) + "/colmap_reference.json" : args.colmap_reference;
  const double colmap_m = ColmapMedian(ref_path, dataset);

  std::vector<double> baseline, baseline_cpu;
  TimeOpenCvSift(gray, args.baseline_size, baseline_features, 1, &baseline, &baseline_cpu);  // warm-up
  baseline.clear();
  baseline_cpu.clear();
  TimeOpenCvSift(gray, args.baseline_size, baseline_features, args.repeats, &baseline, &baseline_cpu);

  if (!args.json) {
    std::printf("map %s (%s), %zu queries x %u repeats, single thread, sift %s%s, kd checks %u, "
                "gravity %s\n",
                args.map.c_str(), dataset.c_str(), images.size(), args.repeats,
                tools::SiftImplName(args.sift), args.fine_octave ? " with the fine octave" : "",
                base.kd_max_checks, gravity ? "on" : "off");
    if (colmap_m > 0) {
      std::printf("COLMAP median position error %.4f m (%s)\n", colmap_m, ref_path.c_str());
    }
    std::printf("\n%5s %5s %5s %4s | %-17s %9s %8s %7s | %7s | %7s %7s %7s %7s %7s %7s %7s | %7s %7s %7s | %7s\n",
                "size", "feat", "2nd<", "grp", "recall", "med m", "med deg", "/COLMAP", "inliers", "extract",
                "search", "vote", "verify", "pose", "total", "p90", "/OCV640", "cpu", "/cpu", "faults");
    std::printf("%5s %5s %5s %4s | %-17s %9s %8s %7s | %7s | %-55s | %-23s | %7s\n", "", "", "", "",
                ".25/2  .5/5  5/10", "", "", "", "median", "wall ms per stage, median (p90 of the total)",
                "total CPU ms and /OCV640", "minor");
  }
  struct Row {
    unsigned size, features, rematch;
    double group;
    double r1, r2, r3, med_m, med_deg, inliers, mean_inliers;
    double ext, search, vote, verify, pose, other, total, total_p90, total_cpu, faults;
  };
  std::vector<Row> rows;
  for (unsigned size : args.sizes) {
    for (unsigned nf : features) {
      for (unsigned rb : rematch) {
      for (double gs : group) {
        LocalizerOptions o = base;
        o.candidate_group_spacings = gs;
        o.max_image_size = size;
        o.max_features = nf;
        o.rematch_below_inliers = rb;
        o.fine_octave = args.fine_octave;
        st = Localizer::ValidateOptions(o);
        if (!st.ok()) return tools::Fail(st.message);
        Localizer loc(&view, o);
        std::vector<double> t_ext, t_search, t_vote, t_verify, t_pose, t_other, t_total, t_cpu, faults,
            em, ed, inl;
        size_t n1 = 0, n2 = 0, n3 = 0;
        std::ofstream poses;
        if (!args.poses_dir.empty()) {
          std::string p = args.poses_dir + "/poses_" + std::to_string(size) + "_" + std::to_string(nf);
          if (rematch.size() > 1) p += "_" + std::to_string(rb);
          if (group.size() > 1) p += "_g" + std::to_string(int(std::lround(gs * 10)));
          p += ".txt";
          poses.open(p);
          if (!poses) return tools::Fail("cannot write " + p);
        }
        for (size_t i = 0; i < images.size(); ++i) {
          const PosedImage& im = ds.images[i];
          const vloc_image vi = ToVlocImage(images[i]);
          const vloc_camera cam = ToVlocCamera(im.camera);
          vloc_gravity g{};
          const vloc_gravity* gp = nullptr;
          auto it = ds.accelerometer.find(im.timestamp);
          if (gravity && it != ds.accelerometer.end()) {
            g = ToVlocGravity(it->second);
            gp = &g;
          }
          for (unsigned r = 0; r < args.repeats; ++r) {
            vloc_result res{};
            res.struct_size = sizeof(res);
            std::string error;
            const double f0 = ThreadMinorFaults(), c0 = ThreadCpuMs();
            const vloc_status s = capi::Localize(loc, vi, cam, gp, &res, &error);
            t_cpu.push_back(ThreadCpuMs() - c0);
            faults.push_back(ThreadMinorFaults() - f0);
            if (s != VLOC_OK && s != VLOC_NOT_LOCALISED) return tools::Fail(im.name + ": " + error);
            const vloc_stage_times& t = res.times;
            t_ext.push_back(t.extract_ms);
            t_search.push_back(t.search_ms);
            t_vote.push_back(t.vote_ms);
            t_verify.push_back(t.verify_ms);
            t_pose.push_back(t.pose_ms);
            t_other.push_back(t.total_ms - t.extract_ms - t.search_ms - t.vote_ms - t.verify_ms - t.pose_ms);
            t_total.push_back(t.total_ms);
            if (r > 0) continue;
            inl.push_back(res.num_inliers);
            if (s == VLOC_OK) {
              const Pose est = Pose::FromQuaternion(res.qw, res.qx, res.qy, res.qz,
                                                    Eigen::Vector3d(res.tx, res.ty, res.tz));
              const double m = PositionError(est, im.pose), d = RotationErrorDeg(est, im.pose);
              em.push_back(m);
              ed.push_back(d);
              n1 += m <= 0.25 && d <= 2.0;
              n2 += m <= 0.5 && d <= 5.0;
              n3 += m <= 5.0 && d <= 10.0;
              if (poses) {
                char line[256];
                std::snprintf(line, sizeof(line), " %.12g %.12g %.12g %.12g %.12g %.12g %.12g\n", res.qw,
                              res.qx, res.qy, res.qz, res.tx, res.ty, res.tz);
                poses << im.name << line;
              }
            } else {
              em.push_back(1e9);
              ed.push_back(180);
            }
          }
        }
        double mean_inl = 0;
        for (double v : inl) mean_inl += v / double(inl.size());
        const double n = double(images.size());
        rows.push_back({size, nf, rb, gs, n1 / n, n2 / n, n3 / n, Median(em), Median(ed),
                        Median(inl), mean_inl, Median(t_ext), Median(t_search),
                        Median(t_vote), Median(t_verify), Median(t_pose),
                        Median(t_other), Median(t_total), Quantile(t_total, 0.9),
                        Median(t_cpu), Median(faults)});
        if (!args.json) {
          const Row& w = rows.back();
          char vs[16] = "-";
          if (colmap_m > 0) std::snprintf(vs, sizeof(vs), "%.2fx", w.med_m / colmap_m);
          std::printf("%5u %5u %5u %4.1f | %4.0f%% %4.0f%% %4.0f%% %9.4f %8.3f %7s | %7.0f | %7.1f %7.1f %7.1f "
                      "%7.1f %7.1f %7.1f %7.1f | %6.2fx %7.1f %6.2fx | %7.0f\n",
                      w.size, w.features, w.rematch, w.group, 100 * w.r1, 100 * w.r2, 100 * w.r3, w.med_m, w.med_deg, vs,
                      w.inliers, w.ext, w.search, w.vote, w.verify, w.pose, w.total, w.total_p90,
                      w.total / std::max(1e-9, Median(baseline)), w.total_cpu,
                      w.total_cpu / std::max(1e-9, Median(baseline_cpu)), w.faults);
          std::fflush(stdout);
        }
      }
      }
    }
  }
  // The baseline again after the rows, pooled: drift on a shared machine shows
  // as a gap between the two halves.
  const double before = Median(baseline);
  std::vector<double> after, after_cpu;
  TimeOpenCvSift(gray, args.baseline_size, baseline_features, args.repeats, &after, &after_cpu);
  baseline.insert(baseline.end(), after.begin(), after.end());
  baseline_cpu.insert(baseline_cpu.end(), after_cpu.begin(), after_cpu.end());
  const double base_ms = Median(baseline), base_cpu_ms = Median(baseline_cpu);
  if (args.json) {
    for (const Row& w : rows) {
      nlohmann::json j{{"dataset", dataset},
                       {"sift", tools::SiftImplName(args.sift)},
                       {"fine_octave", args.fine_octave},
                       {"size", w.size},
                       {"features", w.features},
                       {"rematch_below_inliers", w.rematch},
                       {"candidate_group_spacings", w.group},
                       {"queries", images.size()},
                       {"recall_0.25m_2deg", w.r1},
                       {"recall_0.5m_5deg", w.r2},
                       {"recall_5m_10deg", w.r3},
                       {"median_m", w.med_m},
                       {"median_deg", w.med_deg},
                       {"median_inliers", w.inliers},
                       {"mean_inliers", w.mean_inliers},
                       {"extract_ms", w.ext},
                       {"search_ms", w.search},
                       {"vote_ms", w.vote},
                       {"verify_ms", w.verify},
                       {"pose_ms", w.pose},
                       {"other_ms", w.other},
                       {"total_ms", w.total},
                       {"total_p90_ms", w.total_p90},
                       {"opencv_sift_640_ms", base_ms},
                       {"total_over_opencv_sift_640", w.total / std::max(1e-9, base_ms)},
                       {"total_cpu_ms", w.total_cpu},
                       {"minor_faults", w.faults},
                       {"opencv_sift_640_cpu_ms", base_cpu_ms},
                       {"total_over_opencv_sift_640_cpu", w.total_cpu / std::max(1e-9, base_cpu_ms)}};
      j["colmap_median_m"] = colmap_m > 0 ? nlohmann::json(colmap_m) : nlohmann::json(nullptr);
      j["peak_rss_kb"] = std::atol(ProcStatus("VmHWM:").c_str());
      std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    }
    return 0;
  }
  std::printf("\nOpenCV SIFT alone at %u px, %u features, on the same queries (working image, "
              "resize excluded): median %.1f ms (%.1f before the rows, %.1f after), p90 %.1f; "
              "0.6x = %.1f ms; CPU time median %.1f ms. /OCV640 above uses the pre-row medians.\n",
              args.baseline_size, baseline_features, base_ms, before, Median(after),
              Quantile(baseline, 0.9), 0.6 * base_ms, base_cpu_ms);
  std::printf("peak resident memory %s kB (VmHWM; includes decoded query images)\n",
              ProcStatus("VmHWM:").c_str());
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Per-stage time of vloc_localize, one thread, median over queries and repeats, "
               "at several working sizes and feature counts, beside OpenCV's SIFT alone at 640 px.",
               "bench_localize");
  vloc::tools::ConfigureApp(&app);
  vloc::BenchArgs a;
  app.add_option("--map", a.map, "The .vloc map")->required();
  app.add_option("--kapture", a.kapture, "kapture dataset or its query split")->required();
  app.add_option("--sizes", a.sizes, "Working sizes (longer side), comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(64u, 8192u));
  app.add_option("--features", a.features,
                 "SIFT features per query, comma-separated (default: the library's)")
      ->delimiter(',')
      ->check(CLI::Range(16u, 65536u));
  app.add_option("--rematch-below", a.rematch,
                 "Second look at poses with fewer inliers than this, comma-separated; 0: off "
                 "(default: the library's). The map's confidence model is the same in every row")
      ->delimiter(',');
  app.add_option("--group", a.group,
                 "Candidates within this many camera spacings lend a candidate their "
                 "correspondences, comma-separated; 0: each alone (default: the library's)")
      ->delimiter(',')
      ->check(vloc::tools::RealRange(0.0, 1000.0));
  vloc::tools::AddSiftImplOption(&app, &a.sift, "SIFT of the queries (the map's must match)");
  app.add_option("--repeats", a.repeats, "Runs per query")->check(CLI::Range(1u, 1000u));
  app.add_option("--checks", a.checks, "kd-forest leaves visited (default: the library's)");
  app.add_option("--baseline-size", a.baseline_size, "Working size of the OpenCV SIFT baseline")
      ->check(CLI::Range(64u, 8192u));
  app.add_option("--baseline-features", a.baseline_features,
                 "Features of the OpenCV SIFT baseline (default: the library's)");
  app.add_option("--colmap-reference", a.colmap_reference,
                 "colmap_reference.json (default: beside the dataset folder)");
  app.add_option("--dataset", a.dataset, "Dataset name in it (default: the kapture folder's name)");
  app.add_option("--poses-dir", a.poses_dir,
                 "Write each row's poses (benchmark format) as DIR/poses_SIZE_FEATURES.txt");
  app.add_flag("--no-gravity", a.no_gravity, "Ignore records_accelerometer.txt");
  app.add_flag("--fine-octave", a.fine_octave,
               "vloc's SIFT adds an octave at the working size below its first (every row)");
  app.add_flag("--json", a.json, "One JSON object per row, one per line, instead of the table");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
