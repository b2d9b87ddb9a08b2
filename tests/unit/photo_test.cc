// Photos as phones write them (issue 14, part 1): raw pixels, EXIF
// orientation turning image and intrinsics together, EXIF intrinsics, sizes
// that do not match, truncated JPEGs; and COLMAP's binary model.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "mapping/api_glue.h"
#include "mapping/kapture.h"
#include "mapping/map_builder.h"
#include "mapping/map_writer.h"
#include "mapping/photo.h"
#include "support/exif_writer.h"
#include "support/synthetic_map.h"
#include "vloc/vloc.h"

namespace {

namespace fs = std::filesystem;
using vloc::testing::EncodeJpeg;
using vloc::testing::ExifFields;
using vloc::testing::WithExif;
using vloc::testing::WriteBytes;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vloc_photo_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// OPENCV model projection of a camera-frame point (x right, y down, z forward).
Eigen::Vector2d Project(const vloc_camera& c, const Eigen::Vector3d& X) {
  const double x = X.x() / X.z(), y = X.y() / X.z(), r2 = x * x + y * y;
  const double radial = 1 + c.k1 * r2 + c.k2 * r2 * r2;
  const double xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
  const double yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
  return {c.fx * xd + c.cx, c.fy * yd + c.cy};
}

TEST(Photo, TurnImageIsThePixelMapOfEachOrientation) {
  const int w = 7, h = 4;
  cv::Mat img(h, w, CV_8UC1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) img.at<uint8_t>(v, u) = uint8_t(v * w + u);
  for (int o = 1; o <= 8; ++o) {
    const vloc::ExifTurn t = vloc::ExifOrientationTurn(o, w, h);
    const cv::Mat shown = vloc::TurnImage(img, o);
    ASSERT_EQ(shown.cols, t.width) << o;
    ASSERT_EQ(shown.rows, t.height) << o;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const Eigen::Vector2d p = t.A * Eigen::Vector2d(u, v) + t.b;
        EXPECT_EQ(shown.at<uint8_t>(int(p.y()), int(p.x())), img.at<uint8_t>(v, u)) << "orientation " << o;
      }
    }
    EXPECT_EQ(t.mirrored(), o == 2 || o == 4 || o == 5 || o == 7) << o;
  }
}

// The turned camera sees the turned frame's points where the turned image has
// them: project X with the stored camera, map the pixel, and compare with the
// projection of M X by the turned camera. Exact, distortion included.
TEST(Photo, TurnCameraMatchesTheTurnedImage) {
  vloc_camera c{};
  c.struct_size = sizeof(c);
  c.fx = 1500;
  c.fy = 1480;
  c.cx = 1010.3;
  c.cy = 530.7;
  c.has_distortion = 1;
  c.k1 = -0.08;
  c.k2 = 0.02;
  c.p1 = 0.003;
  c.p2 = -0.002;
  const int w = 1920, h = 1080;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.5, 0.5), z(2, 8);
  for (int o = 1; o <= 8; ++o) {
    const vloc::ExifTurn t = vloc::ExifOrientationTurn(o, w, h);
    const vloc_camera turned = vloc::TurnCamera(c, t);
    EXPECT_GT(turned.fx, 0);
    EXPECT_GT(turned.fy, 0);
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    M.topLeftCorner<2, 2>() = t.A;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d X(xy(rng) * 4, xy(rng) * 3, z(rng));
      const Eigen::Vector2d expected = t.A * Project(c, X) + t.b;
      const Eigen::Vector2d got = Project(turned, M * X);
      EXPECT_NEAR((got - expected).norm(), 0, 1e-6) << "orientation " << o;
    }
  }
}

TEST(Photo, PoseBackToTheStoredCamera) {
  // A pose of the turned camera, R_shown = M R, gives back R.
  vloc::Photo photo;
  photo.turned = true;
  const vloc::ExifTurn t = vloc::ExifOrientationTurn(6, 1920, 1080);
  photo.shown_from_stored.setIdentity();
  photo.shown_from_stored.topLeftCorner<2, 2>() = t.A;
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
  const Eigen::Vector3d tr(1, -2, 3);
  const Eigen::Quaterniond qs(photo.shown_from_stored * q.toRotationMatrix());
  const Eigen::Vector3d ts = photo.shown_from_stored * tr;
  vloc_result r{};
  r.qw = qs.w(), r.qx = qs.x(), r.qy = qs.y(), r.qz = qs.z();
  r.tx = ts.x(), r.ty = ts.y(), r.tz = ts.z();
  vloc::PoseToStoredCamera(photo, &r);
  EXPECT_NEAR(std::abs(Eigen::Quaterniond(r.qw, r.qx, r.qy, r.qz).dot(q)), 1, 1e-12);
  EXPECT_NEAR((Eigen::Vector3d(r.tx, r.ty, r.tz) - tr).norm(), 0, 1e-12);
}

