// IMU sources and frame/gravity pairing: axis mappings, the IIO accelerometer
// against a sysfs-shaped folder (polled, and buffered from a regular file
// standing in for /dev/iio:deviceN), kapture replay, the pairing tolerance.
#include <gtest/gtest.h>

#include <unistd.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "platform/files/files_source.h"
#include "platform/imu/iio_accelerometer.h"
#include "platform/imu/kapture_imu.h"
#include "platform/kapture_text.h"
#include "vloc/platform.hpp"

namespace vloc {
namespace {

namespace fs = std::filesystem;
using platform::GravityPairer;
using platform::ImuSample;
using platform::NextResult;
using platform::Status;

Eigen::Vector3d V(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }
Eigen::Matrix3d M(const platform::AxisMatrix& m) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vloc_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text << "\n";
}

std::string ReadText(const fs::path& p) {
  std::ifstream f(p);
  std::string s;
  std::getline(f, s);
  return s;
}

ImuSample Sample(int64_t t, double x, double y, double z) {
  ImuSample s;
  s.timestamp_ns = t;
  s.accel = {x, y, z};
  return s;
}

constexpr int64_t kMs = 1000000;

// ---------------------------------------------------------------- axes

TEST(AxisMapping, AndroidDeviceAxesToTheRearCamera) {
  const Eigen::Matrix3d r = M(platform::AndroidDeviceToCamera());
  // Upright phone: Android reads +g along device y; the camera's y points down.
  const Eigen::Vector3d upright = r * Eigen::Vector3d(0, 9.81, 0);
  EXPECT_NEAR((upright - Eigen::Vector3d(0, -9.81, 0)).norm(), 0, 1e-12);
  // Lying screen up (camera looking at the floor): +g along device z, so the
  // specific force points back out of the camera, -z in camera axes.
  const Eigen::Vector3d flat = r * Eigen::Vector3d(0, 0, 9.81);
  EXPECT_NEAR((flat - Eigen::Vector3d(0, 0, -9.81)).norm(), 0, 1e-12);
  EXPECT_TRUE(platform::ValidateAxisMapping(platform::AndroidDeviceToCamera()).ok());
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(AxisMapping, ParsesAndRejectsNonOrthogonalMatrices) {
  platform::AxisMatrix m;
  ASSERT_TRUE(platform::ParseAxisMapping("0,-1,0, 1,0,0, 0,0,1", &m).ok());
  EXPECT_EQ(m[1], -1);  // row 0, column 1
  EXPECT_EQ(m[3], 1);   // row 1, column 0
  ASSERT_TRUE(platform::ParseAxisMapping("-1,0,0;0,-1,0;0,0,-1", &m).ok());  // sign flip allowed
  EXPECT_FALSE(platform::ParseAxisMapping("1,0,0,0,1,0", &m).ok());
  EXPECT_FALSE(platform::ParseAxisMapping("1,0,0,0,1,0,0,0,1,", &m).ok());
  EXPECT_FALSE(platform::ParseAxisMapping("1,0,0,0,1,0,0,0,1,0", &m).ok());
  const Status st = platform::ParseAxisMapping("2,0,0,0,1,0,0,0,1", &m);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("orthogonal"), std::string::npos) << st.message;
  EXPECT_FALSE(platform::ParseAxisMapping("1,1,0,0,1,0,0,0,1", &m).ok());
}

// ------------------------------------------------------------- pairing

TEST(GravityPairing, NearestSampleWithinTwentyMilliseconds) {
  GravityPairer p;  // default tolerance
  EXPECT_EQ(p.tolerance_ns(), 20 * kMs);
  ImuSample s;
  EXPECT_FALSE(p.Nearest(0, &s));  // nothing yet
  // 100 Hz, out of order on purpose.
  for (int64_t t : {0, 20, 10, 30, 40}) p.Add(Sample(t * kMs, double(t), -9.8, 0));
  EXPECT_EQ(p.size(), 5u);
  int64_t dt = 0;
  ASSERT_TRUE(p.Nearest(23 * kMs, &s, &dt));
  EXPECT_EQ(s.timestamp_ns, 20 * kMs);
  EXPECT_EQ(dt, -3 * kMs);
  ASSERT_TRUE(p.Nearest(27 * kMs, &s, &dt));
  EXPECT_EQ(s.timestamp_ns, 30 * kMs);
  EXPECT_EQ(dt, 3 * kMs);
  ASSERT_TRUE(p.Nearest(25 * kMs, &s));
  EXPECT_EQ(s.timestamp_ns, 20 * kMs);  // a tie goes to the earlier sample
  // The edges: exactly 20 ms away pairs, 20 ms and 1 ns does not.
  ASSERT_TRUE(p.Nearest(60 * kMs, &s, &dt));
  EXPECT_EQ(s.timestamp_ns, 40 * kMs);
  EXPECT_FALSE(p.Nearest(60 * kMs + 1, &s));
  ASSERT_TRUE(p.Nearest(-20 * kMs, &s));
  EXPECT_EQ(s.timestamp_ns, 0);
  EXPECT_FALSE(p.Nearest(-20 * kMs - 1, &s));
}

TEST(GravityPairing, GravityForFillsAnAccelerometerReading) {
  GravityPairer p(5 * kMs);
  p.Add(Sample(100 * kMs, 0.1, -9.7, 0.3));
  vloc_gravity g{};
  int64_t dt = 0;
  ASSERT_TRUE(p.GravityFor(102 * kMs, &g, &dt));
  EXPECT_EQ(g.struct_size, sizeof(g));
  EXPECT_EQ(g.kind, VLOC_GRAVITY_ACCELEROMETER);
  EXPECT_DOUBLE_EQ(g.v[1], -9.7);
  EXPECT_EQ(dt, -2 * kMs);
  EXPECT_FALSE(p.GravityFor(106 * kMs, &g));
  // A zero reading (a sensor in free fall, or a broken one) is no gravity.
  p.Add(Sample(200 * kMs, 0, 0, 0));
  EXPECT_FALSE(p.GravityFor(200 * kMs, &g));
}

TEST(GravityPairing, KeepsAtMostItsCapacityDroppingTheOldest) {
  GravityPairer p(kMs, 3);
  for (int64_t t = 0; t < 10; ++t) p.Add(Sample(t * 100 * kMs, 0, -9.8, 0));
  EXPECT_EQ(p.size(), 3u);
  ImuSample s;
  EXPECT_FALSE(p.Nearest(0, &s));
  EXPECT_TRUE(p.Nearest(900 * kMs, &s));
}

// ----------------------------------------------------------------- IIO

TEST(Iio, ParsesScanTypes) {
  platform::IioScanType t;
  ASSERT_TRUE(platform::ParseIioScanType("le:s16/16>>0", &t).ok());
  EXPECT_FALSE(t.big_endian);
  EXPECT_TRUE(t.is_signed);
  EXPECT_EQ(t.bits, 16);
  EXPECT_EQ(t.storage_bits, 16);
  EXPECT_EQ(t.shift, 0);
  ASSERT_TRUE(platform::ParseIioScanType("be:u12/16>>4", &t).ok());
  EXPECT_TRUE(t.big_endian);
  EXPECT_FALSE(t.is_signed);
  EXPECT_EQ(t.bits, 12);
  EXPECT_EQ(t.shift, 4);
  ASSERT_TRUE(platform::ParseIioScanType("le:s64/64>>0", &t).ok());
  ASSERT_TRUE(platform::ParseIioScanType("le:s16/16X2>>0", &t).ok());
  EXPECT_EQ(t.repeat, 2);
  for (const char* bad : {"", "xx:s16/16>>0", "le:f16/16>>0", "le:s16>>0", "le:s16/16", "le:s20/16>>0",
                          "le:s12/16>>8", "le:s16/16>>0 junk"}) {
    EXPECT_FALSE(platform::ParseIioScanType(bad, &t).ok()) << bad;
  }
  EXPECT_EQ(platform::ParseIioScanType("le:s24/24>>0", &t).code, VLOC_ERROR_UNSUPPORTED);
}

TEST(Iio, DecodesElementsWithByteOrderShiftAndSign) {
  platform::IioScanType t;
  ASSERT_TRUE(platform::ParseIioScanType("le:s16/16>>0", &t).ok());
  const uint8_t m1000[2] = {0x18, 0xFC};  // -1000 little-endian
  EXPECT_EQ(platform::DecodeIioElement(m1000, t), -1000);
  ASSERT_TRUE(platform::ParseIioScanType("be:s12/16>>4", &t).ok());
  const uint8_t neg[2] = {0xFF, 0xF0};  // 12-bit -1 in the top bits, big-endian
  EXPECT_EQ(platform::DecodeIioElement(neg, t), -1);
  const uint8_t pos[2] = {0x7F, 0xF5};  // 0x7FF = 2047; the low nibble is not data
  EXPECT_EQ(platform::DecodeIioElement(pos, t), 2047);
  ASSERT_TRUE(platform::ParseIioScanType("le:u8/8>>0", &t).ok());
  const uint8_t u = 200;
  EXPECT_EQ(platform::DecodeIioElement(&u, t), 200);
  ASSERT_TRUE(platform::ParseIioScanType("le:s64/64>>0", &t).ok());
  int64_t ts = -5;
  uint8_t b[8];
  std::memcpy(b, &ts, 8);  // x86 and ARM are little-endian
  EXPECT_EQ(platform::DecodeIioElement(b, t), -5);
}

TEST(Iio, LaysScansOutLikeTheKernel) {
  std::vector<platform::IioChannel> ch(4);
  const char* names[4] = {"timestamp", "accel_z", "accel_x", "accel_y"};
  const int index[4] = {3, 2, 0, 1};
  for (int i = 0; i < 4; ++i) {
    ch[size_t(i)].name = names[i];
    ch[size_t(i)].index = index[i];
    ASSERT_TRUE(platform::ParseIioScanType(i == 0 ? "le:s64/64>>0" : "le:s16/16>>0", &ch[size_t(i)].type).ok());
  }
  // x, y, z at 0, 2, 4; the 8-byte timestamp aligned to 8; 16 bytes in all.
  EXPECT_EQ(platform::LayoutIioScan(&ch), 16u);
  EXPECT_EQ(ch[0].name, "accel_x");
  EXPECT_EQ(ch[0].offset, 0u);
  EXPECT_EQ(ch[1].offset, 2u);
  EXPECT_EQ(ch[2].offset, 4u);
  EXPECT_EQ(ch[3].name, "timestamp");
  EXPECT_EQ(ch[3].offset, 8u);
  // Three 16-bit channels alone: 6 bytes.
  ch.pop_back();
  EXPECT_EQ(platform::LayoutIioScan(&ch), 6u);
}

TEST(Iio, ParsesMountMatrices) {
  Eigen::Matrix3d m;
  ASSERT_TRUE(platform::ParseIioMountMatrix("0, -1, 0; 1, 0, 0; 0, 0, 1", &m).ok());
  EXPECT_EQ(m(0, 1), -1);
  EXPECT_EQ(m(1, 0), 1);
  EXPECT_EQ(m(2, 2), 1);
  EXPECT_FALSE(platform::ParseIioMountMatrix("1, 0, 0; 0, 1, 0", &m).ok());
  EXPECT_FALSE(platform::ParseIioMountMatrix("1, 0, 0; 0, one, 0; 0, 0, 1", &m).ok());
}

// A sysfs-shaped folder: <root>/sys/bus/iio/devices/iio:device{0,1}, device0 a
// light sensor, device1 an accelerometer named "accel_3d".
struct FakeSysfs {
  fs::path root, dev;
  explicit FakeSysfs(const std::string& name) : root(TempDir(name)) {
    const fs::path devices = root / "sys/bus/iio/devices";
    Write(devices / "iio:device0/name", "als");
    Write(devices / "iio:device0/in_illuminance_raw", "100");
    dev = devices / "iio:device1";
    Write(dev / "name", "accel_3d");
    Write(dev / "in_accel_scale", "0.009806650");  // m/s^2 per count: 1 mg
    Write(dev / "in_accel_x_raw", "120");
    Write(dev / "in_accel_y_raw", "1000");
    Write(dev / "in_accel_z_raw", "-30");
  }
  ~FakeSysfs() { fs::remove_all(root); }
};

TEST(Iio, ListsOnlyAccelerometers) {
  FakeSysfs sys("iio_list");
  const std::vector<platform::IioDeviceInfo> all = platform::ListIioAccelerometers(sys.root.string());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].id, "iio:device1");
  EXPECT_EQ(all[0].name, "accel_3d");
  EXPECT_TRUE(all[0].polled);
  EXPECT_FALSE(all[0].buffered);
  EXPECT_TRUE(platform::ListIioAccelerometers("/nonexistent/vloc").empty());
}

