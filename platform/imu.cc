#include "platform/imu.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace vloc {
namespace platform {

Eigen::Matrix3d AndroidDeviceToCamera() {
  return Eigen::Vector3d(1, -1, -1).asDiagonal();
}

Status ValidateAxisMapping(const Eigen::Matrix3d& m) {
  if (!m.allFinite()) return {VLOC_ERROR_INVALID_ARGUMENT, "the axis mapping has a non-finite entry"};
  const double err = (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "the axis mapping must be orthogonal (a rotation, possibly with a sign flip); "
            "M^T M differs from the identity by " + std::to_string(err)};
  }
  return Status::Ok();
}

Status ParseAxisMapping(const std::string& text, Eigen::Matrix3d* m) {
  std::vector<double> v;
  const char* s = text.c_str();
  bool want_number = true;  // at the start and after each separator
  while (*s && want_number) {
    char* end = nullptr;
    const double x = std::strtod(s, &end);
    if (end == s) break;
    v.push_back(x);
    s = end;
    while (*s == ' ') ++s;
    want_number = *s == ',' || *s == ';';
    if (want_number) ++s;
  }
  if (want_number || *s != '\0' || v.size() != 9) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "an axis mapping is nine numbers, row-major, e.g. 1,0,0,0,-1,0,0,0,-1; not '" + text + "'"};
  }
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = v[size_t(i)];
  Status st = ValidateAxisMapping(r);
  if (!st.ok()) return st;
  *m = r;
  return Status::Ok();
}

GravityPairer::GravityPairer(int64_t tolerance_ns, size_t capacity)
    : tolerance_ns_(tolerance_ns), capacity_(std::max<size_t>(1, capacity)) {}

void GravityPairer::Add(const ImuSample& sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty() || samples_.back().timestamp_ns <= sample.timestamp_ns) {
    samples_.push_back(sample);
  } else {
    auto it = std::upper_bound(samples_.begin(), samples_.end(), sample.timestamp_ns,
                               [](int64_t t, const ImuSample& s) { return t < s.timestamp_ns; });
    samples_.insert(it, sample);
  }
  while (samples_.size() > capacity_) samples_.pop_front();
}

bool GravityPairer::Nearest(int64_t t, ImuSample* out, int64_t* dt_ns) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty()) return false;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                             [](const ImuSample& s, int64_t v) { return s.timestamp_ns < v; });
  // Candidates: the first sample at or after t, and the one before it.
  const ImuSample* best = nullptr;
  int64_t best_dt = 0;
  if (it != samples_.begin()) {
    best = &*(it - 1);
    best_dt = best->timestamp_ns - t;
  }
  if (it != samples_.end()) {
    const int64_t dt = it->timestamp_ns - t;
    if (best == nullptr || std::llabs(dt) < std::llabs(best_dt)) {
      best = &*it;
      best_dt = dt;
    }
  }
  if (best == nullptr || std::llabs(best_dt) > tolerance_ns_) return false;
  if (out) *out = *best;
  if (dt_ns) *dt_ns = best_dt;
  return true;
}

bool GravityPairer::GravityFor(int64_t t, vloc_gravity* gravity, int64_t* dt_ns) const {
  ImuSample s;
  if (!Nearest(t, &s, dt_ns)) return false;
  if (!s.accel.allFinite() || s.accel.norm() <= 0) return false;
  *gravity = vloc_gravity{};
  gravity->struct_size = sizeof(*gravity);
  gravity->kind = VLOC_GRAVITY_ACCELEROMETER;
  for (int k = 0; k < 3; ++k) gravity->v[k] = s.accel[k];
  return true;
}

size_t GravityPairer::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return samples_.size();
}

}  // namespace platform
}  // namespace vloc
