// capture_and_localize: frames from a camera or from files, the accelerometer
// from a sensor or a recording, each frame paired with the nearest gravity
// sample (20 ms tolerance) and localised through the public C API. One JSON
// line per localised frame on stdout; a summary line on stderr at the end.
//
// Public headers only (vloc/vloc.h, vloc/platform.hpp), CLI11 and nlohmann-json:
// this folder builds on its own against an installed vloc (README.md).
//
// Sources are URIs, opened by whichever backend registered the scheme:
//   --source v4l2:/dev/video0 | libcamera:0 | files:DIR_OR_VIDEO | kapture:DIR
//   --imu iio:device0 | kapture:DIR
//
// Two ways to run:
//   default      one thread captures and localises in turn; the localizer reads
//                the source's buffer in place (no copy). A camera's driver
//                drops frames meanwhile; the summary counts them from the
//                sequence numbers.
//   --skip-busy  a worker thread localises while the capture thread keeps
//                reading; a frame that arrives while the worker is busy is
//                dropped and counted; the one handed over is copied first, as
//                the source recycles its buffer on the next read.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vloc/platform.hpp"
#include "vloc/vloc.h"

namespace {

namespace platform = vloc::platform;
using platform::Frame;
using platform::NextResult;
using platform::Status;
using Json = nlohmann::ordered_json;

int Fail(const std::string& msg) {
  std::cerr << "capture_and_localize: " << msg << "\n";
  return 1;
}

// `v` to `digits` decimals, for fields that a person reads (times, confidence).
double Rounded(double v, int digits) {
  const double k = std::pow(10.0, digits);
  return std::round(v * k) / k;
}

// The one call to vloc_localizer_create: its message says which option is wrong.
vloc_status CreateLocalizer(const vloc_map* map, const vloc_localizer_options& options,
                            vloc_localizer** out, std::string* error) {
  char message[256] = "";
  const vloc_status st = vloc_localizer_create(map, &options, out, message, sizeof(message));
  if (st != VLOC_OK) {
    *error = std::string("cannot create a localizer: ") + message + " (" + vloc_status_str(st) + ")";
  }
  return st;
}

// What is localised: a frame's pixels (borrowed or copied) and what came with them.
struct Job {
  Frame frame;  // frame.image may point into `copy`
  platform::ImageBuffer copy;
  bool has_gravity = false;
  vloc_gravity gravity{};
  int64_t gravity_dt_ns = 0;
};

struct Counters {
  size_t captured = 0, localised = 0, not_localised = 0, errors = 0, dropped_busy = 0,
         dropped_by_source = 0, no_gravity = 0;
};

class Localiser {
 public:
  // With a tracker (not NULL) frames go through it (vloc_tracker_push): a
  // pose per frame, and far less work per frame once it has a track.
  Localiser(const vloc_map* map, vloc_localizer* loc, vloc_tracker* tracker, bool use_gravity)
      : map_(map), loc_(loc), tracker_(tracker), use_gravity_(use_gravity) {}