TEST(Iio, PolledReadingIsScaledAndMappedToTheCamera) {
  FakeSysfs sys("iio_polled");
  for (const std::string dev : {"", "accel_3d", "iio:device1", "device1", "1"}) {
    platform::IioOptions o;
    o.root = sys.root.string();
    o.device = dev;
    platform::IioAccelerometer acc(o);
    const Status st = acc.Open();
    ASSERT_TRUE(st.ok()) << dev << ": " << st.message;
    EXPECT_EQ(acc.device().id, "iio:device1");
    EXPECT_FALSE(acc.buffered());
    ASSERT_TRUE(acc.Start().ok());
    ImuSample s;
    NextResult r;
    ASSERT_TRUE(acc.Next(&s, 1000, &r).ok());
    ASSERT_EQ(r, NextResult::kFrame);
    // Device axes (Android): (1.18, 9.81, -0.29); camera axes: x, -y, -z.
    EXPECT_NEAR(s.accel[0], 120 * 0.00980665, 1e-9);
    EXPECT_NEAR(s.accel[1], -1000 * 0.00980665, 1e-9);
    EXPECT_NEAR(s.accel[2], 30 * 0.00980665, 1e-9);
    EXPECT_GT(s.timestamp_ns, 0);
    acc.Stop();
  }
}

