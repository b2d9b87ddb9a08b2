// Tests of the kapture / COLMAP text readers (mapping/kapture.h).
#include "mapping/kapture.h"
#include "support/test_util.h"
#include "vloc/vloc.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

using vloc::testing_util::TempDir;

namespace fs = std::filesystem;
using vloc::CameraIntrinsics;
using vloc::CameraModelType;
using vloc::ImageDataset;
using vloc::Pose;
using vloc::Status;

void WriteFile(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

void WriteImage(const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  cv::Mat img(4, 6, CV_8UC1, cv::Scalar(128));
  ASSERT_TRUE(cv::imwrite(path, img)) << path;
}

const char kHeader[] = "# kapture format: 1.1\n";

// A minimal valid split: one PINHOLE camera `cam`, one image, one pose.
void WriteSimpleSplit(const TempDir& dir) {
  WriteFile(dir / "sensors/sensors.txt",
            std::string(kHeader) + "# sensor_id, name, sensor_type, [sensor_params]+\n"
                                   "cam, , camera, PINHOLE, 640, 480, 500, 510, 320, 240\n");
  WriteFile(dir / "sensors/records_camera.txt",
            std::string(kHeader) + "# timestamp, device_id, image_path\n"
                                   "5, cam, images/a.png\n");
  WriteFile(dir / "sensors/trajectories.txt",
            std::string(kHeader) + "5, cam, 1, 0, 0, 0, 0.5, -0.25, 2\n");
  WriteImage(dir / "sensors/records_data/images/a.png");
}

bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

Eigen::Vector2d Project(const CameraIntrinsics& c, const Eigen::Vector3d& x_cam) {
  return Eigen::Vector2d(c.fx() * x_cam.x() / x_cam.z() + c.cx(),
                         c.fy() * x_cam.y() / x_cam.z() + c.cy());
}

// ---------------------------------------------------------------------------

TEST(KaptureTest, ReadsSimpleSplitFromSplitOrSensorsFolder) {
  TempDir dir;
  WriteSimpleSplit(dir);
  for (const std::string& d : {dir.str(), dir / "sensors"}) {
    ImageDataset ds;
    const Status st = vloc::ReadKapture(d, true, &ds);
    ASSERT_TRUE(st.ok()) << st.message;
    ASSERT_EQ(ds.images.size(), 1u);
    const vloc::PosedImage& im = ds.images[0];
    EXPECT_EQ(im.name, "images/a.png");
    EXPECT_EQ(im.sensor_id, "cam");
    EXPECT_EQ(im.timestamp, 5);
    EXPECT_TRUE(fs::exists(im.path)) << im.path;
    EXPECT_TRUE(fs::equivalent(im.path, dir / "sensors/records_data/images/a.png"));
    EXPECT_EQ(im.camera.model, CameraModelType::kPinhole);
    EXPECT_EQ(im.camera.width, 640u);
    EXPECT_EQ(im.camera.height, 480u);
    ASSERT_TRUE(im.has_pose);
    EXPECT_TRUE(im.pose.R.isApprox(Eigen::Matrix3d::Identity()));
    EXPECT_TRUE(im.pose.t.isApprox(Eigen::Vector3d(0.5, -0.25, 2)));
    EXPECT_TRUE(ds.accelerometer.empty());
  }
}

TEST(KaptureTest, RigCompositionMatchesHandComputedPose) {
  TempDir dir;
  const double c45 = std::sqrt(0.5);
  WriteFile(dir / "sensors/sensors.txt",
            "cam0, , camera, PINHOLE, 640, 480, 500, 500, 320, 240\n"
            "cam1, , camera, SIMPLE_PINHOLE, 640, 480, 400, 320, 240\n"
            "solo, , camera, PINHOLE, 640, 480, 500, 500, 320, 240\n");
  // cam1 is turned 90 degrees about z in the rig and sits 0.1 behind its origin.
  WriteFile(dir / "sensors/rigs.txt",
            "rig, cam0, 1, 0, 0, 0, 0, 0, 0\n"
            "rig, cam1, " + std::to_string(c45) + ", 0, 0, " + std::to_string(c45) +
                ", 0, 0, -0.1\n"
            "rig, solo, 1, 0, 0, 0, 9, 9, 9\n");
  WriteFile(dir / "sensors/records_camera.txt",
            "10, cam0, a.png\n"
            "10, cam1, b.png\n"
            "10, solo, c.png\n");
  // World -> rig: a pure translation (1, 2, 3). `solo` has its own pose, which
  // wins over the rig's.
  WriteFile(dir / "sensors/trajectories.txt",
            "10, rig, 1, 0, 0, 0, 1, 2, 3\n"
            "10, solo, 0, 1, 0, 0, 4, 5, 6\n");
  for (const char* f : {"a.png", "b.png", "c.png"}) WriteImage(dir / (std::string("sensors/records_data/") + f));

  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir.str(), true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 3u);

  // cam0: identity in the rig -> the rig's pose.
  EXPECT_TRUE(ds.images[0].pose.R.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(ds.images[0].pose.t.isApprox(Eigen::Vector3d(1, 2, 3), 1e-12));

  // cam1 by hand: Rz90 maps (x, y, z) -> (-y, x, z); t = Rz90 (1, 2, 3) + (0, 0, -0.1).
  Eigen::Matrix3d rz90;
  rz90 << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Pose& p1 = ds.images[1].pose;
  EXPECT_NEAR((p1.R - rz90).norm(), 0.0, 1e-6);
  EXPECT_NEAR((p1.t - Eigen::Vector3d(-2, 1, 2.9)).norm(), 0.0, 1e-6);
  EXPECT_EQ(ds.images[1].camera.model, CameraModelType::kSimplePinhole);

  // A world point seen through the rig, step by step, lands on the same pixel.
  const Eigen::Vector3d x_world(0.3, -0.7, 4.0);
  const Eigen::Vector3d x_rig = x_world + Eigen::Vector3d(1, 2, 3);
  const Eigen::Vector3d x_cam1(-x_rig.y(), x_rig.x(), x_rig.z() - 0.1);
  const Eigen::Vector2d expected = Project(ds.images[1].camera, x_cam1);
  const Eigen::Vector2d got = Project(ds.images[1].camera, p1.Transform(x_world));
  EXPECT_NEAR((expected - got).norm(), 0.0, 1e-6);
  // x_rig = (1.3, 1.3, 7), x_cam1 = (-1.3, 1.3, 6.9), f = 400, c = (320, 240).
  EXPECT_NEAR(got.x(), 320 - 400 * 1.3 / 6.9, 1e-9);
  EXPECT_NEAR(got.y(), 240 + 400 * 1.3 / 6.9, 1e-9);

  // solo: its own pose (180 degrees about x), not the rig's.
  const Pose& p2 = ds.images[2].pose;
  EXPECT_TRUE(p2.R.isApprox(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12));
  EXPECT_TRUE(p2.t.isApprox(Eigen::Vector3d(4, 5, 6), 1e-12));
}

TEST(KaptureTest, CameraModelsGiveFocalsAndCentres) {
  struct Case {
    std::string name;
    std::vector<double> params;
    CameraModelType type;
    double fx, fy, cx, cy;
    Eigen::Vector4d dist;
  };
  const std::vector<Case> cases = {
      {"SIMPLE_PINHOLE", {100, 10, 20}, CameraModelType::kSimplePinhole, 100, 100, 10, 20,
       Eigen::Vector4d::Zero()},
      {"PINHOLE", {100, 110, 10, 20}, CameraModelType::kPinhole, 100, 110, 10, 20,
       Eigen::Vector4d::Zero()},
      {"SIMPLE_RADIAL", {100, 10, 20, 0.1}, CameraModelType::kSimpleRadial, 100, 100, 10, 20,
       Eigen::Vector4d(0.1, 0, 0, 0)},
      {"RADIAL", {100, 10, 20, 0.1, -0.2}, CameraModelType::kRadial, 100, 100, 10, 20,
       Eigen::Vector4d(0.1, -0.2, 0, 0)},
      {"OPENCV", {100, 110, 10, 20, 0.1, -0.2, 0.01, -0.02}, CameraModelType::kOpenCV, 100, 110,
       10, 20, Eigen::Vector4d(0.1, -0.2, 0.01, -0.02)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    CameraIntrinsics cam;
    std::string error;
    ASSERT_TRUE(vloc::ParseCameraModel(c.name, c.params, 64, 48, &cam, &error)) << error;
    EXPECT_EQ(cam.model, c.type);
    EXPECT_EQ(cam.width, 64u);
    EXPECT_EQ(cam.height, 48u);
    EXPECT_EQ(cam.fx(), c.fx);
    EXPECT_EQ(cam.fy(), c.fy);
    EXPECT_EQ(cam.cx(), c.cx);
    EXPECT_EQ(cam.cy(), c.cy);
    EXPECT_EQ(cam.Distortion(), c.dist);
    EXPECT_EQ(cam.HasDistortion(), !c.dist.isZero());

    // One parameter too many and one too few are both refused, naming the count.
    for (int delta : {-1, 1}) {
      std::vector<double> p = c.params;
      if (delta < 0) p.pop_back(); else p.push_back(0.0);
      error.clear();
      EXPECT_FALSE(vloc::ParseCameraModel(c.name, p, 64, 48, &cam, &error));
      EXPECT_TRUE(Contains(error, c.name)) << error;
      EXPECT_TRUE(Contains(error, "takes " + std::to_string(c.params.size()))) << error;
      EXPECT_TRUE(Contains(error, "got " + std::to_string(p.size()))) << error;
    }
  }
  std::string error;
  CameraIntrinsics cam;
  EXPECT_FALSE(vloc::ParseCameraModel("OPENCV_FISHEYE", {1, 1, 1, 1, 0, 0, 0, 0}, 64, 48, &cam,
                                      &error));
  EXPECT_TRUE(Contains(error, "OPENCV_FISHEYE")) << error;
  EXPECT_TRUE(Contains(error, "unknown camera model")) << error;
  EXPECT_FALSE(vloc::ParseCameraModel("PINHOLE", {-1, 1, 1, 1}, 64, 48, &cam, &error));
}

TEST(KaptureTest, WrongParameterCountInSensorsTxtNamesFileAndLine) {
  TempDir dir;
  WriteSimpleSplit(dir);
  WriteFile(dir / "sensors/sensors.txt",
            std::string(kHeader) + "cam, , camera, OPENCV, 640, 480, 500, 510, 320, 240, 0.1\n");
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir.str(), true, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "sensors.txt:2:")) << st.message;
  EXPECT_TRUE(Contains(st.message, "OPENCV takes 8")) << st.message;
  EXPECT_FALSE(Contains(st.message, "\n"));
}

