#include "platform/imu/kapture_imu.h"

#include <algorithm>

#include "platform/kapture_text.h"

namespace vloc {
namespace platform {

KaptureImuSource::KaptureImuSource(KaptureImuOptions options) : options_(std::move(options)) {}

std::string KaptureImuSource::Describe() const {
  return "kapture accelerometer " + (file_.empty() ? options_.path : file_) + ", " +
         std::to_string(samples_.size()) + " samples";
}

Status KaptureImuSource::Open() {
  Status st = ValidateAxisMapping(options_.to_camera);
  if (!st.ok()) return st;
  file_ = kapture::FindSensorsFile(options_.path, "records_accelerometer.txt");
  if (file_.empty()) return {VLOC_ERROR_IO, "no records_accelerometer.txt at " + options_.path};
  std::vector<kapture::AccelerometerRecord> records;
  std::string error;
  const vloc_status code = kapture::ReadRecordsAccelerometer(file_, &records, &error);
  if (code != VLOC_OK) return {code, error};
  samples_.clear();
  const AxisMatrix& m = options_.to_camera;
  for (const kapture::AccelerometerRecord& r : records) {
    if (!options_.device_id.empty() && r.device_id != options_.device_id) continue;
    ImuSample s;
    s.timestamp_ns = r.timestamp * options_.time_unit_ns;
    for (size_t i = 0; i < 3; ++i) {
      s.accel[i] = m[3 * i] * r.accel[0] + m[3 * i + 1] * r.accel[1] + m[3 * i + 2] * r.accel[2];
    }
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

namespace {

const ImuBackendRegistrar kKaptureImu({
    "kapture", "a kapture records_accelerometer.txt, replayed (kapture:DIR)",
    [](const std::string& location, const ImuOptions& o, std::unique_ptr<ImuSource>* out) {
      KaptureImuOptions k;
      k.path = location;
      k.time_unit_ns = o.time_unit_ns;
      if (o.has_axes) k.to_camera = o.axes;
      *out = std::make_unique<KaptureImuSource>(k);
      return Status::Ok();
    },
    nullptr});

}  // namespace

}  // namespace platform
}  // namespace vloc
