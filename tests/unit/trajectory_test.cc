// Tests of the TUM and KITTI trajectory readers (mapping/trajectory_input.h):
// a shared kapture dataset written as a robot would log it reads back to the
// same posed images and builds the same map; the rig of that dataset checks
// --camera-to-body; and every malformed input is a one-line error.
#include "mapping/trajectory_input.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "map/map_data.h"
#include "mapping/kapture.h"
#include "mapping/map_builder.h"
#include "support/test_util.h"

namespace {

namespace fs = std::filesystem;
using vloc::ImageDataset;
using vloc::Pose;
using vloc::Status;
using vloc::StatusCode;
using vloc::TrajectoryFormat;
using vloc::TrajectoryInput;
using vloc::testing_util::TempDir;

const std::string kVg = VLOC_DATASETS_DIR "/virtual-gallery/mapping";

void WriteFile(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

// "t tx ty tz qx qy qz qw" of a body-to-world pose.
std::string TumLine(double t, const Pose& body_to_world) {
  const Eigen::Quaterniond q(body_to_world.R);
  const Eigen::Vector3d& p = body_to_world.t;
  return Num(t) + " " + Num(p.x()) + " " + Num(p.y()) + " " + Num(p.z()) + " " + Num(q.x()) +
         " " + Num(q.y()) + " " + Num(q.z()) + " " + Num(q.w()) + "\n";
}

std::string KittiLine(const Pose& body_to_world) {
  std::string s;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s += Num(body_to_world.R(r, c)) + " ";
    s += Num(body_to_world.t[r]) + (r < 2 ? " " : "\n");
  }
  return s;
}

void ExpectSamePoses(const ImageDataset& a, const ImageDataset& b, double tol) {
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    SCOPED_TRACE(a.images[i].name);
    EXPECT_EQ(a.images[i].name, b.images[i].name);
    EXPECT_TRUE(fs::equivalent(a.images[i].path, b.images[i].path));
    EXPECT_EQ(a.images[i].camera.params, b.images[i].camera.params);
    EXPECT_LT((a.images[i].pose.R - b.images[i].pose.R).norm(), tol);
    EXPECT_LT((a.images[i].pose.t - b.images[i].pose.t).norm(), tol);
  }
}

// The kapture dataset's images written as TUM (per camera pose, the second
// camera of a rig frame 1 us later), KITTI and an image list.
struct Logged {
  TrajectoryInput tum, kitti;
};

Logged LogDataset(const ImageDataset& ds, const std::string& dir) {
  std::string tum = "# timestamp tx ty tz qx qy qz qw\n", kitti, list = "# timestamp filename\n";
  int64_t last_ts = -1;
  int same = 0;
  for (const vloc::PosedImage& im : ds.images) {
    same = im.timestamp == last_ts ? same + 1 : 0;
    last_ts = im.timestamp;
    const double t = double(im.timestamp) + 1e-6 * same;  // VG's timestamps are frame numbers
    tum += TumLine(t, im.pose.Inverse());
    kitti += KittiLine(im.pose.Inverse());
    list += Num(t) + " " + im.name + "\n";
  }
  WriteFile(dir + "/traj.tum", tum);
  WriteFile(dir + "/poses.kitti", kitti);
  WriteFile(dir + "/rgb.txt", list);
  Logged l;
  l.tum.format = TrajectoryFormat::kTum;
  l.tum.poses_path = dir + "/traj.tum";
  l.tum.images_dir = kVg + "/sensors/records_data";
  l.tum.image_list = dir + "/rgb.txt";
  l.tum.camera = ds.images[0].camera;
  l.kitti = l.tum;
  l.kitti.format = TrajectoryFormat::kKitti;
  l.kitti.poses_path = dir + "/poses.kitti";
  return l;
}

TEST(Trajectory, KaptureToTumAndKittiReadsBackTheSamePosedImages) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  TempDir tmp;
  const Logged l = LogDataset(ds, tmp.str());
  for (const TrajectoryInput* in : {&l.tum, &l.kitti}) {
    ImageDataset back;
    vloc::TrajectoryReport rep;
    const Status st = vloc::ReadTrajectoryDataset(*in, &back, &rep);
    ASSERT_TRUE(st.ok()) << st.message;
    EXPECT_EQ(rep.poses, ds.images.size());
    EXPECT_EQ(rep.matched, ds.images.size());
    EXPECT_EQ(rep.unmatched, 0u);
    ExpectSamePoses(ds, back, 1e-12);
  }
}

