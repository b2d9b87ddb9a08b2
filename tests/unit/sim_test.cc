// Tests of the synthetic mall generator (sdk/src/sim, the vloc-sim tool): the
// renderer's geometry is exact, depth maps agree with the poses, output is
// deterministic, the kapture folders read back, the size option is honoured,
// and queries look at what the mapping run saw.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/pose.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "sim/mall.h"
#include "sim/render.h"
#include "sim/sim.h"
#include "sim/texture.h"
#include "support/test_util.h"

namespace {

using vloc::testing_util::TempDir;

namespace fs = std::filesystem;
using vloc::ImageDataset;
using vloc::Pose;
using vloc::Status;
using vloc::sim::MallLayout;
using vloc::sim::PinholeCamera;
using vloc::sim::Quad;
using vloc::sim::Renderer;
using vloc::sim::RenderOptions;
using vloc::sim::RenderResult;
using vloc::sim::SimOptions;
using vloc::sim::TextureCache;
using vloc::sim::World;

constexpr double kPi = 3.14159265358979323846;

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Relative path -> contents of every file below `root`.
std::map<std::string, std::string> Snapshot(const std::string& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = ReadAll(e.path());
  }
  return files;
}

// Small images keep the end-to-end tests fast; the world is the full one.
SimOptions SmallOptions(const std::string& out, uint64_t seed) {
  SimOptions o;
  o.out_dir = out;
  o.seed = seed;
  o.mapping_images = 6;
  o.queries = 2;
  o.map_width = 160;
  o.map_height = 120;
  o.query_width = 288;
  o.query_height = 216;
  o.quiet = true;
  return o;
}

