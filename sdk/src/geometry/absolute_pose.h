// Robust absolute pose from 2D-3D correspondences: P3P (or gravity-aligned
// upright P2P) hypotheses inside LO-RANSAC, then non-linear refinement of the
// reprojection error over the inliers.
//
// Poses are world-to-camera (x_cam = R x_world + t). Image points are pixels of
// an undistorted pinhole camera K.
#ifndef VLOC_GEOMETRY_ABSOLUTE_POSE_H_
#define VLOC_GEOMETRY_ABSOLUTE_POSE_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"

namespace vloc {

struct AbsolutePoseOptions {
  double max_reprojection_error_px = 4.0;  // inlier threshold
  uint32_t max_iterations = 1000;
  uint32_t min_iterations = 10;
  double confidence = 0.9999;  // adaptive stopping (standard RANSAC bound)
  uint64_t seed = 1;
  // Upright P2P: when set, hypotheses come from the 2-point solver constrained so
  // that R * gravity_world = gravity_cam (both unit vectors pointing down).
  bool use_gravity = false;
  Eigen::Vector3d gravity_cam = Eigen::Vector3d(0, 1, 0);
  Eigen::Vector3d gravity_world = Eigen::Vector3d(0, 1, 0);
  bool refine = true;  // Gauss-Newton/LM on the inliers at the end (and in LO)
};

struct AbsolutePoseStats {
  uint32_t iterations = 0;
  uint32_t num_inliers = 0;
  double mean_reprojection_error_px = 0;  // over the final inliers
  double score = 0;                       // MSAC score of the best model (lower is better)
  std::vector<char> inlier_mask;          // one per correspondence
};

// Returns false when no model has at least the minimal sample's worth of inliers
// (or fewer correspondences than the solver needs).
bool EstimateAbsolutePose(const std::vector<Eigen::Vector2d>& points2d,
                          const std::vector<Eigen::Vector3d>& points3d, const Camera& camera,
                          const AbsolutePoseOptions& options, Pose* pose,
                          AbsolutePoseStats* stats);

// Minimises the sum of squared reprojection errors (Huber-robustified with
// `huber_px`) over the correspondences with mask != 0, starting from *pose.
// Returns false if there are fewer than 3 such points or it diverges.
bool RefineAbsolutePose(const std::vector<Eigen::Vector2d>& points2d,
                        const std::vector<Eigen::Vector3d>& points3d,
                        const std::vector<char>& mask, const Camera& camera, double huber_px,
                        Pose* pose);

// The same with a Gaussian prior on the rotation, the maximum a posteriori
// pose when the pixels have unit noise: the cost gains
//   0.5 |log(R R_prior^T)|^2 / prior_sigma_rad^2,
// so a rotation prior_sigma_rad away from R_prior costs as much as one pixel
// of error on one point. Where the correspondences pin the rotation (many,
// spread over the image) they win; where they hardly constrain it (a strip
// of the image) the prior does. Used with a rotation from gravity and
// vanishing points (yaw_from_vp.h). False also for a sigma that is not > 0.
bool RefineAbsolutePoseWithRotationPrior(const std::vector<Eigen::Vector2d>& points2d,
                                         const std::vector<Eigen::Vector3d>& points3d,
                                         const std::vector<char>& mask, const Camera& camera,
                                         double huber_px, const Eigen::Matrix3d& R_prior,
                                         double prior_sigma_rad, Pose* pose);

}  // namespace vloc

#endif  // VLOC_GEOMETRY_ABSOLUTE_POSE_H_
