// Geometry module against exact synthetic ground truth: midpoint
// triangulation, P3P, upright P2P, LO-RANSAC absolute pose and its refinement,
// and the pose conventions of common/pose.h. All randomness uses fixed seeds.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "common/pose.h"
#include "geometry/absolute_pose.h"
#include "geometry/p3p.h"
#include "geometry/ransac.h"
#include "mapping/triangulation.h"
#include "geometry/up2p.h"
#include "support/test_util.h"

namespace {

using vloc::testing_util::RandomPose;
using vloc::testing_util::RandomRotation;
using vloc::testing_util::RandomUnit;

using vloc::Pose;

// A camera-frame point in the frustum |x/z|, |y/z| <= half_tan, z in [zmin, zmax].
Eigen::Vector3d RandomPointInView(std::mt19937_64& rng, double half_tan, double zmin,
                                  double zmax) {
  std::uniform_real_distribution<double> uv(-half_tan, half_tan);
  std::uniform_real_distribution<double> depth(zmin, zmax);
  const double z = depth(rng);
  return Eigen::Vector3d(uv(rng) * z, uv(rng) * z, z);
}

// Pose distance used for "recovers the pose": rotation Frobenius error plus
// translation error relative to the scene scale.
double PoseDistance(const Pose& a, const Pose& b, double scale) {
  return (a.R - b.R).norm() + (a.t - b.t).norm() / scale;
}

// ---------------------------------------------------------------------------
// Pose conventions.

TEST(PoseConvention, QuaternionAndComposition) {
  // 90 degrees about z maps the x axis onto the y axis: x_cam = R x_world + t.
  const double h = std::sqrt(0.5);
  const Pose p = Pose::FromQuaternion(h, 0, 0, h, Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR((p.Transform(Eigen::Vector3d(1, 0, 0)) - Eigen::Vector3d(1, 3, 3)).norm(), 0.0,
              1e-12);
  // The camera centre maps to the camera origin.
  EXPECT_NEAR(p.Transform(p.Centre()).norm(), 0.0, 1e-12);

  // Unnormalised input with w < 0 comes back normalised with w >= 0.
  const Pose q = Pose::FromQuaternion(-2.0, 0.4, -1.0, 0.6, Eigen::Vector3d(-1, 0.5, 2));
  const Eigen::Quaterniond expected = Eigen::Quaterniond(2.0, -0.4, 1.0, -0.6).normalized();
  const Eigen::Quaterniond got = q.Quaternion();
  EXPECT_GE(got.w(), 0.0);
  EXPECT_NEAR((got.coeffs() - expected.coeffs()).norm(), 0.0, 1e-12);
  const Pose q2 = Pose::FromQuaternion(got.w(), got.x(), got.y(), got.z(), q.t);
  EXPECT_NEAR((q2.R - q.R).norm(), 0.0, 1e-12);

  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Pose a = RandomPose(rng), b = RandomPose(rng);
    const Eigen::Vector3d x = RandomUnit(rng) * 3.0;
    // (a * b)(x) = a(b(x)); inverse undoes; centre is -R^T t.
    EXPECT_NEAR(((a * b).Transform(x) - a.Transform(b.Transform(x))).norm(), 0.0, 1e-10);
    const Pose identity = a.Inverse() * a;
    EXPECT_NEAR((identity.R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(identity.t.norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.Inverse().Transform(a.Transform(x)) - x).norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.Centre() - a.Inverse().t).norm(), 0.0, 1e-12);
    EXPECT_NEAR(vloc::RotationErrorDeg(a, a), 0.0, 1e-5);
    EXPECT_NEAR(vloc::PositionError(a, a * Pose()), 0.0, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Triangulation.

TEST(Triangulation, TwoViewsExact) {
  const Eigen::Vector3d X(0.3, -1.2, 7.5);
  const std::vector<Eigen::Vector3d> origins = {Eigen::Vector3d(0, 0, 0),
                                                Eigen::Vector3d(1.5, 0.2, -0.1)};
  // Directions need not be unit.
  const std::vector<Eigen::Vector3d> dirs = {(X - origins[0]) * 3.0, (X - origins[1]) * 0.25};
  Eigen::Vector3d got;
  ASSERT_TRUE(vloc::TriangulateMidpoint(origins, dirs, &got));
  EXPECT_NEAR((got - X).norm(), 0.0, 1e-10);
  EXPECT_GT(vloc::MaxTriangulationAngleDeg(origins, got), 5.0);
}

TEST(Triangulation, FiveViewsExactAndNoisy) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1e-3);  // ~1 mrad ray noise
  double max_exact = 0, max_noisy = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d X = RandomUnit(rng) * 2.0 + Eigen::Vector3d(0, 0, 10);
    std::vector<Eigen::Vector3d> origins, dirs, noisy;
    for (int i = 0; i < 5; ++i) {
      origins.push_back(RandomUnit(rng) * 3.0);
      dirs.push_back(X - origins.back());
      noisy.push_back(dirs.back().normalized() +
                      Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    Eigen::Vector3d got;
    ASSERT_TRUE(vloc::TriangulateMidpoint(origins, dirs, &got));
    max_exact = std::max(max_exact, (got - X).norm());
    ASSERT_TRUE(vloc::TriangulateMidpoint(origins, noisy, &got));
    max_noisy = std::max(max_noisy, (got - X).norm());
  }
  std::printf("[triangulation] max error exact %.3g, with 1 mrad noise %.3g (depth ~10)\n",
              max_exact, max_noisy);
  EXPECT_LT(max_exact, 1e-9);
  // Range ~10, baseline ~3: 1 mrad noise gives centimetres, bounded well below 0.3.
  EXPECT_LT(max_noisy, 0.3);
}

TEST(Triangulation, DegenerateRaysFail) {
  Eigen::Vector3d got(42, 42, 42);
  const Eigen::Vector3d d(0.2, 0.1, 1.0);
  // Parallel rays from different origins never meet.
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {d, 2.0 * d}, &got));
  // Anti-parallel is the same line direction.
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {d, -d}, &got));
  // Near-parallel (1e-7 rad) is rejected by the conditioning check.
  const Eigen::Vector3d d2 = Eigen::AngleAxisd(1e-7, Eigen::Vector3d::UnitY()) * d;
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {d, d2}, &got));
  // Fewer than two rays, mismatched sizes, zero direction.
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0)}, {d}, &got));
  EXPECT_FALSE(vloc::TriangulateMidpoint({}, {}, &got));
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {d}, &got));
  EXPECT_FALSE(vloc::TriangulateMidpoint({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)},
                                         {d, Eigen::Vector3d::Zero()}, &got));
  EXPECT_EQ(got, Eigen::Vector3d(42, 42, 42));  // untouched on failure
}