TEST(Iio, PerAxisScaleOffsetAndMountMatrix) {
  FakeSysfs sys("iio_axis");
  Write(sys.dev / "in_accel_x_scale", "0.01");  // overrides the shared scale for x
  Write(sys.dev / "in_accel_y_offset", "-100");
  // The chip is turned 90 degrees on the board: device x = -sensor y, device y = sensor x.
  Write(sys.dev / "in_accel_mount_matrix", "0, -1, 0; 1, 0, 0; 0, 0, 1");
  platform::IioOptions o;
  o.root = sys.root.string();
  o.device_to_camera = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // look at device axes
  platform::IioAccelerometer acc(o);
  ASSERT_TRUE(acc.Open().ok());
  EXPECT_DOUBLE_EQ(acc.scale().x(), 0.01);
  EXPECT_DOUBLE_EQ(acc.scale().y(), 0.00980665);
  EXPECT_DOUBLE_EQ(acc.offset().y(), -100);
  ASSERT_TRUE(acc.Start().ok());
  ImuSample s;
  NextResult r;
  ASSERT_TRUE(acc.Next(&s, 1000, &r).ok());
  const Eigen::Vector3d sensor(120 * 0.01, (1000 - 100) * 0.00980665, -30 * 0.00980665);
  const Eigen::Vector3d device(-sensor.y(), sensor.x(), sensor.z());
  EXPECT_NEAR((V(s.accel) - device).norm(), 0, 1e-9);

  // Ignoring the mount matrix gives sensor axes.
  o.use_mount_matrix = false;
  platform::IioAccelerometer raw(o);
  ASSERT_TRUE(raw.Open().ok());
  ASSERT_TRUE(raw.Start().ok());
  ASSERT_TRUE(raw.Next(&s, 1000, &r).ok());
  EXPECT_NEAR((V(s.accel) - sensor).norm(), 0, 1e-9);
}

