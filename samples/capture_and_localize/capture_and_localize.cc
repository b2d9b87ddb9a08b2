// capture_and_localize: frames from a camera (V4L2 or libcamera) or from files,
// the accelerometer from Linux IIO or a kapture recording, each frame paired
// with the nearest gravity sample (20 ms tolerance) and localised through the
// public C API. One JSON line per localised frame on stdout; a summary line on
// stderr at the end.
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
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/timer.h"
#include "platform/capture.h"
#include "platform/imu.h"
#include "tooling/args.h"
#include "tooling/json.h"
#include "vloc/vloc.h"
#ifdef VLOC_HAVE_PLATFORM_FILES
#include "platform/files/files_source.h"
#endif
#ifdef VLOC_HAVE_PLATFORM_V4L2
#include "platform/v4l2/v4l2_source.h"
#endif
#ifdef VLOC_HAVE_PLATFORM_LIBCAMERA
#include "platform/libcamera/libcamera_source.h"
#endif
#ifdef VLOC_HAVE_PLATFORM_IMU
#include "platform/imu/iio_accelerometer.h"
#include "platform/imu/kapture_imu.h"
#endif

namespace vloc {
namespace {

using platform::Frame;
using platform::FrameSource;
using platform::ImuSource;
using platform::NextResult;

const char* kUsage =
    "usage: capture_and_localize --map FILE (--files PATH | --v4l2 /dev/videoN | --libcamera [ID])\n"
    "                            [--imu iio:DEVICE|kapture:DIR] [options]\n"
    "  --files PATH            a folder of images, a kapture query folder, or a video file\n"
    "  --v4l2 DEVICE           a V4L2 capture device\n"
    "  --libcamera [ID]        a libcamera camera (default: the first)\n"
    "  --list                  list the V4L2 devices, libcamera cameras and IIO accelerometers\n"
    "  --intrinsics fx,fy,cx,cy[,k1,k2,p1,p2]  pixels of --width x --height for cameras, of the\n"
    "                          files' size for files; replaces a kapture folder's own\n"
    "  --width W --height H    camera size to ask for (default 1280x720)\n"
    "  --format FOURCC         camera pixel format to prefer (e.g. YUYV, NV12, MJPG)\n"
    "  --imu iio:DEVICE        Linux IIO accelerometer: iio:device0, iio:NAME, or iio: (first)\n"
    "  --imu kapture:DIR       replay a kapture records_accelerometer.txt\n"
    "  --imu-axes r00,...,r22  IMU axes to camera axes, row-major (default for IIO: Android\n"
    "                          device axes to the rear camera, 1,0,0,0,-1,0,0,0,-1; for\n"
    "                          kapture: identity)\n"
    "  --iio-root DIR          prefix of /sys and /dev for IIO (tests)\n"
    "  --gravity-tolerance-ms T  pair a frame with a sample at most T ms away (default 20)\n"
    "  --time-unit-ns N        kapture timestamps times N are nanoseconds (default 1)\n"
    "  --realtime              play files at the pace of their timestamps\n"
    "  --skip-busy             localise on a worker thread; drop frames while it is busy\n"
    "  --max-frames N          stop after N frames localised\n"
    "  --timeout-ms T          wait at most T ms for a frame before giving up (default 5000)\n"
    "  --solver auto|pnp|upright  --max-image-size N  --max-features N\n"
    "  --no-gravity            do not pass gravity even when paired\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "capture_and_localize: %s\n", msg.c_str());
  return 1;
}

std::string Num(double v, const char* fmt = "%.9g") { return JsonNumber(v, fmt); }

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
  Localiser(vloc_map* map, vloc_localizer* loc, bool use_gravity)
      : map_(map), loc_(loc), use_gravity_(use_gravity) {}