TEST(Triangulation, MaxAngle) {
  const Eigen::Vector3d X(0, 0, 0);
  std::vector<Eigen::Vector3d> origins = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 2, 0)};
  EXPECT_NEAR(vloc::MaxTriangulationAngleDeg(origins, X), 90.0, 1e-9);
  origins.push_back(Eigen::Vector3d(1, 1e-3, 0));  // nearly along the first: max stays 90
  EXPECT_NEAR(vloc::MaxTriangulationAngleDeg(origins, X), 90.0, 1e-9);
  origins.push_back(Eigen::Vector3d(-3, 0, 0));  // opposite the first
  EXPECT_NEAR(vloc::MaxTriangulationAngleDeg(origins, X), 180.0, 1e-9);
  EXPECT_EQ(vloc::MaxTriangulationAngleDeg({Eigen::Vector3d(1, 0, 0)}, X), 0.0);
}

// ---------------------------------------------------------------------------
// P3P.

struct MinimalProblem {
  Pose gt;
  Eigen::Vector3d bearings[3];
  Eigen::Vector3d points[3];
};

MinimalProblem RandomMinimalProblem(std::mt19937_64& rng) {
  MinimalProblem p;
  p.gt = RandomPose(rng);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d Xc = RandomPointInView(rng, 1.0, 1.0, 10.0);  // 90 degree FOV
    p.bearings[i] = Xc.normalized();
    p.points[i] = p.gt.R.transpose() * (Xc - p.gt.t);
  }
  return p;
}

