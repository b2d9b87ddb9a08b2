// Gravity, vanishing points, yaw from vanishing points and translation with a
// known rotation (geometry/gravity.h, vanishing.h, yaw_from_vp.h,
// translation_known_rotation.h) against exact synthetic ground truth: rendered
// Manhattan rooms for the LSD-based detector, random scenes with fixed seeds
// for the solvers. A last case runs the detector on the shared real datasets
// (skipped where absent) and prints the yaw error it would give.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <random>
#include <string>
#include <vector>

#include "common/pose.h"
#include "geometry/absolute_pose.h"
#include "geometry/gravity.h"
#include "geometry/translation_known_rotation.h"
#include "geometry/vanishing.h"
#include "geometry/yaw_from_vp.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "support/test_util.h"

namespace {

using vloc::testing_util::RandomPose;
using vloc::testing_util::RandomRotation;
using vloc::testing_util::RandomUnit;

using vloc::Camera;
using vloc::Pose;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// Camera-from-levelled rotation built with Eigen, independently of gravity.cc:
// roll about the optical axis z, pitch about x (gravity.h's convention).
Eigen::Matrix3d CameraFromLevel(double pitch, double roll) {
  return AxisRotation(Eigen::Vector3d::UnitZ(), roll) * AxisRotation(Eigen::Vector3d::UnitX(), pitch);
}

// Angle between two lines (directions up to sign), degrees.
double LineAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::abs(a.normalized().dot(b.normalized()));
  return std::acos(std::min(1.0, c)) / kDeg;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

double YawDiffDeg(double a, double b) { return std::abs(vloc::WrapAngle(a - b)) / kDeg; }

// g rotated by `angle` about a random axis perpendicular to it.
Eigen::Vector3d PerturbDirection(const Eigen::Vector3d& g, double angle, std::mt19937_64& rng) {
  Eigen::Vector3d axis = g.cross(RandomUnit(rng));
  return (AxisRotation(axis, angle) * g).normalized();
}

// ---------------------------------------------------------------------------
// Gravity, pitch and roll.

TEST(Gravity, PitchRollOfKnownTilts) {
  // Upright camera looking at the horizon.
  vloc::PitchRoll pr = vloc::PitchRollFromGravity(Eigen::Vector3d(0, 1, 0));
  EXPECT_NEAR(pr.pitch, 0.0, 1e-15);
  EXPECT_NEAR(pr.roll, 0.0, 1e-15);
  // Looking 30 deg down: gravity gains a forward (+z) component.
  pr = vloc::PitchRollFromGravity(Eigen::Vector3d(0, std::cos(30 * kDeg), std::sin(30 * kDeg)));
  EXPECT_NEAR(pr.pitch / kDeg, 30.0, 1e-12);
  EXPECT_NEAR(pr.roll, 0.0, 1e-12);
  // Right side raised by 20 deg: gravity leans to the camera's -x.
  pr = vloc::PitchRollFromGravity(Eigen::Vector3d(-std::sin(20 * kDeg), std::cos(20 * kDeg), 0));
  EXPECT_NEAR(pr.pitch, 0.0, 1e-12);
  EXPECT_NEAR(pr.roll / kDeg, 20.0, 1e-12);
  // Accelerometer of an upright phone reads about (0, -9.81, 0).
  pr = vloc::PitchRollFromAccelerometer(Eigen::Vector3d(0, -9.81, 0));
  EXPECT_NEAR(pr.pitch, 0.0, 1e-15);
  EXPECT_NEAR(pr.roll, 0.0, 1e-15);
  EXPECT_NEAR((vloc::GravityFromAccelerometer(Eigen::Vector3d(0.3, -9.7, 1.1)) -
               Eigen::Vector3d(-0.3, 9.7, -1.1).normalized())
                  .norm(),
              0.0, 1e-15);
}

TEST(Gravity, PitchRollRoundTripAndTilt) {
  const double pitches[] = {-80, -35, -5, 0, 3, 12, 45, 85};
  const double rolls[] = {-170, -60, -8, 0, 4, 30, 90, 179};
  for (double p : pitches) {
    for (double r : rolls) {
      const Eigen::Matrix3d C = CameraFromLevel(p * kDeg, r * kDeg);
      const Eigen::Vector3d g_cam = C * Eigen::Vector3d::UnitY();
      EXPECT_NEAR((vloc::GravityFromPitchRoll(p * kDeg, r * kDeg) - g_cam).norm(), 0.0, 1e-14);
      // The accelerometer (specific force, any magnitude) gives the same.
      const vloc::PitchRoll pr = vloc::PitchRollFromAccelerometer(-9.81 * g_cam);
      EXPECT_NEAR(pr.pitch / kDeg, p, 1e-9) << p << " " << r;
      EXPECT_NEAR(pr.roll / kDeg, r, 1e-9) << p << " " << r;
      // R_tilt levels: gravity to +y, and it is C^T.
      const Eigen::Matrix3d T = vloc::TiltRotationFromGravity(g_cam);
      EXPECT_NEAR((T * g_cam - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
      EXPECT_NEAR((T - C.transpose()).norm(), 0.0, 1e-9);
      // The levelled z axis is the heading: horizontal, and the optical axis
      // lies in the levelled y-z plane, below the horizon for pitch > 0.
      const Eigen::Vector3d axis_l = T * Eigen::Vector3d::UnitZ();
      EXPECT_NEAR(axis_l.x(), 0.0, 1e-12);
      EXPECT_NEAR(axis_l.y(), std::sin(p * kDeg), 1e-12);
    }
  }
  // Straight down: a valid tilt with roll 0.
  const Eigen::Matrix3d T = vloc::TiltRotationFromGravity(Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR((T * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(vloc::PitchRollFromGravity(Eigen::Vector3d(0, 0, 1)).roll, 0.0, 0.0);
}

TEST(Gravity, RotationFromGravityAndYawRoundTrips) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> yaw_dist(-kPi, kPi);
  const Eigen::Vector3d worlds[] = {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1),
                                    Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0),
                                    RandomUnit(rng)};
  for (const Eigen::Vector3d& g_world : worlds) {
    const Eigen::Vector3d f0 = vloc::WorldYawReference(g_world);
    EXPECT_NEAR(f0.dot(g_world), 0.0, 1e-14);
    for (int trial = 0; trial < 200; ++trial) {
      // R -> yaw -> R.
      const Eigen::Matrix3d R = RandomRotation(rng);
      const Eigen::Vector3d g_cam = R * g_world;
      const double yaw = vloc::YawOf(R, g_world);
      const Eigen::Matrix3d R2 = vloc::RotationFromGravityAndYaw(g_cam, g_world, yaw);
      EXPECT_NEAR((R2 - R).norm(), 0.0, 1e-9);
      // yaw -> R -> yaw, and R maps gravity to gravity.
      const double yaw_in = yaw_dist(rng);
      const Eigen::Matrix3d R3 = vloc::RotationFromGravityAndYaw(g_cam, g_world, yaw_in);
      EXPECT_NEAR((R3 * g_world - g_cam).norm(), 0.0, 1e-12);
      EXPECT_NEAR((R3 * R3.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
      EXPECT_NEAR(R3.determinant(), 1.0, 1e-12);
      EXPECT_LT(YawDiffDeg(vloc::YawOf(R3, g_world), yaw_in), 1e-9);
      // Meaning: the camera's heading in the world has azimuth yaw from f0
      // (right-handed about the down axis). Skip near-vertical optical axes.
      const Eigen::Vector3d axis_w = R3.transpose() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d heading = axis_w - axis_w.dot(g_world) * g_world;
      if (heading.norm() > 0.2) {
        EXPECT_LT(YawDiffDeg(vloc::WorldAzimuth(heading, g_world), yaw_in), 1e-8);
        EXPECT_NEAR((vloc::WorldDirectionFromAzimuth(yaw_in, g_world) - heading.normalized()).norm(),
                    0.0, 1e-9);
      }
    }
  }
  // A concrete case: y-down world, f0 = +x and g x f0 = -z, so +z has azimuth
  // -90 deg; the identity camera (upright, heading +z) has yaw -90 deg.
  const Eigen::Vector3d g(0, 1, 0);
  EXPECT_NEAR(vloc::YawOf(Eigen::Matrix3d::Identity(), g) / kDeg, -90.0, 1e-12);
  EXPECT_NEAR(vloc::WorldAzimuth(Eigen::Vector3d(0, 0, 1), g) / kDeg, -90.0, 1e-12);
  EXPECT_NEAR(vloc::WorldAzimuth(Eigen::Vector3d(0, 0, -1), g) / kDeg, 90.0, 1e-12);
}

// ---------------------------------------------------------------------------
// Rendered Manhattan room.

struct Quad {
  Eigen::Vector3d corners[4];
  int grey;
};

// Room coordinates = world coordinates, +y down: floor at y = +1.4, ceiling at
// y = -1.6, walls at x = -6, +6 and z = -6, +8. Walls carry a grid of
// posters, the floor a checkerboard of 1 m tiles.
std::vector<Quad> ManhattanRoom() {
  std::vector<Quad> quads;
  const double x0 = -6, x1 = 6, y0 = -1.6, y1 = 1.4, z0 = -6, z1 = 8;
  auto add = [&](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c, Eigen::Vector3d d,
                 int grey) { quads.push_back({{a, b, c, d}, grey}); };
  // Surfaces.
  add({x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, 150);  // far wall z = z1
  add({x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}, 150);  // back wall
  add({x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}, 120);  // left wall x = x0
  add({x1, y0, z0}, {x1, y0, z1}, {x1, y1, z1}, {x1, y1, z0}, 175);  // right wall
  add({x0, y1, z0}, {x1, y1, z0}, {x1, y1, z1}, {x0, y1, z1}, 80);   // floor
  add({x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}, 215);  // ceiling
  // Floor tiles.
  for (int i = 0; i < 12; ++i) {
    for (int k = 0; k < 14; ++k) {
      if ((i + k) % 2) continue;
      const double xa = x0 + i, za = z0 + k;
      add({xa, y1, za}, {xa + 1, y1, za}, {xa + 1, y1, za + 1}, {xa, y1, za + 1}, 50);
    }
  }
  // Posters: 0.7 m x 0.5 m, every metre along each wall, three rows.
  int grey = 0;
  auto next_grey = [&]() {
    static const int kGreys[] = {30, 235, 70, 200, 100, 20, 250, 60};
    return kGreys[grey++ % 8];
  };
  for (int j = 0; j < 3; ++j) {
    const double ya = -1.3 + 0.85 * j, yb = ya + 0.5;
    for (double xa = x0 + 0.4; xa + 0.7 < x1; xa += 1.0) {  // far and back walls (x varies)
      const double xb = xa + 0.7;
      add({xa, ya, z1 - 1e-3}, {xb, ya, z1 - 1e-3}, {xb, yb, z1 - 1e-3}, {xa, yb, z1 - 1e-3},
          next_grey());
      add({xa, ya, z0 + 1e-3}, {xb, ya, z0 + 1e-3}, {xb, yb, z0 + 1e-3}, {xa, yb, z0 + 1e-3},
          next_grey());
    }
    for (double za = z0 + 0.4; za + 0.7 < z1; za += 1.0) {  // side walls (z varies)
      const double zb = za + 0.7;
      add({x0 + 1e-3, ya, za}, {x0 + 1e-3, ya, zb}, {x0 + 1e-3, yb, zb}, {x0 + 1e-3, yb, za},
          next_grey());
      add({x1 - 1e-3, ya, za}, {x1 - 1e-3, ya, zb}, {x1 - 1e-3, yb, zb}, {x1 - 1e-3, yb, za},
          next_grey());
    }
  }
  return quads;
}

// Renders the quads in order (painter's: surfaces, then what lies on them) with
// anti-aliased sub-pixel filling, after clipping each against the near plane.
cv::Mat Render(const std::vector<Quad>& quads, const Pose& pose, const Camera& K, int width,
               int height, uint64_t noise_seed) {
  cv::Mat img(height, width, CV_8UC1, cv::Scalar(128));
  constexpr int kShift = 4;
  const double near = 0.05;
  for (const Quad& q : quads) {
    std::vector<Eigen::Vector3d> poly;
    for (const Eigen::Vector3d& c : q.corners) poly.push_back(pose.Transform(c));
    // Sutherland-Hodgman against z >= near.
    std::vector<Eigen::Vector3d> clipped;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector3d& a = poly[i];
      const Eigen::Vector3d& b = poly[(i + 1) % poly.size()];
      const bool ain = a.z() >= near, bin = b.z() >= near;
      if (ain) clipped.push_back(a);
      if (ain != bin) {
        const double s = (near - a.z()) / (b.z() - a.z());
        clipped.push_back(a + s * (b - a));
      }
    }
    if (clipped.size() < 3) continue;
    std::vector<cv::Point> pts;
    bool ok = true;
    for (const Eigen::Vector3d& X : clipped) {
      const Eigen::Vector2d p = K.Project(X);
      // Keep coordinates in a range fillConvexPoly handles (it clips itself).
      if (std::abs(p.x()) > 1e5 || std::abs(p.y()) > 1e5) ok = false;
      pts.emplace_back(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                       static_cast<int>(std::lround(p.y() * (1 << kShift))));
    }
    if (!ok) continue;
    cv::fillConvexPoly(img, pts, cv::Scalar(q.grey), cv::LINE_AA, kShift);
  }
  // Mild sensor noise, fixed seed.
  cv::Mat noise(height, width, CV_16SC1);
  cv::RNG rng(noise_seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat out;
  img.convertTo(out, CV_16SC1);
  out += noise;
  out.convertTo(img, CV_8UC1);
  return img;
}

// World-to-camera pose from camera centre and tilt/yaw, built with Eigen
// (independently of gravity.cc): for the y-down world, heading angle `psi`
// measured from +x as gravity.h defines yaw.
Pose CameraPose(const Eigen::Vector3d& centre, double yaw, double pitch, double roll) {
  // Levelled frame axes in world: forward h = cos(yaw) x + sin(yaw) (y cross x)
  // = cos(yaw) x - sin(yaw) z; down = y; right = down x forward.
  const Eigen::Vector3d down(0, 1, 0);
  const Eigen::Vector3d fwd = std::cos(yaw) * Eigen::Vector3d::UnitX() +
                              std::sin(yaw) * down.cross(Eigen::Vector3d::UnitX());
  const Eigen::Vector3d right = down.cross(fwd);
  Eigen::Matrix3d level_from_world;
  level_from_world.row(0) = right.transpose();
  level_from_world.row(1) = down.transpose();
  level_from_world.row(2) = fwd.transpose();
  Pose p;
  p.R = CameraFromLevel(pitch, roll) * level_from_world;
  p.t = -p.R * centre;
  return p;
}

const Camera kRenderK{500.0, 500.0, 319.5, 239.5};

// Checks that the two strongest horizontal directions are the room's x and z
// axes in the camera, within tol_deg.
void ExpectRoomAxes(const vloc::VanishingPoints& vps, const Eigen::Matrix3d& R, double tol_deg,
                    const std::string& what) {
  ASSERT_GE(vps.horizontal.size(), 2u) << what;
  const Eigen::Vector3d ex = R * Eigen::Vector3d::UnitX(), ez = R * Eigen::Vector3d::UnitZ();
  double ax[2], az[2];
  for (int k = 0; k < 2; ++k) {
    ax[k] = LineAngleDeg(vps.horizontal[k].direction, ex);
    az[k] = LineAngleDeg(vps.horizontal[k].direction, ez);
  }
  const double err = std::min(std::max(ax[0], az[1]), std::max(az[0], ax[1]));
  std::printf("  %s: horizontal errors %.3f / %.3f deg (x) %.3f / %.3f deg (z), "
              "vertical %.3f deg from gravity, manhattan error %.3f deg, %zu dirs, "
              "support %d + %d segments\n",
              what.c_str(), ax[0], ax[1], az[0], az[1], vps.vertical.angle_to_gravity_deg,
              vps.manhattan_error_deg, vps.horizontal.size(), vps.horizontal[0].num_segments,
              vps.horizontal[1].num_segments);
  EXPECT_LT(err, tol_deg) << what;
  for (const auto& h : vps.horizontal) {
    EXPECT_NEAR(h.direction.norm(), 1.0, 1e-12);
    EXPECT_GT(h.azimuth, -0.5 * kPi);
    EXPECT_LE(h.azimuth, 0.5 * kPi);
  }
}

struct RenderCase {
  Eigen::Vector3d centre;
  double yaw_deg, pitch_deg, roll_deg;
};

const RenderCase kRenderCases[] = {
    {{0.3, 0.0, -1.0}, 25, 8, -6},
    {{-1.0, -0.3, 0.5}, -130, -5, 9},
    {{1.5, 0.2, 2.0}, 70, 12, 4},
    {{0.0, 0.1, -2.5}, -20, 3, -10},
};

TEST(Vanishing, RecoversRoomAxesFromRenderedImages) {
  const std::vector<Quad> room = ManhattanRoom();
  const Eigen::Vector3d g_world(0, 1, 0);
  int idx = 0;
  for (const RenderCase& rc : kRenderCases) {
    const Pose pose =
        CameraPose(rc.centre, rc.yaw_deg * kDeg, rc.pitch_deg * kDeg, rc.roll_deg * kDeg);
    const Eigen::Vector3d g_cam = pose.R * g_world;
    // The tilt is what it says.
    const vloc::PitchRoll pr = vloc::PitchRollFromGravity(g_cam);
    EXPECT_NEAR(pr.pitch / kDeg, rc.pitch_deg, 1e-9);
    EXPECT_NEAR(pr.roll / kDeg, rc.roll_deg, 1e-9);
    EXPECT_NEAR(vloc::YawOf(pose.R, g_world) / kDeg, rc.yaw_deg, 1e-9);

    const cv::Mat img = Render(room, pose, kRenderK, 640, 480, 100 + idx);
    std::vector<vloc::LineSegment> segments;
    const vloc::VanishingPoints vps =
        vloc::DetectVanishingPoints(img, kRenderK, g_cam, {}, {}, &segments);
    EXPECT_GT(segments.size(), 30u);
    ExpectRoomAxes(vps, pose.R, 1.0, "view " + std::to_string(idx));
    EXPECT_TRUE(vps.manhattan);
    EXPECT_LT(vps.manhattan_error_deg, 1.5);
    // The vertical vanishing point agrees with gravity.
    EXPECT_GT(vps.vertical.num_segments, 5);
    EXPECT_TRUE(vps.vertical.refined);
    EXPECT_LT(vps.vertical.angle_to_gravity_deg, 1.0);
    EXPECT_LT(AngleDeg(vps.vertical.direction, g_cam), 1.0);
    // The vertical VP in pixels is K g (homogeneous).
    const Eigen::Vector3d vp_g(kRenderK.fx * g_cam.x() + kRenderK.cx * g_cam.z(),
                               kRenderK.fy * g_cam.y() + kRenderK.cy * g_cam.z(), g_cam.z());
    EXPECT_LT(LineAngleDeg(vps.vertical.vp, vp_g), 1.0);

    // Strictly gravity-constrained (no refined vertical): the same here.
    vloc::VanishingOptions constrained;
    constrained.use_refined_vertical = false;
    const vloc::VanishingPoints strict =
        vloc::EstimateVanishingPoints(segments, kRenderK, g_cam, constrained);
    ExpectRoomAxes(strict, pose.R, 1.0, "view " + std::to_string(idx) + " (constrained to g)");
    EXPECT_NEAR(strict.down.dot(g_cam), 1.0, 1e-12);

    // A 1 deg wrong gravity: the refined vertical absorbs it (default); held
    // to the wrong gravity, the votes spread by up to cot(beta) x 1 deg.
    std::mt19937_64 rng(11 + idx);
    const Eigen::Vector3d g_noisy = PerturbDirection(g_cam, 1.0 * kDeg, rng);
    const vloc::VanishingPoints noisy = vloc::EstimateVanishingPoints(segments, kRenderK, g_noisy);
    EXPECT_LT(AngleDeg(noisy.down, g_cam), 0.3);
    ExpectRoomAxes(noisy, pose.R, 1.0, "view " + std::to_string(idx) + " (1 deg gravity error)");
    const vloc::VanishingPoints noisy_strict =
        vloc::EstimateVanishingPoints(segments, kRenderK, g_noisy, constrained);
    ExpectRoomAxes(noisy_strict, pose.R, 3.0,
                   "view " + std::to_string(idx) + " (1 deg gravity error, constrained to it)");
    ++idx;
  }
}

TEST(Vanishing, PortraitPhoneRolled90Degrees) {
  // A phone held in portrait: the camera is rolled by about 90 deg, the image
  // is 480 x 640 and gravity points along the camera's -x.
  const std::vector<Quad> room = ManhattanRoom();
  const Camera K{500.0, 500.0, 239.5, 319.5};
  const double rolls[] = {88.0, -93.0};
  for (double roll : rolls) {
    const Pose pose = CameraPose({-0.5, -0.2, 1.5}, 160 * kDeg, 6 * kDeg, roll * kDeg);
    const Eigen::Vector3d g_cam = pose.R * Eigen::Vector3d(0, 1, 0);
    const cv::Mat img = Render(room, pose, K, 480, 640, 9);
    const vloc::VanishingPoints vps = vloc::DetectVanishingPoints(img, K, g_cam);
    ExpectRoomAxes(vps, pose.R, 1.0, "portrait, roll " + std::to_string(int(roll)));
    EXPECT_LT(vps.vertical.angle_to_gravity_deg, 1.0);
    EXPECT_NEAR(vloc::PitchRollFromGravity(g_cam).roll / kDeg, roll, 1e-9);
  }
}

TEST(Vanishing, DetectorReturnsSegmentsInInputPixels) {
  // A filled rectangle: its edges, found on a 2x downscaled copy, come back in
  // the full image's pixels (edge between pixels 199 and 200 is x = 199.5).
  cv::Mat img(960, 1280, CV_8UC1, cv::Scalar(40));
  cv::rectangle(img, cv::Point(200, 300), cv::Point(999, 699), cv::Scalar(210), cv::FILLED);
  vloc::LineDetectionOptions opts;
  opts.max_image_side = 640;
  const std::vector<vloc::LineSegment> segs = vloc::DetectLineSegments(img, opts);
  ASSERT_GE(segs.size(), 4u);
  int vertical_left = 0;
  for (const auto& s : segs) {
    if (std::abs(s.p1.x() - s.p2.x()) < 1.0 && s.p1.x() < 600) {
      EXPECT_NEAR(0.5 * (s.p1.x() + s.p2.x()), 199.5, 1.0);
      EXPECT_GT(s.Length(), 300.0);
      ++vertical_left;
    }
  }
  EXPECT_GE(vertical_left, 1);
  // Colour input works the same.
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(vloc::DetectLineSegments(bgr, opts).size(), segs.size());
  EXPECT_TRUE(vloc::DetectLineSegments(cv::Mat(), opts).empty());
}

TEST(Vanishing, TimingOn640x480) {
  const std::vector<Quad> room = ManhattanRoom();
  const RenderCase& rc = kRenderCases[0];
  const Pose pose =
      CameraPose(rc.centre, rc.yaw_deg * kDeg, rc.pitch_deg * kDeg, rc.roll_deg * kDeg);
  const Eigen::Vector3d g_cam = pose.R * Eigen::Vector3d(0, 1, 0);
  const cv::Mat img = Render(room, pose, kRenderK, 640, 480, 7);
  const int reps = 10;
  std::vector<vloc::LineSegment> segs;
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) segs = vloc::DetectLineSegments(img);
  auto t1 = std::chrono::steady_clock::now();
  vloc::VanishingPoints vps;
  for (int i = 0; i < reps; ++i) vps = vloc::EstimateVanishingPoints(segs, kRenderK, g_cam);
  auto t2 = std::chrono::steady_clock::now();
  const double lsd_ms = std::chrono::duration<double, std::milli>(t1 - t0).count() / reps;
  const double vp_ms = std::chrono::duration<double, std::milli>(t2 - t1).count() / reps;
  std::printf("  640x480 rendered room: LSD %.2f ms (%zu segments), VP estimation %.3f ms, "
              "total %.2f ms per image (mean of %d)\n",
              lsd_ms, segs.size(), vp_ms, lsd_ms + vp_ms, reps);
  EXPECT_GE(vps.horizontal.size(), 2u);
}

TEST(Vanishing, DominantWorldDirectionsFromDatabaseViews) {
  const std::vector<Quad> room = ManhattanRoom();
  const Eigen::Vector3d g_world(0, 1, 0);
  std::vector<vloc::WeightedDirection> all;
  int idx = 0;
  for (const RenderCase& rc : kRenderCases) {
    const Pose pose =
        CameraPose(rc.centre, rc.yaw_deg * kDeg, rc.pitch_deg * kDeg, rc.roll_deg * kDeg);
    const cv::Mat img = Render(room, pose, kRenderK, 640, 480, 200 + idx++);
    const auto dirs = vloc::DetectWorldHorizontalDirections(img, kRenderK, pose.R, g_world);
    for (const auto& d : dirs) EXPECT_NEAR(d.direction.dot(g_world), 0.0, 1e-9);
    all.insert(all.end(), dirs.begin(), dirs.end());
  }
  const vloc::DominantDirections dom = vloc::DominantWorldDirections(all, g_world);
  ASSERT_GE(dom.directions.size(), 2u);
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX(), ez = Eigen::Vector3d::UnitZ();
  const double e0 = std::min(LineAngleDeg(dom.directions[0].direction, ex),
                             LineAngleDeg(dom.directions[0].direction, ez));
  const double e1 = std::min(LineAngleDeg(dom.directions[1].direction, ex),
                             LineAngleDeg(dom.directions[1].direction, ez));
  EXPECT_LT(e0, 0.5);
  EXPECT_LT(e1, 0.5);
  EXPECT_LT(LineAngleDeg(dom.directions[0].direction, dom.directions[1].direction), 90.01);
  EXPECT_GT(LineAngleDeg(dom.directions[0].direction, dom.directions[1].direction), 89.0);
  EXPECT_TRUE(dom.manhattan);
  // The folded Manhattan frame: f0 = +x has azimuth 0, so the axes are at ~0 / 90.
  EXPECT_LT(std::min(dom.manhattan_azimuth, 0.5 * kPi - dom.manhattan_azimuth) / kDeg, 0.5);
  EXPECT_GT(dom.manhattan_support, 0.8);
  for (double a : dom.azimuths) {
    EXPECT_GE(a, 0.0);
    EXPECT_LT(a, kPi);
  }
  std::printf("  dominant world directions: %zu, errors %.3f / %.3f deg, manhattan support %.2f\n",
              dom.directions.size(), e0, e1, dom.manhattan_support);

  // Pure bookkeeping: directions at 10 and 100 deg (and their opposites) with
  // a weak stray one.
  std::vector<vloc::WeightedDirection> synth;
  auto add = [&](double deg, double w) {
    synth.push_back({vloc::WorldDirectionFromAzimuth(deg * kDeg, g_world), w});
  };
  add(10.2, 3);
  add(9.8, 3);
  add(190.0, 2);
  add(100.1, 4);
  add(-80.1, 1);
  add(47, 0.2);
  const vloc::DominantDirections d2 = vloc::DominantWorldDirections(synth, g_world);
  ASSERT_EQ(d2.directions.size(), 2u);
  EXPECT_NEAR(d2.azimuths[0] / kDeg, 10.0, 0.1);
  EXPECT_NEAR(d2.azimuths[1] / kDeg, 100.0, 0.1);
  EXPECT_NEAR(d2.directions[0].weight, 8.0, 1e-9);
  EXPECT_NEAR(d2.manhattan_error_deg, 0.0, 0.2);
}

// ---------------------------------------------------------------------------
// Yaw from vanishing points.

TEST(YawFromVp, CandidatesContainTrueYawWithNoisyGravity) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> yaw_dist(-kPi, kPi), tilt(-15 * kDeg, 15 * kDeg);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d worlds[] = {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)};
  for (const Eigen::Vector3d& g_world : worlds) {
    // The building's axes at azimuth 17 deg and 107 deg.
    const std::vector<vloc::WeightedDirection> world = {
        {vloc::WorldDirectionFromAzimuth(17 * kDeg, g_world), 2.0},
        {vloc::WorldDirectionFromAzimuth(107 * kDeg, g_world), 1.0}};
    for (int trial = 0; trial < 200; ++trial) {
      const double yaw = yaw_dist(rng);
      const Eigen::Vector3d g_true = vloc::GravityFromPitchRoll(tilt(rng), tilt(rng));
      const Eigen::Matrix3d R = vloc::RotationFromGravityAndYaw(g_true, g_world, yaw);
      // Query directions: the building axes seen by the camera, with random
      // signs and 0.2 deg of direction noise; gravity off by 1 deg.
      std::vector<vloc::WeightedDirection> query;
      for (const auto& w : world) {
        Eigen::Vector3d d = R * w.direction;
        d = PerturbDirection(d, 0.2 * kDeg, rng);
        if (n01(rng) < 0) d = -d;
        query.push_back({d, 100.0 + 50.0 * (trial % 3)});
      }
      if (trial % 4 == 0) query.pop_back();  // sometimes one direction only
      const Eigen::Vector3d g_meas = PerturbDirection(g_true, 1.0 * kDeg, rng);
      const auto cands = vloc::YawCandidatesFromVanishingPoints(g_meas, query, world, g_world);
      ASSERT_FALSE(cands.empty());
      double best = 1e9;
      for (const auto& c : cands) {
        best = std::min(best, YawDiffDeg(c.yaw, yaw));
        EXPECT_LT(YawDiffDeg(vloc::YawOf(c.R, g_world), c.yaw), 1e-9);
        EXPECT_NEAR((c.R * g_world - g_meas).norm(), 0.0, 1e-12);
      }
      EXPECT_LT(best, 1.0) << "trial " << trial;
      // Manhattan: four yaws, 90 deg apart.
      EXPECT_EQ(cands.size(), 4u) << "trial " << trial;
      if (query.size() == 2) {
        // Both query axes explain every candidate.
        for (const auto& c : cands) EXPECT_EQ(c.num_pairs, 2);
      }
    }
    // Without the Manhattan assumption: a direction fixes yaw up to 180 deg.
    const double yaw = 0.7;
    const Eigen::Vector3d g_cam = vloc::GravityFromPitchRoll(0.1, -0.05);
    const Eigen::Matrix3d R = vloc::RotationFromGravityAndYaw(g_cam, g_world, yaw);
    vloc::YawFromVpOptions opts;
    opts.manhattan = false;
    const auto cands = vloc::YawCandidatesFromVanishingPoints(
        g_cam, {{R * world[0].direction, 1.0}}, {world[0]}, g_world, opts);
    ASSERT_EQ(cands.size(), 2u);
    EXPECT_LT(std::min(YawDiffDeg(cands[0].yaw, yaw), YawDiffDeg(cands[1].yaw, yaw)), 1e-9);
    EXPECT_NEAR(YawDiffDeg(cands[0].yaw, cands[1].yaw), 180.0, 1e-9);
  }
}

TEST(YawFromVp, RenderedQueryAgainstRenderedMap) {
  // End to end on rendered images: database views give the world directions,
  // a query view with 1 deg of gravity error gives candidates, one of which is
  // the true yaw.
  const std::vector<Quad> room = ManhattanRoom();
  const Eigen::Vector3d g_world(0, 1, 0);
  std::vector<vloc::WeightedDirection> all;
  for (int i = 0; i < 3; ++i) {
    const RenderCase& rc = kRenderCases[i];
    const Pose pose =
        CameraPose(rc.centre, rc.yaw_deg * kDeg, rc.pitch_deg * kDeg, rc.roll_deg * kDeg);
    const cv::Mat img = Render(room, pose, kRenderK, 640, 480, 300 + i);
    const auto dirs = vloc::DetectWorldHorizontalDirections(img, kRenderK, pose.R, g_world);
    all.insert(all.end(), dirs.begin(), dirs.end());
  }
  const vloc::DominantDirections world = vloc::DominantWorldDirections(all, g_world);
  std::mt19937_64 rng(5);
  const RenderCase queries[] = {{{0.5, -0.1, 1.0}, 140, 6, 7}, {{-2.0, 0.2, 3.0}, -75, 10, -4}};
  for (const RenderCase& rc : queries) {
    const Pose pose =
        CameraPose(rc.centre, rc.yaw_deg * kDeg, rc.pitch_deg * kDeg, rc.roll_deg * kDeg);
    const cv::Mat img = Render(room, pose, kRenderK, 640, 480, 400);
    const Eigen::Vector3d g_meas = PerturbDirection(pose.R * g_world, 1.0 * kDeg, rng);
    const vloc::VanishingPoints vps = vloc::DetectVanishingPoints(img, kRenderK, g_meas);
    const auto cands = vloc::YawCandidatesFromVanishingPoints(g_meas, vps, world, g_world);
    double best = 1e9;
    for (const auto& c : cands) best = std::min(best, YawDiffDeg(c.yaw, rc.yaw_deg * kDeg));
    std::printf("  rendered query yaw %.0f deg: %zu candidates, best error %.3f deg\n",
                rc.yaw_deg, cands.size(), best);
    EXPECT_LT(best, 1.0);
  }
}

// ---------------------------------------------------------------------------
// Translation with known rotation.

// A camera-frame point in the frustum |x/z|, |y/z| <= half_tan, z in [zmin, zmax].
Eigen::Vector3d RandomPointInView(std::mt19937_64& rng, double half_tan, double zmin,
                                  double zmax) {
  std::uniform_real_distribution<double> uv(-half_tan, half_tan);
  std::uniform_real_distribution<double> depth(zmin, zmax);
  const double z = depth(rng);
  return Eigen::Vector3d(uv(rng) * z, uv(rng) * z, z);
}

TEST(TranslationKnownRotation, MinimalSolversAreExact) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 500; ++trial) {
    const Pose gt = RandomPose(rng);
    Eigen::Vector3d f[2], X[2];
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d Xc = RandomPointInView(rng, 0.6, 1.0, 20.0);
      f[k] = Xc.normalized();
      X[k] = gt.Inverse().Transform(Xc);
    }
    Eigen::Vector3d t;
    ASSERT_TRUE(vloc::TranslationFrom2Points(f, X, gt.R, &t));
    EXPECT_LT((t - gt.t).norm(), 1e-9 * (1 + gt.t.norm())) << trial;
    // One point with its z-depth; the bearing's length does not matter.
    const Eigen::Vector3d Xc = gt.Transform(X[0]);
    ASSERT_TRUE(vloc::TranslationFrom1Point(3.7 * f[0], X[0], gt.R, Xc.z(), &t));
    EXPECT_LT((t - gt.t).norm(), 1e-10 * (1 + gt.t.norm()));
  }
  // Degenerate: the same ray twice.
  const Eigen::Vector3d f[2] = {Eigen::Vector3d(0.1, 0.2, 1).normalized(),
                                Eigen::Vector3d(0.1, 0.2, 1).normalized()};
  const Eigen::Vector3d X[2] = {Eigen::Vector3d(0.1, 0.2, 1), Eigen::Vector3d(0.2, 0.4, 2)};
  Eigen::Vector3d t;
  EXPECT_FALSE(vloc::TranslationFrom2Points(f, X, Eigen::Matrix3d::Identity(), &t));
  EXPECT_FALSE(vloc::TranslationFrom1Point(f[0], X[0], Eigen::Matrix3d::Identity(), -1.0, &t));
}

