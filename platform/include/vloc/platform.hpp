// vloc::platform: frames from cameras and files, accelerometer samples from
// sensors and recordings, and the pairing of the two, for feeding the C API
// (vloc/vloc.h). C++17; this header and vloc.h are all an application includes.
//
// Sources are opened by a URI-like string "scheme:location"; each backend
// registers its scheme when the library loads (after libcamera's pipeline
// handlers: the core names no backend):
//
//   frames  v4l2:/dev/video0      a Video4Linux2 capture device
//           libcamera:0           a libcamera camera by index or id ("libcamera:" the first)
//           files:DIR|VIDEO       a folder of images, a kapture folder, or a video file
//           kapture:DIR           a kapture query folder (records_camera.txt, sensors.txt)
//   IMU     iio:device0           a Linux IIO accelerometer (iio:NAME; "iio:" the first)
//           kapture:DIR           a kapture records_accelerometer.txt, replayed
//
// FrameSourceSchemes() / ImuSourceSchemes() say which this build has.
//
//   std::unique_ptr<vloc::platform::FrameSource> src;
//   vloc::platform::SourceOptions opt;   // size, intrinsics, ...
//   Status st = vloc::platform::OpenFrameSource("v4l2:/dev/video0", opt, &src);
//   if (!st.ok()) ...                    // st.message says what is wrong
//   src->Start();
//   for (;;) {
//     Frame f; NextResult r;
//     st = src->Next(&f, 1000, &r);
//     if (!st.ok() || r == NextResult::kEndOfStream) break;
//     if (r == NextResult::kTimeout) continue;
//     vloc_localize(loc, &f.image, &f.camera, ...);  // f.image borrows the source's buffer
//   }
//   src->Stop();
//
// Ownership: a Frame's pixels belong to the source. They stay valid until the
// next call to Next() or Stop() on that source (a camera buffer goes back to the
// driver then), so a consumer on another thread copies them (ImageBuffer).
//
// Thread safety (libcamera's vocabulary): a source is reentrant: it belongs to
// one thread at a time, and different sources may be used on different
// threads. GravityPairer is thread-safe. The registry is filled before main()
// and only read afterwards.
//
// Timestamps are nanoseconds. Cameras and the IIO accelerometer stamp with
// CLOCK_MONOTONIC; recordings give recorded times scaled by time_unit_ns. To
// pair frames with IMU samples both must use the same clock.
//
// Accelerometer samples are the specific force in the CAMERA frame (x right,
// y down, z forward), m/s^2: at rest about (0, -9.8, 0) for an upright camera,
// which is what vloc_localize takes as VLOC_GRAVITY_ACCELEROMETER.
#ifndef VLOC_PLATFORM_HPP_
#define VLOC_PLATFORM_HPP_

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vloc/vloc.h"

#if defined(_WIN32)
#define VLOC_PLATFORM_API __declspec(dllexport)
#elif defined(__GNUC__)
#define VLOC_PLATFORM_API __attribute__((visibility("default")))
#else
#define VLOC_PLATFORM_API
#endif

