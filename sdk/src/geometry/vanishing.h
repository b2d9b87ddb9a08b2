// Line segments (LSD) and gravity-constrained vanishing points: the vertical
// vanishing point from gravity, and the dominant HORIZONTAL vanishing
// directions that give a query's yaw (yaw_from_vp.h), for the pose method of
// Liang et al., IPIN 2013, after Hallquist & Zakhor (WACV 2013, section III: pitch and roll from the
// phone, yaw from vanishing points).
//
// Segments. cv::LineSegmentDetector with LSD_REFINE_STD (Grompone von Gioi,
// Jakubowicz, Morel & Randall, "LSD: a fast line segment detector with a false
// detection control", PAMI 2010) on an 8-bit grey copy of the image, first
// downscaled (INTER_AREA) so that its larger side is at most max_image_side.
// Endpoints are returned in pixels of the image PASSED, origin at the centre of
// pixel (0, 0) (the convention of K's cx, cy here): a working-image coordinate
// x_s maps back to x = (x_s + 0.5) / s - 0.5 for the scale factor s.
//
// Geometry (Hartley & Zisserman 2nd ed., ch. 8: the plane back-projected from
// an image line, vanishing points of directions; camera frame x right, y down,
// z forward; unit gravity g = g_cam pointing down, gravity.h). A segment p1 p2
// and the camera centre span its interpretation plane, with unit normal
//
//   n = normalize((K^-1 p1~) x (K^-1 p2~)),   p~ = (u, v, 1).
//
// Every 3-D line that images onto the segment lies in that plane, so its
// direction d satisfies n . d = 0; a direction d is the segment's vanishing
// direction when |n . d| < sin(threshold) (the angle between d and the plane;
// the image-space vanishing point is K d, at infinity when d_z = 0).
//
//  (a) Vertical: the vertical vanishing direction is g itself (VP = K g). The
//      segments with |n . g| < sin(vertical_inlier_deg) are its support. With
//      `refine_vertical`, v minimises sum_i len_i (n_i . v)^2 over them (the
//      smallest eigenvector of sum_i len_i n_i n_i^T), re-selecting the inliers
//      three times; a refined v further than max_vertical_refine_deg from g is
//      rejected (v = g kept, refined = false). By default (use_refined_vertical)
//      the refined v replaces g as "down" in (b).
//  (b) Horizontal (g below is the "down" of this step: g_cam, or the refined
//      vertical): a horizontal direction has d . g = 0 AND n_i . d = 0, so a
//      non-vertical segment votes for the single horizontal direction
//
//        d_i = normalize(n_i x g),
//
//      ill-conditioned when n_i is close to +-g (the interpretation plane is
//      nearly horizontal: the segment lies on the horizon line, where every
//      horizontal direction projects). Such segments (|n_i x g| < min_vote_sin)
//      do not vote. In the levelled frame (R_tilt, gravity.h) the vote is
//      (sin a_i, 0, cos a_i): its angle a_i = atan2(x_L, z_L), modulo pi, is
//      histogrammed (weights len_i |n_i x g|, Gaussian-smoothed circularly),
//      the peak is refined by mean-shift (circular mean of 2 a_i in a
//      +-cluster_window_deg window) and then by constrained least squares: with
//      d(a) = R_tilt^T (sin a, 0, cos a) and m_i = R_tilt n_i,
//
//        min_a sum_i len_i (n_i . d(a))^2 = sum_i len_i (m_ix sin a + m_iz cos a)^2,
//
//      the smallest eigenvector (sin a, cos a) of sum_i len_i [m_ix m_iz]^T [m_ix m_iz]
//      over the inliers |n_i . d| < sin(horizontal_inlier_deg), re-selected
//      three times. The inliers then stop voting and the next peak is sought,
//      up to max_horizontal directions with at least min_segments inliers each.
//      Under the Manhattan assumption the two strongest are 90 deg apart;
//      manhattan_error_deg = |90 - their angle|.
//      Sign: d points into the forward half of the levelled frame, i.e. its
//      angle a = atan2(x_L, z_L), the azimuth of d relative to the camera's
//      heading (+ to the right), is in (-pi/2, pi/2].
//
// World frame (map building). For a database image with known world-to-camera
// R, estimate with g_cam = R g_world; the world directions are R^T d.
// DominantWorldDirections clusters those of many images, modulo 180 deg, by
// their azimuth about g_world (gravity.h: phi from the reference axis f0), with
// the same histogram + mean-shift, and also folds all votes modulo 90 deg to
// give the building's best single Manhattan frame.
#ifndef VLOC_GEOMETRY_VANISHING_H_
#define VLOC_GEOMETRY_VANISHING_H_

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "geometry/absolute_pose.h"  // Camera