TEST(P3P, RecoversTruePoseOverRandomConfigurations) {
  std::mt19937_64 rng(20240601);
  constexpr int kTrials = 1000;
  int failures = 0, total_solutions = 0, invalid_solutions = 0, max_solutions = 0;
  double worst_found = 0;
  std::vector<Pose> sols;
  for (int trial = 0; trial < kTrials; ++trial) {
    const MinimalProblem p = RandomMinimalProblem(rng);
    const int n = vloc::P3P(p.bearings, p.points, &sols);
    ASSERT_EQ(n, static_cast<int>(sols.size()));
    ASSERT_LE(n, 4);
    total_solutions += n;
    max_solutions = std::max(max_solutions, n);
    const double scale = 1.0 + p.gt.t.norm();
    double best = 1e300;
    for (const Pose& s : sols) {
      best = std::min(best, PoseDistance(s, p.gt, scale));
      // Every returned pose must be a rotation that maps each point onto its ray,
      // in front of the camera.
      EXPECT_NEAR(s.R.determinant(), 1.0, 1e-9);
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d Xc = s.Transform(p.points[i]);
        if (Xc.normalized().cross(p.bearings[i]).norm() > 1e-6 || Xc.z() <= 0) {
          ++invalid_solutions;
          break;
        }
      }
    }
    if (best > 1e-6) ++failures;
    else worst_found = std::max(worst_found, best);
  }
  std::printf(
      "[p3p] %d configurations: %d without the true pose to 1e-6, %d solutions "
      "(max %d per call), %d invalid, worst recovered error %.3g\n",
      kTrials, failures, total_solutions, max_solutions, invalid_solutions, worst_found);
  // Random configurations include a few close to the danger cylinder, where
  // the pose is ill-conditioned; allow at most 0.5%.
  EXPECT_LE(failures, kTrials / 200);
  EXPECT_LE(invalid_solutions, kTrials / 200);
}

TEST(P3P, DegenerateInputs) {
  std::vector<Pose> sols(3);
  const Eigen::Vector3d bearings[3] = {Eigen::Vector3d(0, 0, 1),
                                       Eigen::Vector3d(0.1, 0, 1).normalized(),
                                       Eigen::Vector3d(0, 0.1, 1).normalized()};
  // Collinear world points.
  const Eigen::Vector3d collinear[3] = {Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5),
                                        Eigen::Vector3d(2, 0, 5)};
  EXPECT_EQ(vloc::P3P(bearings, collinear, &sols), 0);
  EXPECT_TRUE(sols.empty());
  // Coincident world points.
  const Eigen::Vector3d same[3] = {Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(0, 0, 5),
                                   Eigen::Vector3d(1, 0, 5)};
  EXPECT_EQ(vloc::P3P(bearings, same, &sols), 0);
}

// ---------------------------------------------------------------------------
// Upright P2P.

TEST(UprightP2P, RecoversTruePoseOverRandomConfigurations) {
  std::mt19937_64 rng(99);
  constexpr int kTrials = 1000;
  int failures = 0, total_solutions = 0, gravity_violations = 0;
  double worst_found = 0;
  std::vector<Pose> sols;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Pose gt = RandomPose(rng);
    const Eigen::Vector3d g_world = RandomUnit(rng);
    const Eigen::Vector3d g_cam = gt.R * g_world;
    Eigen::Vector3d bearings[2], points[2];
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d Xc = RandomPointInView(rng, 1.0, 1.0, 10.0);
      bearings[i] = Xc.normalized();
      points[i] = gt.R.transpose() * (Xc - gt.t);
    }
    const int n = vloc::UprightP2P(bearings, points, g_cam, g_world, &sols);
    ASSERT_EQ(n, static_cast<int>(sols.size()));
    ASSERT_LE(n, 2);
    total_solutions += n;
    double best = 1e300;
    for (const Pose& s : sols) {
      best = std::min(best, PoseDistance(s, gt, 1.0 + gt.t.norm()));
      if ((s.R * g_world - g_cam).norm() > 1e-9) ++gravity_violations;
    }
    if (best > 1e-6) ++failures;
    else worst_found = std::max(worst_found, best);
  }
  std::printf("[up2p] %d configurations: %d without the true pose to 1e-6, %d solutions, "
              "worst recovered error %.3g\n",
              kTrials, failures, total_solutions, worst_found);
  EXPECT_LE(failures, kTrials / 200);
  EXPECT_EQ(gravity_violations, 0);
}