  // Localises one job and prints its JSON line.
  void Run(const Job& job, Counters* counters) {
    const Frame& f = job.frame;
    vloc_result r{};
    r.struct_size = sizeof(r);
    vloc_track_result tr{};
    tr.struct_size = sizeof(tr);
    std::string error;
    vloc_status st;
    const auto start = std::chrono::steady_clock::now();
    if (!f.has_camera) {
      st = VLOC_ERROR_INVALID_ARGUMENT;
      error = "the frame has no intrinsics; give --intrinsics fx,fy,cx,cy";
    } else {
      const vloc_gravity* g = (use_gravity_ && job.has_gravity) ? &job.gravity : nullptr;
      if (tracker_ != nullptr) {
        st = vloc_tracker_push(tracker_, double(f.timestamp_ns) * 1e-9, &f.image, &f.camera, g,
                               nullptr, &tr, &r);
        if (st != VLOC_OK) error = vloc_tracker_last_error(tracker_);
        // The frame's answer is the tracker's: a pose unless it is lost.
        if (st == VLOC_OK && tr.state == VLOC_TRACK_LOST) st = VLOC_NOT_LOCALISED;
        if (st == VLOC_OK) {
          r.qw = tr.qw, r.qx = tr.qx, r.qy = tr.qy, r.qz = tr.qz;
          r.tx = tr.tx, r.ty = tr.ty, r.tz = tr.tz;
          for (int k = 0; k < 3; ++k) r.position[k] = tr.position[k];
          r.confidence = tr.confidence;
        }
      } else {
        st = vloc_localize(loc_, &f.image, &f.camera, g, &r);
        if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) error = vloc_localizer_last_error(loc_);
      }
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (st == VLOC_OK) ++counters->localised;
    else if (st == VLOC_NOT_LOCALISED) ++counters->not_localised;
    else ++counters->errors;

    Json j;
    j["frame"] = f.sequence;
    if (!f.name.empty()) j["name"] = f.name;
    j["timestamp_ns"] = f.timestamp_ns;
    j["width"] = f.image.width;
    j["height"] = f.image.height;
    j["format"] = platform::PixelFormatName(f.image.format);
    j["status"] = vloc_status_str(st);
    const bool ok = st == VLOC_OK;
    for (const auto& [key, value] : {std::pair<const char*, double>{"qw", r.qw}, {"qx", r.qx},
                                     {"qy", r.qy}, {"qz", r.qz}, {"tx", r.tx}, {"ty", r.ty},
                                     {"tz", r.tz}}) {
      j[key] = ok ? Json(value) : Json(nullptr);
    }
    j["position"] = ok ? Json::array({r.position[0], r.position[1], r.position[2]}) : Json(nullptr);
    const bool ran = ok || st == VLOC_NOT_LOCALISED;
    j["confidence"] = Rounded(ran ? r.confidence : 0.0, 4);
    j["inliers"] = ran ? r.num_inliers : 0;
    const char* db = ran && r.db_image_index != UINT32_MAX
                         ? vloc_map_image_name(map_, r.db_image_index)
                         : nullptr;
    j["db_image"] = db ? Json(db) : Json(nullptr);
    j["refusal"] = st == VLOC_NOT_LOCALISED ? Json(vloc_refusal_str(r.refusal)) : Json(nullptr);
    j["retried"] = r.retried != 0;
    j["time_ms"] = Rounded(ms, 2);
    if (job.has_gravity && use_gravity_) {
      j["gravity"] = {job.gravity.v[0], job.gravity.v[1], job.gravity.v[2]};
      j["gravity_dt_ms"] = double(job.gravity_dt_ns) / 1e6;
    } else {
      j["gravity"] = nullptr;
      j["gravity_dt_ms"] = nullptr;
    }
    j["used_gravity"] = ran && r.used_gravity;
    if (tracker_ != nullptr) {
      static const char* const kStates[] = {"lost", "tracking", "relocalised", "predicted"};
      static const char* const kPaths[] = {"none", "global", "prior", "prior+global"};
      j["state"] = ran && tr.state < 4 ? kStates[tr.state] : "lost";
      j["path"] = ran && tr.path < 4 ? kPaths[tr.path] : "none";
    }
    if (!error.empty()) j["error"] = error;
    std::cout << j.dump() << std::endl;  // one line, flushed: a consumer reads it at once
  }

 private:
  const vloc_map* map_;
  vloc_localizer* loc_;
  vloc_tracker* tracker_;
  bool use_gravity_;
};

// Reads an IMU source into the pairer: all at once for a recording, on a
// thread for a sensor.
class ImuFeeder {
 public:
  ImuFeeder(platform::ImuSource* src, platform::GravityPairer* pairer) : src_(src), pairer_(pairer) {}
  ~ImuFeeder() { StopThread(); }

