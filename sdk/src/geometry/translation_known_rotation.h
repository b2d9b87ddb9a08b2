// Camera translation when the rotation is already known (from gravity plus a
// vanishing-point yaw, gravity.h / yaw_from_vp.h): closed forms, LO-RANSAC
// over 2D-3D matches, and Liang et al.'s (IPIN 2013) "constrained homography" over 2D-2D
// matches with sparse database depth (Hallquist & Zakhor, WACV 2013, section
// III: "SIFT matches are used to solve a constrained homography problem within
// RANSAC to recover translation between query and database images. The method
// for scale recovery of the translation vector only requires depth values at
// the SIFT features which are considered inliers").
//
// Poses are world-to-camera, x_cam = R x_world + t (common/pose.h).
//
// (a) Known rotation, 2D-3D. A unit bearing f (f ~ K^-1 (u, v, 1)) sees the
//     world point X when f x (R X + t) = 0, i.e.
//
//       [f]x t = -[f]x R X,
//
//     three equations of rank two: two linear equations in t per point. Since
//     [f]x^T [f]x = I - f f^T =: P_f (the projector orthogonal to the ray), the
//     least-squares solution over N >= 2 points (2N equations, 3 unknowns) is
//
//       t = -(sum_i P_i)^-1 sum_i P_i R X_i,
//
//     which minimises sum_i |P_i (R X_i + t)|^2, the squared distances of the
//     points R X_i + t from their rays (object-space error; Lu, Hager &
//     Mjolsness, PAMI 2000, give the same t for their fixed-R step). Two points
//     on distinct rays determine t exactly for noise-free data: 4 equations,
//     3 unknowns, consistent. sum_i P_i is singular only when all rays are
//     parallel. One point with a known depth is exact: X_cam = z f / f_z for
//     the z-depth z (the camera-frame Z, what a depth map stores), and
//     t = X_cam - R X.
//     EstimateTranslationKnownRotation: LO-RANSAC (ransac.h) with 2-point
//     samples, MSAC on the pixel reprojection error (points behind the camera
//     cost tau^2); local optimisation and the final fit are the linear least
//     squares above on the inliers followed by Gauss-Newton on t alone
//     (Huber IRLS at half the threshold, Levenberg damping) on the pixel error
//     r_i = pi(R X_i + t) - p_i, with
//       d r_i / d t = [fx/Z 0 -fx X/Z^2; 0 fy/Z -fy Y/Z^2] at (X, Y, Z) = R X_i + t.
//
// (b) Known rotations, 2D-2D with database depth ("constrained homography").
//     The query's world-to-camera rotation R_q is known (gravity + VP yaw), and
//     so is the database image's full pose (R_db, t_db). A database keypoint at
//     pixel p with z-depth z is the database-camera point
//
//       X_db = z K_db^-1 (p, 1)                     (third coordinate = z),
//
//     and in the query camera
//
//       X_q = R_q R_db^T (X_db - t_db) + t_q = R_rel X_db + t_rel,
//       R_rel = R_q R_db^T (known),  t_rel = t_q - R_rel t_db (unknown),
//       (q, 1) ~ K_q X_q.
//
//     With R_rel known this is LINEAR in t_rel given z: f_q x (R_rel X_db + t_rel)
//     = 0, exactly system (a) with R := R_rel and X := X_db (equivalently
//     R := R_q, X := X_world = R_db^T (X_db - t_db), t := t_q, which is how it
//     is computed here), 2 matches per sample.
//
//     Relation to the homography. If the matched points lie on one plane
//     n^T X_db = d of the database camera (n unit, d the plane's distance), then
//     X_q = (R_rel + t_rel n^T / d) X_db and
//
//       (q, 1) ~ H (p, 1),   H = K_q (R_rel + t_rel n^T / d) K_db^-1.
//
//     With R_rel known, H is "constrained": only t_rel / d and the plane normal
//     n remain, and t_rel / d fixes the translation DIRECTION (2 dof) and its
//     size relative to the plane distance; the metric scale then comes from the
//     depths of the homography's inliers (d, or equivalently the depth of each
//     inlier on the plane). That is Liang et al.'s formulation as we read it: the
//     per-plane assumption enters in the model of the inliers (one dominant
//     plane, e.g. a store sign; matches off that plane are outliers) and in the
//     scale, which uses only that plane's depths. Using each match's own depth
//     is the generalisation: the plane term t_rel n^T X_db / d equals t_rel
//     on the plane (n^T X_db = d), so with X_db known from its depth the plane
//     parameters drop out and every match with a depth constrains the full
//     3-dof t_rel (direction and scale together) whether or not the points are
//     coplanar. A planar scene is the special case, not a requirement.
//
//     Matches whose depth is not a positive finite number are left out (their
//     inlier mask is 0); Liang et al. fill such depths from the nearest keypoint
//     that has one, which the caller can do before calling.
#ifndef VLOC_GEOMETRY_TRANSLATION_KNOWN_ROTATION_H_
#define VLOC_GEOMETRY_TRANSLATION_KNOWN_ROTATION_H_