  // Localises one job and prints its JSON line.
  void Run(const Job& job, Counters* counters) {
    const Frame& f = job.frame;
    vloc_result r{};
    r.struct_size = sizeof(r);
    std::string error;
    vloc_status st;
    Timer timer;
    if (!f.has_camera) {
      st = VLOC_ERROR_INVALID_ARGUMENT;
      error = "the frame has no intrinsics; give --intrinsics fx,fy,cx,cy";
    } else {
      const vloc_gravity* g = (use_gravity_ && job.has_gravity) ? &job.gravity : nullptr;
      st = vloc_localize(loc_, &f.image, &f.camera, g, &r);
      if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) error = vloc_localizer_last_error(loc_);
    }
    const double ms = timer.ElapsedMs();
    if (st == VLOC_OK) ++counters->localised;
    else if (st == VLOC_NOT_LOCALISED) ++counters->not_localised;
    else ++counters->errors;
    std::string j = "{\"frame\": " + std::to_string(f.sequence);
    if (!f.name.empty()) j += ", \"name\": " + JsonString(f.name);
    j += ", \"timestamp_ns\": " + std::to_string(f.timestamp_ns);
    j += ", \"width\": " + std::to_string(f.image.width) + ", \"height\": " +
         std::to_string(f.image.height) + ", \"format\": \"" +
         platform::PixelFormatName(f.image.format) + "\"";
    j += ", \"status\": " + JsonString(vloc_status_str(st));
    if (st == VLOC_OK) {
      j += ", \"qw\": " + Num(r.qw) + ", \"qx\": " + Num(r.qx) + ", \"qy\": " + Num(r.qy) +
           ", \"qz\": " + Num(r.qz) + ", \"tx\": " + Num(r.tx) + ", \"ty\": " + Num(r.ty) +
           ", \"tz\": " + Num(r.tz) + ", \"position\": [" + Num(r.position[0]) + ", " +
           Num(r.position[1]) + ", " + Num(r.position[2]) + "]";
    } else {
      j += ", \"qw\": null, \"qx\": null, \"qy\": null, \"qz\": null, \"tx\": null, \"ty\": null, "
           "\"tz\": null, \"position\": null";
    }
    const bool ran = st == VLOC_OK || st == VLOC_NOT_LOCALISED;
    j += ", \"confidence\": " + Num(ran ? r.confidence : 0.0, "%.4f");
    j += ", \"inliers\": " + std::to_string(ran ? r.num_inliers : 0);
    const char* db = ran && r.db_image_index != UINT32_MAX ? vloc_map_image_name(map_, r.db_image_index)
                                                           : nullptr;
    j += ", \"db_image\": " + (db ? JsonString(db) : std::string("null"));
    j += ", \"time_ms\": " + Num(ms, "%.2f");
    if (job.has_gravity && use_gravity_) {
      j += ", \"gravity\": [" + Num(job.gravity.v[0], "%.6f") + ", " + Num(job.gravity.v[1], "%.6f") +
           ", " + Num(job.gravity.v[2], "%.6f") + "], \"gravity_dt_ms\": " +
           Num(double(job.gravity_dt_ns) / 1e6, "%.3f");
    } else {
      j += ", \"gravity\": null, \"gravity_dt_ms\": null";
    }
    j += std::string(", \"used_gravity\": ") + (ran && r.used_gravity ? "true" : "false");
    if (!error.empty()) j += ", \"error\": " + JsonString(error);
    j += "}\n";
    std::fputs(j.c_str(), stdout);
    std::fflush(stdout);
  }

 private:
  vloc_map* map_;
  vloc_localizer* loc_;
  bool use_gravity_;
};

// Reads an IMU source into the pairer: all at once for a recording, on a
// thread for a sensor.
class ImuFeeder {
 public:
  ImuFeeder(ImuSource* src, platform::GravityPairer* pairer) : src_(src), pairer_(pairer) {}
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
          std::fprintf(stderr, "capture_and_localize: IMU: %s\n", st.message.c_str());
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
  ImuSource* src_;
  platform::GravityPairer* pairer_;
  std::thread thread_;
  std::atomic<bool> quit_{false};
};

