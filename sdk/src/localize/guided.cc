#include "localize/guided.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "index/kd_forest.h"
#include "map/map_format.h"

namespace vloc {
namespace {

constexpr double kDeg = M_PI / 180.0;

double AxisAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / kDeg;
}

// The query features bucketed in square cells, compressed-row layout: the
// features of cell c are index[begin[c] .. begin[c + 1]).
class FeatureGrid {
 public:
  FeatureGrid(const std::vector<Eigen::Vector2d>& px, double width, double height, double cell)
      : cell_(cell),
        cols_(std::max(1, int(std::ceil(width / cell)))),
        rows_(std::max(1, int(std::ceil(height / cell)))) {
    begin_.assign(size_t(cols_ * rows_) + 1, 0);
    std::vector<int> cell_of(px.size());
    for (size_t i = 0; i < px.size(); ++i) {
      cell_of[i] = CellOf(px[i]);
      ++begin_[size_t(cell_of[i]) + 1];
    }
    for (size_t c = 1; c < begin_.size(); ++c) begin_[c] += begin_[c - 1];
    index_.resize(px.size());
    std::vector<uint32_t> fill(begin_.begin(), begin_.end() - 1);
    for (size_t i = 0; i < px.size(); ++i) index_[fill[size_t(cell_of[i])]++] = uint32_t(i);
  }

  // Calls fn(feature) for every feature in the cells the square
  // [x - r, x + r] x [y - r, y + r] touches.
  template <typename Fn>
  void ForEachNear(const Eigen::Vector2d& p, double r, const Fn& fn) const {
    // A damaged map's point can project to NaN: nothing is near it.
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(r)) return;
    const int c0 = Clamp(std::floor((p.x() - r) / cell_), cols_);
    const int c1 = Clamp(std::floor((p.x() + r) / cell_), cols_);
    const int r0 = Clamp(std::floor((p.y() - r) / cell_), rows_);
    const int r1 = Clamp(std::floor((p.y() + r) / cell_), rows_);
    for (int row = r0; row <= r1; ++row) {
      for (int col = c0; col <= c1; ++col) {
        const size_t c = size_t(row * cols_ + col);
        for (uint32_t k = begin_[c]; k < begin_[c + 1]; ++k) fn(index_[k]);
      }
    }
  }

 private:
  static int Clamp(int v, int n) { return std::min(std::max(v, 0), n - 1); }
  // Clamped in double first: a value beyond int's range (or NaN) converted to
  // int is undefined behaviour. NaN gives cell 0.
  static int Clamp(double v, int n) { return v > 0 ? (v < n - 1 ? int(v) : n - 1) : 0; }
  int CellOf(const Eigen::Vector2d& p) const {
    return Clamp(std::floor(p.y() / cell_), rows_) * cols_ +
           Clamp(std::floor(p.x() / cell_), cols_);
  }
  double cell_;
  int cols_, rows_;
  std::vector<uint32_t> begin_, index_;
};

}  // namespace

std::vector<uint32_t> SelectPriorCandidates(const std::vector<DatabaseView>& views,
                                            const PosePrior& prior, double camera_spacing,
                                            const GuidedOptions& o,
                                            const std::vector<char>& excluded) {
  const Eigen::Vector3d centre = prior.pose.Centre();
  const Eigen::Vector3d axis = prior.pose.R.row(2).transpose();
  const double max_angle = o.max_axis_angle_deg + o.sigmas * prior.rotation_sigma_deg;
  const double spacing = camera_spacing > 0 ? camera_spacing : 1.0;
  std::vector<std::pair<double, uint32_t>> scored;
  for (uint32_t i = 0; i < uint32_t(views.size()); ++i) {
    if (i < excluded.size() && excluded[i]) continue;
    const DatabaseView& v = views[i];
    if (!v.has_depth) continue;  // nothing to project
    const double angle = AxisAngleDeg(v.axis, axis);
    if (angle > max_angle) continue;
    scored.emplace_back((v.centre - centre).norm() / spacing + angle / 10.0, i);
  }
  const size_t n = std::min<size_t>(o.max_candidates, scored.size());
  std::partial_sort(scored.begin(), scored.begin() + long(n), scored.end());
  std::vector<uint32_t> out(n);
  for (size_t k = 0; k < n; ++k) out[k] = scored[k].second;
  return out;
}

