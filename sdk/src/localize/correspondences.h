// Stage 4: 2D-3D correspondences from a verified candidate's matches and the
// map's sparse depth (Liang et al., IPIN 2013): a database keypoint with a 3D
// point gives it; one without lends the depth of the nearest keypoint with
// depth, within a radius, back-projected through the database camera.
#ifndef VLOC_LOCALIZE_CORRESPONDENCES_H_
#define VLOC_LOCALIZE_CORRESPONDENCES_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/status.h"
#include "localize/keypoint_cache.h"
#include "localize/verification.h"
#include "map/map_reader.h"

namespace vloc {

// 2D-3D correspondences with where each came from, as parallel arrays.
struct Correspondences {
  std::vector<Eigen::Vector2d> p2;  // query, working pixels
  std::vector<Eigen::Vector3d> p3;  // world
  std::vector<uint32_t> query;      // query keypoint
  std::vector<uint32_t> db_image;
  std::vector<Eigen::Vector2f> db_px;
  std::vector<double> db_depth;     // own or lent sparse depth
  size_t size() const { return p2.size(); }
  void Add(const Eigen::Vector2d& q, const Eigen::Vector3d& X, uint32_t qi, uint32_t img, float x,
           float y, double depth) {
    p2.push_back(q);
    p3.push_back(X);
    query.push_back(qi);
    db_image.push_back(img);
    db_px.emplace_back(x, y);
    db_depth.push_back(depth);
  }
  void AddFrom(const Correspondences& o, size_t k) {
    Add(o.p2[k], o.p3[k], o.query[k], o.db_image[k], o.db_px[k].x(), o.db_px[k].y(),
        o.db_depth[k]);
  }
};

constexpr double kBorrowRadiusFrac = 0.02;  // of the database image diagonal

// The radius, in the database image's working pixels, within which a matched
// keypoint without depth borrows the depth of the nearest one with depth; the
// map builder keeps such keypoints when asked (MapBuildOptions::keep_borrowers,
// vloc-map build --borrowers).
inline double BorrowRadius(const Camera& cam) {
  return kBorrowRadiusFrac * std::hypot(double(cam.width), double(cam.height));
}

// The world point at working pixel (x, y) of a database image with pose
// `pose` (world to camera) and camera `cam`, `depth` along its optical axis.
Eigen::Vector3d DbPointFromDepth(const Pose& pose, const Camera& cam, double x, double y,
                                 double depth);

// Appends the correspondences of `candidate`'s matches to `out`. Errors: a
// keypoint block that does not decode.
Status BuildCorrespondences(const MapView& map, const VerifiedCandidate& candidate,
                            const std::vector<Eigen::Vector2d>& query_px, KeypointCache* keypoints,
                            Correspondences* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_CORRESPONDENCES_H_
