// IMU sources, the same shape as FrameSource (capture.h), and the pairing of
// each camera frame with the accelerometer sample nearest to it in time.
//
// A sample is the accelerometer's specific force in the CAMERA frame (x right,
// y down, z forward), m/s^2: at rest it points away from the ground, about
// (0, -9.8, 0) for an upright camera. That is exactly what vloc_localize takes
// as VLOC_GRAVITY_ACCELEROMETER. Sources rotate from their sensor's axes into
// the camera frame with a configurable 3x3 matrix (AxisMapping).
#ifndef VLOC_PLATFORM_IMU_H_
#define VLOC_PLATFORM_IMU_H_

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include "common/status.h"
#include "platform/capture.h"
#include "vloc/vloc.h"

namespace vloc {
namespace platform {

struct ImuSample {
  int64_t timestamp_ns = 0;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // camera frame, m/s^2, specific force
};

class ImuSource {
 public:
  virtual ~ImuSource() = default;
  virtual Status Open() = 0;
  virtual Status Start() = 0;
  // As FrameSource::Next: an error, or Ok with *result saying whether a sample came.
  virtual Status Next(ImuSample* out, int timeout_ms, NextResult* result) = 0;
  virtual void Stop() = 0;
  // True for sensors (samples arrive in real time), false for recordings.
  virtual bool live() const = 0;
  virtual std::string Describe() const = 0;
};

// ---------------------------------------------------------------- axes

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
Eigen::Matrix3d AndroidDeviceToCamera();

// Checks that `m` is orthogonal (M^T M = I within 1e-6), so it only re-labels and
// flips axes. A determinant of -1 is allowed on purpose: it is how a sign
// convention (gravity vs. specific force) is corrected.
Status ValidateAxisMapping(const Eigen::Matrix3d& m);

// Parses nine comma-separated numbers, row-major, e.g. "1,0,0,0,-1,0,0,0,-1",
// and validates them.
Status ParseAxisMapping(const std::string& text, Eigen::Matrix3d* m);

// ------------------------------------------------------------- pairing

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
class GravityPairer {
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

#endif  // VLOC_PLATFORM_IMU_H_