TEST(Iio, ErrorsNameTheProblem) {
  FakeSysfs sys("iio_errors");
  platform::IioOptions o;
  o.root = sys.root.string();
  o.device = "lis3dh";
  Status st = platform::IioAccelerometer(o).Open();
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("iio:device1 (accel_3d)"), std::string::npos) << st.message;

  o.device = "";
  o.mode = platform::IioOptions::Mode::kBuffered;
  st = platform::IioAccelerometer(o).Open();
  EXPECT_EQ(st.code, VLOC_ERROR_UNSUPPORTED);
  EXPECT_NE(st.message.find("no buffered interface"), std::string::npos) << st.message;

  o.mode = platform::IioOptions::Mode::kAuto;
  fs::remove(sys.dev / "in_accel_scale");
  st = platform::IioAccelerometer(o).Open();
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("in_accel_scale"), std::string::npos) << st.message;

  o.root = "/nonexistent/vloc";
  st = platform::IioAccelerometer(o).Open();
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("no IIO accelerometer"), std::string::npos) << st.message;

  o.root = sys.root.string();
  o.device_to_camera = {2, 0, 0, 0, 2, 0, 0, 0, 2};
  EXPECT_EQ(platform::IioAccelerometer(o).Open().code, VLOC_ERROR_INVALID_ARGUMENT);
}