Pose LookAt(const Eigen::Vector3d& centre, double yaw_deg, double pitch_deg, double roll_deg) {
  const double y = yaw_deg * kPi / 180, p = pitch_deg * kPi / 180, r = roll_deg * kPi / 180;
  // Camera to world: heading (sin y, 0, cos y), then pitch (positive looks up:
  // y is down) and roll about the optical axis.
  const Eigen::Matrix3d R_cw = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(p, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(r, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  Pose pose;
  pose.R = R_cw.transpose();
  pose.t = -pose.R * centre;
  return pose;
}

vloc::sim::TextureRef UvTexture(int marker) {
  vloc::sim::TextureSpec s;
  s.kind = vloc::sim::TextureKind::kUvDebug;
  s.width = s.height = 256;
  s.style = marker;
  return vloc::sim::MakeTexture(s);
}

Quad MakeQuad(const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
              int marker) {
  Quad q;
  q.origin = origin;
  q.u = u;
  q.v = v;
  q.texture = UvTexture(marker);
  return q;
}

// The ray of pixel (x, y) meets quad q's plane at camera depth z, at (a, b);
// false if it misses the plane (parallel or behind).
bool Intersect(const PinholeCamera& cam, const Pose& pose, const Quad& q, int x, int y, double* z,
               double* a, double* b) {
  const Eigen::Vector3d d = cam.Ray(x, y);
  const Eigen::Vector3d O = pose.Transform(q.origin), U = pose.R * q.u, V = pose.R * q.v;
  const Eigen::Vector3d n = U.cross(V);
  const double den = n.dot(d);
  if (std::fabs(den) < 1e-12) return false;
  *z = n.dot(O) / den;
  if (*z <= 0) return false;
  // Solve z d = O + a U + b V for (a, b) in the plane.
  Eigen::Matrix<double, 3, 2> M;
  M << U, V;
  const Eigen::Vector2d ab = M.colPivHouseholderQr().solve(*z * d - O);
  *a = ab.x();
  *b = ab.y();
  return true;
}

// A hand-made scene: a slanted wall, an occluder in front of it, a floor that
// runs under and behind the camera (near-plane clipping), a quad behind the
// camera and one facing away (neither may appear).
struct Scene {
  World world;
  PinholeCamera cam;
  Pose pose;
  enum { kWall = 0, kOccluder = 1, kFloor = 2, kBehind = 3, kAway = 4 };
};

Scene MakeScene() {
  Scene s;
  s.cam.width = 320;
  s.cam.height = 240;
  s.cam.fx = s.cam.fy = 260;
  s.cam.cx = 161.3;
  s.cam.cy = 118.7;
  // Wall: 3 x 2.4 m, its normal 25 degrees off the view axis, about 5 m away.
  const double t = 25 * kPi / 180;
  const Eigen::Vector3d wall_u(3 * std::cos(t), 0, -3 * std::sin(t));
  s.world.quads.push_back(
      MakeQuad(Eigen::Vector3d(-1.2, -2.6, 5.5), wall_u, Eigen::Vector3d(0, 2.4, 0), 10));
  s.world.quads.push_back(MakeQuad(Eigen::Vector3d(0.1, -1.9, 3.0), Eigen::Vector3d(0.5, 0, 0),
                                   Eigen::Vector3d(0, 0.8, 0), 20));
  // Floor y = 0 from z = -3 (behind the camera) to z = 8, facing up (normal -y).
  s.world.quads.push_back(MakeQuad(Eigen::Vector3d(-4, 0, 8), Eigen::Vector3d(8, 0, 0),
                                   Eigen::Vector3d(0, 0, -11), 30));
  s.world.quads.push_back(MakeQuad(Eigen::Vector3d(1, -2, -3), Eigen::Vector3d(-2, 0, 0),
                                   Eigen::Vector3d(0, 1.5, 0), 40));
  s.world.quads.push_back(MakeQuad(Eigen::Vector3d(1.5, -2.5, 4), Eigen::Vector3d(-1, 0, 0),
                                   Eigen::Vector3d(0, 1, 0), 50));
  s.pose = LookAt(Eigen::Vector3d(0.2, -1.5, 0.0), 6, -8, 4);
  return s;
}

TEST(SimRender, WallPointsProjectToTheirQuadWithExactDepth) {
  Scene s = MakeScene();
  // The quad behind the camera faces it; the "away" quad does not.
  EXPECT_GT((s.pose.Centre() - s.world.quads[Scene::kBehind].origin)
                .dot(s.world.quads[Scene::kBehind].Normal()),
            0);
  EXPECT_LT((s.pose.Centre() - s.world.quads[Scene::kAway].origin)
                .dot(s.world.quads[Scene::kAway].Normal()),
            0);
  TextureCache cache;
  Renderer renderer(s.world, &cache);
  RenderResult rr;
  renderer.Render(s.cam, s.pose, {}, RenderOptions(), &rr);
  const Quad& wall = s.world.quads[Scene::kWall];
  const Quad& occ = s.world.quads[Scene::kOccluder];

  // (1) From points to pixels: a point on the wall projects where the wall was
  // drawn (or the occluder in front of it), with the point's depth.
  vloc::sim::Rng rng(3);
  int visible = 0, occluded = 0;
  for (int i = 0; i < 3000; ++i) {
    const double a = rng.Uniform(0.02, 0.98), b = rng.Uniform(0.02, 0.98);
    const Eigen::Vector3d Xc = s.pose.Transform(wall.At(a, b));
    const Eigen::Vector2d px = s.cam.Project(Xc);
    const int x = int(std::lround(px.x())), y = int(std::lround(px.y()));
    if (x < 0 || y < 0 || x >= s.cam.width || y >= s.cam.height) continue;
    double zo, ao, bo;
    const bool behind_occluder = Intersect(s.cam, s.pose, occ, x, y, &zo, &ao, &bo) &&
                                 ao >= -0.01 && ao <= 1.01 && bo >= -0.01 && bo <= 1.01 &&
                                 zo < Xc.z();
    const int id = rr.ids.at<int>(y, x);
    if (behind_occluder) {
      if (ao > 0.01 && ao < 0.99 && bo > 0.01 && bo < 0.99) {
        EXPECT_EQ(id, Scene::kOccluder) << x << "," << y;
        ++occluded;
      }
      continue;
    }
    ASSERT_EQ(id, Scene::kWall) << "pixel " << x << "," << y << " of wall point (" << a << ", " << b
                                << ")";
    // Nearest pixel: depth within the slope of half a pixel.
    EXPECT_NEAR(rr.depth.at<float>(y, x), Xc.z(), 2e-3 * Xc.z()) << x << "," << y;
    // Exactly: 1/z is affine in the pixel coordinates over a plane, so the
    // bilinear interpolation of 1/depth at the projection is the point's 1/z.
    const int x0 = int(std::floor(px.x())), y0 = int(std::floor(px.y()));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= s.cam.width || y0 + 1 >= s.cam.height) continue;
    bool all_wall = true;
    for (int k = 0; k < 4; ++k)
      all_wall = all_wall && rr.ids.at<int>(y0 + k / 2, x0 + k % 2) == Scene::kWall;
    if (!all_wall) continue;
    const double tx = px.x() - x0, ty = px.y() - y0;
    auto inv = [&](int yy, int xx) { return 1.0 / rr.depth.at<float>(yy, xx); };
    const double iz = (1 - ty) * ((1 - tx) * inv(y0, x0) + tx * inv(y0, x0 + 1)) +
                      ty * ((1 - tx) * inv(y0 + 1, x0) + tx * inv(y0 + 1, x0 + 1));
    EXPECT_NEAR(1.0 / iz, Xc.z(), 1e-5 * Xc.z()) << "wall point (" << a << ", " << b << ")";
    ++visible;
  }
  EXPECT_GT(visible, 1500);
  EXPECT_GT(occluded, 20);

  // (2) From pixels to points: at every pixel the ray's exact intersection with
  // the nearest quad is what was drawn: id, depth (to float precision) and,
  // through the UV texture, perspective-correct texture coordinates.
  int wall_px = 0, floor_px = 0, occ_px = 0;
  for (int y = 0; y < s.cam.height; ++y) {
    for (int x = 0; x < s.cam.width; ++x) {
      int best = -1;
      double best_z = 1e300, best_a = 0, best_b = 0, margin = 0;
      for (int k = 0; k < int(s.world.quads.size()); ++k) {
        const Quad& q = s.world.quads[size_t(k)];
        if ((s.pose.Centre() - q.origin).dot(q.Normal()) <= 0) continue;  // back face
        double z, a, b;
        if (!Intersect(s.cam, s.pose, q, x, y, &z, &a, &b) || z < 0.05) continue;
        if (a < 0 || a > 1 || b < 0 || b > 1) continue;
        if (z < best_z) {
          best = k;
          best_z = z;
          best_a = a;
          best_b = b;
          margin = std::min(std::min(a, 1 - a), std::min(b, 1 - b));
        }
      }
      const int id = rr.ids.at<int>(y, x);
      EXPECT_NE(id, Scene::kBehind);
      EXPECT_NE(id, Scene::kAway);
      if (best < 0) {
        EXPECT_EQ(id, -1) << x << "," << y;
        continue;
      }
      if (margin < 1e-4) continue;  // on an edge: either quad is right
      ASSERT_EQ(id, best) << "pixel " << x << "," << y;
      EXPECT_NEAR(rr.depth.at<float>(y, x), best_z, 2e-6 * best_z) << x << "," << y;
      const cv::Vec3f c = rr.colour.at<cv::Vec3f>(y, x);
      if ((best == Scene::kWall || best == Scene::kOccluder) && margin > 0.02) {
        EXPECT_NEAR(c[0], 255.0 * best_a, 1.0) << x << "," << y;
        EXPECT_NEAR(c[1], 255.0 * best_b, 1.0) << x << "," << y;
      }
      EXPECT_NEAR(c[2], best == Scene::kWall ? 10 : best == Scene::kOccluder ? 20 : 30, 1.0);
      wall_px += best == Scene::kWall;
      floor_px += best == Scene::kFloor;
      occ_px += best == Scene::kOccluder;
    }
  }
  EXPECT_GT(wall_px, 10000);
  EXPECT_GT(floor_px, 5000);  // the floor reaches the bottom rows: clipped, not lost
  EXPECT_GT(occ_px, 1000);
  // The floor comes right down to the image's bottom edge.
  EXPECT_EQ(rr.ids.at<int>(s.cam.height - 1, s.cam.width / 2), Scene::kFloor);
}

TEST(SimRender, DepthBackProjectsOntoTheQuadThatWasHit) {
  const MallLayout layout = vloc::sim::ChooseLayout(40, 1, 0.4);
  const World world = vloc::sim::BuildMall(layout, 5);
  const auto frames = vloc::sim::MappingWalk(world, 20, 9);
  ASSERT_EQ(frames.size(), 20u);
  TextureCache cache;
  Renderer renderer(world, &cache);
  SimOptions o;
  o.map_width = 320;
  o.map_height = 240;
  const PinholeCamera cam = vloc::sim::MappingCamera(o);
  RenderOptions ro;
  ro.colour = false;
  for (int f : {2, 11, 19}) {
    for (int c = 0; c < 2; ++c) {
      const Pose pose = vloc::sim::RigToCamera(c) * frames[size_t(f)].world_to_rig;
      RenderResult rr;
      renderer.Render(cam, pose, {}, ro, &rr);
      int hits = 0, checked = 0;
      for (int y = 0; y < cam.height; y += 3) {
        for (int x = 0; x < cam.width; x += 3) {
          const int id = rr.ids.at<int>(y, x);
          ++checked;
          if (id < 0) continue;
          ++hits;
          const double z = rr.depth.at<float>(y, x);
          ASSERT_GT(z, 0.05);
          const Eigen::Vector3d X = pose.R.transpose() * (z * cam.Ray(x, y) - pose.t);
          const Quad& q = world.quads[size_t(id)];
          const Eigen::Vector3d n = q.Normal();
          EXPECT_NEAR((X - q.origin).dot(n), 0.0, 2e-6 * z + 1e-7)
              << "frame " << f << " pixel " << x << "," << y;
          // Inside the quad: (a, b) from the dual basis.
          const Eigen::Vector3d P = q.v.cross(n) / q.v.cross(n).dot(q.u);
          const Eigen::Vector3d Q = q.u.cross(n) / q.u.cross(n).dot(q.v);
          const double a = (X - q.origin).dot(P), b = (X - q.origin).dot(Q);
          EXPECT_GE(a, -1e-5);
          EXPECT_LE(a, 1 + 1e-5);
          EXPECT_GE(b, -1e-5);
          EXPECT_LE(b, 1 + 1e-5);
        }
      }
      EXPECT_EQ(hits, checked) << "the mall is closed: every pixel sees a surface";
    }
  }
}

TEST(SimDataset, SameSeedGivesIdenticalFilesAndOtherSeedsDiffer) {
  TempDir a, b, c;
  SimOptions oa = SmallOptions(a.str(), 11);
  SimOptions ob = SmallOptions(b.str(), 11);
  ob.threads = 2;  // the output does not depend on the thread count
  SimOptions oc = SmallOptions(c.str(), 12);
  ASSERT_TRUE(vloc::sim::Generate(oa, nullptr).ok());
  ASSERT_TRUE(vloc::sim::Generate(ob, nullptr).ok());
  ASSERT_TRUE(vloc::sim::Generate(oc, nullptr).ok());
  const auto fa = Snapshot(a.str()), fb = Snapshot(b.str()), fc = Snapshot(c.str());
  ASSERT_GE(fa.size(), 6u + 2u + 6u + 2u + 8u);  // images, depth maps, text files
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(bytes == fb.at(name)) << name << " differs between two runs with the same seed";
  }
  // Another seed: another world, walk and queries.
  ASSERT_EQ(fa.size(), fc.size());
  int differ = 0;
  for (const auto& [name, bytes] : fa) differ += fc.count(name) && fc.at(name) != bytes;
  EXPECT_GT(differ, int(fa.size()) / 2);
  EXPECT_NE(fa.at("mapping/sensors/trajectories.txt"), fc.at("mapping/sensors/trajectories.txt"));
  EXPECT_NE(fa.at("query/sensors/trajectories.txt"), fc.at("query/sensors/trajectories.txt"));
  EXPECT_NE(fa.at("mapping/sensors/records_data/cam_left/000000.jpg"),
            fc.at("mapping/sensors/records_data/cam_left/000000.jpg"));
  // Running again over a previous output replaces it.
  ASSERT_TRUE(vloc::sim::Generate(oc, nullptr).ok());
  EXPECT_EQ(Snapshot(c.str()), fc);
}