TEST(KaptureTest, DistortUndistortRoundTripFoxModel) {
  CameraIntrinsics cam;
  std::string error;
  // fox/mapping's phone camera.
  ASSERT_TRUE(vloc::ParseCameraModel(
      "OPENCV", {1375.52, 1374.49, 554.558, 965.268, 0.0578421, -0.0805099, -0.000980296, 0.00015575},
      1080, 1920, &cam, &error))
      << error;
  ASSERT_TRUE(cam.HasDistortion());
  const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const Eigen::Vector4d d = cam.Distortion();
  const std::vector<double> dist = {d[0], d[1], d[2], d[3]};
  double worst_round_trip = 0, worst_inverse = 0, worst_opencv = 0;
  for (double v = -40; v <= 1960; v += 50) {
    for (double u = -40; u <= 1120; u += 29) {
      const Eigen::Vector2d px(u, v);
      // Distorted pixel -> pinhole -> distorted.
      const Eigen::Vector2d und = cam.Undistort(px);
      worst_round_trip = std::max(worst_round_trip, (cam.Distort(und) - px).norm());
      // Pinhole -> distorted -> pinhole.
      worst_inverse = std::max(worst_inverse, (cam.Undistort(cam.Distort(px)) - px).norm());
      // Distort agrees with OpenCV's projectPoints (same coefficient order).
      const std::vector<cv::Point3d> pts = {
          cv::Point3d((u - cam.cx()) / cam.fx(), (v - cam.cy()) / cam.fy(), 1.0)};
      std::vector<cv::Point2d> proj;
      cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, proj);
      worst_opencv = std::max(worst_opencv,
                              (cam.Distort(px) - Eigen::Vector2d(proj[0].x, proj[0].y)).norm());
    }
  }
  EXPECT_LT(worst_round_trip, 1e-6);
  EXPECT_LT(worst_inverse, 1e-6);
  EXPECT_LT(worst_opencv, 1e-6);

  // The distortion is not trivial: the corner moves by pixels.
  EXPECT_GT((cam.Undistort(Eigen::Vector2d(0, 0)) - Eigen::Vector2d(0, 0)).norm(), 1.0);

  // Stronger distortion, radial-only models.
  for (const auto& [name, params] :
       std::vector<std::pair<std::string, std::vector<double>>>{
           {"SIMPLE_RADIAL", {800, 320, 240, -0.2}},
           {"RADIAL", {800, 320, 240, -0.25, 0.05}},
           {"OPENCV", {800, 790, 321, 239, -0.28, 0.07, 0.002, -0.001}}}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(vloc::ParseCameraModel(name, params, 640, 480, &cam, &error)) << error;
    double worst = 0;
    for (double v = 0; v <= 480; v += 20) {
      for (double u = 0; u <= 640; u += 20) {
        const Eigen::Vector2d px(u, v);
        worst = std::max(worst, (cam.Distort(cam.Undistort(px)) - px).norm());
      }
    }
    EXPECT_LT(worst, 1e-6);
  }

  // No distortion: both are the identity.
  ASSERT_TRUE(vloc::ParseCameraModel("PINHOLE", {500, 500, 320, 240}, 640, 480, &cam, &error));
  EXPECT_EQ(cam.Undistort(Eigen::Vector2d(3, 4)), Eigen::Vector2d(3, 4));
  EXPECT_EQ(cam.Distort(Eigen::Vector2d(3, 4)), Eigen::Vector2d(3, 4));
}

