#include "common/pose.h"

#include <algorithm>
#include <cmath>

namespace vloc {

double RotationErrorDeg(const Pose& a, const Pose& b) {
  const Eigen::Matrix3d d = a.R * b.R.transpose();
  const double c = std::clamp((d.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

double PositionError(const Pose& a, const Pose& b) { return (a.Centre() - b.Centre()).norm(); }

}  // namespace vloc
