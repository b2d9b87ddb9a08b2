#include "mapping/look_alikes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>
#include <utility>

#include "common/pose.h"
#include "common/timer.h"
#include "index/kd_forest.h"
#include "map/map_format.h"
#include "util/parallel.h"
#include "util/progress.h"

namespace vloc {
namespace {

struct PointPair {
  uint32_t from_point;
  uint32_t to_point;
  bool operator<(const PointPair& o) const {
    return from_point != o.from_point ? from_point < o.from_point : to_point < o.to_point;
  }
  bool operator==(const PointPair& o) const {
    return from_point == o.from_point && to_point == o.to_point;
  }
};

// to ~ R from + t over the pairs `use` (Umeyama's least squares, no scale);
// false when it is no proper rotation.
bool FitRigid(const std::vector<Eigen::Vector3f>& points, const std::vector<PointPair>& pairs,
              const std::vector<uint32_t>& use, Pose* out) {
  Eigen::Matrix3Xd a(3, use.size()), b(3, use.size());
  for (size_t k = 0; k < use.size(); ++k) {
    a.col(Eigen::Index(k)) = points[pairs[use[k]].from_point].cast<double>();
    b.col(Eigen::Index(k)) = points[pairs[use[k]].to_point].cast<double>();
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  if (!T.allFinite()) return false;
  out->R = T.topLeftCorner<3, 3>();
  out->t = T.topRightCorner<3, 1>();
  return out->R.determinant() > 0;
}

std::vector<uint32_t> InliersOf(const std::vector<Eigen::Vector3f>& points,
                                const std::vector<PointPair>& pairs, const Pose& s, double thr) {
  std::vector<uint32_t> in;
  for (uint32_t k = 0; k < pairs.size(); ++k) {
    const Eigen::Vector3d p = points[pairs[k].from_point].cast<double>();
    const Eigen::Vector3d q = points[pairs[k].to_point].cast<double>();
    if ((s.Transform(p) - q).norm() <= thr) in.push_back(k);
  }
  return in;
}

// Distinct points of the image among the pairs `use`.
uint32_t DistinctFrom(const std::vector<PointPair>& pairs, const std::vector<uint32_t>& use) {
  uint32_t n = 0;
  for (size_t k = 0; k < use.size(); ++k) {
    n += k == 0 || pairs[use[k]].from_point != pairs[use[k - 1]].from_point;
  }
  return n;  // `pairs` is sorted, so equal points are adjacent in `use`
}

// The points span a surface, not a line: their second principal spread
// exceeds `thr` (a transform from points on a line leaves a rotation free).
bool SpansSurface(const std::vector<Eigen::Vector3f>& points, const std::vector<PointPair>& pairs,
                  const std::vector<uint32_t>& use, double thr) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (uint32_t k : use) mean += points[pairs[k].from_point].cast<double>();
  mean /= double(use.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (uint32_t k : use) {
    const Eigen::Vector3d d = points[pairs[k].from_point].cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= double(use.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending
  return eig.info() == Eigen::Success && std::sqrt(std::max(0.0, eig.eigenvalues()(1))) > thr;
}

}  // namespace

std::vector<LookAlikeLink> FindLookAlikes(const MapData& m, const DescriptorSet& codes,
                                          const LookAlikeOptions& o, unsigned threads, bool quiet,
                                          LookAlikeReport* report) {
  Timer timer;
  LookAlikeReport rep;
  std::vector<LookAlikeLink> links;
  const size_t n = m.images.size();
  std::vector<uint64_t> begin(n + 1, 0);  // each image's first row in `codes`
  for (size_t i = 0; i < n; ++i) begin[i + 1] = begin[i] + m.images[i].keypoints.size();
  std::vector<Eigen::Vector3d> centres(n);
  for (size_t i = 0; i < n; ++i) centres[i] = m.images[i].pose.Centre();
  const double spacing = MedianCameraSpacing(centres);
  rep.not_searched = !m.gravity_known ? "they need the map's gravity (--gravity)"
                     : m.index.num_trees == 0 ? "the map has no retrieval index"
                     : n < 2 || spacing <= 0  ? "the map has fewer than two camera positions"
                     : codes.num_points != begin[n] || codes.dim != m.descriptor_dim
                         ? "the descriptors do not match the map's keypoints"
                         : nullptr;
  if (rep.not_searched) {
    if (report) *report = rep;
    return links;
  }
  const double sep = o.separation * spacing;
  const double thr = o.inlier_spacings * spacing;
  const KdForestView view = ViewOf(m.index, codes);
  const Eigen::Vector3d down = m.gravity_world.normalized();
  const double min_cos_tilt = std::cos(o.max_tilt_deg * M_PI / 180.0);
  std::vector<std::vector<LookAlikeLink>> per_image(n);
  Progress progress("look-alikes", n, quiet);
  ParallelFor(n, threads, [&](size_t i) {
    const MapImageData& im = m.images[i];
    KdSearcher searcher(view);
    KdSearchOptions so;
    so.k = o.neighbours;
    so.max_checks = o.max_checks;
    std::vector<Neighbour> found;
    // Matches of the image's points to points at other places, by the image
    // they land in.
    std::unordered_map<uint32_t, std::vector<PointPair>> by_image;
    for (size_t k = 0; k < im.keypoints.size(); ++k) {
      const uint32_t p = im.keypoints[k].point_id;
      if (p == kNoPoint) continue;
      if (!searcher.Search(codes.data + (begin[i] + k) * codes.dim, so, &found)) continue;
      for (const Neighbour& x : found) {
        const size_t j = size_t(std::upper_bound(begin.begin(), begin.end(), uint64_t(x.index)) -
                                begin.begin()) - 1;
        if (j == i || j >= n) continue;
        const uint32_t q = m.images[j].keypoints[x.index - begin[j]].point_id;
        if (q == kNoPoint || q == p || (centres[j] - centres[i]).norm() <= sep ||
            (m.points[q] - m.points[p]).norm() <= sep) {
          continue;
        }
        by_image[uint32_t(j)].push_back({p, q});
      }
    }
    // The groups large enough, largest first.
    std::vector<std::pair<uint32_t, uint32_t>> order;  // (distinct pairs, image)
    for (auto& [j, pairs] : by_image) {
      std::sort(pairs.begin(), pairs.end());
      pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
      if (pairs.size() >= o.min_inliers) order.push_back({uint32_t(pairs.size()), j});
    }
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    std::mt19937_64 rng(o.seed + i);
    std::vector<LookAlikeLink>& out = per_image[i];
    size_t fitted = 0;
    for (const auto& [size, j] : order) {
      // At most three fits per link kept: the largest groups are the likely
      // copies, and each fit is a RANSAC over its pairs.
      if (out.size() >= o.max_links || fitted >= 3 * size_t(o.max_links)) break;
      // One link per copy's place: the first group there had the most pairs.
      bool place_known = false;
      for (const LookAlikeLink& l : out) place_known |= (centres[l.to] - centres[j]).norm() <= sep;
      if (place_known) continue;
      ++fitted;
      const std::vector<PointPair>& pairs = by_image[j];
      std::uniform_int_distribution<uint32_t> pick(0, uint32_t(pairs.size() - 1));
      std::vector<uint32_t> best;
      for (uint32_t it = 0; it < o.ransac_iterations; ++it) {
        std::vector<uint32_t> sample = {pick(rng), pick(rng), pick(rng)};
        if (sample[0] == sample[1] || sample[0] == sample[2] || sample[1] == sample[2]) continue;
        Pose s;
        if (!FitRigid(m.points, pairs, sample, &s)) continue;
        std::vector<uint32_t> in = InliersOf(m.points, pairs, s, thr);
        if (in.size() > best.size()) best = std::move(in);
      }
      if (best.size() < 3) continue;
      Pose s;
      if (!FitRigid(m.points, pairs, best, &s)) continue;
      best = InliersOf(m.points, pairs, s, thr);  // again, on the refit
      if (best.size() < 3 || !FitRigid(m.points, pairs, best, &s)) continue;
      if (DistinctFrom(pairs, best) < o.min_inliers || !SpansSurface(m.points, pairs, best, thr)) {
        continue;
      }
      if ((s.R * down).dot(down) < min_cos_tilt) continue;
      LookAlikeLink l;
      l.from = uint32_t(i);
      l.to = j;
      l.inliers = DistinctFrom(pairs, best);
      l.transform = s;
      out.push_back(l);
    }
    std::sort(out.begin(), out.end(),
              [](const LookAlikeLink& a, const LookAlikeLink& b) { return a.to < b.to; });
    progress.Advance();
  });
  progress.Finish();
  for (std::vector<LookAlikeLink>& v : per_image) {
    rep.images_with_links += !v.empty();
    links.insert(links.end(), v.begin(), v.end());
  }
  rep.links = uint32_t(links.size());
  rep.seconds = timer.ElapsedMs() / 1000.0;
  if (report) *report = rep;
  return links;
}

}  // namespace vloc