TEST(KaptureTest, MissingImageFileIsAnErrorNamingIt) {
  TempDir dir;
  WriteSimpleSplit(dir);
  WriteFile(dir / "sensors/records_camera.txt",
            std::string(kHeader) + "5, cam, images/a.png\n6, cam, images/missing.png\n");
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir.str(), false, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kIo);
  EXPECT_TRUE(Contains(st.message, "images/missing.png")) << st.message;
  EXPECT_TRUE(Contains(st.message, "records_camera.txt:3:")) << st.message;
  EXPECT_TRUE(Contains(st.message, "records_data")) << st.message;
}

TEST(KaptureTest, MissingPoseIsAnErrorOnlyWhenRequired) {
  TempDir dir;
  WriteSimpleSplit(dir);
  WriteFile(dir / "sensors/records_camera.txt",
            std::string(kHeader) + "5, cam, images/a.png\n7, cam, images/a.png\n");
  ImageDataset ds;
  Status st = vloc::ReadKapture(dir.str(), true, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "records_camera.txt:3:")) << st.message;
  EXPECT_TRUE(Contains(st.message, "no pose")) << st.message;
  EXPECT_TRUE(Contains(st.message, "images/a.png")) << st.message;
  EXPECT_TRUE(Contains(st.message, "timestamp 7")) << st.message;

  st = vloc::ReadKapture(dir.str(), false, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 2u);
  EXPECT_TRUE(ds.images[0].has_pose);
  EXPECT_FALSE(ds.images[1].has_pose);

  // No trajectories.txt at all: fine unless poses are required.
  fs::remove(dir / "sensors/trajectories.txt");
  st = vloc::ReadKapture(dir.str(), false, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_FALSE(ds.images[0].has_pose);
  st = vloc::ReadKapture(dir.str(), true, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "trajectories.txt")) << st.message;
}

