#include "platform/imu/iio_accelerometer.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "platform/kapture_text.h"

namespace vloc {
namespace platform {
namespace {

namespace fs = std::filesystem;

const char* kAxes[3] = {"x", "y", "z"};

using kapture::Trim;

Eigen::Matrix3d ToEigen(const AxisMatrix& m) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(m.data());
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

bool ReadAttr(const fs::path& p, std::string* value) {
  std::ifstream f(p);
  if (!f) return false;
  std::stringstream ss;
  ss << f.rdbuf();
  *value = Trim(ss.str());
  return true;
}

bool WriteAttr(const fs::path& p, const std::string& value) {
  std::ofstream f(p, std::ios::out | std::ios::trunc);
  if (!f) return false;
  f << value << "\n";
  return bool(f);
}

bool ParseDouble(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(*v);
}

bool ParseInt(const std::string& s, long long* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtoll(s.c_str(), &end, 10);
  return errno == 0 && end != s.c_str() && *end == '\0';
}

fs::path DevicesDir(const std::string& root) {
  return fs::path(root.empty() ? "/" : root) / "sys" / "bus" / "iio" / "devices";
}

// Per-axis attribute, then the shared one: in_accel_x_scale, in_accel_scale.
bool ReadAxisNumber(const fs::path& dir, int axis, const char* what, double* v) {
  std::string s;
  if (ReadAttr(dir / (std::string("in_accel_") + kAxes[axis] + "_" + what), &s) ||
      ReadAttr(dir / (std::string("in_accel_") + what), &s)) {
    return ParseDouble(s, v);
  }
  return false;
}

std::string Errno() { return std::strerror(errno); }

}  // namespace

std::vector<IioDeviceInfo> ListIioAccelerometers(const std::string& root) {
  std::vector<std::pair<long, IioDeviceInfo>> found;
  std::error_code ec;
  for (fs::directory_iterator it(DevicesDir(root), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string id = it->path().filename().string();
    if (id.rfind("iio:device", 0) != 0) continue;
    const std::string num = id.substr(10);
    if (num.empty() || !std::all_of(num.begin(), num.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
      continue;
    }
    IioDeviceInfo info;
    info.id = id;
    info.sysfs_dir = it->path().string();
    ReadAttr(it->path() / "name", &info.name);
    info.polled = Exists(it->path() / "in_accel_x_raw");
    info.buffered = Exists(it->path() / "scan_elements" / "in_accel_x_en");
    if (info.polled || info.buffered) found.emplace_back(std::stol(num), info);
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<IioDeviceInfo> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

Status ParseIioScanType(const std::string& text, IioScanType* t) {
  const Status bad{VLOC_ERROR_INVALID_ARGUMENT,
                   "an IIO scan type is [be|le]:[s|u]BITS/STORAGEBITS[XREPEAT]>>SHIFT, not '" +
                       text + "'"};
  IioScanType r;
  const std::string s = Trim(text);
  if (s.size() < 4 || s[2] != ':') return bad;
  if (s.compare(0, 2, "le") == 0) r.big_endian = false;
  else if (s.compare(0, 2, "be") == 0) r.big_endian = true;
  else return bad;
  size_t i = 3;
  if (s[i] == 's') r.is_signed = true;
  else if (s[i] == 'u') r.is_signed = false;
  else return bad;
  ++i;
  auto number = [&](int* v) {
    size_t j = i;
    while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
    if (j == i || j - i > 4) return false;
    *v = std::atoi(s.substr(i, j - i).c_str());
    i = j;
    return true;
  };
  if (!number(&r.bits) || i >= s.size() || s[i] != '/') return bad;
  ++i;
  if (!number(&r.storage_bits)) return bad;
  if (i < s.size() && s[i] == 'X') {
    ++i;
    if (!number(&r.repeat) || r.repeat < 1) return bad;
  }
  if (s.compare(i, 2, ">>") != 0) return bad;
  i += 2;
  if (!number(&r.shift) || i != s.size()) return bad;
  if (r.storage_bits != 8 && r.storage_bits != 16 && r.storage_bits != 32 && r.storage_bits != 64) {
    return {VLOC_ERROR_UNSUPPORTED, "IIO storage of " + std::to_string(r.storage_bits) +
                                        " bits is not supported ('" + text + "')"};
  }
  if (r.bits < 1 || r.bits + r.shift > r.storage_bits) return bad;
  *t = r;
  return Status::Ok();
}

int64_t DecodeIioElement(const uint8_t* p, const IioScanType& t) {
  const int n = t.storage_bits / 8;
  uint64_t v = 0;
  for (int k = 0; k < n; ++k) {
    const uint64_t b = p[t.big_endian ? k : n - 1 - k];
    v = (v << 8) | b;
  }
  v >>= t.shift;
  if (t.bits < 64) {
    v &= (uint64_t(1) << t.bits) - 1;
    if (t.is_signed && (v >> (t.bits - 1)) & 1) v |= ~((uint64_t(1) << t.bits) - 1);
  }
  return int64_t(v);
}

size_t LayoutIioScan(std::vector<IioChannel>* channels) {
  std::sort(channels->begin(), channels->end(),
            [](const IioChannel& a, const IioChannel& b) { return a.index < b.index; });
  size_t bytes = 0, largest = 1;
  for (IioChannel& c : *channels) {
    const size_t len = size_t(c.type.storage_bits / 8) * size_t(std::max(1, c.type.repeat));
    if (bytes % len) bytes += len - bytes % len;
    c.offset = bytes;
    bytes += len;
    largest = std::max(largest, len);
  }
  if (bytes % largest) bytes += largest - bytes % largest;
  return bytes;
}

Status ParseIioMountMatrix(const std::string& text, Eigen::Matrix3d* m) {
  std::vector<double> v;
  std::string cell;
  for (char c : text + ",") {
    if (c == ',' || c == ';') {
      double x;
      if (!ParseDouble(Trim(cell), &x)) {
        return {VLOC_ERROR_INVALID_ARGUMENT, "bad IIO mount matrix '" + text + "'"};
      }
      v.push_back(x);
      cell.clear();
    } else {
      cell += c;
    }
  }
  if (v.size() != 9) return {VLOC_ERROR_INVALID_ARGUMENT, "an IIO mount matrix has 9 entries: '" + text + "'"};
  for (int i = 0; i < 9; ++i) (*m)(i / 3, i % 3) = v[size_t(i)];
  return Status::Ok();
}

// ---------------------------------------------------------------------------

struct IioAccelerometer::Impl {
  IioDeviceInfo info;
  fs::path dir;
  bool buffered = false;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Matrix3d mount = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d to_camera = Eigen::Matrix3d::Identity();  // device_to_camera * mount
  bool started = false;
  // Polled.
  int64_t next_poll_ns = 0;
  // Buffered.
  std::string node;
  int fd = -1;
  bool node_is_file = false;
  bool enabled_buffer = false;
  std::vector<IioChannel> channels;
  int accel_channel[3] = {-1, -1, -1};
  int timestamp_channel = -1;
  size_t scan_bytes = 0;
  std::vector<uint8_t> pending;  // bytes read but not yet decoded

  ~Impl() {
    if (fd >= 0) close(fd);
  }

  std::array<double, 3> ToCamera(const Eigen::Vector3d& raw) const {
    const Eigen::Vector3d c = to_camera * (raw + offset).cwiseProduct(scale);
    return {c.x(), c.y(), c.z()};
  }
};

IioAccelerometer::IioAccelerometer(IioOptions options) : options_(std::move(options)) {}
IioAccelerometer::~IioAccelerometer() { Stop(); }

const IioDeviceInfo& IioAccelerometer::device() const {
  static const IioDeviceInfo kNone;
  return impl_ ? impl_->info : kNone;
}
bool IioAccelerometer::buffered() const { return impl_ && impl_->buffered; }
Eigen::Vector3d IioAccelerometer::scale() const { return impl_ ? impl_->scale : Eigen::Vector3d::Ones(); }
Eigen::Vector3d IioAccelerometer::offset() const { return impl_ ? impl_->offset : Eigen::Vector3d::Zero(); }
Eigen::Matrix3d IioAccelerometer::sensor_to_camera() const {
  return impl_ ? impl_->to_camera : Eigen::Matrix3d::Identity();
}

std::string IioAccelerometer::Describe() const {
  if (!impl_) return "iio " + (options_.device.empty() ? std::string("(first accelerometer)") : options_.device);
  return "iio " + impl_->info.id + " (" + impl_->info.name + ") " +
         (impl_->buffered ? "buffered " + impl_->node : std::string("polled every ") +
                                                           std::to_string(options_.poll_interval_ms) + " ms");
}

Status IioAccelerometer::Open() {
  if (impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "the accelerometer is already open"};
  Status st = ValidateAxisMapping(options_.device_to_camera);
  if (!st.ok()) return st;
  const std::vector<IioDeviceInfo> all = ListIioAccelerometers(options_.root);
  const fs::path devices = DevicesDir(options_.root);
  if (all.empty()) return {VLOC_ERROR_IO, "no IIO accelerometer under " + devices.string()};
  auto impl = std::make_unique<Impl>();
  const std::string& want = options_.device;
  const IioDeviceInfo* pick = nullptr;
  for (const IioDeviceInfo& d : all) {
    if (want.empty() || d.id == want || d.id == "iio:" + want || d.id == "iio:device" + want ||
        d.name == want) {
      pick = &d;
      break;
    }
  }
  if (pick == nullptr) {
    std::string names;
    for (const IioDeviceInfo& d : all) names += (names.empty() ? "" : ", ") + d.id + " (" + d.name + ")";
    return {VLOC_ERROR_IO, "no IIO accelerometer '" + want + "' under " + devices.string() +
                               "; there are: " + names};
  }
  impl->info = *pick;
  impl->dir = pick->sysfs_dir;
  for (int a = 0; a < 3; ++a) {
    double s;
    if (!ReadAxisNumber(impl->dir, a, "scale", &s)) {
      return {VLOC_ERROR_IO, impl->dir.string() + " has no readable in_accel_" + kAxes[a] +
                                 "_scale or in_accel_scale"};
    }
    impl->scale[a] = s;
    double o = 0;
    if (ReadAxisNumber(impl->dir, a, "offset", &o)) impl->offset[a] = o;
  }
  std::string mm;
  if (options_.use_mount_matrix &&
      (ReadAttr(impl->dir / "in_accel_mount_matrix", &mm) || ReadAttr(impl->dir / "mount_matrix", &mm))) {
    st = ParseIioMountMatrix(mm, &impl->mount);
    if (!st.ok()) return {st.code, impl->dir.string() + ": " + st.message};
  }
  impl->to_camera = ToEigen(options_.device_to_camera) * impl->mount;

  impl->node = options_.buffer_node.empty()
                   ? (fs::path(options_.root.empty() ? "/" : options_.root) / "dev" / impl->info.id).string()
                   : options_.buffer_node;
  switch (options_.mode) {
    case IioOptions::Mode::kPolled: impl->buffered = false; break;
    case IioOptions::Mode::kBuffered: impl->buffered = true; break;
    case IioOptions::Mode::kAuto: impl->buffered = pick->buffered && Exists(impl->node); break;
  }
  if (impl->buffered && !pick->buffered) {
    return {VLOC_ERROR_UNSUPPORTED, impl->info.id + " has no buffered interface (scan_elements/)"};
  }
  if (!impl->buffered && !pick->polled) {
    return {VLOC_ERROR_UNSUPPORTED, impl->info.id + " has no in_accel_x_raw to poll and no usable "
                                    "buffer node " + impl->node};
  }
  impl_ = std::move(impl);
  return Status::Ok();
}

Status IioAccelerometer::Start() {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "Start() before a successful Open()"};
  Impl& s = *impl_;
  if (s.started) return Status::Ok();
  if (!s.buffered) {
    s.next_poll_ns = MonotonicNowNs();
    s.started = true;
    return Status::Ok();
  }
  const fs::path scan = s.dir / "scan_elements";
  if (options_.configure_buffer) {
    WriteAttr(s.dir / "buffer" / "enable", "0");  // channels cannot change while it runs
    for (const char* a : kAxes) {
      if (!WriteAttr(scan / (std::string("in_accel_") + a + "_en"), "1")) {
        return {VLOC_ERROR_IO, "cannot enable " + (scan / (std::string("in_accel_") + a + "_en")).string() +
                                   ": " + Errno() + " (permissions?)"};
      }
    }
    if (Exists(scan / "in_timestamp_en")) WriteAttr(scan / "in_timestamp_en", "1");
    if (Exists(s.dir / "current_timestamp_clock")) WriteAttr(s.dir / "current_timestamp_clock", "monotonic");
    WriteAttr(s.dir / "buffer" / "length", std::to_string(options_.buffer_length));
  }
  // The scan layout: every enabled channel, ordered by index.
  s.channels.clear();
  std::error_code ec;
  for (fs::directory_iterator it(scan, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    if (f.size() < 7 || f.rfind("in_", 0) != 0 || f.compare(f.size() - 3, 3, "_en") != 0) continue;
    std::string en;
    if (!ReadAttr(it->path(), &en) || en != "1") continue;
    IioChannel c;
    c.name = f.substr(3, f.size() - 6);
    std::string type, index;
    if (!ReadAttr(scan / ("in_" + c.name + "_type"), &type) ||
        !ReadAttr(scan / ("in_" + c.name + "_index"), &index)) {
      return {VLOC_ERROR_IO, scan.string() + ": channel " + c.name + " has no _type or _index"};
    }
    Status st = ParseIioScanType(type, &c.type);
    if (!st.ok()) return {st.code, (scan / ("in_" + c.name + "_type")).string() + ": " + st.message};
    long long idx;
    if (!ParseInt(index, &idx) || idx < 0) {
      return {VLOC_ERROR_IO, (scan / ("in_" + c.name + "_index")).string() + ": bad index '" + index + "'"};
    }
    c.index = int(idx);
    s.channels.push_back(c);
  }
  s.scan_bytes = LayoutIioScan(&s.channels);
  for (size_t i = 0; i < s.channels.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (s.channels[i].name == std::string("accel_") + kAxes[a]) s.accel_channel[a] = int(i);
    }
    if (s.channels[i].name == "timestamp") s.timestamp_channel = int(i);
  }
  for (int a = 0; a < 3; ++a) {
    if (s.accel_channel[a] < 0) {
      return {VLOC_ERROR_IO, s.info.id + ": in_accel_" + kAxes[a] + " is not enabled in scan_elements/"};
    }
  }
  s.fd = open(s.node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (s.fd < 0) return {VLOC_ERROR_IO, "cannot open " + s.node + ": " + Errno()};
  struct stat st {};
  s.node_is_file = fstat(s.fd, &st) == 0 && S_ISREG(st.st_mode);
  if (options_.configure_buffer) {
    if (!WriteAttr(s.dir / "buffer" / "enable", "1")) {
      return {VLOC_ERROR_IO, "cannot enable " + (s.dir / "buffer" / "enable").string() + ": " + Errno()};
    }
    s.enabled_buffer = true;
  }
  s.pending.clear();
  s.started = true;
  return Status::Ok();
}

Status IioAccelerometer::Next(ImuSample* out, int timeout_ms, NextResult* result) {
  *result = NextResult::kTimeout;
  if (!impl_ || !impl_->started) return {VLOC_ERROR_INVALID_ARGUMENT, "Next() before Start()"};
  Impl& s = *impl_;
  if (!s.buffered) {
    const int64_t now = MonotonicNowNs();
    if (s.next_poll_ns > now) {
      const int64_t wait = s.next_poll_ns - now;
      if (timeout_ms >= 0 && wait > int64_t(timeout_ms) * 1000000) {
        std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
        return Status::Ok();
      }
      std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    }
    Eigen::Vector3d raw;
    for (int a = 0; a < 3; ++a) {
      const fs::path p = s.dir / (std::string("in_accel_") + kAxes[a] + "_raw");
      std::string text;
      double v;
      if (!ReadAttr(p, &text)) return {VLOC_ERROR_IO, "cannot read " + p.string() + ": " + Errno()};
      if (!ParseDouble(text, &v)) return {VLOC_ERROR_IO, p.string() + ": not a number: '" + text + "'"};
      raw[a] = v;
    }
    out->timestamp_ns = MonotonicNowNs();
    out->accel = s.ToCamera(raw);
    s.next_poll_ns = std::max(s.next_poll_ns, now) + int64_t(options_.poll_interval_ms) * 1000000;
    *result = NextResult::kFrame;
    return Status::Ok();
  }
  if (s.pending.size() < s.scan_bytes) {
    if (!s.node_is_file) {
      pollfd p{};
      p.fd = s.fd;
      p.events = POLLIN;
      const int r = poll(&p, 1, timeout_ms);
      if (r < 0 && errno != EINTR) return {VLOC_ERROR_IO, s.node + ": poll: " + Errno()};
      if (r <= 0) return Status::Ok();
    }
    uint8_t buf[4096];
    const size_t want = std::max<size_t>(s.scan_bytes, (sizeof(buf) / s.scan_bytes) * s.scan_bytes);
    const ssize_t n = read(s.fd, buf, std::min(sizeof(buf), want));
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) return Status::Ok();
      return {VLOC_ERROR_IO, "cannot read " + s.node + ": " + Errno()};
    }
    if (n == 0) {
      if (s.node_is_file) *result = NextResult::kEndOfStream;
      return Status::Ok();
    }
    s.pending.insert(s.pending.end(), buf, buf + n);
    // Part of a scan: the rest comes with the next read (a recording cut in the
    // middle of a scan ends the stream there).
    if (s.pending.size() < s.scan_bytes) return Status::Ok();
  }
  const uint8_t* scan = s.pending.data();
  Eigen::Vector3d raw;
  for (int a = 0; a < 3; ++a) {
    const IioChannel& c = s.channels[size_t(s.accel_channel[a])];
    raw[a] = double(DecodeIioElement(scan + c.offset, c.type));
  }
  if (s.timestamp_channel >= 0) {
    const IioChannel& c = s.channels[size_t(s.timestamp_channel)];
    out->timestamp_ns = DecodeIioElement(scan + c.offset, c.type);
  } else {
    out->timestamp_ns = MonotonicNowNs();
  }
  out->accel = s.ToCamera(raw);
  s.pending.erase(s.pending.begin(), s.pending.begin() + long(s.scan_bytes));
  *result = NextResult::kFrame;
  return Status::Ok();
}

void IioAccelerometer::Stop() {
  if (!impl_ || !impl_->started) return;
  Impl& s = *impl_;
  if (s.enabled_buffer) {
    WriteAttr(s.dir / "buffer" / "enable", "0");
    s.enabled_buffer = false;
  }
  if (s.fd >= 0) {
    close(s.fd);
    s.fd = -1;
  }
  s.pending.clear();
  s.started = false;
}

namespace {

const ImuBackendRegistrar kIio({
    "iio", "a Linux IIO accelerometer (iio:device0, iio:NAME, iio: the first)",
    [](const std::string& location, const ImuOptions& o, std::unique_ptr<ImuSource>* out) {
      IioOptions io;
      io.root = o.root;
      io.device = location;
      if (o.has_axes) io.device_to_camera = o.axes;
      *out = std::make_unique<IioAccelerometer>(io);
      return Status::Ok();
    },
    [](const ImuOptions& o) {
      std::vector<DeviceInfo> list;
      for (const IioDeviceInfo& d : ListIioAccelerometers(o.root)) {
        const std::string modes = std::string(d.polled ? "polled" : "") +
                                  (d.polled && d.buffered ? ", " : "") + (d.buffered ? "buffered" : "");
        list.push_back({"iio:" + d.id.substr(d.id.rfind(':') + 1), d.name + " (" + modes + ")"});
      }
      return list;
    }});

}  // namespace

}  // namespace platform
}  // namespace vloc
