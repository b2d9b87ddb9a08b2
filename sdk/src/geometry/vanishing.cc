#include "geometry/vanishing.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>
#include <opencv2/imgproc.hpp>

#include "features/image_convert.h"
#include "geometry/gravity.h"

namespace vloc {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// a modulo period, in [0, period).
double Mod(double a, double period) {
  double r = std::fmod(a, period);
  if (r < 0) r += period;
  if (r >= period) r -= period;  // fmod rounding at -tiny
  return r;
}

// |a - b| on the circle of circumference `period`, in [0, period / 2].
double CircularDistance(double a, double b, double period) {
  const double d = Mod(a - b, period);
  return std::min(d, period - d);
}

// The strongest mode of angles (modulo `period`) among the active ones:
// weighted histogram, circular Gaussian smoothing, peak, then mean-shift with a
// flat +-window kernel (circular mean of (2 pi / period) a). Returns false when
// no active weight is left; *window_weight is the weight within the final
// window.
bool StrongestMode(const std::vector<double>& angles, const std::vector<double>& weights,
                   const std::vector<char>& active, double period, double bin_width,
                   double sigma, double window, double* mode, double* window_weight) {
  const int nbins = std::max(8, static_cast<int>(std::lround(period / bin_width)));
  const double bin = period / nbins;
  std::vector<double> hist(nbins, 0.0);
  double total = 0;
  for (size_t i = 0; i < angles.size(); ++i) {
    if (!active[i] || !(weights[i] > 0)) continue;
    const int b = std::min(nbins - 1, static_cast<int>(Mod(angles[i], period) / bin));
    hist[b] += weights[i];
    total += weights[i];
  }
  if (!(total > 0)) return false;

  // Circular Gaussian smoothing.
  const double sigma_bins = std::max(1e-3, sigma / bin);
  const int radius = std::min(nbins / 2, static_cast<int>(std::ceil(3.0 * sigma_bins)));
  std::vector<double> kernel(2 * radius + 1);
  for (int k = -radius; k <= radius; ++k) {
    kernel[k + radius] = std::exp(-0.5 * (k * k) / (sigma_bins * sigma_bins));
  }
  int best_bin = 0;
  double best_value = -1;
  for (int b = 0; b < nbins; ++b) {
    double v = 0;
    for (int k = -radius; k <= radius; ++k) v += kernel[k + radius] * hist[(b + k + nbins) % nbins];
    if (v > best_value) {
      best_value = v;
      best_bin = b;
    }
  }

  // Mean-shift.
  const double omega = 2.0 * kPi / period;
  double theta = (best_bin + 0.5) * bin;
  double in_window = 0;
  for (int iter = 0; iter < 30; ++iter) {
    double c = 0, s = 0;
    in_window = 0;
    for (size_t i = 0; i < angles.size(); ++i) {
      if (!active[i] || !(weights[i] > 0)) continue;
      if (CircularDistance(angles[i], theta, period) > window) continue;
      c += weights[i] * std::cos(omega * angles[i]);
      s += weights[i] * std::sin(omega * angles[i]);
      in_window += weights[i];
    }
    if (!(in_window > 0)) break;
    const double next = Mod(std::atan2(s, c) / omega, period);
    const double step = CircularDistance(next, theta, period);
    theta = next;
    if (step < 1e-9) break;
  }
  *mode = theta;
  *window_weight = in_window;
  return true;
}

// Smallest eigenvector of a symmetric matrix (unit).
template <int N>
Eigen::Matrix<double, N, 1> SmallestEigenvector(const Eigen::Matrix<double, N, N>& M) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> solver;
  solver.computeDirect(M);
  return solver.eigenvectors().col(0);  // eigenvalues ascending
}

Eigen::Vector3d ProjectK(const Camera& K, const Eigen::Vector3d& d) {
  return Eigen::Vector3d(K.fx * d.x() + K.cx * d.z(), K.fy * d.y() + K.cy * d.z(), d.z());
}

// Interpretation-plane normal of a segment (zero for a degenerate one).
Eigen::Vector3d PlaneNormal(const LineSegment& s, const Camera& K) {
  const Eigen::Vector3d r1((s.p1.x() - K.cx) / K.fx, (s.p1.y() - K.cy) / K.fy, 1.0);
  const Eigen::Vector3d r2((s.p2.x() - K.cx) / K.fx, (s.p2.y() - K.cy) / K.fy, 1.0);
  const Eigen::Vector3d n = r1.cross(r2);
  const double norm = n.norm();
  if (!(norm > 1e-12) || !std::isfinite(norm)) return Eigen::Vector3d::Zero();
  return n / norm;
}

}  // namespace