TEST(KaptureTest, TrajectoriesOverride) {
  TempDir dir;
  WriteSimpleSplit(dir);
  WriteFile(dir / "other.txt", "5, cam, 0, 0, 1, 0, 7, 8, 9\n");
  ImageDataset ds;
  Status st = vloc::ReadKapture(dir.str(), true, &ds, dir / "other.txt");
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_TRUE(ds.images[0].pose.t.isApprox(Eigen::Vector3d(7, 8, 9)));
  st = vloc::ReadKapture(dir.str(), true, &ds, dir / "nope.txt");
  EXPECT_EQ(st.code, vloc::StatusCode::kIo);
  EXPECT_TRUE(Contains(st.message, "nope.txt")) << st.message;
}

TEST(KaptureTest, ToleratesCommentsBlankLinesSpacesAndCrlf) {
  TempDir dir;
  WriteFile(dir / "sensors/sensors.txt",
            "# kapture format: 1.1\r\n"
            "\r\n"
            "   # indented comment\n"
            "\tcam ,, camera ,PINHOLE,640 ,  480,500,  510 , 320,240   \r\n"
            "\n"
            "accel, , accelerometer\n");
  WriteFile(dir / "sensors/records_camera.txt",
            "# timestamp, device_id, image_path\n\n\n  5 ,\tcam  ,  images/a.png  \r\n\n");
  WriteFile(dir / "sensors/trajectories.txt",
            "\n# c\n     5, cam,  1.0,  0.0, -0.0,  0.0, 1e-1, -2.5E+0, +3\n\n");
  WriteImage(dir / "sensors/records_data/images/a.png");
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir.str(), true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 1u);
  EXPECT_EQ(ds.images[0].name, "images/a.png");
  EXPECT_EQ(ds.images[0].camera.fy(), 510);
  EXPECT_EQ(ds.images[0].camera.cy(), 240);
  EXPECT_TRUE(ds.images[0].pose.t.isApprox(Eigen::Vector3d(0.1, -2.5, 3)));
}