struct MatchSet {
  Pose gt;
  std::vector<Eigen::Vector2d> px;
  std::vector<Eigen::Vector3d> X;
  std::vector<char> inlier;
};

MatchSet MakeMatches(std::mt19937_64& rng, const Camera& K, int n, double outlier_ratio,
                     double noise_px) {
  MatchSet m;
  m.gt = RandomPose(rng);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u01(0.0, 1.0), ux(0, 640), uy(0, 480);
  const int outliers = static_cast<int>(std::lround(n * outlier_ratio));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d Xc = RandomPointInView(rng, 0.6, 2.0, 15.0);
    m.X.push_back(m.gt.Inverse().Transform(Xc));
    if (i < outliers) {
      m.px.emplace_back(ux(rng), uy(rng));
      m.inlier.push_back(0);
    } else {
      m.px.push_back(K.Project(Xc) + Eigen::Vector2d(noise(rng), noise(rng)));
      m.inlier.push_back(1);
    }
  }
  return m;
}

TEST(TranslationKnownRotation, RansacWith40PercentOutliers) {
  const Camera K{500, 500, 320, 240};
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 30; ++trial) {
    const MatchSet m = MakeMatches(rng, K, 150, 0.4, 0.5);
    vloc::AbsolutePoseOptions opts;
    opts.seed = 1 + trial;
    Pose pose;
    vloc::AbsolutePoseStats stats;
    ASSERT_TRUE(vloc::EstimateTranslationKnownRotation(m.px, m.X, K, m.gt.R, opts, &pose, &stats));
    EXPECT_LT((pose.Centre() - m.gt.Centre()).norm(), 0.05) << trial;
    EXPECT_NEAR((pose.R - m.gt.R).norm(), 0.0, 0.0);
    int true_pos = 0, false_pos = 0;
    for (size_t i = 0; i < m.px.size(); ++i) {
      if (stats.inlier_mask[i]) (m.inlier[i] ? true_pos : false_pos)++;
    }
    EXPECT_GE(true_pos, 85);
    EXPECT_LE(false_pos, 3);
    EXPECT_EQ(stats.num_inliers, static_cast<uint32_t>(true_pos + false_pos));
    EXPECT_LT(stats.mean_reprojection_error_px, 1.0);
    EXPECT_GT(stats.iterations, 0u);
  }
  // Noise-free: exact.
  const MatchSet m = MakeMatches(rng, K, 60, 0.4, 0.0);
  Pose pose;
  vloc::AbsolutePoseStats stats;
  ASSERT_TRUE(vloc::EstimateTranslationKnownRotation(m.px, m.X, K, m.gt.R, {}, &pose, &stats));
  EXPECT_LT((pose.t - m.gt.t).norm(), 1e-6);
  EXPECT_EQ(stats.num_inliers, 36u);
}

