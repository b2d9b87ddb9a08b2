#include "platform/imu/kapture_imu.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace vloc {
namespace platform {
namespace {

namespace fs = std::filesystem;

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

}  // namespace

std::string FindKaptureAccelerometerFile(const std::string& path) {
  const fs::path p(path);
  const char* kName = "records_accelerometer.txt";
  for (const fs::path& c : {p, p / kName, p / "sensors" / kName, p / "query" / "sensors" / kName}) {
    if (IsFile(c)) return c.string();
  }
  return "";
}

Status ReadKaptureAccelerometer(const std::string& file, std::vector<KaptureAccelRecord>* records) {
  records->clear();
  std::ifstream in(file);
  if (!in) return {VLOC_ERROR_IO, "cannot open " + file};
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> f;
    size_t start = 0;
    for (;;) {
      const size_t comma = t.find(',', start);
      f.push_back(Trim(t.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    const std::string where = file + ":" + std::to_string(n) + ": ";
    if (f.size() < 5) {
      return {VLOC_ERROR_INVALID_ARGUMENT,
              where + "expected 'timestamp, device_id, x_acc, y_acc, z_acc', got " +
                  std::to_string(f.size()) + " fields"};
    }
    KaptureAccelRecord r;
    char* end = nullptr;
    errno = 0;
    r.timestamp = std::strtoll(f[0].c_str(), &end, 10);
    if (errno || end == f[0].c_str() || *end) {
      return {VLOC_ERROR_INVALID_ARGUMENT, where + "the timestamp '" + f[0] + "' is not an integer"};
    }
    r.device_id = f[1];
    for (int k = 0; k < 3; ++k) {
      const std::string& s = f[size_t(2 + k)];
      end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      if (end == s.c_str() || *end || !std::isfinite(v)) {
        return {VLOC_ERROR_INVALID_ARGUMENT, where + "'" + s + "' is not a number"};
      }
      r.accel[k] = v;
    }
    records->push_back(std::move(r));
  }
  return Status::Ok();
}

KaptureImuSource::KaptureImuSource(KaptureImuOptions options) : options_(std::move(options)) {}

std::string KaptureImuSource::Describe() const {
  return "kapture accelerometer " + (file_.empty() ? options_.path : file_) + ", " +
         std::to_string(samples_.size()) + " samples";
}

Status KaptureImuSource::Open() {
  Status st = ValidateAxisMapping(options_.to_camera);
  if (!st.ok()) return st;
  file_ = FindKaptureAccelerometerFile(options_.path);
  if (file_.empty()) return {VLOC_ERROR_IO, "no records_accelerometer.txt at " + options_.path};
  std::vector<KaptureAccelRecord> records;
  st = ReadKaptureAccelerometer(file_, &records);
  if (!st.ok()) return st;
  samples_.clear();
  for (const KaptureAccelRecord& r : records) {
    if (!options_.device_id.empty() && r.device_id != options_.device_id) continue;
    ImuSample s;
    s.timestamp_ns = r.timestamp * options_.time_unit_ns;
    s.accel = options_.to_camera * r.accel;
    samples_.push_back(s);
  }
  if (samples_.empty()) {
    return {VLOC_ERROR_IO, file_ + " has no records" +
                               (options_.device_id.empty() ? "" : " for '" + options_.device_id + "'")};
  }
  std::stable_sort(samples_.begin(), samples_.end(), [](const ImuSample& a, const ImuSample& b) {
    return a.timestamp_ns < b.timestamp_ns;
  });
  next_ = 0;
  return Status::Ok();
}

Status KaptureImuSource::Start() {
  if (file_.empty()) return {VLOC_ERROR_INVALID_ARGUMENT, "Start() before a successful Open()"};
  started_ = true;
  return Status::Ok();
}

Status KaptureImuSource::Next(ImuSample* out, int, NextResult* result) {
  if (!started_) return {VLOC_ERROR_INVALID_ARGUMENT, "Next() before Start()"};
  if (next_ >= samples_.size()) {
    *result = NextResult::kEndOfStream;
    return Status::Ok();
  }
  *out = samples_[next_++];
  *result = NextResult::kFrame;
  return Status::Ok();
}

void KaptureImuSource::Stop() { started_ = false; }

}  // namespace platform
}  // namespace vloc
