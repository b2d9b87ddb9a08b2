// vloc.hpp on its own: only it and the standard library are included, linked
// against libvloc.so, on a real dataset map (skipped when the map is absent).
#include "vloc/vloc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace {

// Query rgb_00267 of virtual-gallery (tests/c_api/CMakeLists.txt makes the PGM).
constexpr double kFx = 1760.185, kCx = 959.5, kCy = 539.5;
constexpr double kAcc[3] = {0.107081, -9.778387, -0.736254};

bool ReadPgm(const std::string& path, std::vector<uint8_t>* pixels, uint32_t* w, uint32_t* h) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  unsigned maxval = 0;
  if (!(in >> magic >> *w >> *h >> maxval) || magic != "P5" || maxval != 255) return false;
  in.get();
  pixels->resize(size_t(*w) * *h);
  return bool(in.read(reinterpret_cast<char*>(pixels->data()), std::streamsize(pixels->size())));
}

class CppWrapper : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::ifstream(VLOC_TEST_MAP)) GTEST_SKIP() << VLOC_TEST_MAP << " is absent";
    if (!ReadPgm(VLOC_TEST_QUERY_PGM, &pixels_, &w_, &h_)) GTEST_SKIP() << "no query image";
    const vloc::api::Status st = vloc::api::Map::Open(VLOC_TEST_MAP, &map_);
    ASSERT_TRUE(st.ok()) << st.message;
  }
  std::vector<uint8_t> pixels_;
  uint32_t w_ = 0, h_ = 0;
  vloc::api::Map map_;
};

TEST_F(CppWrapper, OpenReportsWhyItFailed) {
  vloc::api::Map m;
  const vloc::api::Status st = vloc::api::Map::Open("/nonexistent/site.vloc", &m);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("/nonexistent/site.vloc"), std::string::npos) << st.message;
  EXPECT_FALSE(m.valid());
}

TEST_F(CppWrapper, CreateNamesTheBadOption) {
  vloc_localizer_options o = vloc::api::DefaultOptions();
  o.max_image_size = 10;
  vloc::api::Localizer loc;
  const vloc::api::Status st = vloc::api::Localizer::Create(map_, o, &loc);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("max_image_size"), std::string::npos) << st.message;
  EXPECT_FALSE(loc.valid());
}

TEST_F(CppWrapper, LocalisesAQueryNearItsTruePose) {
  vloc_map_info info;
  ASSERT_TRUE(map_.Info(&info).ok());
  EXPECT_GT(info.num_images, 0u);
  EXPECT_FALSE(map_.ImageName(0).empty());
  EXPECT_TRUE(map_.ImageName(info.num_images).empty());

  vloc::api::Localizer loc;
  vloc::api::Status st = vloc::api::Localizer::Create(map_, vloc::api::DefaultOptions(), &loc);
  ASSERT_TRUE(st.ok()) << st.message;
  const vloc_image image = vloc::api::GrayImage(pixels_.data(), w_, h_);
  const vloc_camera camera = vloc::api::Pinhole(kFx, kFx, kCx, kCy);
  const vloc_gravity g = vloc::api::Accelerometer(kAcc[0], kAcc[1], kAcc[2]);
  vloc::api::Result r;
  st = loc.Localize(image, camera, &g, &r);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_TRUE(r.localised());
  // Ground truth: query/sensors/trajectories.txt of virtual-gallery, rgb_00267
  // (world to camera, as vloc_result). Within 2 degrees and 10 cm.
  const double q_true[4] = {0.0360384717, -0.0024772539, 0.9986370287, 0.0376719623};
  const double t_true[3] = {-0.9806765, 0.975211, 1.882934};
  const double dot = std::fabs(r.c.qw * q_true[0] + r.c.qx * q_true[1] + r.c.qy * q_true[2] +
                               r.c.qz * q_true[3]);
  EXPECT_GT(dot, std::cos(2.0 * M_PI / 180.0 / 2));
  EXPECT_LT(std::hypot(r.c.tx - t_true[0], r.c.ty - t_true[1], r.c.tz - t_true[2]), 0.1);
  EXPECT_GT(r.c.num_inliers, 20u);
  EXPECT_NE(r.c.solver, uint32_t(VLOC_SOLVER_AUTO));
  // A gallery frame is rich in features: one extraction at the default threshold.
  EXPECT_EQ(r.c.extractions, 1u);
  EXPECT_EQ(r.c.contrast_threshold, 0.04);

  // Moved-from handles are empty; moving keeps the localizer working.
  vloc::api::Localizer moved = std::move(loc);
  EXPECT_FALSE(loc.valid());
  vloc::api::Result again;
  ASSERT_TRUE(moved.Localize(image, camera, &g, &again).ok());
  EXPECT_EQ(again.c.qw, r.c.qw);
  EXPECT_EQ(again.c.tx, r.c.tx);

  // An error carries the localizer's message.
  vloc_camera bad = camera;
  bad.fx = -1;
  st = moved.Localize(image, bad, &g, &again);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("fx"), std::string::npos) << st.message;
}