TEST(TranslationKnownRotation, ConstrainedHomographyFromDatabaseDepth) {
  std::mt19937_64 rng(41);
  const Camera Kq{600, 600, 320, 240};   // query (e.g. a phone at 640x480)
  const Camera Kdb{450, 460, 310, 245};  // database camera
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0), ux(0, 640), uy(0, 480);
  for (int trial = 0; trial < 20; ++trial) {
    // Database camera anywhere; query 0.5-2 m away, rotated by up to ~20 deg.
    const Pose db = RandomPose(rng);
    Pose q;
    q.R = AxisRotation(RandomUnit(rng), 0.35 * u01(rng)) * db.R;
    const Eigen::Vector3d c_db = db.Centre();
    const Eigen::Vector3d c_q = c_db + (0.5 + 1.5 * u01(rng)) * RandomUnit(rng);
    q.t = -q.R * c_q;

    const bool noise_free = trial == 0;
    const double px_noise = noise_free ? 0 : 0.5, depth_noise = noise_free ? 0 : 0.01;
    std::vector<Eigen::Vector2d> qpx, dbpx;
    std::vector<double> depth;
    std::vector<char> is_inlier;
    while (qpx.size() < 120) {
      // A point 3-12 m in front of the database camera, visible in the query.
      const Eigen::Vector3d Xdb = RandomPointInView(rng, 0.6, 3.0, 12.0);
      const Eigen::Vector3d Xw = db.Inverse().Transform(Xdb);
      const Eigen::Vector3d Xq = q.Transform(Xw);
      if (Xq.z() < 1.0) continue;
      const Eigen::Vector2d pq = Kq.Project(Xq);
      if (pq.x() < 0 || pq.x() > 640 || pq.y() < 0 || pq.y() > 480) continue;
      dbpx.push_back(Kdb.Project(Xdb) + px_noise * Eigen::Vector2d(n01(rng), n01(rng)));
      depth.push_back(Xdb.z() * (1.0 + depth_noise * n01(rng)));
      const bool outlier = qpx.size() % 10 < 3;  // 30% wrong matches
      qpx.push_back(outlier ? Eigen::Vector2d(ux(rng), uy(rng))
                            : pq + px_noise * Eigen::Vector2d(n01(rng), n01(rng)));
      is_inlier.push_back(!outlier);
    }
    // A few matches without depth.
    depth[5] = 0.0;
    depth[6] = std::numeric_limits<double>::quiet_NaN();

    vloc::AbsolutePoseOptions opts;
    opts.seed = 100 + trial;
    Pose est;
    vloc::AbsolutePoseStats stats;
    ASSERT_TRUE(vloc::EstimateTranslationConstrainedHomography(qpx, dbpx, depth, Kq, Kdb, q.R, db,
                                                               opts, &est, &stats));
    const double err = (est.Centre() - q.Centre()).norm();
    if (noise_free) {
      EXPECT_LT(err, 1e-6);
    } else {
      EXPECT_LT(err, 0.05) << trial;  // 1% depth noise on 3-12 m scenes
    }
    EXPECT_EQ(stats.inlier_mask.size(), qpx.size());
    EXPECT_EQ(stats.inlier_mask[5], 0);
    EXPECT_EQ(stats.inlier_mask[6], 0);
    int true_pos = 0, false_pos = 0;
    for (size_t i = 0; i < qpx.size(); ++i) {
      if (stats.inlier_mask[i]) (is_inlier[i] ? true_pos : false_pos)++;
    }
    EXPECT_GE(true_pos, 65) << trial;
    EXPECT_LE(false_pos, 3) << trial;
  }
}