std::vector<LineSegment> DetectLineSegments(cv::Mat image, const LineDetectionOptions& options) {
  std::vector<LineSegment> out;
  if (image.empty() || image.depth() != CV_8U) return out;
  cv::Mat grey;
  if (image.channels() == 1) {
    grey = image;
  } else if (image.channels() == 3 || image.channels() == 4) {
    ColorToGray(image, /*rgb_order=*/false, &grey);  // BGR or BGRA
  } else {
    return out;
  }
  double scale = 1.0;
  const int side = std::max(grey.cols, grey.rows);
  cv::Mat work = grey;
  if (options.max_image_side > 0 && side > options.max_image_side) {
    scale = static_cast<double>(options.max_image_side) / side;
    const int w = std::max(1, static_cast<int>(std::lround(grey.cols * scale)));
    const int h = std::max(1, static_cast<int>(std::lround(grey.rows * scale)));
    ResizeAreaExact(grey, cv::Size(w, h), &work);  // the same pixels on every machine
  }
  // The exact per-axis factors after rounding the size.
  const double sx = static_cast<double>(work.cols) / grey.cols;
  const double sy = static_cast<double>(work.rows) / grey.rows;
  // Only the working copy is needed from here: drop this function's
  // references to the full-size image (freed if the caller moved it in).
  if (work.data != image.data) {
    grey.release();
    image.release();
  }

  cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  std::vector<cv::Vec4f> lines;
  lsd->detect(work, lines);
  out.reserve(lines.size());
  const double min_len2 = options.min_length_working_px * options.min_length_working_px;
  for (const cv::Vec4f& l : lines) {
    const double dx = l[2] - l[0], dy = l[3] - l[1];
    if (dx * dx + dy * dy < min_len2) continue;
    LineSegment s;
    s.p1 = Eigen::Vector2d((l[0] + 0.5) / sx - 0.5, (l[1] + 0.5) / sy - 0.5);
    s.p2 = Eigen::Vector2d((l[2] + 0.5) / sx - 0.5, (l[3] + 0.5) / sy - 0.5);
    out.push_back(s);
  }
  return out;
}