// The buffered interface, with a regular file in place of /dev/iio:device1:
// scans of x, y, z (le:s16, indices 0..2) and a timestamp (le:s64, index 3).
TEST(Iio, BufferedScansFromARegularFile) {
  FakeSysfs sys("iio_buffered");
  const fs::path scan = sys.dev / "scan_elements";
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    Write(scan / (std::string("in_accel_") + axes[a] + "_en"), "0");
    Write(scan / (std::string("in_accel_") + axes[a] + "_index"), std::to_string(a));
    Write(scan / (std::string("in_accel_") + axes[a] + "_type"), "le:s16/16>>0");
  }
  Write(scan / "in_timestamp_en", "0");
  Write(scan / "in_timestamp_index", "3");
  Write(scan / "in_timestamp_type", "le:s64/64>>0");
  Write(sys.dev / "buffer/enable", "0");
  Write(sys.dev / "buffer/length", "2");
  Write(sys.dev / "current_timestamp_clock", "realtime");
  // Three scans, 16 bytes each; the last one cut short (a recording's end).
  struct Scan {
    int16_t x, y, z;
    int16_t pad;
    int64_t t;
  };
  static_assert(sizeof(Scan) == 16, "scan layout");
  const Scan scans[2] = {{100, 1000, -20, 0, 5000000000LL}, {-50, 990, 10, 0, 5010000000LL}};
  const fs::path node = sys.root / "dev" / "iio:device1";
  fs::create_directories(node.parent_path());
  {
    std::ofstream f(node, std::ios::binary);
    f.write(reinterpret_cast<const char*>(scans), sizeof(scans));
    f.write(reinterpret_cast<const char*>(scans), 7);
  }
  platform::IioOptions o;
  o.root = sys.root.string();
  platform::IioAccelerometer acc(o);
  ASSERT_TRUE(acc.Open().ok());
  EXPECT_TRUE(acc.buffered());  // scan_elements/ and the node exist
  ASSERT_TRUE(acc.Start().ok());
  // Start enabled the channels and the buffer and asked for the monotonic clock.
  EXPECT_EQ(ReadText(scan / "in_accel_y_en"), "1");
  EXPECT_EQ(ReadText(scan / "in_timestamp_en"), "1");
  EXPECT_EQ(ReadText(sys.dev / "buffer/enable"), "1");
  EXPECT_EQ(ReadText(sys.dev / "buffer/length"), "64");
  EXPECT_EQ(ReadText(sys.dev / "current_timestamp_clock"), "monotonic");
  std::vector<ImuSample> got;
  for (int guard = 0; guard < 10; ++guard) {
    ImuSample s;
    NextResult r;
    const Status st = acc.Next(&s, 100, &r);
    ASSERT_TRUE(st.ok()) << st.message;
    if (r == NextResult::kEndOfStream) break;
    if (r == NextResult::kFrame) got.push_back(s);
  }
  ASSERT_EQ(got.size(), 2u);
  const double k = 0.00980665;
  EXPECT_EQ(got[0].timestamp_ns, 5000000000LL);
  EXPECT_EQ(got[1].timestamp_ns, 5010000000LL);
  // Android device axes to camera axes: (x, -y, -z).
  EXPECT_NEAR((V(got[0].accel) - Eigen::Vector3d(100 * k, -1000 * k, 20 * k)).norm(), 0, 1e-9);
  EXPECT_NEAR((V(got[1].accel) - Eigen::Vector3d(-50 * k, -990 * k, -10 * k)).norm(), 0, 1e-9);
  acc.Stop();
  EXPECT_EQ(ReadText(sys.dev / "buffer/enable"), "0");

  // Without a timestamp channel, samples are stamped when read.
  Write(scan / "in_timestamp_en", "0");
  o.configure_buffer = false;
  platform::IioAccelerometer untimed(o);
  ASSERT_TRUE(untimed.Open().ok());
  ASSERT_TRUE(untimed.Start().ok());
  // 6-byte scans now: the file holds 39 bytes, 6 whole scans.
  int n = 0;
  for (int guard = 0; guard < 20; ++guard) {
    ImuSample s;
    NextResult r;
    ASSERT_TRUE(untimed.Next(&s, 100, &r).ok());
    if (r == NextResult::kEndOfStream) break;
    if (r == NextResult::kFrame) ++n;
  }
  EXPECT_EQ(n, 6);
}

