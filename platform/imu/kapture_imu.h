// Replays a kapture records_accelerometer.txt (kapture 1.1:
// "timestamp, device_id, x_acc, y_acc, z_acc", m/s^2) as an ImuSource, in
// timestamp order, as fast as it is read.
//
// The datasets vloc tests on record the accelerometer in the camera frame
// already (datasets/README.md), so the default mapping is the identity; give
// another for a recording in device axes.
#ifndef VLOC_PLATFORM_IMU_KAPTURE_IMU_H_
#define VLOC_PLATFORM_IMU_KAPTURE_IMU_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "platform/imu.h"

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
  Eigen::Matrix3d to_camera = Eigen::Matrix3d::Identity();
};

struct KaptureAccelRecord {
  int64_t timestamp = 0;  // as in the file
  std::string device_id;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

// Finds records_accelerometer.txt from a KaptureImuOptions::path; "" if none.
std::string FindKaptureAccelerometerFile(const std::string& path);

// Reads the file; errors name the file and line.
Status ReadKaptureAccelerometer(const std::string& file, std::vector<KaptureAccelRecord>* records);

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