namespace vloc {
namespace platform {

// ------------------------------------------------------------------ status

// A vloc_status code and a message a user can act on. Not the SDK's internal
// status type: this header stands on vloc.h alone.
struct Status {
  vloc_status code = VLOC_OK;
  std::string message;
  bool ok() const { return code == VLOC_OK; }
  static Status Ok() { return {}; }
};

// ---------------------------------------------------------------- sources

// What Next() produced when it did not fail.
enum class NextResult {
  kFrame,        // *out holds a frame (or a sample)
  kTimeout,      // nothing arrived within timeout_ms; try again
  kEndOfStream,  // a finite source (files, recordings) has no more
};

struct Frame {
  int64_t timestamp_ns = 0;
  uint64_t sequence = 0;  // the source's frame counter (gaps mean dropped frames)
  // A view of the pixels; see "Ownership" above. struct_size is set.
  vloc_image image{};
  // Intrinsics for `image` at its size, when the source knows them (kapture
  // sensors.txt, or SourceOptions::camera).
  bool has_camera = false;
  vloc_camera camera{};
  // The file or kapture image name for file sources; empty for cameras.
  std::string name;
};

struct ImuSample {
  int64_t timestamp_ns = 0;
  std::array<double, 3> accel{};  // camera frame, m/s^2, specific force
};

// The contract every backend implements, for frames and for IMU samples alike.
template <typename Item>
class Source {
 public:
  virtual ~Source() = default;
  // Finds the device or files and fixes the format; no streaming yet.
  // OpenFrameSource / OpenImuSource have called it already.
  virtual Status Open() = 0;
  // Starts streaming (buffers queued). Open() must have succeeded.
  virtual Status Start() = 0;
  // Waits at most timeout_ms (0: do not wait, < 0: wait as long as it takes) for
  // the next item. Returns an error status, or Ok with *result saying what came.
  virtual Status Next(Item* out, int timeout_ms, NextResult* result) = 0;
  // Stops streaming; the last frame's pixels are released. Safe to call twice.
  virtual void Stop() = 0;
  // True for devices: items keep coming whether or not they are read, so a slow
  // consumer must drop some. False for files and recordings: items wait.
  virtual bool live() const = 0;
  // One line saying what the source is, e.g. "v4l2 /dev/video0 YUYV 1280x720".
  virtual std::string Describe() const = 0;
};
using FrameSource = Source<Frame>;
using ImuSource = Source<ImuSample>;

// A 3x3 matrix, row-major: sensor (or device) axes to camera axes.
using AxisMatrix = std::array<double, 9>;

// What a frame backend takes; each uses what applies to it.
struct SourceOptions {
  // Cameras: the size to ask for (the driver picks the nearest; 0 x 0 keeps the
  // device's own), pixel formats in order of preference ("YUYV", "NV12",
  // "MJPG", libcamera names...; empty: the backend's order), and buffers.
  uint32_t width = 1280, height = 720;
  std::vector<std::string> formats;
  uint32_t buffer_count = 0;  // 0: the backend's default
  // Intrinsics for every frame: for cameras given at width x height, for files
  // at the files' own size; scaled to each frame's size. For kapture they
  // replace sensors.txt. Cameras report none, so they need these.
  bool has_camera = false;
  vloc_camera camera{};
  // Decode compressed frames (MJPEG, JPEG files) to GRAY8 instead of BGR8.
  bool gray = false;
  // Files: deliver frames at the pace of their timestamps, as a camera would.
  bool realtime = false;
  // Image folders: the time between frames (default 30 frames a second).
  int64_t frame_period_ns = 33333333;
  // kapture leaves the unit of its integer timestamps to the dataset: a
  // timestamp times this is nanoseconds. Keep it equal to ImuOptions' to pair.
  int64_t time_unit_ns = 1;
};

// What an IMU backend takes.
struct ImuOptions {
  // Sensor axes to camera axes; without it each backend has its default (IIO:
  // Android device axes to the rear camera, AndroidDeviceToCamera(); kapture:
  // the identity, as the datasets record in the camera frame).
  bool has_axes = false;
  AxisMatrix axes{};
  // IIO: the prefix of /sys and /dev (a fake tree in tests).
  std::string root = "/";
  // Recordings: a timestamp times this is nanoseconds.
  int64_t time_unit_ns = 1;
};

// Opens "scheme:location" with the backend registered for `scheme` and calls
// its Open(); on success *out is ready for Start(). An unknown scheme is
// VLOC_ERROR_INVALID_ARGUMENT with a message listing the schemes built in.
// On failure *out is reset.
VLOC_PLATFORM_API Status OpenFrameSource(const std::string& uri, const SourceOptions& options,
                                         std::unique_ptr<FrameSource>* out);
VLOC_PLATFORM_API Status OpenImuSource(const std::string& uri, const ImuOptions& options,
                                       std::unique_ptr<ImuSource>* out);

// The schemes this build has, sorted.
VLOC_PLATFORM_API std::vector<std::string> FrameSourceSchemes();
VLOC_PLATFORM_API std::vector<std::string> ImuSourceSchemes();

// A device present on this machine, as a URI to open and a line about it.
struct DeviceInfo {
  std::string uri;
  std::string description;
};
// The cameras and accelerometers the backends find (files schemes list none).
VLOC_PLATFORM_API std::vector<DeviceInfo> ListFrameDevices();
VLOC_PLATFORM_API std::vector<DeviceInfo> ListImuDevices(const ImuOptions& options);

// ----------------------------------------------------------- registration

// A backend: its scheme, a line for help texts, how to make a source for a
// location (without opening it), and optionally how to list its devices.
struct FrameBackend {
  const char* scheme;
  const char* summary;
  Status (*create)(const std::string& location, const SourceOptions& options,
                   std::unique_ptr<FrameSource>* out);
  std::vector<DeviceInfo> (*list)();  // may be null
};
struct ImuBackend {
  const char* scheme;
  const char* summary;
  Status (*create)(const std::string& location, const ImuOptions& options,
                   std::unique_ptr<ImuSource>* out);
  std::vector<DeviceInfo> (*list)(const ImuOptions& options);  // may be null
};

// A backend file defines one of these at namespace scope; its constructor adds
// the backend to the registry. An application may register its own the same
// way. A second registration of a scheme replaces nothing and is reported by
// FrameSourceSchemes() only once (the first wins).
class VLOC_PLATFORM_API FrameBackendRegistrar {
 public:
  explicit FrameBackendRegistrar(const FrameBackend& backend);
};
class VLOC_PLATFORM_API ImuBackendRegistrar {
 public:
  explicit ImuBackendRegistrar(const ImuBackend& backend);
};

// The summaries of the registered schemes, one "scheme:  summary" a line.
VLOC_PLATFORM_API std::string DescribeSchemes();

// ----------------------------------------------------------------- images

// "GRAY8", "NV12", ... ; "unknown" for a value outside the enum.
VLOC_PLATFORM_API const char* PixelFormatName(vloc_pixel_format format);

// Bytes per pixel of the first plane (NV12: 1, YUYV: 2, RGB8: 3, ...); 0 if unknown.
VLOC_PLATFORM_API uint32_t BytesPerPixel(vloc_pixel_format format);

// A vloc_camera with struct_size set, no distortion.
VLOC_PLATFORM_API vloc_camera MakeCamera(double fx, double fy, double cx, double cy);

// Scales intrinsics given for a `from_w` x `from_h` image to `to_w` x `to_h`
// (pixel centres at integer coordinates, as vloc-localize does). A zero `from`
// size means "already at the target size".
VLOC_PLATFORM_API vloc_camera ScaleCamera(const vloc_camera& camera, uint32_t from_w,
                                          uint32_t from_h, uint32_t to_w, uint32_t to_h);

// Parses "fx,fy,cx,cy" or "fx,fy,cx,cy,k1,k2,p1,p2" (OPENCV order). Focal
// lengths must be positive and every value finite.
VLOC_PLATFORM_API Status ParseIntrinsics(const std::string& text, vloc_camera* camera);

// A copy of a frame's pixels that the caller owns, tightly packed: for handing a
// frame to another thread while the source recycles its buffer.
class VLOC_PLATFORM_API ImageBuffer {
 public:
  Status CopyFrom(const vloc_image& image);
  // Valid until the next CopyFrom or the buffer's destruction.
  const vloc_image& view() const { return view_; }
  bool empty() const { return view_.data == nullptr; }