  Status Start() {
    Status st = src_->Start();
    if (!st.ok()) return st;
    if (!src_->live()) {
      for (;;) {
        platform::ImuSample s;
        NextResult r;
        st = src_->Next(&s, 0, &r);
        if (!st.ok()) return st;
        if (r == NextResult::kEndOfStream) return Status::Ok();
        if (r == NextResult::kFrame) pairer_->Add(s);
      }
    }
    thread_ = std::thread([this] {
      while (!quit_) {
        platform::ImuSample s;
        NextResult r;
        Status st = src_->Next(&s, 100, &r);
        if (!st.ok()) {
          std::cerr << "capture_and_localize: IMU: " << st.message << "\n";
          return;
        }
        if (r == NextResult::kEndOfStream) return;
        if (r == NextResult::kFrame) pairer_->Add(s);
      }
    });
    return Status::Ok();
  }

  void StopThread() {
    quit_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  platform::ImuSource* src_;
  platform::GravityPairer* pairer_;
  std::thread thread_;
  std::atomic<bool> quit_{false};
};

int List(const platform::ImuOptions& imu_options) {
  const std::vector<platform::DeviceInfo> cameras = platform::ListFrameDevices();
  const std::vector<platform::DeviceInfo> imus = platform::ListImuDevices(imu_options);
  if (cameras.empty()) std::cout << "no camera\n";
  for (const auto& d : cameras) std::cout << d.uri << "  " << d.description << "\n";
  if (imus.empty()) std::cout << "no accelerometer\n";
  for (const auto& d : imus) std::cout << d.uri << "  " << d.description << "\n";
  return 0;
}

struct Args {
  std::string map, source, imu, intrinsics, format, imu_axes, iio_root = "/", solver = "auto";
  uint32_t width = 1280, height = 720, max_image_size = 0, max_features = 0;
  double gravity_tolerance_ms = 20.0;
  int64_t time_unit_ns = 1;
  unsigned long max_frames = 0;
  int timeout_ms = 5000;
  bool list = false, realtime = false, skip_busy = false, no_gravity = false;
  std::string track = "auto";
};

int Run(const Args& a) {
  platform::ImuOptions imu_options;
  imu_options.root = a.iio_root;
  imu_options.time_unit_ns = a.time_unit_ns;
  if (!a.imu_axes.empty()) {
    Status st = platform::ParseAxisMapping(a.imu_axes, &imu_options.axes);
    if (!st.ok()) return Fail("--imu-axes: " + st.message);
    imu_options.has_axes = true;
  }
  if (a.list) return List(imu_options);

  vloc_localizer_options opt{};
  vloc_localizer_options_default(&opt);
  if (a.max_image_size) opt.max_image_size = a.max_image_size;
  if (a.max_features) opt.max_features = a.max_features;
  opt.solver = a.solver == "pnp"       ? VLOC_SOLVER_PNP
               : a.solver == "upright" ? VLOC_SOLVER_UPRIGHT
                                       : VLOC_SOLVER_AUTO;

  platform::SourceOptions source_options;
  source_options.width = a.width;
  source_options.height = a.height;
  if (!a.format.empty()) source_options.formats = {a.format};
  source_options.realtime = a.realtime;
  source_options.time_unit_ns = a.time_unit_ns;
  if (!a.intrinsics.empty()) {
    Status st = platform::ParseIntrinsics(a.intrinsics, &source_options.camera);
    if (!st.ok()) return Fail("--intrinsics: " + st.message);
    source_options.has_camera = true;
  }

  // The map and the localizer first: a camera should not stream for nothing.
  vloc_map* map = nullptr;
  char msg[512];
  vloc_status vs = vloc_map_open(a.map.c_str(), &map, msg, sizeof(msg));
  if (vs != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(vs) + ")");
  std::unique_ptr<vloc_map, decltype(&vloc_map_close)> map_owner(map, vloc_map_close);
  vloc_localizer* loc = nullptr;
  std::string error;
  if (CreateLocalizer(map, opt, &loc, &error) != VLOC_OK) return Fail(error);
  std::unique_ptr<vloc_localizer, decltype(&vloc_localizer_destroy)> loc_owner(
      loc, vloc_localizer_destroy);

  std::unique_ptr<platform::FrameSource> source;
  Status st = platform::OpenFrameSource(a.source, source_options, &source);
  if (!st.ok()) return Fail(st.message);
  if (source->live() && !source_options.has_camera) {
    return Fail("a camera needs --intrinsics fx,fy,cx,cy (V4L2 and libcamera do not report them)");
  }
  platform::GravityPairer pairer(int64_t(a.gravity_tolerance_ms * 1e6));
  std::unique_ptr<platform::ImuSource> imu;
  std::unique_ptr<ImuFeeder> feeder;
  if (!a.imu.empty()) {
    st = platform::OpenImuSource(a.imu, imu_options, &imu);
    if (!st.ok()) return Fail("IMU: " + st.message);
    feeder = std::make_unique<ImuFeeder>(imu.get(), &pairer);
    st = feeder->Start();
    if (!st.ok()) return Fail("IMU: " + st.message);
  }
  st = source->Start();
  if (!st.ok()) return Fail(st.message);

  // Live cameras are tracked; recordings too with --track (a kapture
  // sequence), not by default (a folder of unrelated photos).
  const bool track = a.track == "on" || (a.track == "auto" && source->live());
  vloc_tracker* tracker = nullptr;
  if (track) {
    vs = vloc_tracker_create(map, &opt, nullptr, &tracker, msg, sizeof(msg));
    if (vs != VLOC_OK) return Fail(std::string("cannot create a tracker: ") + msg);
  }
  std::unique_ptr<vloc_tracker, decltype(&vloc_tracker_destroy)> tracker_owner(
      tracker, vloc_tracker_destroy);
  Counters counters;
  Localiser localiser(map, loc, tracker, !a.no_gravity);
  std::mutex mutex;
  std::condition_variable cond;
  bool busy = false, have_job = false, quit = false;
  Job job;
  std::thread worker;
  if (a.skip_busy) {
    worker = std::thread([&] {
      std::unique_lock<std::mutex> lock(mutex);
      for (;;) {
        cond.wait(lock, [&] { return have_job || quit; });
        if (!have_job) return;
        have_job = false;
        lock.unlock();
        Counters c;
        localiser.Run(job, &c);  // the capture thread leaves `job` alone while busy
        lock.lock();
        counters.localised += c.localised;
        counters.not_localised += c.not_localised;
        counters.errors += c.errors;
        busy = false;
        cond.notify_all();
      }
    });
  }

  int rc = 0;
  bool have_last_seq = false;
  uint64_t last_seq = 0;
  auto done = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return a.max_frames && counters.localised + counters.not_localised + counters.errors >= a.max_frames;
  };
  while (!done()) {
    Frame f;
    NextResult r;
    st = source->Next(&f, a.timeout_ms, &r);
    if (!st.ok()) {
      rc = Fail(st.message);
      break;
    }
    if (r == NextResult::kEndOfStream) break;
    if (r == NextResult::kTimeout) {
      if (source->live()) {
        rc = Fail("no frame within " + std::to_string(a.timeout_ms) + " ms");
        break;
      }
      continue;
    }
    ++counters.captured;
    if (have_last_seq && f.sequence > last_seq + 1) counters.dropped_by_source += f.sequence - last_seq - 1;
    have_last_seq = true;
    last_seq = f.sequence;
    if (a.skip_busy) {
      std::unique_lock<std::mutex> lock(mutex);
      if (busy) {
        ++counters.dropped_busy;
        continue;
      }
      busy = true;
      job.has_gravity = pairer.GravityFor(f.timestamp_ns, &job.gravity, &job.gravity_dt_ns);
      if (imu && !job.has_gravity) ++counters.no_gravity;
      st = job.copy.CopyFrom(f.image);
      if (!st.ok()) {
        busy = false;
        rc = Fail(st.message);
        break;
      }
      job.frame = f;
      job.frame.image = job.copy.view();
      have_job = true;
      cond.notify_all();
    } else {
      Job j;
      j.frame = f;  // borrows the source's buffer until the next Next()
      j.has_gravity = pairer.GravityFor(f.timestamp_ns, &j.gravity, &j.gravity_dt_ns);
      if (imu && !j.has_gravity) ++counters.no_gravity;
      localiser.Run(j, &counters);
    }
  }
  if (a.skip_busy) {
    {
      std::unique_lock<std::mutex> lock(mutex);
      cond.wait(lock, [&] { return !busy; });
      quit = true;
      cond.notify_all();
    }
    worker.join();
  }
  source->Stop();
  if (feeder) feeder->StopThread();
  if (imu) imu->Stop();
  Json summary = {{"source", source->Describe()},
                  {"imu", imu ? Json(imu->Describe()) : Json(nullptr)},
                  {"captured", counters.captured},
                  {"localised", counters.localised},
                  {"not_localised", counters.not_localised},
                  {"errors", counters.errors},
                  {"dropped_busy", counters.dropped_busy},
                  {"dropped_by_source", counters.dropped_by_source},
                  {"frames_without_gravity", counters.no_gravity},
                  {"gravity_tolerance_ms", a.gravity_tolerance_ms}};
  std::cerr << Json{{"summary", summary}}.dump() << std::endl;
  if (counters.errors) rc = 1;
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Localise the frames of a camera or of files against a vloc map, one JSON line "
               "per frame.\n\nSources (this build):\n" +
               platform::DescribeSchemes()};
  app.set_version_flag("--version", std::to_string(VLOC_VERSION_MAJOR) + "." +
                                        std::to_string(VLOC_VERSION_MINOR) + "." +
                                        std::to_string(VLOC_VERSION_PATCH));
  Args a;
  app.add_option("--map", a.map, "the .vloc map");
  app.add_option("--source", a.source,
                 "frames: v4l2:/dev/video0, libcamera:0, files:PATH, kapture:DIR");
  app.add_option("--imu", a.imu, "accelerometer: iio:device0 (iio: the first), kapture:DIR");
  app.add_flag("--list", a.list, "list the cameras and accelerometers found, and exit");
  app.add_option("--intrinsics", a.intrinsics,
                 "fx,fy,cx,cy[,k1,k2,p1,p2]: pixels of --width x --height for cameras, of the "
                 "files' size for files; replaces a kapture folder's own");
  app.add_option("--width", a.width, "camera width to ask for")->capture_default_str();
  app.add_option("--height", a.height, "camera height to ask for")->capture_default_str();
  app.add_option("--format", a.format, "camera pixel format to prefer (YUYV, NV12, MJPG, ...)");
  app.add_option("--imu-axes", a.imu_axes,
                 "r00,...,r22: IMU axes to camera axes, row-major (default for iio: Android "
                 "device axes to the rear camera, 1,0,0,0,-1,0,0,0,-1; for kapture: identity)");
  app.add_option("--iio-root", a.iio_root, "prefix of /sys and /dev for iio: (tests)");
  app.add_option("--gravity-tolerance-ms", a.gravity_tolerance_ms,
                 "pair a frame with a sample at most this far in time")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--time-unit-ns", a.time_unit_ns, "kapture timestamps times this are nanoseconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--realtime", a.realtime, "play files at the pace of their timestamps");
  app.add_option("--track", a.track,
                 "frames through the tracker (a pose per frame, cheaper once tracking): auto "
                 "(live cameras), on (also recordings: a kapture sequence), off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  app.add_flag("--skip-busy", a.skip_busy, "localise on a worker thread; drop frames while it is busy");
  app.add_option("--max-frames", a.max_frames, "stop after this many frames localised (0: all)");
  app.add_option("--timeout-ms", a.timeout_ms, "wait at most this long for a camera frame")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--solver", a.solver, "pose solver")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "pnp", "upright"}));
  app.add_option("--max-image-size", a.max_image_size, "longest image side the localizer uses");
  app.add_option("--max-features", a.max_features, "features the localizer extracts");
  app.add_flag("--no-gravity", a.no_gravity, "do not pass gravity even when paired");
  try {
    app.parse(argc, argv);
    if (!a.list && a.map.empty()) throw CLI::RequiredError("--map");
    if (!a.list && a.source.empty()) throw CLI::RequiredError("--source");
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, the version or the error
    return code == 0 ? 0 : 2;
  }
  try {
    return Run(a);
  } catch (const std::exception& e) {
    return Fail(std::string("internal error: ") + e.what());
  }
}