TEST(KaptureTest, ReadsAccelerometerByTimestamp) {
  TempDir dir;
  WriteSimpleSplit(dir);
  WriteFile(dir / "sensors/sensors.txt",
            std::string(kHeader) + "cam, , camera, PINHOLE, 640, 480, 500, 510, 320, 240\n"
                                   "accel, , accelerometer\n");
  WriteFile(dir / "sensors/records_accelerometer.txt",
            std::string(kHeader) + "# timestamp, device_id, x_acc, y_acc, z_acc\n"
                                   "5, accel, 0.107081, -9.778387, -0.736254\n"
                                   "446, accel, -0.756718, -9.766815, -0.455071\n");
  ImageDataset ds;
  Status st = vloc::ReadKapture(dir.str(), true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.accelerometer.size(), 2u);
  ASSERT_TRUE(ds.accelerometer.count(5));
  EXPECT_EQ(ds.accelerometer.at(5), Eigen::Vector3d(0.107081, -9.778387, -0.736254));
  EXPECT_EQ(ds.accelerometer.at(446), Eigen::Vector3d(-0.756718, -9.766815, -0.455071));
  ASSERT_EQ(ds.images.size(), 1u);  // the accelerometer sensor makes no image

  // Unknown device, bad number.
  WriteFile(dir / "sensors/records_accelerometer.txt", "5, gyro, 0, 0, 0\n");
  st = vloc::ReadKapture(dir.str(), true, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "records_accelerometer.txt:1:")) << st.message;
  EXPECT_TRUE(Contains(st.message, "gyro")) << st.message;
  WriteFile(dir / "sensors/records_accelerometer.txt", "5, accel, 0, 9.8x, 0\n");
  st = vloc::ReadKapture(dir.str(), true, &ds);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "'9.8x'")) << st.message;
}