// The maps built from kapture, TUM and KITTI agree: the same keypoints,
// descriptors and point ids, points and depths to float rounding.
TEST(Trajectory, TumAndKittiBuildTheKaptureMap) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  TempDir tmp;
  const Logged l = LogDataset(ds, tmp.str());
  vloc::MapBuildOptions opt;
  opt.max_image_size = 800;
  opt.max_features = 1000;
  opt.quiet = true;
  vloc::MapData ref;
  ASSERT_TRUE(vloc::BuildMap(ds, opt, &ref, nullptr).ok());
  ASSERT_GT(ref.points.size(), 500u);
  for (const TrajectoryInput* in : {&l.tum, &l.kitti}) {
    ImageDataset back;
    ASSERT_TRUE(vloc::ReadTrajectoryDataset(*in, &back, nullptr).ok());
    vloc::MapData m;
    ASSERT_TRUE(vloc::BuildMap(back, opt, &m, nullptr).ok());
    ASSERT_EQ(m.images.size(), ref.images.size());
    ASSERT_EQ(m.points.size(), ref.points.size());
    for (size_t p = 0; p < m.points.size(); ++p) {
      ASSERT_LT((m.points[p] - ref.points[p]).norm(), 1e-5f) << "point " << p;
    }
    for (size_t i = 0; i < m.images.size(); ++i) {
      const vloc::MapImageData &a = m.images[i], &b = ref.images[i];
      EXPECT_EQ(a.name, b.name);
      ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
      EXPECT_EQ(a.descriptors, b.descriptors);
      for (size_t k = 0; k < a.keypoints.size(); ++k) {
        ASSERT_EQ(a.keypoints[k].x, b.keypoints[k].x);
        ASSERT_EQ(a.keypoints[k].point_id, b.keypoints[k].point_id);
        ASSERT_NEAR(a.keypoints[k].depth, b.keypoints[k].depth, 1e-5f);
      }
    }
  }
}

// The rig of the virtual gallery: the rig's own trajectory plus camera 1's
// pose in the rig gives kapture's composed camera-1 poses.
TEST(Trajectory, CameraToBodyComposesLikeAKaptureRig) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  // rigs.txt: rig -> camera_1 is (qw qx qy qz) = (-0.866, 0, 0.5, 0), t = (0, 0, -0.1).
  const Pose rig_to_cam = Pose::FromQuaternion(-0.8660254037844386, 0, 0.5, 0, {0, 0, -0.1});
  const Pose cam_in_rig = rig_to_cam.Inverse();  // x_rig = R x_cam + t
  ImageDataset cam1;
  std::string tum, list;
  for (const vloc::PosedImage& im : ds.images) {
    if (im.sensor_id != "training_camera_1") continue;
    cam1.images.push_back(im);
    const Pose world_to_rig = rig_to_cam.Inverse() * im.pose;
    tum += TumLine(double(im.timestamp), world_to_rig.Inverse());
    list += std::to_string(im.timestamp) + " " + im.name + "\n";
  }
  ASSERT_EQ(cam1.images.size(), 6u);
  TempDir tmp;
  WriteFile(tmp.str() + "/rig.tum", tum);
  WriteFile(tmp.str() + "/rgb.txt", list);
  TrajectoryInput in;
  in.poses_path = tmp.str() + "/rig.tum";
  in.images_dir = kVg + "/sensors/records_data";
  in.image_list = tmp.str() + "/rgb.txt";
  in.camera = ds.images[0].camera;
  const Eigen::Quaterniond q(cam_in_rig.R);
  const std::string spec = Num(cam_in_rig.t.x()) + "," + Num(cam_in_rig.t.y()) + "," +
                           Num(cam_in_rig.t.z()) + "," + Num(q.x()) + "," + Num(q.y()) + "," +
                           Num(q.z()) + "," + Num(q.w());
  ASSERT_TRUE(vloc::ParseRigidTransform(spec, &in.camera_to_body).ok());
  ImageDataset back;
  ASSERT_TRUE(vloc::ReadTrajectoryDataset(in, &back, nullptr).ok());
  ExpectSamePoses(cam1, back, 1e-12);
  // Without it the poses are the rig's, 0.1 m from the camera's.
  in.camera_to_body = Pose();
  ASSERT_TRUE(vloc::ReadTrajectoryDataset(in, &back, nullptr).ok());
  EXPECT_NEAR(vloc::PositionError(back.images[0].pose, cam1.images[0].pose), 0.1, 1e-9);
}

