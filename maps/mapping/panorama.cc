#include "mapping/panorama.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "mapping/photo.h"

namespace vloc {

CutoutView CutoutOf(int cutout) {
  CutoutView v;
  v.yaw_deg = 30.0 * (cutout % kCutoutYaws) - 180.0;
  v.pitch_deg = 30.0 * (cutout / kCutoutYaws) - 30.0;
  return v;
}

Eigen::Matrix3d CutoutToPanorama(const CutoutView& view) {
  const double y = view.yaw_deg * M_PI / 180, p = view.pitch_deg * M_PI / 180;
  Eigen::Matrix3d yaw, pitch;
  // About the panorama's y (down) axis: the cutout's z turns to longitude y.
  yaw << std::cos(y), 0, std::sin(y), 0, 1, 0, -std::sin(y), 0, std::cos(y);
  // About x: z tilts up (towards -y) for a positive pitch.
  pitch << 1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p);
  return yaw * pitch;
}

namespace {

uint32_t CutoutSide(uint32_t panorama_width) { return panorama_width / 6; }

CameraIntrinsics CutoutCamera(uint32_t panorama_width) {
  const uint32_t s = CutoutSide(panorama_width);
  const double f = 0.5 * s / std::tan(0.5 * kCutoutFovDeg * M_PI / 180);
  CameraIntrinsics c;
  c.model = CameraModelType::kPinhole;
  c.width = c.height = s;
  c.params = {f, f, 0.5 * (s - 1), 0.5 * (s - 1)};
  return c;
}

}  // namespace

Status ExpandPanoramas(ImageDataset* ds, size_t* panoramas) {
  size_t count = 0;
  for (const PosedImage& im : ds->images) count += im.camera.IsPanorama();
  if (panoramas != nullptr) *panoramas = count;
  if (count == 0) return Status::Ok();
  std::vector<PosedImage> out;
  out.reserve(ds->images.size() + count * (kCutoutsPerPanorama - 1));
  int32_t index = 0;
  for (PosedImage& im : ds->images) {
    if (!im.camera.IsPanorama()) {
      out.push_back(std::move(im));
      continue;
    }
    const uint32_t w = im.camera.width, h = im.camera.height;
    if (w < 96 || w % 6 != 0) {
      return {StatusCode::kInvalidArgument,
              im.name + ": a panorama " + std::to_string(w) + " pixels wide cannot be cut into "
              "60-degree views of whole pixels; give a width that is a multiple of 6, at least 96"};
    }
    const CameraIntrinsics camera = CutoutCamera(w);
    for (int k = 0; k < kCutoutsPerPanorama; ++k) {
      const CutoutView v = CutoutOf(k);
      PosedImage c = im;
      char suffix[48];
      std::snprintf(suffix, sizeof(suffix), "#yaw%+04dpitch%+03d", int(std::lround(v.yaw_deg)),
                    int(std::lround(v.pitch_deg)));
      c.name = im.name + suffix;
      c.camera = camera;
      c.panorama = index;
      c.cutout = k;
      c.panorama_width = w;
      c.panorama_height = h;
      const Eigen::Matrix3d to_cutout = CutoutToPanorama(v).transpose();
      c.pose.R = to_cutout * im.pose.R;
      c.pose.t = to_cutout * im.pose.t;
      out.push_back(std::move(c));
    }
    ++index;
  }
  ds->images = std::move(out);
  return Status::Ok();
}

cv::Mat CutoutPixels(const cv::Mat& panorama, const PosedImage& cutout) {
  const int s = int(cutout.camera.width);
  const double f = cutout.camera.fx(), c0 = cutout.camera.cx();
  const Eigen::Matrix3d m = CutoutToPanorama(CutoutOf(cutout.cutout));
  const double w = panorama.cols, h = panorama.rows;
  cv::Mat map_x(s, s, CV_32F), map_y(s, s, CV_32F);
  for (int r = 0; r < s; ++r) {
    float* mx = map_x.ptr<float>(r);
    float* my = map_y.ptr<float>(r);
    for (int col = 0; col < s; ++col) {
      const Eigen::Vector3d d = (m * Eigen::Vector3d((col - c0) / f, (r - c0) / f, 1)).normalized();
      const double lon = std::atan2(d.x(), d.z()), lat = std::asin(-d.y());
      mx[col] = float((lon + M_PI) / (2 * M_PI) * w - 0.5);
      my[col] = float((M_PI / 2 - lat) / M_PI * h - 0.5);
    }
  }
  cv::Mat out;
  // Wrapping joins longitude -180 to +180; the views stay 20 degrees or more
  // from the poles, so the vertical wrap is never reached.
  cv::remap(panorama, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_WRAP);
  return out;
}

cv::Mat ReadPosedImagePixels(const PosedImage& image, bool gray, std::string* why) {
  if (image.cutout < 0) return ReadImagePixels(image.path, gray);
  // A panorama's 36 cutouts are consecutive images, so a thread meets the
  // same panorama again and again: it is decoded once per thread.
  struct Last {
    std::string path;
    bool gray = false;
    cv::Mat pixels;
  };
  thread_local Last last;
  if (last.path != image.path || last.gray != gray || last.pixels.empty()) {
    last.pixels = ReadImagePixels(image.path, gray);
    last.path = image.path;
    last.gray = gray;
  }
  if (last.pixels.empty()) return cv::Mat();
  if (uint32_t(last.pixels.cols) != image.panorama_width ||
      uint32_t(last.pixels.rows) != image.panorama_height) {
    if (why != nullptr) {
      *why = image.path + " is " + std::to_string(last.pixels.cols) + "x" +
             std::to_string(last.pixels.rows) + " pixels but its EQUIRECTANGULAR camera says " +
             std::to_string(image.panorama_width) + "x" + std::to_string(image.panorama_height);
    }
    return cv::Mat();
  }
  return CutoutPixels(last.pixels, image);
}

}  // namespace vloc
