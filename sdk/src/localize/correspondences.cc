#include "localize/correspondences.h"

#include <cmath>

#include "map/map_format.h"

namespace vloc {

Eigen::Vector3d DbPointFromDepth(const Pose& pose, const Camera& cam, double x, double y,
                                 double depth) {
  const Eigen::Vector3d xc((x - cam.cx) / cam.fx * depth, (y - cam.cy) / cam.fy * depth, depth);
  return pose.R.transpose() * (xc - pose.t);
}

namespace {

Status AddMatches(const MapView& map, uint32_t image, const std::vector<Match>& matches,
                  const std::vector<Eigen::Vector2d>& q_work, KeypointCache* keypoints,
                  Correspondences* out) {
  const std::vector<DbKeypoint>* db_keypoints = nullptr;
  const Status st = keypoints->Get(image, &db_keypoints);
  if (!st.ok()) return st;
  const std::vector<DbKeypoint>& db = *db_keypoints;
  const Pose pose = map.image_pose(image);
  const Camera cam = map.image_camera(image);
  const double radius = BorrowRadius(cam);
  for (const Match& m : matches) {
    const DbKeypoint& k = db[m.db_local];
    if (k.point_id != kNoPoint) {
      out->Add(q_work[m.query], map.point(k.point_id).cast<double>(), m.query, image, k.x, k.y,
               k.depth);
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
               image, k.x, k.y, lender->depth);
    }
  }
  return Status::Ok();
}

}  // namespace

Status BuildCorrespondences(const MapView& map, const VerifiedCandidate& v,
                            const std::vector<Eigen::Vector2d>& q_work, KeypointCache* keypoints,
                            Correspondences* out) {
  return AddMatches(map, v.report.image, v.matches, q_work, keypoints, out);
}

CandidateCorrespondences::CandidateCorrespondences(
    const MapView& map, const std::vector<VerifiedCandidate>& candidates,
    const std::vector<Eigen::Vector2d>& query_px, KeypointCache* keypoints,
    const std::vector<DatabaseView>& views, double camera_spacing,
    const CandidateGroupOptions& group)
    : map_(map), candidates_(candidates), query_px_(query_px), keypoints_(keypoints), views_(views),
      radius_(group.radius_spacings * camera_spacing),
      min_cos_(std::cos(group.max_axis_deg * M_PI / 180.0)),
      own_(candidates.size()), built_(candidates.size(), 0) {}

Status CandidateCorrespondences::Own(size_t i, const Correspondences** out) {
  if (!built_[i]) {
    const VerifiedCandidate& v = candidates_[i];
    const std::vector<Match>& m = v.matches.empty() ? v.consistent : v.matches;
    const Status st = AddMatches(map_, v.report.image, m, query_px_, keypoints_, &own_[i]);
    if (!st.ok()) return st;
    built_[i] = 1;
  }
  *out = &own_[i];
  return Status::Ok();
}

Status CandidateCorrespondences::Group(size_t i, Correspondences* out, uint32_t* members) {
  *out = Correspondences();
  *members = 0;
  const DatabaseView& seed = views_[candidates_[i].report.image];
  std::vector<char> seen(query_px_.size(), 0);
  const auto add = [&](size_t k) -> Status {
    const Correspondences* c = nullptr;
    const Status st = Own(k, &c);
    if (!st.ok()) return st;
    bool gave = false;
    for (size_t j = 0; j < c->size(); ++j) {
      if (seen[c->query[j]]) continue;
      seen[c->query[j]] = 1;
      out->AddFrom(*c, j);
      gave = true;
    }
    *members += gave;
    return Status::Ok();
  };
  Status st = add(i);
  if (!st.ok() || radius_ <= 0) return st;
  // The verified neighbours first (candidates_ is sorted by verified matches).
  for (size_t k = 0; k < candidates_.size(); ++k) {
    const VerifiedCandidate& v = candidates_[k];
    if (k == i || (v.matches.empty() && v.consistent.empty())) continue;
    const DatabaseView& w = views_[v.report.image];
    if ((w.centre - seed.centre).norm() > radius_ || w.axis.dot(seed.axis) < min_cos_) continue;
    st = add(k);
    if (!st.ok()) return st;
  }
  return Status::Ok();
}

}  // namespace vloc
