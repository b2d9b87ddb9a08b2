#include "plot/map_plot.h"
#include "vloc/vloc.h"  // vloc_status codes

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace vloc {

Status PlotMapTopDown(const MapView& map, const std::vector<PlotQuery>& queries,
                      const std::string& png_path) {
  Eigen::Vector3d down = Eigen::Vector3d::Zero();
  if (map.gravity_known()) {
    down = map.gravity_world();
  } else {
    for (uint32_t i = 0; i < map.num_images(); ++i) {
      down += map.image_pose(i).R.transpose() * Eigen::Vector3d(0, 1, 0);
    }
  }
  if (down.norm() < 1e-9) down = Eigen::Vector3d(0, 1, 0);
  down.normalize();
  // Plane axes: the principal direction of the camera centres, and its normal.
  std::vector<Eigen::Vector3d> centres;
  for (uint32_t i = 0; i < map.num_images(); ++i) centres.push_back(map.image_pose(i).Centre());
  Eigen::Vector3d e1 = down.unitOrthogonal();
  if (centres.size() >= 2) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& c : centres) mean += c;
    mean /= double(centres.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& c : centres) {
      const Eigen::Vector3d d = (c - mean) - (c - mean).dot(down) * down;
      C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
    const Eigen::Vector3d v = eig.eigenvectors().col(2);
    if ((v - v.dot(down) * down).norm() > 1e-6) e1 = (v - v.dot(down) * down).normalized();
  }
  // Seen from above (looking along "down"), (e1, e2) must be right-handed.
  const Eigen::Vector3d e2 = e1.cross(down).normalized();
  auto to2 = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(p.dot(e1), p.dot(e2)); };

  // Extent from the cameras and the central 98% of points.
  std::vector<double> xs, ys;
  for (const auto& c : centres) { xs.push_back(to2(c).x()); ys.push_back(to2(c).y()); }
  const uint32_t np = map.num_points();
  const uint32_t step = std::max<uint32_t>(1, np / 200000);
  std::vector<Eigen::Vector2d> pts;
  for (uint32_t i = 0; i < np; i += step) pts.push_back(to2(map.point(i).cast<double>()));
  std::vector<double> pxs, pys;
  for (const auto& p : pts) { pxs.push_back(p.x()); pys.push_back(p.y()); }
  auto pct = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
  };
  double x0 = *std::min_element(xs.begin(), xs.end()), x1 = *std::max_element(xs.begin(), xs.end());
  double y0 = *std::min_element(ys.begin(), ys.end()), y1 = *std::max_element(ys.begin(), ys.end());
  if (!pts.empty()) {
    x0 = std::min(x0, pct(pxs, 0.01)); x1 = std::max(x1, pct(pxs, 0.99));
    y0 = std::min(y0, pct(pys, 0.01)); y1 = std::max(y1, pct(pys, 0.99));
  }
  const double span = std::max({x1 - x0, y1 - y0, 1e-6});
  x0 -= 0.05 * span; x1 += 0.05 * span; y0 -= 0.05 * span; y1 += 0.05 * span;
  const int W = 1200;
  const double s = (W - 40) / std::max(x1 - x0, y1 - y0);
  const int H = int((y1 - y0) * s) + 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(int(20 + (p.x() - x0) * s), int(H - 60 - (p.y() - y0) * s));
  };
  for (const auto& p : pts) {
    const cv::Point q = px(p);
    if (q.x >= 0 && q.y >= 0 && q.x < W && q.y < H) img.at<cv::Vec3b>(q) = cv::Vec3b(120, 120, 120);
  }
  const double arrow = 0.04 * span;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const Pose pose = map.image_pose(i);
    const Eigen::Vector3d c = pose.Centre();
    const Eigen::Vector3d z = pose.R.row(2).transpose();
    cv::arrowedLine(img, px(to2(c)), px(to2(c + arrow * z)), cv::Scalar(200, 80, 0), 1, cv::LINE_AA);
    cv::circle(img, px(to2(c)), 3, cv::Scalar(200, 80, 0), cv::FILLED, cv::LINE_AA);
  }
  // Look-alike links (an image's view repeated elsewhere): magenta arcs from
  // each image to its copy's image, bowed to one side so that links along a
  // corridor stay visible beside its cameras.
  for (uint32_t k = 0; k < map.num_look_alikes(); ++k) {
    const LookAlikeLink l = map.look_alike(k);
    const Eigen::Vector2d a = to2(centres[l.from]), b = to2(centres[l.to]);
    const Eigen::Vector2d bow = 0.15 * Eigen::Vector2d(-(b - a).y(), (b - a).x());
    std::vector<cv::Point> arc;
    for (int i = 0; i <= 16; ++i) {
      const double u = i / 16.0;
      arc.push_back(px((1 - u) * (1 - u) * a + 2 * u * (1 - u) * (0.5 * (a + b) + bow) + u * u * b));
    }
    cv::polylines(img, arc, false, cv::Scalar(200, 60, 200), 1, cv::LINE_AA);
  }
  for (const PlotQuery& q : queries) {
    const cv::Point t = px(to2(q.truth.Centre()));
    if (!q.has_estimate) {
      cv::drawMarker(img, t, cv::Scalar(0, 0, 220), cv::MARKER_TILTED_CROSS, 10, 2);
      continue;
    }
    const double err = PositionError(q.truth, q.estimate);
    const cv::Scalar colour = err < 0.25 ? cv::Scalar(0, 170, 0)
                              : err < 1.0 ? cv::Scalar(0, 200, 230)
                                          : cv::Scalar(0, 0, 220);
    cv::line(img, t, px(to2(q.estimate.Centre())), colour, 2, cv::LINE_AA);
    cv::circle(img, t, 4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::circle(img, px(to2(q.estimate.Centre())), 4, colour, cv::FILLED, cv::LINE_AA);
  }
  // Scale bar: a round number of map units near a fifth of the width.
  const double target = 0.2 * (x1 - x0);
  const double mag = std::pow(10.0, std::floor(std::log10(target)));
  const double bar = target >= 5 * mag ? 5 * mag : target >= 2 * mag ? 2 * mag : mag;
  const cv::Point b0(20, H - 25), b1(20 + int(bar * s), H - 25);
  cv::line(img, b0, b1, cv::Scalar(0, 0, 0), 2);
  char label[200];
  std::snprintf(label, sizeof(label),
                "%g %s   %u images, %u points, %u look-alike links   (top-down, %s)", bar, "map units", map.num_images(), map.num_points(), map.num_look_alikes(),
                map.gravity_known() ? "gravity from the map" : "down = mean camera down axis");
  cv::putText(img, label, cv::Point(b1.x + 10, H - 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  try {
    if (!cv::imwrite(png_path, img)) return {StatusCode::kIo, "cannot write '" + png_path + "'"};
  } catch (const cv::Exception& e) {
    return {StatusCode::kIo, "cannot write '" + png_path + "': " + e.what()};
  }
  return Status::Ok();
}

}  // namespace vloc
