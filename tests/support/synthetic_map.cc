#include "synthetic_map.h"

#include <cmath>
#include <random>

#include "mapping/kd_forest_builder.h"

namespace vloc {

MapData MakeSyntheticMap(uint32_t num_images, uint32_t points_per_image, uint32_t dim,
                         bool with_index, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  MapData m;
  m.source = "synthetic";
  m.created_unix_s = 1700000000;
  m.gravity_known = true;
  m.gravity_world = Eigen::Vector3d(0, 1, 0);
  m.descriptor_dim = dim;
  m.codec.input_dim = kSiftDim;
  m.codec.output_dim = dim;
  m.codec.scale = 100.f;
  m.codec.mean.assign(kSiftDim, 0.01f);
  m.codec.basis.assign(size_t(dim) * kSiftDim, 0.f);
  for (uint32_t r = 0; r < dim; ++r) m.codec.basis[size_t(r) * kSiftDim + r] = 1.f;
  // Points on a cylinder wall of radius 5 around the origin, y in [-1, 1].
  const uint32_t num_points = num_images * points_per_image / 2;
  for (uint32_t i = 0; i < num_points; ++i) {
    const double a = 2 * M_PI * (u(rng) + 1) / 2;
    m.points.emplace_back(float(5 * std::cos(a)), float(u(rng)), float(5 * std::sin(a)));
  }
  for (uint32_t i = 0; i < num_images; ++i) {
    MapImageData im;
    im.name = "images/synthetic_" + std::to_string(i) + ".png";
    const double yaw = 2 * M_PI * i / num_images;
    // Camera at radius 1 looking outward (optical axis +z towards the wall).
    const Eigen::Vector3d centre(std::cos(yaw), 0, std::sin(yaw));
    const Eigen::Vector3d z = centre.normalized(), y(0, 1, 0), x = y.cross(z);
    im.pose.R.row(0) = x.transpose();
    im.pose.R.row(1) = y.transpose();
    im.pose.R.row(2) = z.transpose();
    im.pose.t = -im.pose.R * centre;
    im.camera = MakeCamera(640, 480, 500, 500, 319.5, 239.5);
    for (uint32_t p = 0; p < num_points && im.keypoints.size() < points_per_image; ++p) {
      const Eigen::Vector3d xc = im.pose.Transform(m.points[p].cast<double>());
      if (xc.z() < 0.5) continue;
      const double px = 500 * xc.x() / xc.z() + 319.5, py = 500 * xc.y() / xc.z() + 239.5;
      if (px < 0 || py < 0 || px > 639 || py > 479) continue;
      DbKeypoint k;
      k.x = float(px);
      k.y = float(py);
      k.size = float(2 + 10 * (u(rng) + 1));
      k.angle_deg = float(180 * (u(rng) + 1));
      k.depth = float(xc.z());
      k.point_id = p;
      im.keypoints.push_back(k);
      for (uint32_t d = 0; d < dim; ++d) {
        im.descriptors.push_back(int8_t(std::lround(60 * std::sin(0.37 * p + 1.3 * d))));
      }
    }
    // A few keypoints without depth.
    for (int e = 0; e < 5; ++e) {
      DbKeypoint k;
      k.x = float(320 + 300 * u(rng));
      k.y = float(240 + 200 * u(rng));
      k.size = 3;
      k.angle_deg = 10;
      im.keypoints.push_back(k);
      for (uint32_t d = 0; d < dim; ++d) im.descriptors.push_back(int8_t(std::lround(100 * u(rng))));
    }
    m.images.push_back(std::move(im));
  }
  if (with_index) {
    std::vector<int8_t> all;
    for (const MapImageData& im : m.images) all.insert(all.end(), im.descriptors.begin(), im.descriptors.end());
    KdForestBuildOptions o;
    o.num_trees = 2;
    o.seed = seed;
    m.index = BuildKdForest({all.data(), all.size() / dim, dim}, o);
  }
  return m;
}

}  // namespace vloc
