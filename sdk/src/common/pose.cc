#include "common/pose.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vloc {

double RotationErrorDeg(const Pose& a, const Pose& b) {
  const Eigen::Matrix3d d = a.R * b.R.transpose();
  const double c = std::clamp((d.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

double PositionError(const Pose& a, const Pose& b) { return (a.Centre() - b.Centre()).norm(); }

double MedianCameraSpacing(const std::vector<Eigen::Vector3d>& centres) {
  const size_t n = centres.size();
  std::vector<double> nn;
  const size_t step = std::max<size_t>(1, n / 256);
  for (size_t i = 0; i < n; i += step) {
    const Eigen::Vector3d& ci = centres[i];
    double best = std::numeric_limits<double>::infinity();
    const double same_centre = 1e-6 * (1.0 + ci.norm());
    for (size_t j = 0; j < n; ++j) {
      const double d = (centres[j] - ci).norm();
      if (j != i && d > same_centre) best = std::min(best, d);
    }
    if (std::isfinite(best) && best > 0) nn.push_back(best);
  }
  if (nn.empty()) return 0;
  std::nth_element(nn.begin(), nn.begin() + long(nn.size() / 2), nn.end());
  return nn[nn.size() / 2];
}

}  // namespace vloc
