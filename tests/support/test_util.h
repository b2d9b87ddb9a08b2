// Helpers shared by the GoogleTest suites: random rotations and directions
// with a caller's seeded generator, and a scratch directory per test.
#ifndef VLOC_TESTS_SUPPORT_TEST_UTIL_H_
#define VLOC_TESTS_SUPPORT_TEST_UTIL_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <filesystem>
#include <random>
#include <string>

#include "common/pose.h"

namespace vloc {
namespace testing_util {

// Uniform over SO(3): a normalised Gaussian quaternion.
inline Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  return Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized().toRotationMatrix();
}

// Uniform on the unit sphere.
inline Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
}

// A pose with a uniform rotation and a translation uniform in [-5, 5]^3.
inline Pose RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  Pose p;
  p.R = RandomRotation(rng);
  p.t = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

// A fresh directory under the test temp dir, named after the running test and
// removed at the end of the scope.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string name = std::string(info ? info->test_suite_name() : "vloc") + "_" +
                             (info ? info->name() : "x") + "_" + std::to_string(::getpid()) +
                             "_" + std::to_string(counter++);
    path_ = std::filesystem::path(::testing::TempDir()) / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace testing_util
}  // namespace vloc

#endif  // VLOC_TESTS_SUPPORT_TEST_UTIL_H_