TEST(Photo, ExifTagsReadBack) {
  const cv::Mat img(48, 64, CV_8UC3, cv::Scalar(10, 120, 200));
  ExifFields f;
  f.orientation = 6;
  f.focal_length_mm = 4.25;
  f.focal_length_35mm = 26;
  f.focal_plane_x_res = 1000;
  f.focal_plane_unit = 3;  // cm
  const std::vector<uint8_t> jpeg = WithExif(EncodeJpeg(img), f);
  const vloc::ExifGeometry g = vloc::ParseExifGeometry(jpeg.data(), jpeg.size());
  EXPECT_EQ(g.orientation, 6);
  EXPECT_NEAR(g.focal_length_mm, 4.25, 1e-9);
  EXPECT_EQ(g.focal_length_35mm, 26);
  EXPECT_NEAR(g.focal_plane_x_px_per_mm, 100, 1e-9);
  // A JPEG without EXIF, PNG bytes, garbage: nothing, no crash.
  const std::vector<uint8_t> plain = EncodeJpeg(img);
  EXPECT_EQ(vloc::ParseExifGeometry(plain.data(), plain.size()).orientation, 0);
  const std::vector<uint8_t> junk(100, 0xFF);
  EXPECT_EQ(vloc::ParseExifGeometry(junk.data(), junk.size()).orientation, 0);
  // OpenCV decodes the raw pixels with the flags every reader uses.
  const cv::Mat raw = cv::imdecode(jpeg, vloc::RawPixelsFlags(false));
  EXPECT_EQ(raw.cols, 64);
  EXPECT_EQ(raw.rows, 48);
}

TEST(Photo, IntrinsicsFromExif) {
  vloc::ExifGeometry g;
  vloc_camera cam;
  std::string source, error;
  // 36 mm equivalent on a 3:2 image: f = image width (the 35 mm frame is 36 mm wide).
  g.focal_length_35mm = 36;
  ASSERT_TRUE(vloc::IntrinsicsFromExif(g, 3000, 2000, &cam, &source, &error)) << error;
  EXPECT_NEAR(cam.fx, 3000, 1e-9);
  EXPECT_EQ(cam.fx, cam.fy);
  EXPECT_NEAR(cam.cx, 1499.5, 1e-12);
  EXPECT_NEAR(cam.cy, 999.5, 1e-12);
  EXPECT_NE(source.find("FocalLengthIn35mmFilm"), std::string::npos);
  // Focal length in mm times the focal plane's pixels per mm.
  g = {};
  g.focal_length_mm = 5;
  g.focal_plane_x_px_per_mm = 250;
  ASSERT_TRUE(vloc::IntrinsicsFromExif(g, 1600, 1200, &cam, &source, &error)) << error;
  EXPECT_NEAR(cam.fx, 1250, 1e-9);
  // FocalLength alone is not enough; nothing at all says so.
  g.focal_plane_x_px_per_mm = 0;
  EXPECT_FALSE(vloc::IntrinsicsFromExif(g, 1600, 1200, &cam, &source, &error));
  EXPECT_NE(error.find("FocalPlaneXResolution"), std::string::npos) << error;
  g = {};
  EXPECT_FALSE(vloc::IntrinsicsFromExif(g, 1600, 1200, &cam, &source, &error));
  EXPECT_NE(error.find("no EXIF focal length"), std::string::npos) << error;
  // A focal length no camera has.
  g.focal_length_35mm = 60000;
  EXPECT_FALSE(vloc::IntrinsicsFromExif(g, 1600, 1200, &cam, &source, &error));
}

TEST(Photo, TruncatedJpeg) {
  cv::Mat img(120, 160, CV_8UC3);
  cv::randu(img, 0, 255);
  ExifFields f;
  f.orientation = 1;
  const std::vector<uint8_t> whole = WithExif(EncodeJpeg(img), f);
  EXPECT_FALSE(vloc::IsTruncatedJpeg(whole));
  for (double keep : {0.3, 0.6, 0.99}) {
    std::vector<uint8_t> cut(whole.begin(), whole.begin() + long(keep * whole.size()));
    EXPECT_TRUE(vloc::IsTruncatedJpeg(cut)) << keep;
  }
  std::vector<uint8_t> png;
  cv::imencode(".png", img, png);
  EXPECT_FALSE(vloc::IsTruncatedJpeg(png));
  // Bytes after EOI (some phones append data) are not a truncation.
  std::vector<uint8_t> trailing = whole;
  trailing.insert(trailing.end(), {1, 2, 3, 4});
  EXPECT_FALSE(vloc::IsTruncatedJpeg(trailing));
}