TEST(UprightP2P, DefaultConventionYawOnly) {
  // Gravity +y (down) in both frames, camera yawed by 30 degrees about it.
  const Eigen::Vector3d g(0, 1, 0);
  Pose gt;
  gt.R = Eigen::AngleAxisd(30.0 * M_PI / 180.0, g).toRotationMatrix();
  gt.t = Eigen::Vector3d(0.5, -0.2, 1.0);
  const Eigen::Vector3d Xc[2] = {Eigen::Vector3d(-1, 0.5, 4), Eigen::Vector3d(1.5, -0.8, 6)};
  Eigen::Vector3d bearings[2], points[2];
  for (int i = 0; i < 2; ++i) {
    bearings[i] = Xc[i].normalized();
    points[i] = gt.R.transpose() * (Xc[i] - gt.t);
  }
  std::vector<Pose> sols;
  ASSERT_GE(vloc::UprightP2P(bearings, points, g, g, &sols), 1);
  double best = 1e300;
  for (const Pose& s : sols) best = std::min(best, PoseDistance(s, gt, 1.0));
  EXPECT_LT(best, 1e-9);
  // Both points on one vertical line: yaw unobservable.
  const Eigen::Vector3d vertical[2] = {Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(0, 1, 5)};
  EXPECT_EQ(vloc::UprightP2P(bearings, vertical, g, g, &sols), 0);
}

// ---------------------------------------------------------------------------
// Robust absolute pose.

struct Scene {
  vloc::Camera camera;
  Pose gt;
  std::vector<Eigen::Vector2d> points2d;
  std::vector<Eigen::Vector3d> points3d;
  std::vector<char> is_inlier;
  Eigen::Vector3d gravity_world{0, 0, -1};  // z-up world
};

// A 1920x1080 query, f = 1500 px (65 degree horizontal FOV, a phone camera at
// localisation resolution); depths 1-15; outliers are true 3-D points matched
// to random pixels. With 0.5 px noise and ~300 inliers the maximum-likelihood
// pose itself is ~3e-3 degrees from the truth (the rotation/translation
// coupling of a narrow FOV dominates), which leaves the 1e-2 degree bound a
// margin; at 640x480, f = 600 the optimum alone is already ~1e-2 degrees off.
constexpr double kWidth = 1920, kHeight = 1080, kFocal = 1500;

Scene MakeScene(uint64_t seed, int n, double outlier_ratio, double noise_px) {
  std::mt19937_64 rng(seed);
  Scene s;
  s.camera.fx = s.camera.fy = kFocal;
  s.camera.cx = kWidth / 2;
  s.camera.cy = kHeight / 2;
  s.gt = RandomPose(rng);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_real_distribution<double> px_u(0.0, kWidth), px_v(0.0, kHeight);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 + 14.0 * u01(rng);
    const Eigen::Vector2d px(px_u(rng), px_v(rng));
    const Eigen::Vector3d X_cam((px.x() - s.camera.cx) / kFocal * z,
                                (px.y() - s.camera.cy) / kFocal * z, z);
    s.points3d.push_back(s.gt.R.transpose() * (X_cam - s.gt.t));
    const bool inlier = u01(rng) >= outlier_ratio;
    s.is_inlier.push_back(inlier);
    if (inlier) {
      s.points2d.push_back(px + Eigen::Vector2d(noise(rng), noise(rng)));
    } else {
      s.points2d.push_back(Eigen::Vector2d(px_u(rng), px_v(rng)));
    }
  }
  return s;
}