VanishingPoints EstimateVanishingPoints(const std::vector<LineSegment>& segments,
                                        const Camera& camera, const Eigen::Vector3d& g_cam,
                                        const VanishingOptions& options) {
  VanishingPoints out;
  if (!(g_cam.norm() > 0) || !g_cam.allFinite()) return out;
  const Eigen::Vector3d g = g_cam.normalized();
  const size_t n = segments.size();
  std::vector<Eigen::Vector3d> normals(n);
  std::vector<double> lengths(n);
  for (size_t i = 0; i < n; ++i) {
    normals[i] = PlaneNormal(segments[i], camera);
    lengths[i] = segments[i].Length();
  }

  // (a) Vertical vanishing point.
  const double sin_v = std::sin(options.vertical_inlier_deg * kDeg);
  auto vertical_inliers = [&](const Eigen::Vector3d& v, std::vector<int>* idx) {
    idx->clear();
    for (size_t i = 0; i < n; ++i) {
      if (normals[i].squaredNorm() > 0 && std::abs(normals[i].dot(v)) < sin_v) {
        idx->push_back(static_cast<int>(i));
      }
    }
  };
  Eigen::Vector3d v = g;
  std::vector<int> v_inliers;
  vertical_inliers(v, &v_inliers);
  bool refined = false;
  if (options.refine_vertical) {
    for (int round = 0; round < 3; ++round) {
      if (static_cast<int>(v_inliers.size()) < std::max(3, options.min_segments)) break;
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (int i : v_inliers) M += lengths[i] * normals[i] * normals[i].transpose();
      Eigen::Vector3d cand = SmallestEigenvector<3>(M);
      if (cand.dot(g) < 0) cand = -cand;
      const double angle = std::acos(std::clamp(cand.dot(g), -1.0, 1.0));
      if (!(angle <= options.max_vertical_refine_deg * kDeg)) {
        v = g;  // implausible: keep gravity
        vertical_inliers(v, &v_inliers);
        refined = false;
        break;
      }
      v = cand;
      refined = true;
      vertical_inliers(v, &v_inliers);
    }
  }
  out.vertical.direction = v;
  out.vertical.vp = ProjectK(camera, v);
  out.vertical.angle_to_gravity_deg = std::acos(std::clamp(v.dot(g), -1.0, 1.0)) / kDeg;
  out.vertical.refined = refined;
  out.vertical.segments = v_inliers;
  out.vertical.num_segments = static_cast<int>(v_inliers.size());
  for (int i : v_inliers) out.vertical.total_length += lengths[i];

  // (b) Horizontal vanishing directions, in the levelled frame of `down`.
  const Eigen::Vector3d down = (options.use_refined_vertical && refined) ? v : g;
  out.down = down;
  const Eigen::Matrix3d R_tilt = TiltRotationFromGravity(down);
  std::vector<char> is_vertical(n, 0);
  for (int i : v_inliers) is_vertical[i] = 1;
  std::vector<Eigen::Vector3d> m(n);  // levelled normals
  std::vector<double> angles(n, 0.0), vote_weights(n, 0.0);
  std::vector<char> active(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (is_vertical[i] || normals[i].squaredNorm() == 0) continue;
    m[i] = R_tilt * normals[i];
    const double horizontal = std::hypot(m[i].x(), m[i].z());  // |n x down|
    if (horizontal < options.min_vote_sin) continue;
    // d_i = n_i x down, levelled: m x e_y = (-m_z, 0, m_x); angle atan2(x, z).
    angles[i] = Mod(std::atan2(-m[i].z(), m[i].x()), kPi);
    vote_weights[i] = lengths[i] * horizontal;
    active[i] = 1;
  }

  const double sin_h = std::sin(options.horizontal_inlier_deg * kDeg);
  std::vector<double> found_angles;
  const int max_tries = 4 * std::max(1, options.max_horizontal);
  for (int attempt = 0; attempt < max_tries &&
                        static_cast<int>(out.horizontal.size()) < options.max_horizontal;
       ++attempt) {
    double a = 0, window_weight = 0;
    if (!StrongestMode(angles, vote_weights, active, kPi, options.histogram_bin_deg * kDeg,
                       options.histogram_sigma_deg * kDeg, options.cluster_window_deg * kDeg, &a,
                       &window_weight)) {
      break;
    }
    // Constrained least squares on the angle, re-selecting inliers.
    std::vector<int> inliers;
    auto select = [&](double angle) {
      inliers.clear();
      const double s = std::sin(angle), c = std::cos(angle);
      for (size_t i = 0; i < n; ++i) {
        if (active[i] && std::abs(m[i].x() * s + m[i].z() * c) < sin_h) {
          inliers.push_back(static_cast<int>(i));
        }
      }
    };
    select(a);
    for (int round = 0; round < 3 && inliers.size() >= 2; ++round) {
      Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
      for (int i : inliers) {
        const Eigen::Vector2d mi(m[i].x(), m[i].z());
        S += lengths[i] * mi * mi.transpose();
      }
      const Eigen::Vector2d sc = SmallestEigenvector<2>(S);
      const double next = Mod(std::atan2(sc.x(), sc.y()), kPi);
      if (CircularDistance(next, a, kPi) > options.cluster_window_deg * kDeg) break;
      a = next;
      select(a);
    }
    if (static_cast<int>(inliers.size()) < options.min_segments) {
      // The strongest remaining peak is too weak: nothing stronger is left.
      break;
    }
    bool separate = true;
    for (double f : found_angles) {
      separate &= CircularDistance(f, a, kPi) >= options.min_separation_deg * kDeg;
    }
    for (int i : inliers) active[i] = 0;
    if (!separate) continue;  // a shoulder of a direction already found
    found_angles.push_back(a);

    HorizontalVanishingPoint h;
    const double az = a > 0.5 * kPi ? a - kPi : a;  // (-pi/2, pi/2]
    h.azimuth = az;
    h.direction = R_tilt.transpose() * Eigen::Vector3d(std::sin(az), 0.0, std::cos(az));
    h.vp = ProjectK(camera, h.direction);
    h.segments = inliers;
    h.num_segments = static_cast<int>(inliers.size());
    for (int i : inliers) h.total_length += lengths[i];
    out.horizontal.push_back(std::move(h));
  }
  std::stable_sort(out.horizontal.begin(), out.horizontal.end(),
                   [](const HorizontalVanishingPoint& x, const HorizontalVanishingPoint& y) {
                     return x.total_length > y.total_length;
                   });
  if (out.horizontal.size() >= 2) {
    const double d = CircularDistance(out.horizontal[0].azimuth, out.horizontal[1].azimuth, kPi);
    out.manhattan_angle_deg = d / kDeg;
    out.manhattan_error_deg = std::abs(90.0 - out.manhattan_angle_deg);
    out.manhattan = out.manhattan_error_deg <= options.manhattan_tolerance_deg;
  }
  return out;
}

VanishingPoints DetectVanishingPoints(cv::Mat image, const Camera& camera,
                                      const Eigen::Vector3d& g_cam,
                                      const LineDetectionOptions& line_options,
                                      const VanishingOptions& options,
                                      std::vector<LineSegment>* segments) {
  std::vector<LineSegment> local;
  std::vector<LineSegment>& segs = segments != nullptr ? *segments : local;
  segs = DetectLineSegments(std::move(image), line_options);
  return EstimateVanishingPoints(segs, camera, g_cam, options);
}