TEST(Photo, LoadPhotoRefusesAnotherSizeAndMirrors) {
  const fs::path dir = TempDir("load");
  cv::Mat img(100, 200, CV_8UC3);
  cv::randu(img, 0, 255);
  vloc::PosedImage im;
  im.name = "a.jpg";
  im.path = (dir / "a.jpg").string();
  im.sensor_id = "cam";
  std::string error;
  ASSERT_TRUE(vloc::ParseCameraModel("PINHOLE", {180, 180, 99.5, 49.5}, 200, 100, &im.camera, &error));
  ExifFields f;
  f.orientation = 2;
  ASSERT_TRUE(WriteBytes(im.path, WithExif(EncodeJpeg(img), f)));
  vloc::Photo photo;
  vloc::PhotoOptions opt;
  vloc::Status st = vloc::LoadPhoto(im, opt, &photo);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(photo.bgr.cols, 200);
  EXPECT_EQ(photo.exif_orientation, 2);
  EXPECT_FALSE(photo.turned);
  EXPECT_EQ(photo.intrinsics, "kapture");
  opt.exif_orientation = true;
  st = vloc::LoadPhoto(im, opt, &photo);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("mirrored"), std::string::npos) << st.message;
  // A half-size copy with the full-size camera: an error that names both sizes.
  cv::Mat half;
  cv::resize(img, half, cv::Size(100, 50));
  ASSERT_TRUE(cv::imwrite(im.path, half));
  st = vloc::LoadPhoto(im, vloc::PhotoOptions(), &photo);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("is 100x50 but its camera 'cam' is 200x100"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("never stretches"), std::string::npos) << st.message;
  // Turned 90 degrees: the message says so.
  cv::Mat turned;
  cv::rotate(img, turned, cv::ROTATE_90_CLOCKWISE);
  ASSERT_TRUE(cv::imwrite(im.path, turned));
  st = vloc::LoadPhoto(im, vloc::PhotoOptions(), &photo);
  EXPECT_NE(st.message.find("turned 90 degrees"), std::string::npos) << st.message;
  fs::remove_all(dir);
}


// Issue 14 item 4: a 1920x1 strip made the first resize step round to 0 rows
// (VLOC_ERROR_INTERNAL). Sides under 16 px are refused with the minimum; long
// thin images of legal size are answered (not localised), never INTERNAL.
TEST(DegenerateImage, ThinAndTinyImagesAreRefusedWithTheMinimumSize) {
  const std::vector<uint8_t> bytes = vloc::SerializeMap(vloc::MakeSyntheticMap(3, 20, 32, true, 1));
  std::vector<uint64_t> storage(bytes.size() / 8 + 1);
  std::memcpy(storage.data(), bytes.data(), bytes.size());
  vloc_map* map = nullptr;
  char msg[256];
  ASSERT_EQ(vloc_map_open_buffer(storage.data(), bytes.size(), &map, msg, sizeof(msg)), VLOC_OK) << msg;
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map, nullptr, &loc, msg, sizeof(msg)), VLOC_OK) << msg;
  struct Case {
    uint32_t w, h;
    bool refused;
  };
  for (const Case& c : {Case{1920, 1, true}, Case{1280, 1, true}, Case{1, 1, true}, Case{1, 1920, true},
                        Case{15, 400, true}, Case{16384, 16, false}, Case{1920, 16, false},
                        Case{16, 16, false}}) {
    std::vector<uint8_t> pixels(size_t(c.w) * c.h);
    std::mt19937 rng(c.w * 31 + c.h);
    for (uint8_t& p : pixels) p = uint8_t(rng());
    vloc_image im{};
    im.struct_size = sizeof(im);
    im.format = VLOC_PIXEL_GRAY8;
    im.width = c.w;
    im.height = c.h;
    im.data = pixels.data();
    vloc_camera cam{};
    cam.struct_size = sizeof(cam);
    cam.fx = cam.fy = 1000;
    cam.cx = (c.w - 1) / 2.0;
    cam.cy = (c.h - 1) / 2.0;
    vloc_result r{};
    r.struct_size = sizeof(r);
    const std::string what = std::to_string(c.w) + "x" + std::to_string(c.h);
    const vloc_status s = vloc_localize(loc, &im, &cam, nullptr, &r);
    vloc_pose_prior prior{};
    prior.struct_size = sizeof(prior);
    prior.qw = 1;
    prior.position_sigma = 1;
    prior.rotation_sigma_deg = 10;
    const vloc_status sp = vloc_localize_with_prior(loc, &im, &cam, nullptr, &prior, &r);
    if (c.refused) {
      EXPECT_EQ(s, VLOC_ERROR_INVALID_ARGUMENT) << what;
      EXPECT_EQ(sp, VLOC_ERROR_INVALID_ARGUMENT) << what;
      EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find("each side must be 16 to 16384 pixels"),
                std::string::npos)
          << what << ": " << vloc_localizer_last_error(loc);
    } else {
      EXPECT_EQ(s, VLOC_NOT_LOCALISED) << what << ": " << vloc_localizer_last_error(loc);
      EXPECT_TRUE(sp == VLOC_NOT_LOCALISED) << what << ": " << vloc_status_str(sp) << " "
                                           << vloc_localizer_last_error(loc);
    }
  }
  vloc_localizer_destroy(loc);
  vloc_map_close(map);
}