// rigs.txt / trajectories.txt lines: id fields then 7 numbers.
std::map<std::string, Pose> ReadPoseFile(const std::string& path, int id_fields) {
  std::map<std::string, Pose> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    if (int(f.size()) != id_fields + 7) continue;
    std::string key;
    for (int k = 0; k < id_fields; ++k)
      key += (k ? "|" : "") + std::string(f[size_t(k)].substr(f[size_t(k)].find_first_not_of(' ')));
    double v[7];
    for (int k = 0; k < 7; ++k) v[k] = std::stod(f[size_t(id_fields + k)]);
    out[key] = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
  }
  return out;
}

TEST(SimDataset, KaptureReadsBackWithRigPosesAndAccelerometer) {
  TempDir dir;
  SimOptions o = SmallOptions(dir.str(), 21);
  o.mapping_images = 9;  // odd: the last rig frame has its left camera only
  o.queries = 6;
  vloc::sim::SimReport report;
  const Status st = vloc::sim::Generate(o, &report);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(report.mapping_images, 9);
  EXPECT_EQ(report.rig_frames, 5);
  EXPECT_EQ(report.queries, 6);

  ImageDataset map;
  Status rs = vloc::ReadKapture(dir.str() + "/mapping", true, &map);
  ASSERT_TRUE(rs.ok()) << rs.message;
  ASSERT_EQ(map.images.size(), 9u);
  const PinholeCamera mc = vloc::sim::MappingCamera(o);
  const auto rigs = ReadPoseFile(dir.str() + "/mapping/sensors/rigs.txt", 2);
  const auto traj = ReadPoseFile(dir.str() + "/mapping/sensors/trajectories.txt", 2);
  ASSERT_EQ(rigs.size(), 2u);
  ASSERT_EQ(traj.size(), 5u);
  std::map<int64_t, std::map<std::string, Pose>> by_frame;
  for (const vloc::PosedImage& im : map.images) {
    ASSERT_TRUE(im.has_pose) << im.name;
    EXPECT_EQ(im.camera.width, uint32_t(mc.width));
    EXPECT_EQ(im.camera.height, uint32_t(mc.height));
    EXPECT_NEAR(im.camera.fx(), mc.fx, 1e-6);
    EXPECT_NEAR(im.camera.cx(), mc.cx, 1e-6);
    // Composed by the reader: rig->camera * world->rig.
    const Pose expected =
        rigs.at("backpack|" + im.sensor_id) * traj.at(std::to_string(im.timestamp) + "|backpack");
    EXPECT_LT((im.pose.R - expected.R).norm(), 1e-12);
    EXPECT_LT((im.pose.t - expected.t).norm(), 1e-12);
    // Backpack height, level cameras.
    EXPECT_NEAR(im.pose.Centre().y(), -1.65, 0.05);
    const Eigen::Vector3d axis = im.pose.R.row(2).transpose();
    EXPECT_LT(std::fabs(axis.y()), std::sin(5 * kPi / 180)) << im.name;
    by_frame[im.timestamp][im.sensor_id] = im.pose;
    // The same pose and world give back the written depth map, to the millimetre.
    if (im.timestamp == 0) {
      const World world = vloc::sim::BuildMall(
          vloc::sim::ChooseLayout(o.mapping_images, o.floors, o.spacing), o.seed);
      TextureCache cache;
      RenderResult rr;
      RenderOptions ro;
      ro.colour = false;
      Renderer(world, &cache).Render(mc, im.pose, {}, ro, &rr);
      std::string rel = im.name;
      rel.replace(rel.size() - 4, 4, ".png");
      const cv::Mat png = cv::imread(dir.str() + "/mapping/depth/" + rel, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(png.type(), CV_16U) << rel;
      ASSERT_EQ(png.size(), rr.depth.size());
      int wrong = 0;
      for (int y = 0; y < png.rows; ++y)
        for (int x = 0; x < png.cols; ++x)
          wrong +=
              png.at<uint16_t>(y, x) != uint16_t(std::lround(rr.depth.at<float>(y, x) * 1000.0));
      EXPECT_EQ(wrong, 0);
      const cv::Mat jpg = vloc::ReadImagePixels(im.path);
      EXPECT_EQ(jpg.cols, mc.width);
      EXPECT_EQ(jpg.rows, mc.height);
    }
  }
  ASSERT_EQ(by_frame.size(), 5u);
  EXPECT_EQ(by_frame.rbegin()->second.size(), 1u);
  EXPECT_TRUE(by_frame.rbegin()->second.count("cam_left"));
  for (const auto& [ts, cams] : by_frame) {
    if (cams.size() < 2) continue;
    // The two cameras look 90 degrees apart, left one to the left, 0.2 m apart.
    const Pose& l = cams.at("cam_left");
    const Pose& r = cams.at("cam_right");
    const Eigen::Vector3d al = l.R.row(2).transpose(), ar = r.R.row(2).transpose();
    EXPECT_NEAR(std::acos(al.dot(ar)) * 180 / kPi, 90.0, 1e-6);
    const Eigen::Vector3d right_of_left = l.R.row(0).transpose();
    EXPECT_GT(ar.dot(right_of_left), 0.5);
    EXPECT_NEAR((l.Centre() - r.Centre()).norm(), 0.2, 1e-6);
  }

  ImageDataset query;
  rs = vloc::ReadKapture(dir.str() + "/query", true, &query);
  ASSERT_TRUE(rs.ok()) << rs.message;
  ASSERT_EQ(query.images.size(), 6u);
  ASSERT_EQ(query.accelerometer.size(), 6u);
  int portrait = 0;
  for (const vloc::PosedImage& im : query.images) {
    ASSERT_TRUE(im.has_pose);
    portrait += im.sensor_id == "phone_portrait";
    EXPECT_EQ(im.camera.width, uint32_t(im.sensor_id == "phone_portrait" ? 216 : 288));
    const cv::Mat jpg = vloc::ReadImagePixels(im.path);
    EXPECT_EQ(jpg.cols, int(im.camera.width));
    EXPECT_EQ(jpg.rows, int(im.camera.height));
    ASSERT_TRUE(query.accelerometer.count(im.timestamp)) << im.name;
    const Eigen::Vector3d acc = query.accelerometer.at(im.timestamp);
    const Eigen::Vector3d truth = -9.81 * (im.pose.R * Eigen::Vector3d(0, 1, 0));
    const double angle =
        std::acos(std::min(1.0, acc.normalized().dot(truth.normalized()))) * 180 / kPi;
    EXPECT_LT(angle, 3.0) << im.name;
    EXPECT_GT(angle, 0.2) << im.name << ": the sensor should carry some tilt error";
    EXPECT_NEAR(acc.norm(), 9.81, 0.2);
    EXPECT_LT(acc.y(), -8.5) << "phones are held roughly upright";
  }
  (void)portrait;
}

TEST(SimDataset, SizeOptionGivesTheRequestedNumberOfMappingImages) {
  for (int n : {7, 12}) {
    TempDir dir;
    SimOptions o = SmallOptions(dir.str(), 31);
    o.mapping_images = n;
    o.queries = 1;
    o.depth = false;
    ASSERT_TRUE(vloc::sim::Generate(o, nullptr).ok());
    ImageDataset map;
    ASSERT_TRUE(vloc::ReadKapture(dir.str() + "/mapping", true, &map).ok());
    EXPECT_EQ(int(map.images.size()), n);
    EXPECT_FALSE(fs::exists(dir.str() + "/mapping/depth"));
  }
  // The walk alone, up to the scale-benchmark size: exact frame counts, frames
  // in the corridors, at most 0.5 m apart within a level.
  for (const auto& [images, floors] :
       std::vector<std::pair<int, int>>{{50, 1}, {400, 2}, {1000, 1}, {10000, 1}}) {
    const MallLayout layout = vloc::sim::ChooseLayout(images, floors, 0.4);
    const World world = vloc::sim::BuildMall(layout, 1);
    const int frames = (images + 1) / 2;
    const auto walk = vloc::sim::MappingWalk(world, frames, 2);
    ASSERT_EQ(int(walk.size()), frames) << images;
    std::set<int> levels;
    for (size_t i = 0; i < walk.size(); ++i) {
      const auto& f = walk[i];
      levels.insert(f.floor);
      EXPECT_TRUE(world.IsStandable(f.floor, f.position.x(), f.position.y(), 1.0))
          << images << " images, frame " << i << " at " << f.position.transpose();
      if (i > 0 && walk[i - 1].floor == f.floor) {
        EXPECT_LE((walk[i - 1].position - f.position).norm(), 0.5 + 0.2)
            << images << " frame " << i;
      }
    }
    EXPECT_EQ(int(levels.size()), floors);
    if (images >= 1000) {
      EXPECT_TRUE(layout.grid);
    } else {
      EXPECT_FALSE(layout.grid);
    }
    if (images == 10000) EXPECT_GT(world.stores.size(), 300u);
  }
}

TEST(SimMall, ShopsHaveSignsAndWindowsAndSomeElementsRepeat) {
  const World world = vloc::sim::BuildMall(vloc::sim::ChooseLayout(2000, 2, 0.4), 8);
  ASSERT_TRUE(world.layout.grid);
  ASSERT_GT(world.stores.size(), 20u);
  std::map<int, std::set<vloc::sim::Surface>> parts;
  std::set<uint64_t> door_designs, pillar_textures;
  int pillar_quads = 0, railings = 0;
  for (const Quad& q : world.quads) {
    ASSERT_TRUE(q.texture) << vloc::sim::SurfaceName(q.surface);
    EXPECT_GT(q.u.norm(), 0.0);
    EXPECT_NEAR(q.u.dot(q.v), 0.0, 1e-9) << "quads are rectangles";
    if (q.store >= 0) parts[q.store].insert(q.surface);
    if (q.surface == vloc::sim::Surface::kDoor) {
      door_designs.insert(q.texture->key);
      EXPECT_TRUE(q.repeated);
    }
    if (q.surface == vloc::sim::Surface::kPillar) {
      ++pillar_quads;
      pillar_textures.insert(q.texture->key);
      EXPECT_FALSE(q.repeated);
    }
    if (q.surface == vloc::sim::Surface::kRailing) {
      ++railings;
      EXPECT_TRUE(q.repeated);
      EXPECT_TRUE(q.texture->alpha);
    }
    if (q.surface == vloc::sim::Surface::kSign) {
      EXPECT_FALSE(q.texture->text.empty());
    }
  }
  EXPECT_EQ(parts.size(), world.stores.size());
  for (const auto& [store, surfaces] : parts) {
    EXPECT_TRUE(surfaces.count(vloc::sim::Surface::kSign)) << world.stores[size_t(store)].name;
    EXPECT_TRUE(surfaces.count(vloc::sim::Surface::kWindow)) << world.stores[size_t(store)].name;
    EXPECT_TRUE(surfaces.count(vloc::sim::Surface::kDoor)) << world.stores[size_t(store)].name;
  }
  EXPECT_LE(door_designs.size(), 4u);  // three shop doors (and the exit door, on end walls only)
  EXPECT_GT(pillar_quads,
            3 * int(pillar_textures.size()) - 1);  // a texture per pillar, 3-4 faces each
  EXPECT_GT(pillar_textures.size(), 20u);
  EXPECT_GT(railings, 0);  // the upper level's voids
  // Textures are deterministic and rich: a sign and a window, generated twice.
  for (const Quad& q : world.quads) {
    if (q.surface != vloc::sim::Surface::kWindow) continue;
    const cv::Mat a = vloc::sim::GenerateTexture(*q.texture),
                  b = vloc::sim::GenerateTexture(*q.texture);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    cv::Scalar mean, stddev;
    cv::meanStdDev(a, mean, stddev);
    EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 60.0) << "a shop window needs texture";
    break;
  }
}