#include <Eigen/Core>
#include <vector>

#include "common/pose.h"
#include "geometry/absolute_pose.h"

namespace vloc {

// t from one bearing (any length, f_z > 0) of the world point X with known
// camera z-depth. False when depth or f_z is not positive and finite.
bool TranslationFrom1Point(const Eigen::Vector3d& bearing, const Eigen::Vector3d& point,
                           const Eigen::Matrix3d& R, double depth, Eigen::Vector3d* t);

// Least-squares t from two bearing/point pairs (exact for noise-free data).
// False when the rays are (nearly) parallel.
bool TranslationFrom2Points(const Eigen::Vector3d bearings[2], const Eigen::Vector3d points[2],
                            const Eigen::Matrix3d& R, Eigen::Vector3d* t);

// The same over all pairs with mask != 0 (mask may be null: all).
bool TranslationFromPoints(const std::vector<Eigen::Vector3d>& bearings,
                           const std::vector<Eigen::Vector3d>& points,
                           const std::vector<char>* mask, const Eigen::Matrix3d& R,
                           Eigen::Vector3d* t);

// Gauss-Newton/Levenberg on t alone minimising the Huber-robustified pixel
// reprojection error over the masked correspondences, from *t. False with
// fewer than 2 masked points or on divergence (then *t is unchanged).
bool RefineTranslation(const std::vector<Eigen::Vector2d>& points2d,
                       const std::vector<Eigen::Vector3d>& points3d,
                       const std::vector<char>& mask, const Camera& camera,
                       const Eigen::Matrix3d& R, double huber_px, Eigen::Vector3d* t);

// Robust t with R fixed (pose->R = R on success). Uses the threshold,
// iteration, confidence, seed and refine fields of `options` (not the gravity
// ones). Returns false with fewer than 2 inliers.
bool EstimateTranslationKnownRotation(const std::vector<Eigen::Vector2d>& points2d,
                                      const std::vector<Eigen::Vector3d>& points3d,
                                      const Camera& camera, const Eigen::Matrix3d& R,
                                      const AbsolutePoseOptions& options, Pose* pose,
                                      AbsolutePoseStats* stats);

// (b): query pixels, database pixels and database z-depths (one per match),
// the two cameras, the query's world-to-camera rotation and the database
// image's world-to-camera pose. Returns the query's world-to-camera pose
// (R = R_query); the threshold is in query pixels; stats->inlier_mask has one
// entry per match.
bool EstimateTranslationConstrainedHomography(const std::vector<Eigen::Vector2d>& query_px,
                                              const std::vector<Eigen::Vector2d>& db_px,
                                              const std::vector<double>& db_depth,
                                              const Camera& query_camera,
                                              const Camera& db_camera,
                                              const Eigen::Matrix3d& R_query,
                                              const Pose& db_pose,
                                              const AbsolutePoseOptions& options,
                                              Pose* query_pose, AbsolutePoseStats* stats);

}  // namespace vloc

#endif  // VLOC_GEOMETRY_TRANSLATION_KNOWN_ROTATION_H_
