// The Linux IIO accelerometer (drivers/iio, Documentation/ABI/testing/sysfs-bus-iio),
// read through sysfs, in one of two ways:
//
//   polled:   <root>/sys/bus/iio/devices/iio:deviceN/in_accel_{x,y,z}_raw, read
//             every poll_interval_ms; stamped with CLOCK_MONOTONIC when read.
//   buffered: the character device <root>/dev/iio:deviceN, one "scan" per
//             sample, laid out as scan_elements/ says: in_<chan>_en (enabled),
//             in_<chan>_index (order), in_<chan>_type ("le:s16/16>>0":
//             endianness, sign, bits/storage bits, shift); the in_timestamp
//             channel, when enabled, stamps each scan (ns; this source asks for
//             CLOCK_MONOTONIC through current_timestamp_clock where it exists).
//
// Either way: value = (raw + offset) * scale in m/s^2, where scale and offset
// are per axis (in_accel_x_scale) or shared (in_accel_scale), offset 0 when
// absent. Then the mount matrix (in_accel_mount_matrix or mount_matrix, rows
// separated by ';', v_device = M * v_sensor) and the configurable device-to-
// camera matrix (default AndroidDeviceToCamera(), see vloc/platform.hpp).
//
// `root` lets tests point the whole thing at a folder shaped like sysfs and a
// regular file standing in for the device node (a regular file ends the
// stream when it is read to its end; a device waits for data).
#ifndef VLOC_PLATFORM_IMU_IIO_ACCELEROMETER_H_
#define VLOC_PLATFORM_IMU_IIO_ACCELEROMETER_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

struct IioOptions {
  std::string root = "/";
  // "iio:device0", "device0", "0", a device's `name` attribute ("accel_3d",
  // "lis3dh"...), or "" for the first accelerometer.
  std::string device;
  enum class Mode { kAuto, kPolled, kBuffered };
  Mode mode = Mode::kAuto;  // kAuto: buffered when scan_elements/ and the node exist
  std::string buffer_node;  // "" : <root>/dev/iio:deviceN
  // Buffered mode: enable the accel (and timestamp) channels and the buffer on
  // Start, disable the buffer on Stop. Off: use the channels as they are set.
  bool configure_buffer = true;
  uint32_t buffer_length = 64;  // samples the kernel buffer holds
  int poll_interval_ms = 10;    // polled mode: 100 Hz
  bool use_mount_matrix = true;
  AxisMatrix device_to_camera = AndroidDeviceToCamera();
};

struct IioDeviceInfo {
  std::string id;         // "iio:device0"
  std::string name;       // the `name` attribute
  std::string sysfs_dir;  // <root>/sys/bus/iio/devices/iio:device0
  bool polled = false;    // in_accel_x_raw exists
  bool buffered = false;  // scan_elements/in_accel_x_en exists
};

// The IIO devices under `root` that have accelerometer channels, by number.
std::vector<IioDeviceInfo> ListIioAccelerometers(const std::string& root = "/");

// An element type from scan_elements/*_type: [be|le]:[s|u]BITS/STORAGE[XREPEAT]>>SHIFT.
struct IioScanType {
  bool big_endian = false;
  bool is_signed = true;
  int bits = 0;
  int storage_bits = 0;
  int shift = 0;
  int repeat = 1;
};
Status ParseIioScanType(const std::string& text, IioScanType* type);

// One element at `p` (storage_bits / 8 bytes): byte order, shift, mask, sign.
int64_t DecodeIioElement(const uint8_t* p, const IioScanType& type);

struct IioChannel {
  std::string name;  // "accel_x", "timestamp"
  int index = 0;
  IioScanType type;
  size_t offset = 0;  // byte offset in a scan
};
// Orders `channels` by index and gives each its offset (each element aligned to
// its own size, as the kernel lays scans out); returns the bytes per scan
// (padded to a multiple of the largest element).
size_t LayoutIioScan(std::vector<IioChannel>* channels);

// Parses a mount matrix attribute ("1, 0, 0; 0, 1, 0; 0, 0, 1").
Status ParseIioMountMatrix(const std::string& text, Eigen::Matrix3d* m);

class IioAccelerometer : public ImuSource {
 public:
  explicit IioAccelerometer(IioOptions options);
  ~IioAccelerometer() override;

  Status Open() override;
  Status Start() override;
  Status Next(ImuSample* out, int timeout_ms, NextResult* result) override;
  void Stop() override;
  bool live() const override { return true; }
  std::string Describe() const override;

  // After Open.
  const IioDeviceInfo& device() const;
  bool buffered() const;
  // (raw + offset) * scale per axis, sensor axes.
  Eigen::Vector3d scale() const;
  Eigen::Vector3d offset() const;
  // Sensor axes -> camera axes: device_to_camera * mount matrix.
  Eigen::Matrix3d sensor_to_camera() const;

 private:
  struct Impl;
  IioOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_IMU_IIO_ACCELEROMETER_H_