// ------------------------------------------------------------- kapture

TEST(KaptureImu, ReadsRecordsAndReportsBadLines) {
  const fs::path dir = TempDir("kapture_imu");
  Write(dir / "sensors/records_accelerometer.txt",
        "# kapture format: 1.1\n# timestamp, device_id, x_acc, y_acc, z_acc\n"
        "20, accel, 0.2, -9.7, 0.1\n10, accel, 0.1, -9.8, 0.0\n15, other, 1, 2, 3\n");
  platform::KaptureImuOptions o;
  o.path = dir.string();
  o.device_id = "accel";
  o.time_unit_ns = 1000000;  // milliseconds
  platform::KaptureImuSource src(o);
  ASSERT_TRUE(src.Open().ok());
  EXPECT_FALSE(src.live());
  EXPECT_EQ(src.size(), 2u);
  ASSERT_TRUE(src.Start().ok());
  ImuSample s;
  NextResult r;
  ASSERT_TRUE(src.Next(&s, 0, &r).ok());
  EXPECT_EQ(s.timestamp_ns, 10 * kMs);  // sorted by time
  EXPECT_DOUBLE_EQ(s.accel[1], -9.8);
  ASSERT_TRUE(src.Next(&s, 0, &r).ok());
  EXPECT_EQ(s.timestamp_ns, 20 * kMs);
  ASSERT_TRUE(src.Next(&s, 0, &r).ok());
  EXPECT_EQ(r, NextResult::kEndOfStream);

  Write(dir / "bad.txt", "# header\n10, accel, 0.1, x, 0.0\n");
  std::vector<kapture::AccelerometerRecord> recs;
  std::string error;
  EXPECT_EQ(kapture::ReadRecordsAccelerometer((dir / "bad.txt").string(), &recs, &error),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(error.find("bad.txt:2:"), std::string::npos) << error;
  Write(dir / "short.txt", "10, accel, 0.1\n");
  EXPECT_EQ(kapture::ReadRecordsAccelerometer((dir / "short.txt").string(), &recs, &error),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(error.find("short.txt:1:"), std::string::npos) << error;
  platform::KaptureImuOptions missing;
  missing.path = (dir / "nowhere").string();
  EXPECT_EQ(platform::KaptureImuSource(missing).Open().code, VLOC_ERROR_IO);
  fs::remove_all(dir);
}

// The shipped query: its four frames each pair with the reading of the same
// timestamp, and the readings are what records_accelerometer.txt says.
TEST(KaptureImu, PairsTheVirtualGalleryFramesWithTheirReadings) {
  const std::string query = std::string(VLOC_DATASETS_DIR) + "/virtual-gallery/query";
  if (!fs::exists(query)) GTEST_SKIP() << query << " is absent";
  platform::KaptureImuOptions io;
  io.path = query;
  platform::KaptureImuSource imu(io);
  ASSERT_TRUE(imu.Open().ok());
  ASSERT_TRUE(imu.Start().ok());
  GravityPairer pairer;
  for (;;) {
    ImuSample s;
    NextResult r;
    ASSERT_TRUE(imu.Next(&s, 0, &r).ok());
    if (r != NextResult::kFrame) break;
    pairer.Add(s);
  }
  EXPECT_EQ(pairer.size(), 4u);
  platform::FilesOptions fo;
  fo.path = query;
  platform::FilesSource frames(fo);
  ASSERT_TRUE(frames.Open().ok());
  ASSERT_TRUE(frames.Start().ok());
  const double expected_y[4] = {-9.778387, -9.766815, -9.774555, -9.766850};
  for (int i = 0; i < 4; ++i) {
    platform::Frame f;
    NextResult r;
    ASSERT_TRUE(frames.Next(&f, 0, &r).ok());
    ASSERT_EQ(r, NextResult::kFrame);
    vloc_gravity g{};
    int64_t dt = -1;
    ASSERT_TRUE(pairer.GravityFor(f.timestamp_ns, &g, &dt)) << i;
    EXPECT_EQ(dt, 0);
    EXPECT_DOUBLE_EQ(g.v[1], expected_y[i]);
  }
}

TEST(PlatformRegistry, OpensImuSourcesByUri) {
  const std::vector<std::string> schemes = platform::ImuSourceSchemes();
  EXPECT_EQ(schemes, (std::vector<std::string>{"iio", "kapture"}));
  std::unique_ptr<platform::ImuSource> imu;
  platform::ImuOptions o;
  Status st = platform::OpenImuSource("serial:/dev/ttyUSB0", o, &imu);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("iio:, kapture:"), std::string::npos) << st.message;
  // iio: on a fake sysfs tree, with the axes given: device axes as they are.
  FakeSysfs sys("iio_uri");
  o.root = sys.root.string();
  o.has_axes = true;
  o.axes = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  st = platform::OpenImuSource("iio:accel_3d", o, &imu);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_TRUE(imu->live());
  const std::vector<platform::DeviceInfo> devices = platform::ListImuDevices(o);
  ASSERT_EQ(devices.size(), 1u);
  EXPECT_EQ(devices[0].uri, "iio:device1");
  ASSERT_TRUE(imu->Start().ok());
  ImuSample s;
  NextResult r;
  ASSERT_TRUE(imu->Next(&s, 100, &r).ok());
  ASSERT_EQ(r, NextResult::kFrame);
  EXPECT_NEAR(s.accel[1], 1000 * 0.00980665, 1e-9);  // +y: the identity was applied
  imu->Stop();
}

}  // namespace
}  // namespace vloc