TEST(SimDataset, QueriesLookAtMappedSurfaces) {
  SimOptions o;  // the default dataset
  o.seed = 4;
  const World world =
      vloc::sim::BuildMall(vloc::sim::ChooseLayout(o.mapping_images, 1, o.spacing), o.seed);
  const auto frames = vloc::sim::MappingWalk(world, (o.mapping_images + 1) / 2, 7);
  TextureCache cache;
  const auto shots = vloc::sim::PlanQueries(world, frames, o, &cache);
  ASSERT_EQ(int(shots.size()), o.queries);
  int good = 0, head_on = 0, oblique = 0, people = 0;
  for (const auto& q : shots) {
    const Eigen::Vector3d c = q.pose.Centre();
    EXPECT_TRUE(world.IsStandable(q.floor, c.x(), c.z(), 0.8)) << c.transpose();
    good += q.mapped_fraction >= 0.5 && q.distinctive_fraction >= 0.25;
    head_on += q.kind == vloc::sim::QueryKind::kHeadOn;
    oblique += q.kind == vloc::sim::QueryKind::kOblique;
    people += !q.people.empty();
    // Pitch within [-8, 19] degrees, roll within 10 degrees.
    const Eigen::Vector3d axis = q.pose.R.row(2).transpose();
    const double pitch_up = std::asin(-axis.y()) * 180 / kPi;
    EXPECT_GT(pitch_up, -8.0);
    EXPECT_LT(pitch_up, 19.0);
  }
  EXPECT_GE(good, o.queries - 1);
  EXPECT_GT(head_on, 0);
  EXPECT_GT(oblique, 0);
  EXPECT_GT(people, 0);
}


