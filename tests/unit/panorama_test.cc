// Maps from panoramas (mapping/panorama.h, issue 13 part 1): the cutouts'
// geometry against the equirectangular convention, their pixels against the
// panorama's, the kapture model, and a generated panorama mall built into a
// map whose every 3D point is seen from two panoramas or more.
#include "mapping/panorama.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "mapping/kapture.h"
#include "map/map_format.h"
#include "mapping/map_builder.h"
#include "sim/sim.h"
#include "support/test_util.h"

namespace vloc {
namespace {

// The ray of panorama pixel (u, v), the header's convention.
Eigen::Vector3d PanoramaRay(double u, double v, double w, double h) {
  const double lon = 2 * M_PI * (u + 0.5) / w - M_PI, lat = M_PI / 2 - M_PI * (v + 0.5) / h;
  return {std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon)};
}

PosedImage Panorama(const std::string& name, uint32_t w, const Pose& pose) {
  PosedImage p;
  p.name = name;
  p.path = "/nonexistent/" + name;
  std::string error;
  EXPECT_TRUE(ParseCameraModel("EQUIRECTANGULAR", {}, w, w / 2, &p.camera, &error)) << error;
  p.has_pose = true;
  p.pose = pose;
  return p;
}

TEST(Panorama, TheKaptureModelTakesWidthAndHeightOnly) {
  CameraIntrinsics c;
  std::string error;
  ASSERT_TRUE(ParseCameraFields({"EQUIRECTANGULAR", "3840", "1920"}, 0, &c, &error)) << error;
  EXPECT_TRUE(c.IsPanorama());
  EXPECT_EQ(c.width, 3840u);
  EXPECT_FALSE(ParseCameraFields({"EQUIRECTANGULAR", "3840", "1000"}, 0, &c, &error));
  EXPECT_NE(error.find("twice its height"), std::string::npos) << error;
  EXPECT_FALSE(ParseCameraFields({"EQUIRECTANGULAR", "3840", "1920", "500"}, 0, &c, &error));
  EXPECT_NE(error.find("takes 0 parameters"), std::string::npos) << error;
}

TEST(Panorama, CutoutsLookWhereTheirYawAndPitchSay) {
  // Cutout 18: yaw 0, pitch 0, the panorama's own axes.
  EXPECT_TRUE(CutoutToPanorama(CutoutOf(18)).isIdentity(1e-12));
  std::set<std::pair<int, int>> views;
  for (int k = 0; k < kCutoutsPerPanorama; ++k) {
    const CutoutView v = CutoutOf(k);
    views.insert({int(std::lround(v.yaw_deg)), int(std::lround(v.pitch_deg))});
    const Eigen::Matrix3d m = CutoutToPanorama(v);
    EXPECT_TRUE((m * m.transpose()).isIdentity(1e-12));
    EXPECT_NEAR(m.determinant(), 1, 1e-12);
    // The optical axis points at longitude yaw, latitude pitch; x stays level.
    const double y = v.yaw_deg * M_PI / 180, p = v.pitch_deg * M_PI / 180;
    const Eigen::Vector3d want(std::cos(p) * std::sin(y), -std::sin(p), std::cos(p) * std::cos(y));
    EXPECT_LT((m.col(2) - want).norm(), 1e-12) << k;
    EXPECT_NEAR(m.col(0).y(), 0, 1e-12) << k;
  }
  EXPECT_EQ(views.size(), 36u);  // 12 yaws x 3 pitches, all distinct
}

TEST(Panorama, ExpandingGivesThirtySixViewsSharingTheCentre) {
  ImageDataset ds;
  const Pose a = Pose::FromQuaternion(0.9, 0.1, 0.3, -0.2, Eigen::Vector3d(1, 2, 3));
  PosedImage other;
  other.name = "phone.jpg";
  other.camera.width = 640;
  other.camera.height = 480;
  other.camera.params = {500, 500, 319.5, 239.5};
  ds.images = {Panorama("p0.jpg", 3840, a), other,
               Panorama("p1.jpg", 1200, Pose::FromQuaternion(1, 0, 0, 0, Eigen::Vector3d(4, 0, 0)))};
  size_t n = 0;
  ASSERT_TRUE(ExpandPanoramas(&ds, &n).ok());
  EXPECT_EQ(n, 2u);
  ASSERT_EQ(ds.images.size(), 2 * 36 + 1u);
  EXPECT_EQ(ds.images[36].name, "phone.jpg");
  EXPECT_EQ(ds.images[36].panorama, -1);
  EXPECT_EQ(ds.images[0].name, "p0.jpg#yaw-180pitch-30");
  EXPECT_EQ(ds.images[18].name, "p0.jpg#yaw+000pitch+00");
  for (int k = 0; k < 36; ++k) {
    const PosedImage& c = ds.images[size_t(k)];
    EXPECT_EQ(c.panorama, 0);
    EXPECT_EQ(c.cutout, k);
    EXPECT_EQ(c.path, "/nonexistent/p0.jpg");
    EXPECT_EQ(c.camera.width, 640u);  // 3840 / 6
    EXPECT_EQ(c.camera.height, 640u);
    EXPECT_NEAR(c.camera.fx(), 320 / std::tan(M_PI / 6), 1e-9);  // 60 degrees across
    EXPECT_LT((c.pose.Centre() - a.Centre()).norm(), 1e-9);
    // World direction of the optical axis = the panorama's rotation of the view's.
    const Eigen::Vector3d axis_world = c.pose.R.row(2).transpose();
    const Eigen::Vector3d expected = a.R.transpose() * CutoutToPanorama(CutoutOf(k)).col(2);
    EXPECT_LT((axis_world - expected).norm(), 1e-9);
  }
  EXPECT_EQ(ds.images[37].panorama, 1);
  EXPECT_EQ(ds.images[37].camera.width, 200u);

  ImageDataset bad;
  bad.images = {Panorama("odd.jpg", 1000, a)};  // 1000 is not a multiple of 6
  const Status st = ExpandPanoramas(&bad);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("multiple of 6"), std::string::npos) << st.message;
}