// Inserts an empty value after a bare "--libcamera" so that the flag parser,
// which wants a value for it, accepts "--libcamera" alone.
std::vector<std::string> NormaliseArgs(int argc, char** argv) {
  std::vector<std::string> a;
  for (int i = 0; i < argc; ++i) {
    a.push_back(argv[i]);
    if (std::strcmp(argv[i], "--libcamera") == 0 &&
        (i + 1 >= argc || std::strncmp(argv[i + 1], "--", 2) == 0)) {
      a.push_back("");
    }
  }
  return a;
}

int List(const std::string& iio_root) {
#ifdef VLOC_HAVE_PLATFORM_V4L2
  const std::vector<platform::V4l2DeviceInfo> v4l2 = platform::EnumerateV4l2Devices();
  if (v4l2.empty()) std::printf("v4l2: no capture device (/dev/video*)\n");
  for (const platform::V4l2DeviceInfo& d : v4l2) {
    std::string fmts;
    for (const auto& f : d.formats) fmts += (fmts.empty() ? "" : " ") + platform::FourccToString(f.fourcc);
    std::printf("v4l2 %s: %s (%s, %s) formats: %s\n", d.path.c_str(), d.card.c_str(), d.driver.c_str(),
                d.bus_info.c_str(), fmts.c_str());
  }
#endif
#ifdef VLOC_HAVE_PLATFORM_LIBCAMERA
  std::vector<platform::LibcameraCameraInfo> cams;
  Status st = platform::ListLibcameraCameras(&cams);
  if (!st.ok()) std::printf("libcamera: %s\n", st.message.c_str());
  else if (cams.empty()) std::printf("libcamera: no camera\n");
  for (const auto& c : cams) {
    std::printf("libcamera %s: model '%s', pixel array %ux%u, pixel %ux%u nm\n", c.id.c_str(),
                c.model.c_str(), c.pixel_array_width, c.pixel_array_height, c.unit_cell_width_nm,
                c.unit_cell_height_nm);
  }
#endif
#ifdef VLOC_HAVE_PLATFORM_IMU
  const std::vector<platform::IioDeviceInfo> iio = platform::ListIioAccelerometers(iio_root);
  if (iio.empty()) std::printf("iio: no accelerometer under %s\n", iio_root.c_str());
  for (const platform::IioDeviceInfo& d : iio) {
    std::printf("iio %s: %s (%s%s)\n", d.id.c_str(), d.name.c_str(), d.polled ? "polled" : "",
                d.buffered ? (d.polled ? ", buffered" : "buffered") : "");
  }
#endif
  return 0;
}