TEST(SimDevelop, MotionBlurIsAStreakOfTheGivenLengthAndDirection) {
  // One bright point on black: the developed image is the blur kernel.
  cv::Mat colour(81, 81, CV_32FC3, cv::Scalar(0, 0, 0));
  colour.at<cv::Vec3f>(40, 40) = cv::Vec3f(255 * 40, 255 * 40, 255 * 40);
  for (double angle_deg : {0.0, 30.0, 90.0, 135.0}) {
    vloc::sim::ImageResponse r;
    r.blur_sigma = 0;
    r.noise_sigma = 0;
    r.vignette = 0;
    r.motion_blur_px = 20;
    r.motion_blur_angle = angle_deg * kPi / 180;
    const cv::Mat img = vloc::sim::Develop(colour, r);
    // Second moments of the lit pixels: the principal axis is the streak,
    // and a uniform segment of length L has variance L^2 / 12 along it.
    double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const double w = img.at<cv::Vec3b>(y, x)[1];
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        syy += w * y * y;
        sxy += w * x * y;
      }
    ASSERT_GT(sw, 0);
    const double mx = sx / sw, my = sy / sw;
    EXPECT_NEAR(mx, 40, 0.3);
    EXPECT_NEAR(my, 40, 0.3);
    const double cxx = sxx / sw - mx * mx, cyy = syy / sw - my * my, cxy = sxy / sw - mx * my;
    const double axis = 0.5 * std::atan2(2 * cxy, cxx - cyy) * 180 / kPi;
    const double diff = std::remainder(axis - angle_deg, 180.0);
    EXPECT_LT(std::fabs(diff), 2.0) << angle_deg;
    const double major = 0.5 * (cxx + cyy) + std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
    EXPECT_NEAR(std::sqrt(12 * major), 20.0, 1.5) << angle_deg;
  }
}

