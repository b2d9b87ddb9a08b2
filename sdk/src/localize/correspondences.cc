#include "localize/correspondences.h"

#include <cmath>

#include "map/map_format.h"

namespace vloc {

Eigen::Vector3d DbPointFromDepth(const Pose& pose, const Camera& cam, double x, double y,
                                 double depth) {
  const Eigen::Vector3d xc((x - cam.cx) / cam.fx * depth, (y - cam.cy) / cam.fy * depth, depth);
  return pose.R.transpose() * (xc - pose.t);
}

Status BuildCorrespondences(const MapView& map, const VerifiedCandidate& v,
                            const std::vector<Eigen::Vector2d>& q_work, KeypointCache* keypoints,
                            Correspondences* out) {
  const std::vector<DbKeypoint>* db_keypoints = nullptr;
  const Status st = keypoints->Get(v.report.image, &db_keypoints);
  if (!st.ok()) return st;
  const std::vector<DbKeypoint>& db = *db_keypoints;
  const Pose pose = map.image_pose(v.report.image);
  const Camera cam = map.image_camera(v.report.image);
  const double radius = BorrowRadius(cam);
  for (const Match& m : v.matches) {
    const DbKeypoint& k = db[m.db_local];
    if (k.point_id != kNoPoint) {
      out->Add(q_work[m.query], map.point(k.point_id).cast<double>(), m.query, v.report.image, k.x,
               k.y, k.depth);
      continue;
    }
    double best = radius * radius;
    const DbKeypoint* lender = nullptr;
    for (const DbKeypoint& o : db) {
      if (!o.has_depth()) continue;
      const double d2 = (o.x - k.x) * (o.x - k.x) + (o.y - k.y) * (o.y - k.y);
      if (d2 < best) { best = d2; lender = &o; }
    }
    if (lender) {
      out->Add(q_work[m.query], DbPointFromDepth(pose, cam, k.x, k.y, lender->depth), m.query,
               v.report.image, k.x, k.y, lender->depth);
    }
  }
  return Status::Ok();
}

}  // namespace vloc