int Run(int argc, char** argv) {
  std::vector<std::string> norm = NormaliseArgs(argc, argv);
  std::vector<char*> av;
  for (std::string& s : norm) av.push_back(&s[0]);
  Args args(int(av.size()), av.data(), 1,
            {"--map", "--files", "--v4l2", "--libcamera", "--imu", "--intrinsics", "--width",
             "--height", "--format", "--imu-axes", "--iio-root", "--gravity-tolerance-ms",
             "--time-unit-ns", "--max-frames", "--timeout-ms", "--solver", "--max-image-size",
             "--max-features"},
            {"--skip-busy", "--realtime", "--no-gravity", "--list", "--help"});
  if (!args.ok()) return Fail(args.error() + "\n" + kUsage);
  if (args.Has("--help")) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.Has("--list")) return List(args.Get("--iio-root", "/"));
  const int sources = int(args.Has("--files")) + int(args.Has("--v4l2")) + int(args.Has("--libcamera"));
  if (sources != 1) return Fail(std::string("give exactly one of --files, --v4l2, --libcamera\n") + kUsage);
  if (!args.Has("--map")) return Fail(std::string("--map is required\n") + kUsage);

  const uint32_t width = uint32_t(args.GetUint("--width", 1280));
  const uint32_t height = uint32_t(args.GetUint("--height", 720));
  const unsigned long max_frames = args.GetUint("--max-frames", 0);
  const int timeout_ms = int(args.GetUint("--timeout-ms", 5000));
  const double tolerance_ms = args.GetDouble("--gravity-tolerance-ms", 20.0);
  const int64_t time_unit_ns = int64_t(args.GetUint("--time-unit-ns", 1));
  vloc_localizer_options opt;
  vloc_localizer_options_default(&opt);
  opt.max_image_size = uint32_t(args.GetUint("--max-image-size", opt.max_image_size));
  opt.max_features = uint32_t(args.GetUint("--max-features", opt.max_features));
  const std::string solver = args.Get("--solver", "auto");
  if (solver == "auto") opt.solver = VLOC_SOLVER_AUTO;
  else if (solver == "pnp") opt.solver = VLOC_SOLVER_PNP;
  else if (solver == "upright") opt.solver = VLOC_SOLVER_UPRIGHT;
  else return Fail("--solver must be auto, pnp or upright");
  if (!args.ok()) return Fail(args.error());
  if (tolerance_ms < 0) return Fail("--gravity-tolerance-ms must not be negative");

  bool has_camera = false;
  vloc_camera camera{};
  if (args.Has("--intrinsics")) {
    Status st = platform::ParseIntrinsics(args.Get("--intrinsics"), &camera);
    if (!st.ok()) return Fail("--intrinsics: " + st.message);
    has_camera = true;
  }

  // The frame source.
  std::unique_ptr<FrameSource> source;
  bool camera_source = false;
  if (args.Has("--files")) {
#ifdef VLOC_HAVE_PLATFORM_FILES
    platform::FilesOptions o;
    o.path = args.Get("--files");
    o.kapture_time_unit_ns = time_unit_ns;
    o.realtime = args.Has("--realtime");
    o.has_camera = has_camera;
    o.camera = camera;
    source = std::make_unique<platform::FilesSource>(o);
#else
    return Fail("this build has no files backend (VLOC_PLATFORM_FILES=OFF)");
#endif
  } else if (args.Has("--v4l2")) {
#ifdef VLOC_HAVE_PLATFORM_V4L2
    if (!has_camera) return Fail("a camera needs --intrinsics fx,fy,cx,cy (V4L2 does not report them)");
    platform::V4l2Options o;
    o.device = args.Get("--v4l2");
    o.width = width;
    o.height = height;
    if (args.Has("--format")) {
      const uint32_t f = platform::FourccFromString(args.Get("--format"));
      if (f == 0) return Fail("--format takes a four-character code such as YUYV");
      o.formats = {f};
    }
    o.has_camera = true;
    o.camera = camera;
    source = std::make_unique<platform::V4l2Source>(o);
    camera_source = true;
#else
    return Fail("this build has no V4L2 backend (VLOC_PLATFORM_V4L2=OFF)");
#endif
  } else {
#ifdef VLOC_HAVE_PLATFORM_LIBCAMERA
    if (!has_camera) {
      return Fail("a camera needs --intrinsics fx,fy,cx,cy (libcamera 0.0.3 has no focal length property)");
    }
    platform::LibcameraOptions o;
    o.camera_id = args.Get("--libcamera");
    o.width = width;
    o.height = height;
    if (args.Has("--format")) o.formats = {args.Get("--format")};
    o.has_camera = true;
    o.camera = camera;
    source = std::make_unique<platform::LibcameraSource>(o);
    camera_source = true;
#else
    return Fail("this build has no libcamera backend (VLOC_PLATFORM_LIBCAMERA=OFF)");
#endif
  }

  // The IMU.
  std::unique_ptr<ImuSource> imu;
  if (args.Has("--imu")) {
#ifdef VLOC_HAVE_PLATFORM_IMU
    const std::string spec = args.Get("--imu");
    Eigen::Matrix3d axes;
    const bool has_axes = args.Has("--imu-axes");
    if (has_axes) {
      Status st = platform::ParseAxisMapping(args.Get("--imu-axes"), &axes);
      if (!st.ok()) return Fail("--imu-axes: " + st.message);
    }
    if (spec.rfind("iio:", 0) == 0) {
      platform::IioOptions o;
      o.root = args.Get("--iio-root", "/");
      o.device = spec.substr(4);
      if (has_axes) o.device_to_camera = axes;
      imu = std::make_unique<platform::IioAccelerometer>(o);
    } else if (spec.rfind("kapture:", 0) == 0) {
      platform::KaptureImuOptions o;
      o.path = spec.substr(8);
      o.time_unit_ns = time_unit_ns;
      if (has_axes) o.to_camera = axes;
      imu = std::make_unique<platform::KaptureImuSource>(o);
    } else {
      return Fail("--imu takes iio:DEVICE or kapture:DIR, not '" + spec + "'");
    }
#else
    return Fail("this build has no IMU backends (VLOC_PLATFORM_IMU=OFF)");
#endif
  }

  // The map and the localizer.
  vloc_map* map = nullptr;
  char msg[512];
  vloc_status vs = vloc_map_open(args.Get("--map").c_str(), &map, msg, sizeof(msg));
  if (vs != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(vs) + ")");
  vloc_localizer* loc = nullptr;
  vs = vloc_localizer_create(map, &opt, &loc, nullptr, 0);
  if (vs != VLOC_OK) {
    vloc_map_close(map);
    return Fail(std::string("cannot create a localizer: ") + vloc_status_str(vs));
  }
  struct Cleanup {
    vloc_map* map;
    vloc_localizer** loc;
    ~Cleanup() {
      vloc_localizer_destroy(*loc);
      vloc_map_close(map);
    }
  } cleanup{map, &loc};

  Status st = source->Open();
  if (!st.ok()) return Fail(st.message);
  platform::GravityPairer pairer(int64_t(tolerance_ms * 1e6));
  std::unique_ptr<ImuFeeder> feeder;
  if (imu) {
    st = imu->Open();
    if (!st.ok()) return Fail("IMU: " + st.message);
    feeder = std::make_unique<ImuFeeder>(imu.get(), &pairer);
    st = feeder->Start();
    if (!st.ok()) return Fail("IMU: " + st.message);
  }
  st = source->Start();
  if (!st.ok()) return Fail(st.message);

  Counters counters;
  Localiser localiser(map, loc, !args.Has("--no-gravity"));
  const bool skip_busy = args.Has("--skip-busy");
  std::mutex mutex;
  std::condition_variable cond;
  bool busy = false, have_job = false, quit = false;
  Job job;
  std::thread worker;
  if (skip_busy) {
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
    return max_frames && counters.localised + counters.not_localised + counters.errors >= max_frames;
  };
  while (!done()) {
    Frame f;
    NextResult r;
    st = source->Next(&f, timeout_ms, &r);
    if (!st.ok()) {
      std::fprintf(stderr, "capture_and_localize: %s\n", st.message.c_str());
      rc = 1;
      break;
    }
    if (r == NextResult::kEndOfStream) break;
    if (r == NextResult::kTimeout) {
      if (camera_source) {
        std::fprintf(stderr, "capture_and_localize: no frame within %d ms\n", timeout_ms);
        rc = 1;
        break;
      }
      continue;
    }
    ++counters.captured;
    if (have_last_seq && f.sequence > last_seq + 1) counters.dropped_by_source += f.sequence - last_seq - 1;
    have_last_seq = true;
    last_seq = f.sequence;
    if (skip_busy) {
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
        std::fprintf(stderr, "capture_and_localize: %s\n", st.message.c_str());
        rc = 1;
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
  if (skip_busy) {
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
  std::fprintf(stderr,
               "{\"summary\": {\"source\": %s, \"imu\": %s, \"captured\": %zu, \"localised\": %zu, "
               "\"not_localised\": %zu, \"errors\": %zu, \"dropped_busy\": %zu, "
               "\"dropped_by_source\": %zu, \"frames_without_gravity\": %zu, "
               "\"gravity_tolerance_ms\": %.3f}}\n",
               JsonString(source->Describe()).c_str(),
               imu ? JsonString(imu->Describe()).c_str() : "null", counters.captured,
               counters.localised, counters.not_localised, counters.errors, counters.dropped_busy,
               counters.dropped_by_source, counters.no_gravity, tolerance_ms);
  if (counters.errors) rc = 1;
  return rc;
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