Status GuidedMatch(const MapView& map, const std::vector<uint32_t>& candidates,
                   const PosePrior& prior, const GuidedQuery& q, const GuidedOptions& o,
                   KeypointCache* keypoints, Correspondences* out, GuidedStats* stats) {
  GuidedStats local;
  GuidedStats& s = stats ? *stats : local;
  const bool keep = s.keep_projected;
  s = GuidedStats();
  s.keep_projected = keep;
  const std::vector<Eigen::Vector2d>& qpx = *q.work_px;
  const uint32_t dim = map.descriptor_dim();
  const double f = 0.5 * q.K.fx + 0.5 * q.K.fy;  // (fx + fy) / 2 would overflow near DBL_MAX
  const double max_window = o.max_window_frac * std::max(q.width, q.height);
  // Window radius at depth z: the rotation's and the position's uncertainty
  // in pixels, plus the keypoints' own noise.
  const double rot_px = o.sigmas * prior.rotation_sigma_deg * kDeg * f;
  const double pos_px = o.sigmas * prior.position_sigma * f;
  const auto window = [&](double z) {
    return std::clamp(rot_px + pos_px / z + o.base_px, o.min_window_px, max_window);
  };
  // A zero sigma times an infinite focal length is NaN, which std::clamp passes
  // through: the grid's cell size must be a number.
  const double far_window = window(1e9);
  const FeatureGrid grid(qpx, q.width, q.height,
                         std::isfinite(far_window) ? std::clamp(far_window, 16.0, 64.0) : 64.0);

  // Per query feature: the best match so far (squared descriptor distance).
  struct Best {
    int32_t d2 = std::numeric_limits<int32_t>::max();
    uint32_t image = 0;
    uint32_t local = 0;
    Eigen::Vector3d X = Eigen::Vector3d::Zero();
    float x = 0, y = 0;
    double depth = 0;
  };
  std::vector<Best> best(qpx.size());
  const double ratio2 = o.ratio * o.ratio;

  for (uint32_t img : candidates) {
    const std::vector<DbKeypoint>* kps = nullptr;
    const Status st = keypoints->Get(img, &kps);
    if (!st.ok()) return st;
    const Pose db_pose = map.image_pose(img);
    const Camera db_cam = map.image_camera(img);
    const int8_t* db_codes = map.descriptors() + size_t(map.image_keypoint_begin(img)) * dim;
    for (size_t k = 0; k < kps->size(); ++k) {
      const DbKeypoint& kp = (*kps)[k];
      if (!kp.has_depth()) continue;
      const Eigen::Vector3d X = kp.point_id != kNoPoint
                                    ? map.point(kp.point_id).cast<double>()
                                    : DbPointFromDepth(db_pose, db_cam, kp.x, kp.y, kp.depth);
      const Eigen::Vector3d xq = prior.pose.Transform(X);
      if (xq.z() <= 1e-6) continue;
      const Eigen::Vector2d p = q.K.Project(xq);
      const double r = window(xq.z());
      if (p.x() < -r || p.y() < -r || p.x() > q.width + r || p.y() > q.height + r) continue;
      ++s.projected;
      if (keep) s.projected_px.push_back(p.cast<float>());
      const int8_t* dc = db_codes + k * dim;
      int32_t d1 = std::numeric_limits<int32_t>::max(), d2 = d1;
      uint32_t arg = UINT32_MAX;
      const double r2 = r * r;
      grid.ForEachNear(p, r, [&](uint32_t i) {
        if ((qpx[i] - p).squaredNorm() > r2) return;
        const int32_t d = Distance2(dc, q.codes + size_t(i) * dim, dim);
        if (d < d1) {
          d2 = d1;
          d1 = d;
          arg = i;
        } else if (d < d2) {
          d2 = d;
        }
      });
      if (arg == UINT32_MAX) continue;
      // With one feature in the window there is no second to compare with:
      // the ratio test needs two.
      if (d2 == std::numeric_limits<int32_t>::max() || double(d1) >= ratio2 * double(d2)) continue;
      ++s.matched;
      Best& b = best[arg];
      if (d1 < b.d2) b = {d1, img, uint32_t(k), X, kp.x, kp.y, double(kp.depth)};
    }
  }
  for (size_t i = 0; i < best.size(); ++i) {
    const Best& b = best[i];
    if (b.d2 == std::numeric_limits<int32_t>::max()) continue;
    out->Add(qpx[i], b.X, uint32_t(i), b.image, b.x, b.y, b.depth);
  }
  return Status::Ok();
}

Status MatchMapAroundPose(const MapView& map, const std::vector<DatabaseView>& views,
                          double camera_spacing, const Pose& pose, const NeighbourhoodOptions& o,
                          const GuidedQuery& q, const std::vector<char>& excluded,
                          KeypointCache* keypoints, Correspondences* out,
                          std::vector<uint32_t>* images, GuidedStats* stats) {
  PosePrior at;
  at.pose = pose;
  at.position_sigma = o.position_sigma_spacings * camera_spacing;
  at.rotation_sigma_deg = o.rotation_sigma_deg;
  GuidedOptions go;
  go.max_candidates = o.max_images;
  go.max_axis_angle_deg = o.max_axis_angle_deg;
  const std::vector<uint32_t> chosen = SelectPriorCandidates(views, at, camera_spacing, go, excluded);
  if (images != nullptr) *images = chosen;
  return GuidedMatch(map, chosen, at, q, go, keypoints, out, stats);
}

bool WithinPriorGate(const Pose& pose, const PosePrior& prior, const GuidedOptions& o) {
  const double dp = PositionError(pose, prior.pose);
  const double dr = RotationErrorDeg(pose, prior.pose);
  return dp <= o.gate_sigmas * prior.position_sigma + o.gate_floor_position &&
         dr <= o.gate_sigmas * prior.rotation_sigma_deg + o.gate_floor_rotation_deg;
}

}  // namespace vloc