TEST(Panorama, CutoutPixelsAreThePanoramasAlongTheSameRay) {
  // A panorama whose pixels encode their own longitude (blue) and latitude
  // (green), smoothly, so bilinear sampling is near exact.
  const int w = 1200, h = 600;
  cv::Mat pano(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      pano.at<cv::Vec3b>(v, u) = cv::Vec3b(uint8_t(u * 255 / (w - 1)), uint8_t(v * 255 / (h - 1)), 0);
    }
  }
  ImageDataset ds;
  ds.images = {Panorama("p.jpg", w, Pose())};
  ASSERT_TRUE(ExpandPanoramas(&ds).ok());
  for (int k : {1, 7, 18, 23, 30}) {
    const PosedImage& c = ds.images[size_t(k)];
    const cv::Mat cut = CutoutPixels(pano, c);
    ASSERT_EQ(cut.cols, 200);
    ASSERT_EQ(cut.rows, 200);
    const Eigen::Matrix3d m = CutoutToPanorama(CutoutOf(k));
    for (const auto& [col, row] : {std::pair<int, int>{100, 100}, {10, 20}, {190, 180}, {50, 150}}) {
      const Eigen::Vector3d d =
          (m * Eigen::Vector3d((col - c.camera.cx()) / c.camera.fx(),
                               (row - c.camera.cy()) / c.camera.fy(), 1)).normalized();
      // The panorama pixel that looks along d.
      const double lon = std::atan2(d.x(), d.z()), lat = std::asin(-d.y());
      const double u = (lon + M_PI) / (2 * M_PI) * w - 0.5, v = (M_PI / 2 - lat) / M_PI * h - 0.5;
      EXPECT_LT((PanoramaRay(u, v, w, h) - d).norm(), 1e-9);
      const cv::Vec3b got = cut.at<cv::Vec3b>(row, col);
      if (u > 1 && u < w - 2) EXPECT_NEAR(got[0], u * 255 / (w - 1), 1.5) << k << " " << col;
      EXPECT_NEAR(got[1], v * 255 / (h - 1), 1.5) << k << " " << row;
    }
  }
}

// A generated mall mapped from panoramas: 36 database images per panorama,
// and no 3D point triangulated from the cutouts of one panorama alone (they
// share a centre; the builder never pairs them).
TEST(Panorama, AGeneratedPanoramaMallBuildsFromOtherPanoramasDepth) {
  testing_util::TempDir tmp;
  sim::SimOptions so;
  so.out_dir = tmp.str() + "/mall";
  so.mapping_images = 40;
  so.queries = 0;
  so.depth = false;
  so.quiet = true;
  so.panoramas = true;
  so.panorama_width = 1536;
  sim::SimReport sr;
  const Status gst = sim::Generate(so, &sr);
  ASSERT_TRUE(gst.ok()) << gst.message;
  ASSERT_GE(sr.panoramas, 3);
  ImageDataset ds;
  ASSERT_TRUE(ReadKapture(so.out_dir + "/mapping", true, &ds).ok());
  ASSERT_EQ(ds.images.size(), size_t(sr.panoramas));
  ASSERT_TRUE(ExpandPanoramas(&ds).ok());
  MapBuildOptions opt;
  opt.quiet = true;
  MapData map;
  MapBuildReport rep;
  const Status st = BuildMap(ds, opt, &map, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(map.images.size(), size_t(36 * sr.panoramas));
  ASSERT_GT(map.points.size(), 100u);
  std::vector<std::set<int>> panoramas_of(map.points.size());
  for (size_t i = 0; i < map.images.size(); ++i) {
    for (const DbKeypoint& k : map.images[i].keypoints) {
      if (k.point_id != kNoPoint) panoramas_of[k.point_id].insert(int(i / 36));
    }
  }
  size_t single = 0;
  for (const auto& s : panoramas_of) single += s.size() < 2;
  std::printf("%d panoramas, %zu cutouts, %zu points, %zu seen from one panorama only\n",
              sr.panoramas, map.images.size(), map.points.size(), single);
  EXPECT_EQ(single, 0u);
}

}  // namespace
}  // namespace vloc