// ---------------------------------------------------------------- COLMAP binary

template <typename T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(v));
}

// COLMAP's own layout (reconstruction_io.cc), written independently of the reader.
void WriteColmapBinary(const vloc::ImageDataset& ds, const std::map<std::string, uint32_t>& cam_ids,
                       const fs::path& dir, std::string* cameras, std::string* images) {
  const std::map<vloc::CameraModelType, int32_t> model_id = {
      {vloc::CameraModelType::kSimplePinhole, 0}, {vloc::CameraModelType::kPinhole, 1},
      {vloc::CameraModelType::kSimpleRadial, 2}, {vloc::CameraModelType::kRadial, 3},
      {vloc::CameraModelType::kOpenCV, 4}};
  std::map<uint32_t, const vloc::CameraIntrinsics*> cams;
  for (const auto& im : ds.images) cams[cam_ids.at(im.sensor_id)] = &im.camera;
  Put<uint64_t>(cameras, cams.size());
  for (const auto& [id, c] : cams) {
    Put<int32_t>(cameras, int32_t(id));
    Put<int32_t>(cameras, model_id.at(c->model));
    Put<uint64_t>(cameras, c->width);
    Put<uint64_t>(cameras, c->height);
    for (double p : c->params) Put<double>(cameras, p);
  }
  Put<uint64_t>(images, ds.images.size());
  uint32_t id = 1;
  for (const auto& im : ds.images) {
    Put<uint32_t>(images, id++);
    const Eigen::Quaterniond q = im.pose.Quaternion();
    for (double v : {q.w(), q.x(), q.y(), q.z(), im.pose.t.x(), im.pose.t.y(), im.pose.t.z()}) Put<double>(images, v);
    Put<uint32_t>(images, cam_ids.at(im.sensor_id));
    images->append(im.name);
    images->push_back('\0');
    Put<uint64_t>(images, 2);  // two POINTS2D, one without a 3D point
    for (int k = 0; k < 2; ++k) {
      Put<double>(images, 10.0 * k);
      Put<double>(images, 20.0);
      Put<int64_t>(images, k ? -1 : 7);
    }
  }
  std::ofstream(dir / "cameras.bin", std::ios::binary) << *cameras;
  std::ofstream(dir / "images.bin", std::ios::binary) << *images;
}

const std::string kDatasets = VLOC_DATASETS_DIR;