// Timestamps from TUM RGB-D file names; the nearest pose within --max-dt; the
// images without one are left out and counted.
TEST(Trajectory, TumFileNameTimestampsAndNearestPose) {
  TempDir tmp;
  const std::string img = tmp.str() + "/rgb";
  fs::create_directories(img);
  for (const char* n : {"100.000000.png", "100.033000.png", "100.066000.png", "101.500000.png"}) {
    WriteFile(img + "/" + n, "x");
  }
  WriteFile(img + "/notes.txt", "not an image");
  // Poses at 100.000, 100.030, 100.070, 100.100: x = 10 * t - 1000, so the
  // chosen pose shows in the position.
  std::string tum = "# ORB-SLAM3 CameraTrajectory.txt\n";
  for (double t : {100.1, 100.0, 100.03, 100.07}) {  // out of order on purpose
    Pose p;
    p.t = Eigen::Vector3d(10 * t - 1000, 0, 0);
    tum += TumLine(t, p);
  }
  WriteFile(tmp.str() + "/traj.txt", tum);
  TrajectoryInput in;
  in.poses_path = tmp.str() + "/traj.txt";
  in.images_dir = img;
  ASSERT_TRUE(vloc::ParseCameraSpec("PINHOLE, 640, 480, 500, 500, 319.5, 239.5", &in.camera).ok());
  ImageDataset ds;
  vloc::TrajectoryReport rep;
  Status st = vloc::ReadTrajectoryDataset(in, &ds, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(rep.poses, 4u);
  EXPECT_EQ(rep.images, 4u);
  ASSERT_EQ(ds.images.size(), 3u);
  EXPECT_EQ(rep.unmatched, 1u);
  EXPECT_EQ(rep.first_unmatched, "101.500000.png");
  EXPECT_EQ(ds.images[0].name, "100.000000.png");
  EXPECT_EQ(ds.images[1].timestamp, 100033000);  // microseconds
  const double want_x[3] = {0.0, 0.3, 0.7};    // poses at 100.000, 100.030, 100.070
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ds.images[size_t(i)].pose.Centre().x(), want_x[i], 1e-9);
  EXPECT_NEAR(rep.max_dt_used_s, 0.004, 1e-9);
  EXPECT_EQ(ds.images[0].camera.width, 640u);

  in.max_dt_s = 0.002;  // 100.033 and 100.066 are 3 and 4 ms from their poses
  ASSERT_TRUE(vloc::ReadTrajectoryDataset(in, &ds, &rep).ok());
  EXPECT_EQ(ds.images.size(), 1u);
  in.max_dt_s = 0;  // only 100.000000.png has a pose at exactly its time: remove it
  fs::remove(img + "/100.000000.png");
  st = vloc::ReadTrajectoryDataset(in, &ds, &rep);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("--max-dt"), std::string::npos) << st.message;
}

TEST(Trajectory, KittiNeedsOnePosePerImage) {
  TempDir tmp;
  for (const char* n : {"000000.png", "000001.png", "000002.png"}) WriteFile(tmp.str() + "/img/" + n, "x");
  Pose p;
  WriteFile(tmp.str() + "/poses.txt", KittiLine(p) + KittiLine(p));
  TrajectoryInput in;
  in.format = TrajectoryFormat::kKitti;
  in.poses_path = tmp.str() + "/poses.txt";
  in.images_dir = tmp.str() + "/img";
  ASSERT_TRUE(vloc::ParseCameraSpec("SIMPLE_PINHOLE, 64, 48, 50, 32, 24", &in.camera).ok());
  ImageDataset ds;
  Status st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("2 poses but 3 images"), std::string::npos) << st.message;
  // An image list of exactly two, paths alone.
  WriteFile(tmp.str() + "/list.txt", "000002.png\n000000.png\n");
  in.image_list = tmp.str() + "/list.txt";
  st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 2u);
  EXPECT_EQ(ds.images[0].name, "000002.png");  // list order, not name order
}

struct BadCase {
  const char* text;
  const char* expect;  // in the message
};