void CheckRobustEstimate(bool use_gravity) {
  constexpr int kScenes = 10;
  double worst_rot = 0, worst_pos = 0, worst_vs_oracle = 0;
  for (int k = 0; k < kScenes; ++k) {
    const Scene s = MakeScene(1000 + k, 500, 0.4, 0.5);
    vloc::AbsolutePoseOptions opt;
    opt.seed = 5 + k;
    opt.use_gravity = use_gravity;
    opt.gravity_world = s.gravity_world;
    opt.gravity_cam = s.gt.R * s.gravity_world;
    Pose pose;
    vloc::AbsolutePoseStats stats;
    ASSERT_TRUE(vloc::EstimateAbsolutePose(s.points2d, s.points3d, s.camera, opt, &pose, &stats));
    const double rot = vloc::RotationErrorDeg(pose, s.gt);
    const double pos = vloc::PositionError(pose, s.gt);
    worst_rot = std::max(worst_rot, rot);
    worst_pos = std::max(worst_pos, pos);
    EXPECT_LT(rot, 1e-2) << "scene " << k;
    EXPECT_LT(pos, 1e-2) << "scene " << k;  // depths 1-15
    // The estimator should reach the optimum an oracle gets by refining the
    // true pose on the true inliers; only a rare false inlier may move it.
    Pose oracle = s.gt;
    ASSERT_TRUE(vloc::RefineAbsolutePose(s.points2d, s.points3d, s.is_inlier, s.camera,
                                         0.5 * opt.max_reprojection_error_px, &oracle));
    const double vs_oracle = vloc::RotationErrorDeg(pose, oracle);
    worst_vs_oracle = std::max(worst_vs_oracle, vs_oracle);
    EXPECT_LT(vs_oracle, 1e-3) << "scene " << k;
    ASSERT_EQ(stats.inlier_mask.size(), s.points3d.size());
    int missed = 0, false_inliers = 0, true_inliers = 0;
    for (size_t i = 0; i < s.points3d.size(); ++i) {
      true_inliers += s.is_inlier[i];
      missed += s.is_inlier[i] && !stats.inlier_mask[i];
      false_inliers += !s.is_inlier[i] && stats.inlier_mask[i];
    }
    // 0.5 px noise against a 4 px threshold: every true inlier is found; a
    // random pixel lands within 4 px of its projection with probability ~2.4e-5.
    EXPECT_EQ(missed, 0) << "scene " << k;
    EXPECT_LE(false_inliers, 1) << "scene " << k;
    EXPECT_EQ(stats.num_inliers, static_cast<uint32_t>(true_inliers - missed + false_inliers));
    EXPECT_GT(stats.mean_reprojection_error_px, 0.4);
    EXPECT_LT(stats.mean_reprojection_error_px, 0.9);  // Rayleigh mean 0.63 px
    EXPECT_GE(stats.iterations, opt.min_iterations);
    EXPECT_LE(stats.iterations, opt.max_iterations);
    if (k == 0) {
      std::printf("[absolute_pose gravity=%d] scene 0: %u iterations, %u inliers of %d true, "
                  "mean error %.3f px, score %.1f\n",
                  use_gravity, stats.iterations, stats.num_inliers, true_inliers,
                  stats.mean_reprojection_error_px, stats.score);
    }
  }
  std::printf("[absolute_pose gravity=%d] %d scenes: worst rotation %.2g deg, position %.2g, "
              "rotation vs oracle optimum %.2g deg\n",
              use_gravity, kScenes, worst_rot, worst_pos, worst_vs_oracle);
}

TEST(AbsolutePose, RansacWithOutliersP3P) { CheckRobustEstimate(false); }
TEST(AbsolutePose, RansacWithOutliersUprightP2P) { CheckRobustEstimate(true); }

TEST(AbsolutePose, DeterministicGivenSeed) {
  const Scene s = MakeScene(77, 200, 0.5, 0.5);
  vloc::AbsolutePoseOptions opt;
  opt.seed = 1234;
  Pose a, b;
  vloc::AbsolutePoseStats sa, sb;
  ASSERT_TRUE(vloc::EstimateAbsolutePose(s.points2d, s.points3d, s.camera, opt, &a, &sa));
  ASSERT_TRUE(vloc::EstimateAbsolutePose(s.points2d, s.points3d, s.camera, opt, &b, &sb));
  EXPECT_EQ(sa.iterations, sb.iterations);
  EXPECT_EQ(sa.inlier_mask, sb.inlier_mask);
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.t, b.t);
}

TEST(AbsolutePose, DegenerateInputsFail) {
  const Scene s = MakeScene(3, 10, 0.0, 0.0);
  vloc::AbsolutePoseOptions opt;
  Pose pose;
  vloc::AbsolutePoseStats stats;
  const std::vector<Eigen::Vector2d> p2(s.points2d.begin(), s.points2d.begin() + 2);
  const std::vector<Eigen::Vector3d> p3(s.points3d.begin(), s.points3d.begin() + 2);
  EXPECT_FALSE(vloc::EstimateAbsolutePose(p2, p3, s.camera, opt, &pose, &stats));
  EXPECT_FALSE(vloc::EstimateAbsolutePose({}, {}, s.camera, opt, &pose, &stats));
  EXPECT_FALSE(vloc::EstimateAbsolutePose(s.points2d, p3, s.camera, opt, &pose, &stats));
  opt.use_gravity = true;
  EXPECT_FALSE(vloc::EstimateAbsolutePose({s.points2d[0]}, {s.points3d[0]}, s.camera, opt, &pose,
                                          &stats));
  // Three collinear world points: every P3P sample is degenerate.
  opt.use_gravity = false;
  const std::vector<Eigen::Vector3d> line = {Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5),
                                             Eigen::Vector3d(2, 0, 5)};
  const std::vector<Eigen::Vector2d> px = {Eigen::Vector2d(1, 2), Eigen::Vector2d(3, 4),
                                           Eigen::Vector2d(5, 6)};
  EXPECT_FALSE(vloc::EstimateAbsolutePose(px, line, s.camera, opt, &pose, &stats));
  EXPECT_FALSE(vloc::RefineAbsolutePose(p2, p3, {1, 1}, s.camera, 1.0, &pose));
  EXPECT_FALSE(vloc::RefineAbsolutePose(s.points2d, s.points3d,
                                        std::vector<char>(s.points3d.size(), 0), s.camera, 1.0,
                                        &pose));
}

