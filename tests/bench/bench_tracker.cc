// bench_tracker: the tracker against the frame-by-frame localiser on a
// sequence, side by side in one run, single-threaded.
//
//   bench_tracker --map FILE --kapture SPLIT [--odometry FILE] [--frames N]
//                 [--out DIR] [--json] [tracker and prior-path options]
//
// Every frame is decoded once, before timing. Then, frame by frame in
// timestamp order, the same frame goes to: a localizer without a prior (the
// frame-by-frame localiser, "cold"); a tracker given no motion; and, with
// --odometry, a tracker given the app's relative motion. Interleaving them
// frame by frame shares the machine's load fairly among them.
//
// Printed: per run, the sequence report of vloc-eval --sequence (share of
// frames within (0.25 m, 2 deg), jitter percentiles, the worst error of a
// frame reported as tracking, the frames to recover after a kidnap); then the
// per-stage median times of cold frames and of tracked frames (state
// "tracking", prior path) and their ratio. Pose files and --jsonl lines of
// each run go to --out (default: a folder under /tmp), readable by vloc-eval.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "capi/translate.h"
#include "common/mapped_file.h"
#include "common/pose.h"
#include "eval_sequence.h"
#include "localize/localizer.h"
#include "localize/tracker.h"
#include "map/map_reader.h"
#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "tool_main.h"
#include "util/progress.h"