TEST(Trajectory, MalformedFilesAreOneLineErrorsNamingTheLine) {
  TempDir tmp;
  WriteFile(tmp.str() + "/img/1.0.png", "x");
  const BadCase tum_cases[] = {
      {"1.0 0 0 0 0 0 0\n", "traj.txt:1: expected 8 fields"},
      {"1.0 0 0 0 0 0 0 nan\n", "traj.txt:1: field 8: value 'nan' is NaN"},
      {"# c\n1.0 0 0 0 0 0 0 0\n", "traj.txt:2: quaternion (qw, qx, qy, qz) has zero norm"},
      {"1.0 0 0 0 0 0 0 1\n1.0 1 0 0 0 0 0 1\n", "traj.txt:2: second pose at timestamp"},
      {"", "no poses"},
  };
  TrajectoryInput in;
  in.poses_path = tmp.str() + "/traj.txt";
  in.images_dir = tmp.str() + "/img";
  ASSERT_TRUE(vloc::ParseCameraSpec("PINHOLE, 64, 48, 50, 50, 32, 24", &in.camera).ok());
  ImageDataset ds;
  for (const BadCase& c : tum_cases) {
    WriteFile(in.poses_path, c.text);
    const Status st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
    EXPECT_EQ(st.code, StatusCode::kInvalidArgument) << c.text;
    EXPECT_NE(st.message.find(c.expect), std::string::npos) << st.message;
    EXPECT_EQ(st.message.find('\n'), std::string::npos);
  }
  in.format = TrajectoryFormat::kKitti;
  const BadCase kitti_cases[] = {
      {"1 0 0 0 0 1 0 0 0 0 1\n", "traj.txt:1: expected 12 numbers"},
      {"1 0 0 0 0 1 0 0 0 0 2 0\n", "traj.txt:1: the 3x3 part is not a rotation"},
      {"1 0 0 0 0 1 0 0 0 0 -1 0\n", "not a rotation"},  // a reflection
  };
  for (const BadCase& c : kitti_cases) {
    WriteFile(in.poses_path, c.text);
    const Status st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
    EXPECT_NE(st.message.find(c.expect), std::string::npos) << st.message;
  }
  // A file name that is not a time, a missing listed image, a missing folder.
  in.format = TrajectoryFormat::kTum;
  WriteFile(in.poses_path, "1.0 0 0 0 0 0 0 1\n");
  WriteFile(tmp.str() + "/img/frame.png", "x");
  Status st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
  EXPECT_NE(st.message.find("frame.png: no timestamp in the file name"), std::string::npos) << st.message;
  WriteFile(tmp.str() + "/list.txt", "1.0 missing.png\n");
  in.image_list = tmp.str() + "/list.txt";
  st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
  EXPECT_EQ(st.code, StatusCode::kIo);
  EXPECT_NE(st.message.find("list.txt:1: image"), std::string::npos) << st.message;
  in.image_list.clear();
  in.images_dir = tmp.str() + "/nowhere";
  st = vloc::ReadTrajectoryDataset(in, &ds, nullptr);
  EXPECT_EQ(st.code, StatusCode::kIo);
  EXPECT_NE(st.message.find("is not a folder"), std::string::npos) << st.message;
}

TEST(Trajectory, CommandLineSpecs) {
  vloc::CameraIntrinsics cam;
  EXPECT_TRUE(vloc::ParseCameraSpec("OPENCV, 1080, 1920, 1375, 1374, 554, 965, 0.05, -0.08, 0, 0", &cam).ok());
  EXPECT_TRUE(cam.HasDistortion());
  Status st = vloc::ParseCameraSpec("PINHOLE, 640, 480, 500", &cam);
  EXPECT_NE(st.message.find("PINHOLE takes 4 parameters"), std::string::npos) << st.message;
  st = vloc::ParseCameraSpec("PINHOLE, 640", &cam);
  EXPECT_NE(st.message.find("expected 'MODEL, width, height"), std::string::npos) << st.message;
  Pose p;
  ASSERT_TRUE(vloc::ParseRigidTransform("0.1 0.2 0.3 0 0 0 1", &p).ok());
  EXPECT_NEAR((p.t - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 0, 1e-15);
  ASSERT_TRUE(vloc::ParseRigidTransform("0,-1,0,1, 1,0,0,2, 0,0,1,3", &p).ok());
  EXPECT_NEAR(p.R(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(p.t.z(), 3.0, 1e-12);
  EXPECT_FALSE(vloc::ParseRigidTransform("1 2 3", &p).ok());
  EXPECT_FALSE(vloc::ParseRigidTransform("0 0 0 0 0 0 0", &p).ok());
}

TEST(Trajectory, SubsampleByMotionKeepsAFrameEveryMetreOrTurn) {
  ImageDataset ds;
  // 0.1 m steps along x for 31 frames, then 10 frames turning 5 deg each in place.
  for (int i = 0; i <= 40; ++i) {
    vloc::PosedImage im;
    im.has_pose = true;
    Pose c2w;
    c2w.t = Eigen::Vector3d(0.1 * std::min(i, 30), 0, 0);
    c2w.R = Eigen::AngleAxisd(std::max(0, i - 30) * 5.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    im.pose = c2w.Inverse();
    im.name = std::to_string(i);
    ds.images.push_back(im);
  }
  ImageDataset a = ds;
  // Every 1 m (frames 0, 10, 20, 30; the 1e-9 rounding of 10 * 0.1 is why
  // the limit is 0.999) and every 15 deg (frames 33, 36, 39).
  EXPECT_EQ(vloc::SubsampleByMotion(&a, 0.999, 14.999), 7u);
  std::vector<std::string> names;
  for (const auto& im : a.images) names.push_back(im.name);
  EXPECT_EQ(names, (std::vector<std::string>{"0", "10", "20", "30", "33", "36", "39"}));
  ImageDataset b = ds;
  EXPECT_EQ(vloc::SubsampleByMotion(&b, 0.999, 0), 4u);  // distance only
  ImageDataset c = ds;
  EXPECT_EQ(vloc::SubsampleByMotion(&c, 0, 0), 41u);  // both off: everything
}

}  // namespace