TEST(AbsolutePose, RefineConvergesFromPerturbedStart) {
  std::mt19937_64 rng(31);
  for (int k = 0; k < 20; ++k) {
    const bool noisy = k % 2 == 1;
    const Scene s = MakeScene(500 + k, 100, 0.0, noisy ? 0.5 : 0.0);
    Pose start = s.gt;
    const Eigen::Matrix3d dR =
        Eigen::AngleAxisd(3.0 * M_PI / 180.0, RandomUnit(rng)).toRotationMatrix();
    start.R = dR * start.R;
    start.t += 0.3 * RandomUnit(rng);
    Pose pose = start;
    ASSERT_TRUE(vloc::RefineAbsolutePose(s.points2d, s.points3d,
                                         std::vector<char>(s.points3d.size(), 1), s.camera, 2.0,
                                         &pose));
    if (noisy) {
      EXPECT_LT(vloc::RotationErrorDeg(pose, s.gt), 0.05);
      EXPECT_LT(vloc::PositionError(pose, s.gt), 0.05);
    } else {
      EXPECT_LT((pose.R - s.gt.R).norm(), 1e-9);
      EXPECT_LT((pose.t - s.gt.t).norm(), 1e-8);
    }
    EXPECT_NEAR((pose.R * pose.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  }
}

TEST(AbsolutePose, RefineIgnoresMaskedOutliers) {
  Scene s = MakeScene(8, 60, 0.0, 0.0);
  std::vector<char> mask(s.points3d.size(), 1);
  for (size_t i = 0; i < 10; ++i) {
    s.points2d[i] += Eigen::Vector2d(80, -60);  // gross errors, masked out
    mask[i] = 0;
  }
  Pose pose = s.gt;
  pose.t += Eigen::Vector3d(0.1, -0.1, 0.2);
  ASSERT_TRUE(vloc::RefineAbsolutePose(s.points2d, s.points3d, mask, s.camera, 1.0, &pose));
  EXPECT_LT((pose.t - s.gt.t).norm(), 1e-8);
}

// Points on one 3D line leave the camera free to turn about that line (its
// centre moving on a circle round it): every such pose projects them alike.
// Started on a pose 5 degrees round, plain refinement has nothing to correct;
// with the true rotation as a prior it comes back to the truth.
TEST(AbsolutePose, RotationPriorPinsWhatCollinearPointsLeaveFree) {
  const vloc::Camera K{500, 500, 319.5, 239.5};
  Pose truth;  // at the origin, looking down +z
  const Eigen::Vector3d c(0.3, 0, 5);  // the line x = 0.3, z = 5, along y
  std::vector<Eigen::Vector3d> p3;
  std::vector<Eigen::Vector2d> p2;
  for (int k = 0; k < 30; ++k) {
    p3.emplace_back(c.x(), -1.0 + 2.0 * k / 29, c.z());
    p2.push_back(K.Project(truth.Transform(p3.back())));
  }
  const std::vector<char> mask(p3.size(), 1);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(-5 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Pose round;  // the camera moved 5 degrees about the line
  round.R = turn;
  round.t = c - turn * c;
  for (size_t k = 0; k < p3.size(); ++k) {
    ASSERT_LT((K.Project(round.Transform(p3[k])) - p2[k]).norm(), 1e-9);
  }
  Pose plain = round;
  ASSERT_TRUE(vloc::RefineAbsolutePose(p2, p3, mask, K, 2.0, &plain));
  EXPECT_NEAR(vloc::RotationErrorDeg(plain, truth), 5.0, 0.01);
  Pose with_prior = round;
  ASSERT_TRUE(vloc::RefineAbsolutePoseWithRotationPrior(p2, p3, mask, K, 2.0, truth.R,
                                                        1.0 * M_PI / 180, &with_prior));
  EXPECT_LT(vloc::RotationErrorDeg(with_prior, truth), 0.01);
  EXPECT_LT(vloc::PositionError(with_prior, truth), 0.002);
  // A sigma that is not positive is refused.
  Pose p = round;
  EXPECT_FALSE(vloc::RefineAbsolutePoseWithRotationPrior(p2, p3, mask, K, 2.0, truth.R, 0, &p));
}

// Where the points pin the rotation, a wrong prior moves it little.
TEST(AbsolutePose, WellSpreadPointsOverruleAWrongRotationPrior) {
  const Scene s = MakeScene(77, 100, 0.0, 0.5);
  const Eigen::Matrix3d off =
      Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * s.gt.R;
  Pose pose = s.gt;
  ASSERT_TRUE(vloc::RefineAbsolutePoseWithRotationPrior(
      s.points2d, s.points3d, std::vector<char>(s.points3d.size(), 1), s.camera, 2.0, off,
      1.0 * M_PI / 180, &pose));
  EXPECT_LT(vloc::RotationErrorDeg(pose, s.gt), 0.1);
}

TEST(Ransac, SamplerIsUniformAndDistinct) {
  vloc::UniformSampler sampler(3);
  std::vector<int> counts(7, 0);
  size_t sample[3];
  for (int i = 0; i < 70000; ++i) {
    sampler.Sample(7, 3, sample);
    ASSERT_NE(sample[0], sample[1]);
    ASSERT_NE(sample[0], sample[2]);
    ASSERT_NE(sample[1], sample[2]);
    for (size_t idx : sample) ++counts[idx];
  }
  for (int c : counts) EXPECT_NEAR(c, 30000, 900);  // 210000 draws over 7 indices
  // Standard bound: w = 0.6, s = 3, 99.99% -> 38 samples.
  EXPECT_EQ(vloc::RequiredRansacIterations(0.6, 3, 0.9999, 0, 1000), 38u);
  EXPECT_EQ(vloc::RequiredRansacIterations(1.0, 3, 0.9999, 10, 1000), 10u);
  EXPECT_EQ(vloc::RequiredRansacIterations(0.0, 3, 0.9999, 10, 1000), 1000u);
}

// ---------------------------------------------------------------------------
// Timing: printed, never asserted.

TEST(Timing, P3PPerCall) {
  std::mt19937_64 rng(5);
  std::vector<MinimalProblem> problems;
  for (int i = 0; i < 1000; ++i) problems.push_back(RandomMinimalProblem(rng));
  std::vector<Pose> sols;
  sols.reserve(4);
  constexpr int kRepeats = 50;
  size_t total = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < kRepeats; ++r) {
    for (const MinimalProblem& p : problems) total += vloc::P3P(p.bearings, p.points, &sols);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const double us = std::chrono::duration<double, std::micro>(t1 - t0).count() /
                    (kRepeats * problems.size());
  std::printf("[timing] P3P: %.3f us per call (%zu solutions)\n", us, total);
  SUCCEED();
}

TEST(Timing, EstimateAbsolutePose500) {
  for (bool use_gravity : {false, true}) {
    constexpr int kRuns = 20;
    double total_ms = 0;
    uint64_t iterations = 0;
    for (int k = 0; k < kRuns; ++k) {
      const Scene s = MakeScene(9000 + k, 500, 0.4, 0.5);
      vloc::AbsolutePoseOptions opt;
      opt.seed = k + 1;
      opt.use_gravity = use_gravity;
      opt.gravity_world = s.gravity_world;
      opt.gravity_cam = s.gt.R * s.gravity_world;
      Pose pose;
      vloc::AbsolutePoseStats stats;
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = vloc::EstimateAbsolutePose(s.points2d, s.points3d, s.camera, opt, &pose,
                                                 &stats);
      const auto t1 = std::chrono::steady_clock::now();
      EXPECT_TRUE(ok);
      total_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      iterations += stats.iterations;
    }
    std::printf("[timing] EstimateAbsolutePose, 500 correspondences, 40%% outliers, gravity=%d: "
                "%.3f ms per call (mean %.1f iterations)\n",
                use_gravity, total_ms / kRuns, static_cast<double>(iterations) / kRuns);
  }
  SUCCEED();
}

}  // namespace