std::vector<WeightedDirection> WorldHorizontalDirections(const VanishingPoints& vps,
                                                         const Eigen::Matrix3d& R_world_to_cam) {
  std::vector<WeightedDirection> out;
  out.reserve(vps.horizontal.size());
  for (const HorizontalVanishingPoint& h : vps.horizontal) {
    WeightedDirection w;
    w.direction = R_world_to_cam.transpose() * h.direction;
    w.weight = h.total_length;
    out.push_back(w);
  }
  return out;
}

std::vector<WeightedDirection> DetectWorldHorizontalDirections(
    const cv::Mat& image, const Camera& camera, const Eigen::Matrix3d& R_world_to_cam,
    const Eigen::Vector3d& g_world, const LineDetectionOptions& line_options,
    const VanishingOptions& options) {
  const Eigen::Vector3d g_cam = (R_world_to_cam * g_world).normalized();
  VanishingOptions opts = options;
  opts.use_refined_vertical = false;  // R^T d must be horizontal in the world
  return WorldHorizontalDirections(
      DetectVanishingPoints(image, camera, g_cam, line_options, opts), R_world_to_cam);
}

DominantDirections DominantWorldDirections(const std::vector<WeightedDirection>& directions,
                                           const Eigen::Vector3d& g_world,
                                           const DominantDirectionOptions& options) {
  DominantDirections out;
  if (!(g_world.norm() > 0) || !g_world.allFinite()) return out;
  const Eigen::Vector3d g = g_world.normalized();
  const Eigen::Matrix3d A = WorldLevelRotation(g);
  const size_t n = directions.size();
  std::vector<double> angles(n, 0.0), weights(n, 0.0);
  std::vector<char> active(n, 0);
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d l = A * directions[i].direction;
    const double horizontal = std::hypot(l.x(), l.z());
    if (!(horizontal > 0.5 * directions[i].direction.norm()) || !(directions[i].weight > 0)) {
      continue;  // within 30 deg of vertical: not a horizontal direction
    }
    angles[i] = Mod(std::atan2(l.x(), l.z()), kPi);
    weights[i] = directions[i].weight;
    active[i] = 1;
    total += weights[i];
  }
  if (!(total > 0)) return out;
  const double window = options.cluster_window_deg * kDeg;

  std::vector<std::pair<double, double>> found;  // (weight, azimuth)
  const int max_tries = 4 * std::max(1, options.max_directions);
  for (int attempt = 0;
       attempt < max_tries && static_cast<int>(found.size()) < options.max_directions;
       ++attempt) {
    double a = 0, w = 0;
    if (!StrongestMode(angles, weights, active, kPi, options.histogram_bin_deg * kDeg,
                       options.histogram_sigma_deg * kDeg, window, &a, &w)) {
      break;
    }
    if (w < options.min_weight_fraction * total) break;
    bool separate = true;
    for (const auto& f : found) {
      separate &= CircularDistance(f.second, a, kPi) >= options.min_separation_deg * kDeg;
    }
    for (size_t i = 0; i < n; ++i) {
      if (active[i] && CircularDistance(angles[i], a, kPi) <= window) active[i] = 0;
    }
    if (separate) found.emplace_back(w, a);
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  for (const auto& f : found) {
    WeightedDirection d;
    d.direction = WorldDirectionFromAzimuth(f.second, g);
    d.weight = f.first;
    out.directions.push_back(d);
    out.azimuths.push_back(f.second);
  }
  if (found.size() >= 2) {
    const double d = CircularDistance(found[0].second, found[1].second, kPi);
    out.manhattan_error_deg = std::abs(90.0 - d / kDeg);
    out.manhattan = out.manhattan_error_deg <= options.manhattan_tolerance_deg;
  }

  // Manhattan fold: every vote modulo 90 deg.
  std::vector<char> all(n, 0);
  for (size_t i = 0; i < n; ++i) all[i] = weights[i] > 0;
  double a = 0, w = 0;
  if (StrongestMode(angles, weights, all, 0.5 * kPi, options.histogram_bin_deg * kDeg,
                    options.histogram_sigma_deg * kDeg, window, &a, &w)) {
    out.manhattan_azimuth = a;
    out.manhattan_axes[0] = WorldDirectionFromAzimuth(a, g);
    out.manhattan_axes[1] = WorldDirectionFromAzimuth(a + 0.5 * kPi, g);
    out.manhattan_support = w / total;
  }
  return out;
}

}  // namespace vloc