namespace vloc {
namespace {

using tools::Fail;

struct Frame {
  const PosedImage* im = nullptr;
  cv::Mat bgr;
  Camera camera;
  bool has_gravity = false;
  GravityReading gravity;
  bool has_motion = false;
  Pose motion;
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One run's outputs: a pose file and --jsonl lines, as vloc-localize writes.
struct Run {
  std::string name;
  FILE* poses = nullptr;
  FILE* jsonl = nullptr;
  std::map<std::string, Pose> est;
  // Stage times of the frames counted (cold: all; tracker: tracking frames).
  std::vector<double> convert, extract, search, vote, verify, pose, total;
  void AddTimes(const StageTimes& t, double all_ms) {
    convert.push_back(t.convert_ms);
    extract.push_back(t.extract_ms);
    search.push_back(t.search_ms);
    vote.push_back(t.vote_ms);
    verify.push_back(t.verify_ms);
    pose.push_back(t.pose_ms);
    total.push_back(all_ms);
  }
  void Write(const Frame& f, bool has_pose, const Pose& p, nlohmann::ordered_json line) {
    if (has_pose) {
      const Eigen::Quaterniond q = p.Quaternion();
      std::fprintf(poses, "%s %.10f %.10f %.10f %.10f %.10f %.10f %.10f\n", f.im->name.c_str(),
                   q.w(), q.x(), q.y(), q.z(), p.t.x(), p.t.y(), p.t.z());
      est[f.im->name] = p;
    }
    line["image"] = f.im->name;
    line["timestamp"] = f.im->timestamp;
    std::fprintf(jsonl, "%s\n", line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  }
};

int Main(int argc, char** argv) {
  CLI::App app("The tracker against the frame-by-frame localiser on a sequence, side by side.",
               "bench_tracker");
  tools::ConfigureApp(&app);
  std::string map_path, kapture, odometry_path, out_dir = "/tmp/bench_tracker";
  size_t max_frames = 0;
  bool json = false;
  std::string blackout;
  LocalizerOptions lo;
  TrackerOptions to;
  app.add_option("--map", map_path, "The .vloc map")->required();
  app.add_option("--kapture", kapture, "A kapture query split with timestamps (vloc-sim's query_seq/)")
      ->required();
  app.add_option("--odometry", odometry_path,
                 "The app's odometry (sensors/odometry.txt): a third run gets its relative motion");
  app.add_option("--frames", max_frames, "Only the first N frames");
  app.add_option("--out", out_dir, "Where the pose files and JSONL of each run go");
  app.add_flag("--json", json, "The reports as one JSON object");
  app.add_option("--blackout", blackout,
                 "START:LEN: frames START to START+LEN-1 are black (a covered lens): no fix, so "
                 "the trackers predict, with the app's motion or without");
  app.add_option("--size", lo.max_image_size, "Working size without a prior");
  app.add_option("--prior-size", lo.prior_max_image_size, "Working size with a prior");
  app.add_flag("--fine-octave", lo.fine_octave, "vloc's SIFT adds an octave at the working size (global path)");
  app.add_option("--prior-features", lo.prior_max_features, "Features with a prior");
  app.add_option("--relocalise-interval", to.relocalise_interval_s, "Seconds between global checks");
  app.add_option("--acceleration-sigma", to.acceleration_sigma, "Process noise, m/s^2");
  app.add_option("--angular-sigma", to.angular_acceleration_sigma_deg, "Process noise, deg/s^2");
  app.add_option("--fix-position-sigma", to.fix_position_sigma, "A fix's noise at 100 inliers");
  app.add_option("--fix-rotation-sigma", to.fix_rotation_sigma_deg, "A fix's noise at 100 inliers");
  app.add_option("--gate-sigmas", to.gate_sigmas, "Gate on the innovation");
  return tools::RunMain(&app, argc, argv, [&]() -> int {
    Status st = Localizer::ValidateOptions(lo);
    if (st.ok()) st = Tracker::ValidateOptions(to);
    if (!st.ok()) return Fail(st.message);
    const std::string split = ResolveKaptureSplit(kapture, "query");
    ImageDataset ds;
    st = ReadKapture(split, /*require_poses=*/true, &ds);
    if (!st.ok()) return Fail(st.message);
    std::map<int64_t, Pose> odometry;
    if (!odometry_path.empty()) {
      st = ReadTrajectoryByTimestamp(odometry_path, &odometry);
      if (!st.ok()) return Fail(st.message);
    }
    MappedFile file;
    MapView map;
    st = file.Open(map_path);
    if (st.ok()) st = MapView::Open(file.data(), file.size(), &map);
    if (!st.ok()) return Fail(st.message);

    std::vector<const PosedImage*> order;
    for (const PosedImage& im : ds.images) order.push_back(&im);
    std::stable_sort(order.begin(), order.end(),
                     [](const PosedImage* a, const PosedImage* b) { return a->timestamp < b->timestamp; });
    if (max_frames > 0 && order.size() > max_frames) order.resize(max_frames);
    size_t black_begin = 0, black_end = 0;
    if (!blackout.empty()) {
      const size_t colon = blackout.find(':');
      if (colon == std::string::npos) return Fail("--blackout takes START:LEN");
      black_begin = std::stoul(blackout.substr(0, colon));
      black_end = black_begin + std::stoul(blackout.substr(colon + 1));
    }
    std::vector<Frame> frames(order.size());
    std::fprintf(stderr, "bench_tracker: decoding %zu frames\n", frames.size());
    for (size_t k = 0; k < frames.size(); ++k) {
      Frame& f = frames[k];
      f.im = order[k];
      f.bgr = vloc::ReadImagePixels(f.im->path);
      if (f.bgr.empty()) return Fail("cannot read " + f.im->path);
      if (k >= black_begin && k < black_end) f.bgr.setTo(cv::Scalar::all(0));
      const vloc_camera vc = ToVlocCamera(f.im->camera);
      st = capi::ToCamera(vc, &f.camera);
      if (!st.ok()) return Fail(st.message);
      auto acc = ds.accelerometer.find(f.im->timestamp);
      if (acc != ds.accelerometer.end()) {
        f.has_gravity = true;
        f.gravity.kind = GravityKind::kAccelerometer;
        for (int i = 0; i < 3; ++i) f.gravity.v[i] = acc->second[i];
      }
      auto o = odometry.find(f.im->timestamp);
      auto prev = k > 0 ? odometry.find(frames[k - 1].im->timestamp) : odometry.end();
      if (o != odometry.end() && prev != odometry.end()) {
        f.has_motion = true;
        f.motion = o->second * prev->second.Inverse();
      }
    }

    std::filesystem::create_directories(out_dir);
    Localizer cold(&map, lo);
    cold.WarmUp();
    Tracker plain(&map, lo, to), with_motion(&map, lo, to);
    plain.localizer().WarmUp();
    with_motion.localizer().WarmUp();
    std::vector<Run> runs(odometry.empty() ? 2 : 3);
    runs[0].name = "frame-by-frame";
    runs[1].name = "tracker";
    if (runs.size() > 2) runs[2].name = "tracker+odometry";
    for (Run& r : runs) {
      const std::string base = out_dir + "/" + r.name;
      r.poses = std::fopen((base + ".txt").c_str(), "w");
      r.jsonl = std::fopen((base + ".jsonl").c_str(), "w");
      if (!r.poses || !r.jsonl) return Fail("cannot write under " + out_dir);
    }
    const auto track = [&](Tracker& t, Run& run, const Frame& f, const ImageView& view, bool motion) {
      TrackResult tr;
      LocalizeResult fix;
      const Status s = t.Push(double(f.im->timestamp) * 1e-6, view, f.camera,
                              f.has_gravity ? &f.gravity : nullptr,
                              motion && f.has_motion ? &f.motion : nullptr, &tr, &fix);
      if (!s.ok()) return s;
      if (tr.state == TrackState::kTracking && tr.path == LocalizePath::kPrior) {
        run.AddTimes(fix.times, tr.total_ms);
      }
      run.Write(f, tr.state != TrackState::kLost, tr.pose,
                {{"status", fix.status == StatusCode::kOk ? "ok" : "not localised"},
                 {"state", tools::TrackStateName(uint32_t(tr.state))},
                 {"path", tools::PathName(uint32_t(tr.path))},
                 {"fix", tools::FixUseName(uint32_t(tr.fix))},
                 {"inliers", fix.num_inliers},
                 {"times_ms", {{"total", tr.total_ms}}}});
      return Status::Ok();
    };
    Progress progress("tracking", frames.size(), false);
    for (const Frame& f : frames) {
      ImageView view;
      view.format = PixelFormat::kBgr8;
      view.width = uint32_t(f.bgr.cols);
      view.height = uint32_t(f.bgr.rows);
      view.stride = uint32_t(f.bgr.step[0]);
      view.data = f.bgr.data;
      LocalizeResult r;
      st = cold.Localize(view, f.camera, f.has_gravity ? &f.gravity : nullptr, &r);
      if (!st.ok()) return Fail(f.im->name + ": " + st.message);
      runs[0].AddTimes(r.times, r.times.total_ms);
      runs[0].Write(f, r.status == StatusCode::kOk, r.pose,
                    {{"status", r.status == StatusCode::kOk ? "ok" : "not localised"},
                     {"inliers", r.num_inliers},
                     {"times_ms", {{"total", r.times.total_ms}}}});
      st = track(plain, runs[1], f, view, false);
      if (st.ok() && runs.size() > 2) st = track(with_motion, runs[2], f, view, true);
      if (!st.ok()) return Fail(f.im->name + ": " + st.message);
      progress.Advance();
    }
    progress.Finish();
    nlohmann::ordered_json all;
    for (Run& r : runs) {
      std::fclose(r.poses);
      std::fclose(r.jsonl);
      const nlohmann::ordered_json rep =
          EvaluateSequence(split, ds, r.est, out_dir + "/" + r.name + ".jsonl");
      all[r.name] = rep;
      if (!json) {
        std::printf("== %s\n", r.name.c_str());
        PrintSequenceReport(rep);
      }
    }
    // Per-stage medians: cold frames against tracked ones.
    const auto row = [&](const char* stage, const std::vector<double>& a,
                         const std::vector<double>& b) {
      const double ma = Median(a), mb = Median(b);
      if (!json) std::printf("| %-8s | %8.2f | %8.2f | %5.2f |\n", stage, ma, mb, ma > 0 ? mb / ma : 0);
      all["stages_ms"][stage] = {{"cold", ma}, {"tracked", mb}};
    };
    const Run& c = runs[0];
    const Run& t = runs[1];
    if (!json) {
      std::printf("\nper-stage medians, ms (cold: %zu frame-by-frame frames; tracked: %zu frames "
                  "tracked on the prior path, tracker without odometry)\n",
                  c.total.size(), t.total.size());
      std::printf("| stage    |     cold |  tracked | ratio |\n|---|---|---|---|\n");
    }
    row("convert", c.convert, t.convert);
    row("extract", c.extract, t.extract);
    row("search", c.search, t.search);
    row("vote", c.vote, t.vote);
    row("verify", c.verify, t.verify);
    row("pose", c.pose, t.pose);
    row("total", c.total, t.total);
    if (json) std::printf("%s\n", all.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    return 0;
  });
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) { return vloc::Main(argc, argv); }