TEST(SimHardFrames, KindsCycleAndBlankSurfacesCoverSeventyPercentOfTheImage) {
  SimOptions o;  // the default mall of sim_end_to_end
  o.seed = 3;
  o.hard_frames = 15;
  const World world =
      vloc::sim::BuildMall(vloc::sim::ChooseLayout(o.mapping_images, 1, o.spacing), o.seed);
  const auto frames = vloc::sim::MappingWalk(world, (o.mapping_images + 1) / 2, 7);
  TextureCache cache;
  const auto hard = vloc::sim::PlanHardFrames(world, frames, o, &cache);
  ASSERT_EQ(int(hard.size()), o.hard_frames);
  const Renderer renderer(world, &cache);
  RenderOptions ro;
  ro.colour = false;
  int blank_frames = 0, printed_rest = 0;
  for (int i = 0; i < o.hard_frames; ++i) {
    const vloc::sim::HardShot& h = hard[size_t(i)];
    const vloc::sim::QueryShot& q = h.shot;
    EXPECT_EQ(int(h.kind), i % vloc::sim::kNumHardKinds);
    const Eigen::Vector3d c = q.pose.Centre();
    EXPECT_TRUE(world.IsStandable(q.floor, c.x(), c.z(), 0.8)) << i;
    switch (h.kind) {
      case vloc::sim::HardKind::kBlur: {
        const int longer = std::max(q.camera.width, q.camera.height);
        EXPECT_GE(q.response.motion_blur_px, 0.007 * longer);
        EXPECT_LE(q.response.motion_blur_px, 0.017 * longer);
        EXPECT_TRUE(q.people.empty());
        break;
      }
      case vloc::sim::HardKind::kDark:
        EXPECT_GE(q.response.gain, 0.1);
        EXPECT_LE(q.response.gain, 0.2);
        EXPECT_GE(q.response.noise_sigma, 3.0);
        EXPECT_LE(q.response.noise_sigma, 6.0);
        EXPECT_EQ(q.response.motion_blur_px, 0.0);
        break;
      default: {
        // One textureless quad, the only extra; measured again at a quarter
        // of the resolution (the planner looked at an eighth).
        ASSERT_EQ(q.people.size(), 1u) << i;
        const Quad& blank = q.people[0];
        EXPECT_TRUE(blank.texture->kind == vloc::sim::TextureKind::kWall ||
                    blank.texture->kind == vloc::sim::TextureKind::kShutter);
        RenderResult rr;
        renderer.Render(q.camera.Scaled(0.25), q.pose, q.people, ro, &rr);
        const int id = int(world.quads.size());
        const double share = double(cv::countNonZero(rr.ids == id)) / double(rr.ids.total());
        EXPECT_GE(share, 0.7) << "frame " << i << " (" << vloc::sim::HardKindName(h.kind) << ")";
        EXPECT_LE(share, 0.85) << i;
        EXPECT_NEAR(share, h.blank_fraction, 0.03) << i;
        EXPECT_GE(h.blank_fraction, 0.7) << i;
        EXPECT_LE(h.blank_fraction, 0.8) << i;
        // What is left is mostly printed facade the mapping run saw alike
        // (the planner's aim; it takes the best of its tries).
        ++blank_frames;
        printed_rest += q.mapped_printed_fraction >= 0.5 * (1 - h.blank_fraction) - 1e-9;
      }
    }
  }
  EXPECT_EQ(blank_frames, 9);
  EXPECT_GE(printed_rest, blank_frames - 2);
}

