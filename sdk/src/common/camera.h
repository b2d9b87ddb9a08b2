// The one camera of the core: pinhole intrinsics in pixels, the image size they
// are for, and optional OpenCV distortion (k1, k2, p1, p2). A database image's
// camera (undistorted, at its working size), a query's intrinsics as the app
// passes them, and the working-size camera the solvers use are all this type.
// Pixel centres are at integer coordinates (OpenCV, COLMAP, kapture).
#ifndef VLOC_COMMON_CAMERA_H_
#define VLOC_COMMON_CAMERA_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace vloc {

struct Camera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  uint32_t width = 0, height = 0;  // 0 where not known (a query: the image passed)
  bool has_distortion = false;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0;

  // Unit ray through pixel `px` (undistorted), camera frame.
  Eigen::Vector3d Bearing(const Eigen::Vector2d& px) const {
    return Eigen::Vector3d((px.x() - cx) / fx, (px.y() - cy) / fy, 1.0).normalized();
  }
  // Pixel of a camera-frame point in front of the camera (z > 0), undistorted.
  Eigen::Vector2d Project(const Eigen::Vector3d& x_cam) const {
    return Eigen::Vector2d(fx * x_cam.x() / x_cam.z() + cx, fy * x_cam.y() / x_cam.z() + cy);
  }
};

// A distortion-free camera for a width x height image.
inline Camera MakeCamera(uint32_t width, uint32_t height, double fx, double fy, double cx, double cy) {
  Camera c;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  c.width = width;
  c.height = height;
  return c;
}

}  // namespace vloc

#endif  // VLOC_COMMON_CAMERA_H_
