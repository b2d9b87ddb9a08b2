// Software renderer of textured quads: per pixel, the exact ray-plane
// intersection (so texture mapping is perspective-correct and the depth exact),
// a z-buffer, trilinear mip-mapped texture sampling, alpha-tested holes.
//
// Pixel convention (OpenCV, as the kapture readers of this SDK): the centre of
// pixel (col, row) is at (col, row), so a camera point X projects to
// (fx X/Z + cx, fy Y/Z + cy) and the image centre is cx = (W - 1) / 2.
#ifndef VLOC_SIM_RENDER_H_
#define VLOC_SIM_RENDER_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/pose.h"
#include "sim/mall.h"
#include "sim/texture.h"

namespace vloc {
namespace sim {

struct PinholeCamera {
  int width = 640, height = 480;
  double fx = 500, fy = 500, cx = 319.5, cy = 239.5;
  // The same camera at another resolution (intrinsics scaled, pixel centres kept).
  PinholeCamera Scaled(double s) const;
  Eigen::Vector2d Project(const Eigen::Vector3d& x_cam) const {
    return Eigen::Vector2d(fx * x_cam.x() / x_cam.z() + cx, fy * x_cam.y() / x_cam.z() + cy);
  }
  // Ray through a pixel, with z = 1.
  Eigen::Vector3d Ray(double col, double row) const {
    return Eigen::Vector3d((col - cx) / fx, (row - cy) / fy, 1.0);
  }
};

struct RenderOptions {
  double near = 0.05;      // metres; geometry nearer than this is clipped
  bool colour = true;      // false: depth and ids only (alpha textures still tested)
  double lod_bias = -0.5;  // mip level bias (negative: sharper)
  cv::Vec3f background = cv::Vec3f(40, 40, 40);
};

struct RenderResult {
  cv::Mat colour;  // CV_32FC3, BGR in 0..255 (shade applied), if options.colour
  cv::Mat depth;   // CV_32F, z along the optical axis in metres; 0 where nothing was hit
  cv::Mat ids;     // CV_32S, index of the quad drawn (world quads, then extras), -1 for none
  size_t quads_drawn = 0;
};

class Renderer {
 public:
  Renderer(const World& world, TextureCache* cache) : world_(world), cache_(cache) {}
  // Renders the world plus `extra` quads (e.g. people; their ids follow the
  // world's) from world-to-camera pose `pose`.
  void Render(const PinholeCamera& camera, const Pose& pose, const std::vector<Quad>& extra,
              const RenderOptions& options, RenderResult* out) const;
  const World& world() const { return world_; }

 private:
  const World& world_;
  TextureCache* cache_;
};

// The quad with id `id` (world quad, or extras after it).
const Quad& QuadById(const World& world, const std::vector<Quad>& extra, int id);

}  // namespace sim
}  // namespace vloc

#endif  // VLOC_SIM_RENDER_H_
