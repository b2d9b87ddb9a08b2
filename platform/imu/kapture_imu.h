// Replays a kapture records_accelerometer.txt (kapture 1.1:
// "timestamp, device_id, x_acc, y_acc, z_acc", m/s^2, read with
// kapture_text.h) as an ImuSource, in timestamp order, as fast as it is read.
// Registered as the IMU scheme kapture:PATH.
//
// The datasets vloc tests on record the accelerometer in the camera frame
// already (datasets/README.md), so the default mapping is the identity; give
// another for a recording in device axes.
#ifndef VLOC_PLATFORM_IMU_KAPTURE_IMU_H_
#define VLOC_PLATFORM_IMU_KAPTURE_IMU_H_

#include <cstdint>
#include <string>
#include <vector>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

struct KaptureImuOptions {
  // A kapture split (holding sensors/), its sensors/ folder, a dataset holding
  // query/sensors/, or the records_accelerometer.txt file itself.
  std::string path;
  std::string device_id;  // only this accelerometer's records; "" : all
  // Sample time = kapture timestamp * time_unit_ns (keep it equal to the frame
  // source's kapture_time_unit_ns so that they pair).
  int64_t time_unit_ns = 1;
  AxisMatrix to_camera = {1, 0, 0, 0, 1, 0, 0, 0, 1};
};

class KaptureImuSource : public ImuSource {
 public:
  explicit KaptureImuSource(KaptureImuOptions options);

  Status Open() override;
  Status Start() override;
  Status Next(ImuSample* out, int timeout_ms, NextResult* result) override;
  void Stop() override;
  bool live() const override { return false; }
  std::string Describe() const override;

  size_t size() const { return samples_.size(); }

 private:
  KaptureImuOptions options_;
  std::string file_;
  std::vector<ImuSample> samples_;
  size_t next_ = 0;
  bool started_ = false;
};

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_IMU_KAPTURE_IMU_H_