TEST(SimDataset, HardFramesAreASplitOfTheirOwnAndChangeNothingElse) {
  TempDir a, b;
  SimOptions oa = SmallOptions(a.str(), 11);
  SimOptions ob = SmallOptions(b.str(), 11);
  ob.hard_frames = 5;
  ASSERT_TRUE(vloc::sim::Generate(oa, nullptr).ok());
  vloc::sim::SimReport rep;
  ASSERT_TRUE(vloc::sim::Generate(ob, &rep).ok());
  EXPECT_EQ(rep.hard_frames, 5);
  for (int k = 0; k < vloc::sim::kNumHardKinds; ++k) EXPECT_EQ(rep.hard_per_kind[k], 1);
  const auto fa = Snapshot(a.str()), fb = Snapshot(b.str());
  size_t hard_images = 0;
  for (const auto& [name, bytes] : fb) {
    if (name.rfind("query_hard/", 0) == 0) {
      hard_images += name.find("records_data/") != std::string::npos;
      continue;
    }
    if (name == "README.txt") continue;  // it lists the hard frames
    ASSERT_TRUE(fa.count(name)) << name;
    EXPECT_TRUE(bytes == fa.at(name)) << name << " changed with --hard-frames";
  }
  EXPECT_EQ(hard_images, 5u);
  EXPECT_EQ(fa.size() + 5 /*images*/ + 5 /*depth*/ + 5 /*text files*/, fb.size());
  ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(b.str() + "/query_hard", true, &ds).ok());
  EXPECT_EQ(ds.images.size(), 5u);
  EXPECT_EQ(ds.accelerometer.size(), 5u);
  const std::string details = ReadAll(fs::path(b.str()) / "query_hard/query_details.txt");
  for (const char* kind : {"blur", "dark", "wall", "floor", "shutter"})
    EXPECT_NE(details.find(std::string(", ") + kind + ","), std::string::npos) << kind;
}

}  // namespace