namespace vloc {

struct LineSegment {
  Eigen::Vector2d p1 = Eigen::Vector2d::Zero(), p2 = Eigen::Vector2d::Zero();  // pixels
  double Length() const { return (p2 - p1).norm(); }
};

struct LineDetectionOptions {
  // Downscale (INTER_AREA) so that max(width, height) <= this before LSD; 0 or
  // negative: run on the full image.
  int max_image_side = 640;
  // Segments shorter than this, in pixels of the WORKING (downscaled) image,
  // are dropped.
  double min_length_working_px = 12.0;
};

// LSD segments of `image` (CV_8UC1, CV_8UC3 BGR or CV_8UC4 BGRA), endpoints in
// its own pixel coordinates. Empty for an empty or unsupported image.
// `image` is taken by value so that a caller can move its last reference in:
// the full-size image is then freed as soon as the downscaled working copy
// exists, before LSD allocates its own buffers (a 1080p grey frame is 2 MB).
std::vector<LineSegment> DetectLineSegments(cv::Mat image,
                                            const LineDetectionOptions& options = {});

struct VanishingOptions {
  double vertical_inlier_deg = 1.5;
  bool refine_vertical = true;
  double max_vertical_refine_deg = 5.0;
  // Use the refined vertical (when refinement succeeded) instead of g_cam as
  // the "down" of the horizontal step. A horizontal vote d_i = n_i x down moves
  // by about delta cot(beta_i) for a gravity error delta and an interpretation
  // plane at dihedral angle beta_i to the horizontal (up to 5x at the
  // min_vote_sin limit), so an accelerometer error of 1 deg spreads the votes
  // by degrees, while the vertical refined from tens of segments was within
  // 0.05-0.5 deg of the truth on the shared real datasets (vp_test). The directions are then horizontal for the refined vertical;
  // yaw_from_vp.h levels them with the g it is given (their horizontal part).
  bool use_refined_vertical = true;
  double horizontal_inlier_deg = 1.5;
  double min_vote_sin = 0.2;  // skip votes from planes within ~11.5 deg of horizontal
  double histogram_bin_deg = 0.5;
  double histogram_sigma_deg = 1.0;  // smoothing of the vote histogram
  double cluster_window_deg = 3.0;   // mean-shift half window
  double min_separation_deg = 5.0;   // between two returned horizontal directions
  int max_horizontal = 3;
  int min_segments = 3;
  double manhattan_tolerance_deg = 5.0;
};

struct VerticalVanishingPoint {
  Eigen::Vector3d direction = Eigen::Vector3d(0, 1, 0);  // unit, camera frame, . g_cam > 0
  Eigen::Vector3d vp = Eigen::Vector3d(0, 1, 0);         // K direction (homogeneous pixel)
  double angle_to_gravity_deg = 0;                       // of the refined direction
  bool refined = false;
  int num_segments = 0;
  double total_length = 0;  // pixels
  std::vector<int> segments;
};

struct HorizontalVanishingPoint {
  Eigen::Vector3d direction = Eigen::Vector3d(0, 0, 1);  // unit, camera frame, . down = 0
  Eigen::Vector3d vp = Eigen::Vector3d(0, 0, 1);         // K direction (homogeneous pixel)
  double azimuth = 0;  // radians in (-pi/2, pi/2], relative to the camera heading (of down)
  int num_segments = 0;
  double total_length = 0;  // pixels
  std::vector<int> segments;
};

struct VanishingPoints {
  VerticalVanishingPoint vertical;
  Eigen::Vector3d down = Eigen::Vector3d(0, 1, 0);  // the "down" the horizontal step used
  std::vector<HorizontalVanishingPoint> horizontal;  // strongest (total length) first
  double manhattan_angle_deg = 0;   // angle between the two strongest, in [0, 90]
  double manhattan_error_deg = 90;  // |90 - manhattan_angle_deg|; 90 with < 2 directions
  bool manhattan = false;           // error <= manhattan_tolerance_deg
};

// Vanishing points of given segments for camera K and gravity g_cam (unit,
// down, camera frame).
VanishingPoints EstimateVanishingPoints(const std::vector<LineSegment>& segments,
                                        const Camera& camera, const Eigen::Vector3d& g_cam,
                                        const VanishingOptions& options = {});

// DetectLineSegments + EstimateVanishingPoints; `segments` (optional) receives
// the segments the indices refer to. `image` by value, as DetectLineSegments.
VanishingPoints DetectVanishingPoints(cv::Mat image, const Camera& camera,
                                      const Eigen::Vector3d& g_cam,
                                      const LineDetectionOptions& line_options = {},
                                      const VanishingOptions& options = {},
                                      std::vector<LineSegment>* segments = nullptr);

// A direction with a weight (e.g. the total segment length behind it).
struct WeightedDirection {
  Eigen::Vector3d direction = Eigen::Vector3d(0, 0, 1);
  double weight = 1.0;
};

// The horizontal directions of `vps` rotated into the world, R^T d, weighted
// by total segment length; R is the image's world-to-camera rotation, and vps
// should have been estimated with g_cam = R g_world.
std::vector<WeightedDirection> WorldHorizontalDirections(const VanishingPoints& vps,
                                                         const Eigen::Matrix3d& R_world_to_cam);

// Convenience for the map builder: detect in one database image with known
// rotation R (with g_cam = R g_world and use_refined_vertical forced off, so
// that R^T d is horizontal in the world) and return its world horizontal
// directions.
std::vector<WeightedDirection> DetectWorldHorizontalDirections(
    const cv::Mat& image, const Camera& camera, const Eigen::Matrix3d& R_world_to_cam,
    const Eigen::Vector3d& g_world, const LineDetectionOptions& line_options = {},
    const VanishingOptions& options = {});

struct DominantDirectionOptions {
  double histogram_bin_deg = 0.5;
  double histogram_sigma_deg = 1.0;
  double cluster_window_deg = 3.0;
  double min_separation_deg = 10.0;
  int max_directions = 3;
  double min_weight_fraction = 0.05;  // of the total weight, for a direction to count
  double manhattan_tolerance_deg = 5.0;
};

struct DominantDirections {
  // Horizontal unit world directions, azimuth (gravity.h) in [0, pi),
  // strongest first; weight = summed input weight within the mean-shift window.
  std::vector<WeightedDirection> directions;
  std::vector<double> azimuths;
  double manhattan_error_deg = 90;  // |90 - angle between the two strongest|
  bool manhattan = false;
  // All votes folded modulo 90 deg: the best single Manhattan frame, azimuth
  // in [0, pi/2), its two axes (the second at +90 deg), and the share of the
  // total weight within the window of either axis.
  double manhattan_azimuth = 0;
  Eigen::Vector3d manhattan_axes[2] = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0)};
  double manhattan_support = 0;
};

// Clusters world directions from many images (each is projected onto the
// horizontal plane of g_world; sign and 180-deg turns do not matter).
DominantDirections DominantWorldDirections(const std::vector<WeightedDirection>& directions,
                                           const Eigen::Vector3d& g_world,
                                           const DominantDirectionOptions& options = {});

}  // namespace vloc

#endif  // VLOC_GEOMETRY_VANISHING_H_