TEST(ColmapBinary, SameCamerasAndPosesAsTheTextModelAndAMapBuilds) {
  const std::string mapping = kDatasets + "/virtual-gallery/mapping";
  if (!fs::exists(mapping)) GTEST_SKIP() << mapping << " is absent";
  vloc::ImageDataset ds;
  vloc::Status st = vloc::ReadKapture(mapping, true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  const fs::path dir = TempDir("colmap");
  fs::create_directories(dir / "text");
  fs::create_directories(dir / "bin");
  // The text model, COLMAP's format, from the kapture records.
  std::map<std::string, uint32_t> cam_ids;
  for (const auto& im : ds.images) cam_ids.emplace(im.sensor_id, uint32_t(cam_ids.size() + 1));
  {
    std::ofstream c(dir / "text" / "cameras.txt"), i(dir / "text" / "images.txt");
    std::map<uint32_t, const vloc::CameraIntrinsics*> cams;
    for (const auto& im : ds.images) cams[cam_ids.at(im.sensor_id)] = &im.camera;
    const char* names[] = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV"};
    c.precision(17);
    i.precision(17);
    for (const auto& [id, cam] : cams) {
      c << id << " " << names[int(cam->model)] << " " << cam->width << " " << cam->height;
      for (double p : cam->params) c << " " << p;
      c << "\n";
    }
    uint32_t id = 1;
    for (const auto& im : ds.images) {
      const Eigen::Quaterniond q = im.pose.Quaternion();
      i << id++ << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " " << im.pose.t.x()
        << " " << im.pose.t.y() << " " << im.pose.t.z() << " " << cam_ids.at(im.sensor_id) << " "
        << im.name << "\n0 20 7 10 20 -1\n";
    }
  }
  std::string cameras, images;
  WriteColmapBinary(ds, cam_ids, dir / "bin", &cameras, &images);
  const std::string images_dir = mapping + "/sensors/records_data";
  vloc::ImageDataset text, binary;
  st = vloc::ReadColmapModel((dir / "text").string(), images_dir, &text);
  ASSERT_TRUE(st.ok()) << st.message;
  st = vloc::ReadColmapModel((dir / "bin").string(), images_dir, &binary);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(binary.images.size(), ds.images.size());
  ASSERT_EQ(text.images.size(), ds.images.size());
  for (size_t k = 0; k < ds.images.size(); ++k) {
    const vloc::PosedImage &b = binary.images[k], &t = text.images[k], &g = ds.images[k];
    EXPECT_EQ(b.name, g.name);
    EXPECT_EQ(b.name, t.name);
    EXPECT_EQ(b.path, t.path);
    EXPECT_EQ(b.sensor_id, t.sensor_id);
    EXPECT_EQ(b.camera.model, g.camera.model);
    EXPECT_EQ(b.camera.width, g.camera.width);
    EXPECT_EQ(b.camera.height, g.camera.height);
    EXPECT_EQ(b.camera.params, g.camera.params);  // bit for bit: binary doubles
    EXPECT_TRUE(b.has_pose);
    EXPECT_LT((b.pose.R - g.pose.R).norm(), 1e-12);
    EXPECT_LT((b.pose.t - g.pose.t).norm(), 1e-12);
    EXPECT_LT((b.pose.R - t.pose.R).norm(), 1e-12);
    EXPECT_LT((b.pose.t - t.pose.t).norm(), 1e-12);
  }
  // Every cut of either file is an error that says truncated; no crash.
  for (size_t cut : {size_t(0), size_t(5), size_t(8), size_t(40), images.size() / 2, images.size() - 1}) {
    vloc::ImageDataset out;
    st = vloc::ParseColmapBinary(reinterpret_cast<const uint8_t*>(cameras.data()), cameras.size(),
                                 reinterpret_cast<const uint8_t*>(images.data()), cut, "", false, &out);
    EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument) << cut;
    EXPECT_NE(st.message.find("images.bin"), std::string::npos) << st.message;
  }
  for (size_t cut : {size_t(3), cameras.size() - 8}) {
    vloc::ImageDataset out;
    st = vloc::ParseColmapBinary(reinterpret_cast<const uint8_t*>(cameras.data()), cut,
                                 reinterpret_cast<const uint8_t*>(images.data()), images.size(), "",
                                 false, &out);
    EXPECT_NE(st.message.find("cameras.bin: truncated"), std::string::npos) << st.message;
  }
  // A count far beyond the file: refused before anything is allocated.
  {
    std::string huge = images;
    const uint64_t n = uint64_t(1) << 60;
    std::memcpy(&huge[0], &n, 8);
    vloc::ImageDataset out;
    st = vloc::ParseColmapBinary(reinterpret_cast<const uint8_t*>(cameras.data()), cameras.size(),
                                 reinterpret_cast<const uint8_t*>(huge.data()), huge.size(), "", false, &out);
    EXPECT_NE(st.message.find("more than its"), std::string::npos) << st.message;
  }
  // A map builds from the binary model, with as many images as the kapture.
  vloc::MapBuildOptions opt;
  opt.quiet = true;
  opt.threads = 2;
  vloc::MapData map;
  vloc::MapBuildReport report;
  st = vloc::BuildMap(binary, opt, &map, &report);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(report.images, ds.images.size());
  EXPECT_GT(report.points, 1000u);
  fs::remove_all(dir);
}

}  // namespace