// ---------------------------------------------------------------------------
// Real images (read-only shared datasets): print what the detector gives.

void RunRealDataset(const std::string& name, const Eigen::Vector3d& g_world, int max_side) {
  const std::string root = std::string(VLOC_DATASETS_DIR) + "/" + name;
  vloc::ImageDataset mapping, query;
  if (!vloc::ReadKapture(root + "/mapping", true, &mapping).ok() ||
      !vloc::ReadKapture(root + "/query", true, &query).ok()) {
    std::printf("  %s: not found under %s, skipped\n", name.c_str(), VLOC_DATASETS_DIR);
    return;
  }
  vloc::LineDetectionOptions lopts;
  lopts.max_image_side = max_side;
  auto pinhole = [](const vloc::CameraIntrinsics& c) {
    return Camera{c.fx(), c.fy(), c.cx(), c.cy()};
  };
  // Map: world directions from every database image with its known pose.
  std::vector<vloc::WeightedDirection> all;
  for (const auto& im : mapping.images) {
    const cv::Mat img = vloc::ReadImagePixels(im.path, /*gray=*/true);
    if (img.empty()) continue;
    const auto dirs =
        vloc::DetectWorldHorizontalDirections(img, pinhole(im.camera), im.pose.R, g_world, lopts);
    all.insert(all.end(), dirs.begin(), dirs.end());
  }
  const vloc::DominantDirections world = vloc::DominantWorldDirections(all, g_world);
  std::printf("  %s: %zu mapping images -> %zu world directions:", name.c_str(),
              mapping.images.size(), world.directions.size());
  for (size_t k = 0; k < world.directions.size(); ++k) {
    std::printf(" %.2f deg (w %.0f)", world.azimuths[k] / kDeg, world.directions[k].weight);
  }
  std::printf("; manhattan error %.2f deg, folded frame %.2f deg (support %.2f)\n",
              world.manhattan_error_deg, world.manhattan_azimuth / kDeg, world.manhattan_support);

  std::vector<double> best_errs, rot_errs, best_errs_v, rot_errs_v;
  for (const auto& im : query.images) {
    const cv::Mat img = vloc::ReadImagePixels(im.path, /*gray=*/true);
    auto acc = query.accelerometer.find(im.timestamp);
    if (img.empty() || acc == query.accelerometer.end()) continue;
    const Camera K = pinhole(im.camera);
    const Eigen::Vector3d g_cam = vloc::GravityFromAccelerometer(acc->second);
    const Eigen::Vector3d g_true = im.pose.R * g_world;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<vloc::LineSegment> segs;
    const vloc::VanishingPoints vps = vloc::DetectVanishingPoints(img, K, g_cam, lopts, {}, &segs);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double yaw_true = vloc::YawOf(im.pose.R, g_world);
    const vloc::YawFromVpOptions yopts{world.manhattan, 2.0};
    // Candidates with the accelerometer's gravity, and with the refined
    // vertical as gravity; errors: yaw, and the whole rotation of the best.
    const auto cands = vloc::YawCandidatesFromVanishingPoints(g_cam, vps, world, g_world, yopts);
    const auto cands_v =
        vloc::YawCandidatesFromVanishingPoints(vps.down, vps, world, g_world, yopts);
    double best = 1e9, best_rot = 1e9, best_v = 1e9, best_rot_v = 1e9;
    int best_rank = -1;
    for (size_t k = 0; k < cands.size(); ++k) {
      const double e = YawDiffDeg(cands[k].yaw, yaw_true);
      if (e < best) {
        best = e;
        best_rank = static_cast<int>(k);
        Pose a, b;
        a.R = cands[k].R;
        b.R = im.pose.R;
        best_rot = vloc::RotationErrorDeg(a, b);
      }
    }
    for (const auto& c : cands_v) {
      const double e = YawDiffDeg(c.yaw, yaw_true);
      if (e < best_v) {
        best_v = e;
        Pose a, b;
        a.R = c.R;
        b.R = im.pose.R;
        best_rot_v = vloc::RotationErrorDeg(a, b);
      }
    }
    const double top = cands.empty() ? 1e9 : YawDiffDeg(cands[0].yaw, yaw_true);
    std::printf("    %s (%dx%d): gravity error %.2f deg, %zu segments, vertical VP %d segs "
                "(%.2f deg from g_acc, %.2f from true g), %zu horizontal:",
                im.name.c_str(), img.cols, img.rows, AngleDeg(g_cam, g_true), segs.size(),
                vps.vertical.num_segments, vps.vertical.angle_to_gravity_deg,
                AngleDeg(vps.vertical.direction, g_true), vps.horizontal.size());
    for (const auto& h : vps.horizontal) {
      // The same direction in the world, with the TRUE rotation, for reference.
      const Eigen::Vector3d dw = im.pose.R.transpose() * h.direction;
      std::printf(" [az %.2f deg, %d segs, %.0f px, world az %.2f]", h.azimuth / kDeg,
                  h.num_segments, h.total_length, vloc::WorldAzimuth(dw, g_world) / kDeg);
    }
    std::printf("\n      manhattan error %.2f deg; %zu yaw candidates; true yaw %.2f deg; "
                "best candidate: yaw error %.2f deg (rank %d), rotation error %.2f deg; "
                "top-ranked yaw error %.2f deg; with the refined vertical as gravity: yaw error "
                "%.2f deg, rotation error %.2f deg; LSD+VP %.1f ms\n",
                vps.manhattan_error_deg, cands.size(), yaw_true / kDeg, best, best_rank, best_rot,
                top, best_v, best_rot_v, ms);
    best_errs.push_back(best);
    rot_errs.push_back(best_rot);
    best_errs_v.push_back(best_v);
    rot_errs_v.push_back(best_rot_v);
  }
  auto median_max = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return std::make_pair(v[v.size() / 2], v.back());
  };
  if (!best_errs.empty()) {
    const auto a = median_max(best_errs), b = median_max(rot_errs), c = median_max(best_errs_v),
               d = median_max(rot_errs_v);
    std::printf("  %s: %zu queries; best candidate, accelerometer gravity: yaw error median %.2f "
                "max %.2f deg, rotation error median %.2f max %.2f deg; refined vertical: yaw "
                "error median %.2f max %.2f deg, rotation error median %.2f max %.2f deg\n",
                name.c_str(), best_errs.size(), a.first, a.second, b.first, b.second, c.first,
                c.second, d.first, d.second);
    // Loose regression bounds (the detector is deterministic): one candidate
    // is the true yaw to about a degree.
    EXPECT_LT(a.first, 1.0) << name;
    EXPECT_LT(a.second, 2.0) << name;
  }
}

TEST(VanishingReal, PrintsYawErrorsOnSharedDatasets) {
  // virtual-gallery: world +y down; strecha: world +z down.
  RunRealDataset("virtual-gallery", Eigen::Vector3d(0, 1, 0), 640);
  RunRealDataset("strecha-entry-P10", Eigen::Vector3d(0, 0, 1), 1024);
  SUCCEED();
}

}  // namespace