// The tracker through the wrapper: the first frame relocalised globally, the
// next tracked on the prior path near the truth; a prior through the
// Localizer's overload answers on the prior path; errors carry the message.
TEST_F(CppWrapper, TrackerAndPriorThroughTheWrapper) {
  const vloc_image image = vloc::api::GrayImage(pixels_.data(), w_, h_);
  const vloc_camera camera = vloc::api::Pinhole(kFx, kFx, kCx, kCy);
  const vloc_gravity g = vloc::api::Accelerometer(kAcc[0], kAcc[1], kAcc[2]);
  vloc::api::Tracker t;
  vloc::api::Status st = vloc::api::Tracker::Create(map_, nullptr, nullptr, &t);
  ASSERT_TRUE(st.ok()) << st.message;
  vloc::api::TrackResult r;
  vloc::api::Result fix;
  ASSERT_TRUE(t.Push(0.0, image, camera, &g, nullptr, &r, &fix).ok());
  EXPECT_EQ(r.state(), VLOC_TRACK_RELOCALISED);
  EXPECT_EQ(fix.c.path, uint32_t(VLOC_PATH_GLOBAL));
  ASSERT_TRUE(t.Push(1.0 / 30, image, camera, &g, nullptr, &r, &fix).ok());
  EXPECT_EQ(r.state(), VLOC_TRACK_TRACKING);
  EXPECT_EQ(r.c.path, uint32_t(VLOC_PATH_PRIOR));
  const double t_true[3] = {-0.9806765, 0.975211, 1.882934};
  EXPECT_LT(std::hypot(r.c.tx - t_true[0], r.c.ty - t_true[1], r.c.tz - t_true[2]), 0.1);
  const vloc_track_result tracked = r.c;
  st = t.Push(1.0 / 30, image, camera, &g, nullptr, &r, nullptr);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("increase"), std::string::npos) << st.message;

  vloc::api::Localizer loc;
  ASSERT_TRUE(vloc::api::Localizer::Create(map_, vloc::api::DefaultOptions(), &loc).ok());
  vloc_pose_prior prior{};
  prior.struct_size = sizeof(prior);
  prior.qw = tracked.qw, prior.qx = tracked.qx, prior.qy = tracked.qy, prior.qz = tracked.qz;
  prior.tx = tracked.tx, prior.ty = tracked.ty, prior.tz = tracked.tz;
  prior.position_sigma = 0.1;
  prior.rotation_sigma_deg = 2;
  vloc::api::Result pr;
  ASSERT_TRUE(loc.Localize(image, camera, &g, &prior, &pr).ok());
  EXPECT_TRUE(pr.localised());
  EXPECT_EQ(pr.c.path, uint32_t(VLOC_PATH_PRIOR));
}

}  // namespace

// A localizer on a set of maps through the wrapper: a set of one gives the
// single-map pose with map_index 0; a hint past the set and a map given twice
// are errors with the reason.
TEST_F(CppWrapper, MapSetThroughTheWrapper) {
  const vloc_image image = vloc::api::GrayImage(pixels_.data(), w_, h_);
  const vloc_camera camera = vloc::api::Pinhole(kFx, kFx, kCx, kCy);
  const vloc_gravity g = vloc::api::Accelerometer(kAcc[0], kAcc[1], kAcc[2]);
  vloc::api::Localizer one, set;
  ASSERT_TRUE(vloc::api::Localizer::Create(map_, vloc::api::DefaultOptions(), &one).ok());
  vloc::api::Status st = vloc::api::Localizer::Create({&map_}, vloc::api::DefaultOptions(), &set);
  ASSERT_TRUE(st.ok()) << st.message;
  vloc::api::Result a, b;
  ASSERT_TRUE(one.Localize(image, camera, &g, &a).ok());
  ASSERT_TRUE(set.LocalizeWithHint(image, camera, &g, nullptr, &b).ok());
  ASSERT_TRUE(a.localised() && b.localised());
  EXPECT_EQ(a.c.qw, b.c.qw);
  EXPECT_EQ(a.c.tx, b.c.tx);
  EXPECT_EQ(a.c.num_inliers, b.c.num_inliers);
  EXPECT_EQ(a.c.map_index, 0u);
  EXPECT_EQ(b.c.map_index, 0u);

  vloc_map_hint hint = {sizeof(vloc_map_hint), 1, 1};
  st = set.LocalizeWithHint(image, camera, &g, &hint, &b);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("map 1"), std::string::npos) << st.message;

  vloc::api::Localizer twice;
  st = vloc::api::Localizer::Create({&map_, &map_}, vloc::api::DefaultOptions(), &twice);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("same map"), std::string::npos) << st.message;
  EXPECT_FALSE(twice.valid());
}