 private:
  std::vector<uint8_t> bytes_;
  vloc_image view_{};
};

// Monotonic clock in nanoseconds: what V4L2, libcamera and IIO stamp with.
VLOC_PLATFORM_API int64_t MonotonicNowNs();

// ------------------------------------------------------------------- axes

// The default mapping from the device axes that Android (and the Linux IIO
// mount-matrix convention, once the mount matrix is applied) uses to the camera
// frame of the REAR camera, image upright in the device's natural orientation:
//   device x: right, along the screen   -> camera x (right)      : x_cam =  x_dev
//   device y: up, along the screen      -> camera y is down      : y_cam = -y_dev
//   device z: out of the screen, toward the user; the rear camera looks the
//             other way                 -> camera z (forward)    : z_cam = -z_dev
// so R = diag(1, -1, -1). A phone held upright reads (0, +9.8, 0) in device
// axes and (0, -9.8, 0) in camera axes. A front (selfie) camera, a sensor
// mounted in landscape, or a driver that reports gravity instead of specific
// force (the opposite sign) each need their own matrix.
VLOC_PLATFORM_API AxisMatrix AndroidDeviceToCamera();

// Checks that `m` is orthogonal (M^T M = I within 1e-6), so it only re-labels and
// flips axes. A determinant of -1 is allowed on purpose: it is how a sign
// convention (gravity vs. specific force) is corrected.
VLOC_PLATFORM_API Status ValidateAxisMapping(const AxisMatrix& m);

// Parses nine comma-separated numbers, row-major, e.g. "1,0,0,0,-1,0,0,0,-1"
// (';' may separate rows), and validates them.
VLOC_PLATFORM_API Status ParseAxisMapping(const std::string& text, AxisMatrix* m);

// ---------------------------------------------------------------- pairing

// Keeps the recent accelerometer samples and gives a frame the one nearest to it
// in time, or nothing when the nearest is further than the tolerance.
//
// The default tolerance, 20 ms, comes from two numbers: an accelerometer at 50 Hz
// or more always has a sample within 10 ms of any instant, and 20 ms still
// covers a 25 Hz sensor or a frame that arrives before its next sample; while a
// hand-held camera turning at 1 rad/s moves the gravity direction by only about
// 1.1 degrees in 20 ms, which the upright solver tolerates. Further away the
// sample describes another attitude, and localising without gravity is the
// better choice.
//
// Thread-safe: one thread may Add while another calls Nearest.
class VLOC_PLATFORM_API GravityPairer {
 public:
  static constexpr int64_t kDefaultToleranceNs = 20 * 1000 * 1000;

  explicit GravityPairer(int64_t tolerance_ns = kDefaultToleranceNs, size_t capacity = 4096);

  // Samples may come slightly out of order; they are kept sorted. When more than
  // `capacity` are held the oldest are dropped.
  void Add(const ImuSample& sample);

  // The sample nearest to `timestamp_ns` if |dt| <= tolerance (ties go to the
  // earlier sample). `dt_ns` (optional) gets sample time minus frame time.
  bool Nearest(int64_t timestamp_ns, ImuSample* out, int64_t* dt_ns = nullptr) const;

  // Fills a vloc_gravity (VLOC_GRAVITY_ACCELEROMETER) from Nearest().
  bool GravityFor(int64_t timestamp_ns, vloc_gravity* gravity, int64_t* dt_ns = nullptr) const;

  int64_t tolerance_ns() const { return tolerance_ns_; }
  size_t size() const;

 private:
  const int64_t tolerance_ns_;
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::deque<ImuSample> samples_;  // sorted by timestamp
};

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_HPP_