// Each malformed input gives a one-line error naming the file (and line).
TEST(KaptureTest, BadInputGivesClearErrors) {
  struct Case {
    const char* what;
    const char* file;     // relative to sensors/, rewritten
    const char* content;  // nullptr: delete the file
    vloc_status code;
    std::vector<std::string> expect;
  };
  const std::vector<Case> cases = {
      {"no sensors.txt", "sensors.txt", nullptr, VLOC_ERROR_IO, {"sensors.txt", "not found"}},
      {"no records", "records_camera.txt", nullptr, VLOC_ERROR_IO,
       {"records_camera.txt", "not found"}},
      {"unknown model", "sensors.txt", "cam, , camera, FOV, 640, 480, 500, 320, 240, 0.1\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"sensors.txt:1:", "unknown camera model", "'FOV'"}},
      {"too few params", "sensors.txt", "\ncam, , camera, PINHOLE, 640, 480, 500, 320, 240\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"sensors.txt:2:", "PINHOLE takes 4", "got 3"}},
      {"bad number", "sensors.txt", "cam, , camera, PINHOLE, 640, 480, 5o0, 500, 320, 240\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"sensors.txt:1:", "'5o0'"}},
      {"bad width", "sensors.txt", "cam, , camera, PINHOLE, -640, 480, 500, 500, 320, 240\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"sensors.txt:1:", "'-640'"}},
      {"NaN", "trajectories.txt", "# x\n5, cam, 1, 0, 0, 0, nan, 0, 0\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"trajectories.txt:2:", "NaN"}},
      {"inf", "trajectories.txt", "5, cam, 1, 0, 0, 0, inf, 0, 0\n", VLOC_ERROR_INVALID_ARGUMENT,
       {"trajectories.txt:1:", "infinite"}},
      {"zero quaternion", "trajectories.txt", "5, cam, 0, 0, 0, 0, 1, 2, 3\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"trajectories.txt:1:", "zero norm"}},
      {"zero rig quaternion", "rigs.txt", "rig, cam, 0, 0, 0, 0, 1, 2, 3\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"rigs.txt:1:", "zero norm"}},
      {"short trajectory", "trajectories.txt", "5, cam, 1, 0, 0, 0, 1, 2\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"trajectories.txt:1:", "expected 9 fields"}},
      {"bad timestamp", "records_camera.txt", "5.5, cam, images/a.png\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"records_camera.txt:1:", "'5.5'"}},
      {"unknown sensor", "records_camera.txt", "# h\n5, cam, images/a.png\n5, camX, images/a.png\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"records_camera.txt:3:", "'camX'", "sensors.txt"}},
      {"short record", "records_camera.txt", "5, cam\n", VLOC_ERROR_INVALID_ARGUMENT,
       {"records_camera.txt:1:", "expected 3 fields"}},
      {"duplicate sensor", "sensors.txt",
       "cam, , camera, PINHOLE, 640, 480, 500, 510, 320, 240\n"
       "cam, , camera, PINHOLE, 640, 480, 500, 510, 320, 240\n",
       VLOC_ERROR_INVALID_ARGUMENT, {"sensors.txt:2:", "already defined on line 1"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    TempDir dir;
    WriteSimpleSplit(dir);
    const std::string path = dir / (std::string("sensors/") + c.file);
    if (c.content) WriteFile(path, c.content); else fs::remove(path);
    ImageDataset ds;
    const Status st = vloc::ReadKapture(dir.str(), true, &ds);
    EXPECT_EQ(uint32_t(st.code), uint32_t(c.code)) << st.message;
    for (const std::string& e : c.expect) EXPECT_TRUE(Contains(st.message, e)) << st.message;
    EXPECT_FALSE(Contains(st.message, "\n")) << st.message;
    EXPECT_TRUE(ds.images.empty());
  }
}

// Garbage of every kind never crashes or throws.
TEST(KaptureTest, GarbageNeverCrashes) {
  const std::vector<std::string> junk = {
      "", ",", ",,,,,,,,,,", "\xEF\xBB\xBF", std::string("a\0b, c", 6), "1e999999, x",
      "cam, , camera, PINHOLE, 99999999999999999999, 480, 1, 1, 1, 1",
      "5, cam, 1, 0, 0, 0, 0x1p3, 1e-320, -0", "\xff\xfe\x00", "cam, , camera",
      "cam, , camera, OPENCV", "5, cam, images/a.png, extra", "#", "   ", "\r\r\r"};
  for (const char* file : {"sensors.txt", "records_camera.txt", "trajectories.txt", "rigs.txt",
                           "records_accelerometer.txt"}) {
    for (const std::string& j : junk) {
      TempDir dir;
      WriteSimpleSplit(dir);
      WriteFile(dir / (std::string("sensors/") + file), j + "\n" + j);
      ImageDataset ds;
      Status st;
      EXPECT_NO_THROW(st = vloc::ReadKapture(dir.str(), true, &ds));
      if (!st.ok()) {
        EXPECT_FALSE(st.message.empty());
        EXPECT_FALSE(Contains(st.message, "\n"));
        EXPECT_NE(st.code, vloc::StatusCode::kInternal) << st.message;
      }
    }
  }
  ImageDataset ds;
  EXPECT_EQ(vloc::ReadKapture("/nonexistent/kapture", true, &ds).code, vloc::StatusCode::kIo);
  EXPECT_EQ(vloc::ReadKapture("/tmp", true, nullptr).code, vloc::StatusCode::kInvalidArgument);
}

TEST(ColmapTextTest, MatchesEquivalentKaptureIncludingEmptyPointsLine) {
  TempDir dir;
  // Two images, two cameras; image 1 has no 2D points (empty line).
  WriteFile(dir / "model/cameras.txt",
            "# Camera list with one line of data per camera:\n"
            "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
            "# Number of cameras: 2\n"
            "1 OPENCV 1080 1920 1375.52 1374.49 554.558 965.268 0.0578421 -0.0805099 "
            "-0.000980296 0.00015575\n"
            "2 SIMPLE_RADIAL 640 480 500 320 240 -0.01\n");
  WriteFile(dir / "model/images.txt",
            "# Image list with two lines of data per image:\n"
            "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
            "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
            "# Number of images: 3, mean observations per image: 1\n"
            "1 0.7073701612 0.667794424 0.1341816489 -0.1888738929 -0.4431934502 -0.4945045635 "
            "6.370331219 1 images/0001.jpg\n"
            "\n"
            "2 0.706014286 0.6689694506 0.134453801 -0.1895939805 -0.3547877233 -0.5261178419 "
            "6.385678608 2 images/0002.jpg\n"
            "10.5 20.5 -1 30.25 40.75 7\n"
            "3 1 0 0 0 1 2 3 1 images/0003.jpg\n"
            "\n");
  WriteFile(dir / "kapture/sensors/sensors.txt",
            "1, , camera, OPENCV, 1080, 1920, 1375.52, 1374.49, 554.558, 965.268, 0.0578421, "
            "-0.0805099, -0.000980296, 0.00015575\n"
            "2, , camera, SIMPLE_RADIAL, 640, 480, 500, 320, 240, -0.01\n");
  WriteFile(dir / "kapture/sensors/records_camera.txt",
            "1, 1, images/0001.jpg\n2, 2, images/0002.jpg\n3, 1, images/0003.jpg\n");
  WriteFile(dir / "kapture/sensors/trajectories.txt",
            "1, 1, 0.7073701612, 0.667794424, 0.1341816489, -0.1888738929, -0.4431934502, "
            "-0.4945045635, 6.370331219\n"
            "2, 2, 0.706014286, 0.6689694506, 0.134453801, -0.1895939805, -0.3547877233, "
            "-0.5261178419, 6.385678608\n"
            "3, 1, 1, 0, 0, 0, 1, 2, 3\n");
  for (const char* n : {"images/0001.jpg", "images/0002.jpg", "images/0003.jpg"}) {
    WriteImage(dir / (std::string("images_dir/") + n));
    WriteImage(dir / (std::string("kapture/sensors/records_data/") + n));
  }

  ImageDataset colmap, kapture;
  Status st = vloc::ReadColmapText(dir / "model", dir / "images_dir", &colmap);
  ASSERT_TRUE(st.ok()) << st.message;
  st = vloc::ReadKapture(dir / "kapture", true, &kapture);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(colmap.images.size(), 3u);
  ASSERT_EQ(kapture.images.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const auto& a = colmap.images[i];
    const auto& b = kapture.images[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.sensor_id, b.sensor_id);
    EXPECT_EQ(a.timestamp, b.timestamp);
    EXPECT_TRUE(a.has_pose);
    EXPECT_TRUE(fs::exists(a.path)) << a.path;
    EXPECT_NEAR((a.pose.R - b.pose.R).norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.pose.t - b.pose.t).norm(), 0.0, 1e-12);
    EXPECT_EQ(a.camera.model, b.camera.model);
    EXPECT_EQ(a.camera.params, b.camera.params);
    EXPECT_EQ(a.camera.width, b.camera.width);
  }
  EXPECT_EQ(colmap.images[1].camera.model, CameraModelType::kSimpleRadial);
  EXPECT_TRUE(colmap.images[2].pose.t.isApprox(Eigen::Vector3d(1, 2, 3)));

  // A missing POINTS2D line is caught, not silently misread.
  WriteFile(dir / "model/images.txt",
            "1 1 0 0 0 1 2 3 1 images/0001.jpg\n"
            "2 1 0 0 0 1 2 3 1 images/0002.jpg\n"
            "\n");
  st = vloc::ReadColmapText(dir / "model", dir / "images_dir", &colmap);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "images.txt:2:")) << st.message;

  // Unknown camera, missing image, missing files.
  WriteFile(dir / "model/images.txt", "1 1 0 0 0 1 2 3 9 images/0001.jpg\n\n");
  st = vloc::ReadColmapText(dir / "model", dir / "images_dir", &colmap);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(st.message, "images.txt:1:")) << st.message;
  WriteFile(dir / "model/images.txt", "1 1 0 0 0 1 2 3 1 images/nope.jpg\n\n");
  st = vloc::ReadColmapText(dir / "model", dir / "images_dir", &colmap);
  EXPECT_EQ(st.code, vloc::StatusCode::kIo);
  EXPECT_TRUE(Contains(st.message, "images/nope.jpg")) << st.message;
  st = vloc::ReadColmapText(dir / "nomodel", dir / "images_dir", &colmap);
  EXPECT_EQ(st.code, vloc::StatusCode::kIo);
  EXPECT_TRUE(Contains(st.message, "cameras.txt")) << st.message;
}

// ---------------------------------------------------------------------------
// Real data.

// kapture_io.py's R_from_quat, written out independently of Eigen.
void RFromQuat(double w, double x, double y, double z, double R[3][3]) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[i][j] = m[i][j];
}

TEST(KaptureRealDataTest, VirtualGalleryMappingRig) {
  const std::string dir = VLOC_DATASETS_DIR "/virtual-gallery/mapping";
  if (!fs::exists(dir)) GTEST_SKIP() << "dataset folder " << dir << " not found; skipping";
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir, true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 12u);
  for (const auto& im : ds.images) {
    EXPECT_TRUE(im.has_pose) << im.name;
    EXPECT_TRUE(fs::exists(im.path)) << im.path;
    EXPECT_EQ(im.camera.model, CameraModelType::kPinhole);
    EXPECT_EQ(im.camera.width, 1920u);
    EXPECT_NEAR(im.camera.fx(), 1371.022, 1e-9);
  }

  // training_camera_1 at timestamp 223, by kapture_io.py's formula. Values copied
  // from rigs.txt and trajectories.txt.
  const vloc::PosedImage* im = nullptr;
  for (const auto& i : ds.images) {
    if (i.timestamp == 223 && i.sensor_id == "training_camera_1") im = &i;
  }
  ASSERT_NE(im, nullptr);
  EXPECT_EQ(im->name, "training/gallery_light1_loop1/frames/rgb/camera_1/rgb_00223.jpg");
  double Rs[3][3], Rr[3][3];
  RFromQuat(-0.8660254037844386, 0.0, 0.5, 0.0, Rs);  // rig -> sensor
  const double ts[3] = {0.0, 0.0, -0.1};
  RFromQuat(0.261494736598887, 0.0, -0.9652049019410743, 0.0, Rr);  // world -> rig
  const double tr[3] = {-1.042558, 1.65, -0.5370996};
  for (int i = 0; i < 3; ++i) {
    double t = ts[i];
    for (int k = 0; k < 3; ++k) t += Rs[i][k] * tr[k];
    EXPECT_NEAR(im->pose.t[i], t, 1e-9) << i;
    for (int j = 0; j < 3; ++j) {
      double r = 0;
      for (int k = 0; k < 3; ++k) r += Rs[i][k] * Rr[k][j];
      EXPECT_NEAR(im->pose.R(i, j), r, 1e-9) << i << "," << j;
    }
  }
  // Both cameras of a rig frame sit 0.1 m from the rig origin, so their centres
  // are within 0.2 m, and they look in different directions.
  const vloc::PosedImage* im0 = nullptr;
  for (const auto& i : ds.images) {
    if (i.timestamp == 223 && i.sensor_id == "training_camera_0") im0 = &i;
  }
  ASSERT_NE(im0, nullptr);
  EXPECT_LT((im0->pose.Centre() - im->pose.Centre()).norm(), 0.2 + 1e-9);
  EXPECT_GT(vloc::RotationErrorDeg(im0->pose, im->pose), 1.0);
}

TEST(KaptureRealDataTest, VirtualGalleryQueryAccelerometer) {
  const std::string dir = VLOC_DATASETS_DIR "/virtual-gallery/query";
  if (!fs::exists(dir)) GTEST_SKIP() << "dataset folder " << dir << " not found; skipping";
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir, true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 4u);
  ASSERT_EQ(ds.accelerometer.size(), 4u);
  for (const auto& im : ds.images) {
    ASSERT_TRUE(ds.accelerometer.count(im.timestamp)) << im.name;
    const Eigen::Vector3d a = ds.accelerometer.at(im.timestamp);
    EXPECT_NEAR(a.norm(), 9.8, 0.1);
    // Specific force points up, away from the ground: -y of the world in the
    // camera frame (world +y points down), to within about a degree.
    const Eigen::Vector3d up_cam = im.pose.R * Eigen::Vector3d(0, -1, 0);
    EXPECT_GT(a.normalized().dot(up_cam), std::cos(2.0 * M_PI / 180.0)) << im.name;
  }
}

TEST(KaptureRealDataTest, FoxMappingOpenCV) {
  const std::string dir = VLOC_DATASETS_DIR "/fox/mapping";
  if (!fs::exists(dir)) GTEST_SKIP() << "dataset folder " << dir << " not found; skipping";
  ImageDataset ds;
  const Status st = vloc::ReadKapture(dir, true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 50u);
  for (const auto& im : ds.images) {
    EXPECT_TRUE(im.has_pose);
    EXPECT_EQ(im.camera.model, CameraModelType::kOpenCV);
    ASSERT_EQ(im.camera.params.size(), 8u);
    EXPECT_EQ(im.camera.width, 1080u);
    EXPECT_EQ(im.camera.height, 1920u);
    EXPECT_TRUE(im.camera.HasDistortion());
  }
  const CameraIntrinsics& c = ds.images[0].camera;
  EXPECT_DOUBLE_EQ(c.fx(), 1375.52);
  EXPECT_DOUBLE_EQ(c.fy(), 1374.49);
  EXPECT_DOUBLE_EQ(c.cx(), 554.558);
  EXPECT_DOUBLE_EQ(c.cy(), 965.268);
  EXPECT_EQ(c.Distortion(), Eigen::Vector4d(0.0578421, -0.0805099, -0.000980296, 0.00015575));
  // Round trip across the real image.
  double worst = 0;
  for (double v = 0; v <= 1920; v += 64)
    for (double u = 0; u <= 1080; u += 36) {
      const Eigen::Vector2d px(u, v);
      worst = std::max(worst, (c.Distort(c.Undistort(px)) - px).norm());
    }
  EXPECT_LT(worst, 1e-6);
}

TEST(KaptureRealDataTest, AllSharedDatasetsRead) {
  const std::string root = VLOC_DATASETS_DIR;
  if (!fs::exists(root)) GTEST_SKIP() << "dataset folder " << root << " not found; skipping";
  int read = 0;
  for (const char* d : {"virtual-gallery", "fox", "strecha-entry-P10", "strecha-castle-P19"}) {
    for (const char* split : {"mapping", "query"}) {
      const std::string dir = root + "/" + d + "/" + split;
      if (!fs::exists(dir)) continue;
      SCOPED_TRACE(dir);
      ImageDataset ds;
      const Status st = vloc::ReadKapture(dir, true, &ds);
      EXPECT_TRUE(st.ok()) << st.message;
      EXPECT_FALSE(ds.images.empty());
      ++read;
    }
  }
  if (read == 0) GTEST_SKIP() << "no dataset under " << root;
}

}  // namespace
