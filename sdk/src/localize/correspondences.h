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
#include "localize/database_views.h"
#include "localize/keypoint_cache.h"
#include "localize/types.h"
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

// The candidates at one place. A query frame taken away from where the
// mapping cameras stood matches a stretch of neighbouring frames of the
// mapping walk, a few features each. On vloc-sim's 10,000-image mall, five
// phone frames had no verified candidate: four of them had 4 to 10 votes on
// each of several consecutive mapping frames, too few for any one to verify,
// and others verified one image with too few inliers to be believed. Their
// correspondences together hold the pose. A candidate's
// group is the candidates whose database camera stands within
// `radius_spacings` camera spacings of its own and looks within
// `max_axis_deg` of its direction; a radius of 0 makes every group the
// candidate alone.
struct CandidateGroupOptions {
  double radius_spacings = kCandidateGroupSpacings;  // LocalizerOptions' default
  double max_axis_deg = 45.0;
};

// The candidates' correspondences, each built on first use, and the
// correspondences of a candidate's group. `candidates`, `query_px`,
// `keypoints` and `views` (the map's DatabaseViews) are borrowed; the
// candidates' matches must not change while this is in use.
class CandidateCorrespondences {
 public:
  CandidateCorrespondences(const MapView& map, const std::vector<VerifiedCandidate>& candidates,
                           const std::vector<Eigen::Vector2d>& query_px, KeypointCache* keypoints,
                           const std::vector<DatabaseView>& views, double camera_spacing,
                           const CandidateGroupOptions& group);
  // Candidate i's own correspondences: from its verified matches, or, for a
  // candidate with too few matches to verify, its orientation-consistent ones.
  Status Own(size_t i, const Correspondences** out);
  // Candidate i's own correspondences, then its group's (the verified
  // candidates' before the others', each in rank order), one per query
  // feature; *members counts the candidates that gave any (i included).
  Status Group(size_t i, Correspondences* out, uint32_t* members);
  size_t num_query_features() const { return query_px_.size(); }

 private:
  const MapView& map_;
  const std::vector<VerifiedCandidate>& candidates_;
  const std::vector<Eigen::Vector2d>& query_px_;
  KeypointCache* keypoints_;
  const std::vector<DatabaseView>& views_;
  double radius_ = 0, min_cos_ = 1;
  std::vector<Correspondences> own_;
  std::vector<char> built_;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_CORRESPONDENCES_H_
