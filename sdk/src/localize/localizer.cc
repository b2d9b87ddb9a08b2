#include "localize/localizer.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <cmath>
#include <numeric>

#include "common/timer.h"
#include "features/descriptor_codec.h"
#include "features/image_convert.h"
#include "features/sift.h"
#include "geometry/absolute_pose.h"
#include "geometry/translation_known_rotation.h"
#include "geometry/vanishing.h"
#include "geometry/yaw_from_vp.h"
#include "map/map_format.h"

namespace vloc {
namespace {

constexpr size_t kCacheImages = 64;
constexpr uint32_t kNeighbours = 8;       // k of the k-NN search per query descriptor
constexpr float kRatio2 = 0.8f * 0.8f;    // Lowe's ratio, on squared distances
constexpr double kOrientationTol = 0.2;   // radians, seed 000
constexpr uint32_t kMinVotes = 6;
// A candidate with fewer votes than this share of the best one's is not worth a
// RANSAC: on real data it never out-verified the leader, and wrong candidates
// (low inlier ratios) are exactly where RANSAC runs to its iteration cap.
constexpr double kMinVoteShare = 0.15;
constexpr int kVerifyIterations = 500;
constexpr uint32_t kMinVerified = 12;
constexpr double kVerifyPx = 3.0;         // F-RANSAC threshold, working pixels
constexpr double kBorrowRadiusFrac = 0.02;// of the database image diagonal
constexpr size_t kMaxYawCandidates = 8;

bool Finite(double v) { return std::isfinite(v); }

struct Match {
  uint32_t query;     // query keypoint
  uint32_t db_local;  // keypoint within the database image
};

// Keeps matches whose orientation change agrees, within `tol`, with the most
// common change (the seed compares raw angles; taking the mode instead keeps the
// test valid when the phone is rolled relative to the database camera).
std::vector<Match> OrientationConsistent(const std::vector<Match>& m,
                                         const std::vector<float>& q_angle,
                                         const std::vector<DbKeypoint>& db, double tol) {
  const int bins = 72;
  std::vector<double> d(m.size());
  std::vector<int> hist(bins, 0);
  for (size_t i = 0; i < m.size(); ++i) {
    double a = (q_angle[m[i].query] - db[m[i].db_local].angle_deg) * M_PI / 180.0;
    a = std::fmod(a, 2 * M_PI);
    if (a < 0) a += 2 * M_PI;
    d[i] = a;
    hist[std::min(bins - 1, int(a / (2 * M_PI) * bins))]++;
  }
  // Mode by a circular window of +-tol over the histogram.
  const int half = std::max(1, int(std::ceil(tol / (2 * M_PI) * bins)));
  int best_bin = 0, best = -1;
  for (int b = 0; b < bins; ++b) {
    int s = 0;
    for (int o = -half; o <= half; ++o) s += hist[(b + o + bins) % bins];
    if (s > best) { best = s; best_bin = b; }
  }
  // Refine the centre as the circular mean of the window's members.
  const double c0 = (best_bin + 0.5) * 2 * M_PI / bins;
  double sx = 0, sy = 0;
  for (double a : d) {
    const double diff = std::remainder(a - c0, 2 * M_PI);
    if (std::fabs(diff) <= (half + 0.5) * 2 * M_PI / bins) { sx += std::cos(a); sy += std::sin(a); }
  }
  const double centre = std::atan2(sy, sx);
  std::vector<Match> out;
  for (size_t i = 0; i < m.size(); ++i) {
    if (std::fabs(std::remainder(d[i] - centre, 2 * M_PI)) <= tol) out.push_back(m[i]);
  }
  return out;
}

Eigen::Vector3d DbPointFromDepth(const Pose& pose, const PinholeCamera& cam, double x, double y,
                                 double depth) {
  const Eigen::Vector3d xc((x - cam.cx) / cam.fx * depth, (y - cam.cy) / cam.fy * depth, depth);
  return pose.R.transpose() * (xc - pose.t);
}

}  // namespace

Solver Localizer::AutoSolver(bool can_use_gravity) {
  return can_use_gravity ? Solver::kUpright : Solver::kPnp;
}

Localizer::Localizer(const MapView* map, const LocalizerOptions& options)
    : map_(map), opt_(options), searcher_(map->index()) {
  {
    std::vector<Eigen::Vector3d> dirs;
    std::vector<double> weights;
    bool manhattan = false;
    if (map->building_directions(&dirs, &weights, &manhattan)) {
      for (size_t i = 0; i < dirs.size(); ++i) building_.directions.push_back({dirs[i], weights[i]});
      building_.manhattan = manhattan;
      has_building_ = true;
    }
  }
  size_t nr = 0, np = 0;
  const float* r = map->confidence_retrieval(&nr);
  const float* p = map->confidence_pose(&np);
  if (nr && np) ConfidenceModel::Parse(r, nr, p, np, &model_);  // malformed: stay uncalibrated
  // Median nearest-neighbour spacing of the database cameras (a sample of at
  // most 256 images), the unit of the retrieval-proximity feature.
  const uint32_t n = map->num_images();
  std::vector<double> nn;
  const uint32_t step = std::max<uint32_t>(1, n / 256);
  for (uint32_t i = 0; i < n; i += step) {
    const Eigen::Vector3d ci = map->image_pose(i).Centre();
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t j = 0; j < n; ++j) {
      if (j != i) best = std::min(best, (map->image_pose(j).Centre() - ci).norm());
    }
    if (std::isfinite(best) && best > 0) nn.push_back(best);
  }
  if (!nn.empty()) {
    std::nth_element(nn.begin(), nn.begin() + long(nn.size() / 2), nn.end());
    camera_spacing_ = nn[nn.size() / 2];
  }
}

Status Localizer::ValidateOptions(const LocalizerOptions& o) {
  if (o.max_image_size < 64 || o.max_image_size > 8192) {
    return {StatusCode::kInvalidArgument, "max_image_size must be 64 to 8192"};
  }
  if (o.max_features < 16 || o.max_features > 65536) {
    return {StatusCode::kInvalidArgument, "max_features must be 16 to 65536"};
  }
  if (o.num_candidates < 1 || o.num_candidates > 1000 || o.num_pose_candidates < 1) {
    return {StatusCode::kInvalidArgument, "num_candidates and num_pose_candidates must be >= 1"};
  }
  if (o.kd_max_checks < 1 || o.min_inliers < 4 || o.ransac_max_iterations < 1) {
    return {StatusCode::kInvalidArgument,
            "kd_max_checks, ransac_max_iterations must be >= 1 and min_inliers >= 4"};
  }
  if (!(o.reprojection_error_px > 0) || !Finite(o.reprojection_error_px)) {
    return {StatusCode::kInvalidArgument, "reprojection_error_px must be a positive number"};
  }
  if (uint32_t(o.solver) >= kNumSolvers) return {StatusCode::kInvalidArgument, "unknown solver"};
  return Status::Ok();
}

Status Localizer::Keypoints(uint32_t image, const std::vector<DbKeypoint>** out) {
  auto it = cache_index_.find(image);
  if (it != cache_index_.end()) {
    cache_.splice(cache_.begin(), cache_, it->second);
    *out = &it->second->second;
    return Status::Ok();
  }
  std::vector<DbKeypoint> kps;
  const Status st = map_->DecodeKeypoints(image, &kps);
  if (!st.ok()) return st;
  cache_.emplace_front(image, std::move(kps));
  cache_index_[image] = cache_.begin();
  if (cache_.size() > kCacheImages) {
    cache_index_.erase(cache_.back().first);
    cache_.pop_back();
  }
  *out = &cache_.front().second;
  return Status::Ok();
}

Status Localizer::Localize(const ImageView& image, const QueryIntrinsics& camera,
                           const GravityReading* gravity, LocalizeResult* result,
                           LocalizeDetails* details) {
  Timer total, lap;
  *result = LocalizeResult();
  auto invalid = [&](const std::string& why) { return Status(StatusCode::kInvalidArgument, why); };
  // Inputs.
  if (!(camera.fx > 0) || !(camera.fy > 0) || !Finite(camera.fx) || !Finite(camera.fy) ||
      !Finite(camera.cx) || !Finite(camera.cy)) {
    return invalid("camera intrinsics must be finite with fx, fy > 0 (pixels of the image passed)");
  }
  if (camera.has_distortion &&
      !(Finite(camera.k1) && Finite(camera.k2) && Finite(camera.p1) && Finite(camera.p2))) {
    return invalid("camera distortion coefficients must be finite");
  }
  Eigen::Vector3d g_cam = Eigen::Vector3d::Zero();
  const bool have_gravity = gravity != nullptr;
  if (have_gravity) {
    const Eigen::Vector3d v(gravity->v[0], gravity->v[1], gravity->v[2]);
    if (!v.allFinite() || v.norm() < 1e-6) {
      return invalid("gravity must be a finite, non-zero vector (pass NULL when there is none)");
    }
    if (gravity->kind == GravityKind::kDirection) {
      g_cam = v.normalized();
    } else if (gravity->kind == GravityKind::kAccelerometer) {
      g_cam = -v.normalized();  // specific force points away from the ground
    } else {
      return invalid("unknown gravity kind");
    }
  }
  const bool vp_solver =
      opt_.solver == Solver::kVpHomography || opt_.solver == Solver::kVpTranslation;
  if ((opt_.solver == Solver::kUpright || vp_solver) && (!have_gravity || !map_->gravity_known())) {
    return invalid(have_gravity ? "this solver needs a map built with --gravity"
                                : "this solver needs a gravity vector");
  }
  if (vp_solver && !has_building_) {
    return invalid("the vanishing-point solvers need a map with building directions "
                   "(build it with --gravity)");
  }
  cv::Mat gray;
  {
    const Status st = ImageToGray(image, &gray);
    if (!st.ok()) return invalid(st.message);
  }
  result->times.convert_ms = lap.LapMs();

  // 1. Features, undistorted, in working pixels.
  SiftFeatures sf;
  ExtractSift(gray, opt_.max_image_size, opt_.max_features, &sf);
  const double s = sf.scale;
  const size_t nq = sf.keypoints.size();
  result->num_features = uint32_t(nq);
  std::vector<cv::Point2f> q_px(nq);
  for (size_t i = 0; i < nq; ++i) q_px[i] = sf.keypoints[i].pt;
  if (camera.has_distortion && nq > 0) {
    const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const cv::Vec4d dist(camera.k1, camera.k2, camera.p1, camera.p2);
    std::vector<cv::Point2f> und;
    cv::undistortPoints(q_px, und, K, dist, cv::noArray(), K);
    q_px = und;
  }
  std::vector<Eigen::Vector2d> q_work(nq);
  std::vector<float> q_angle(nq);
  for (size_t i = 0; i < nq; ++i) {
    q_work[i] = (Eigen::Vector2d(q_px[i].x, q_px[i].y).array() + 0.5) * s - 0.5;
    q_angle[i] = sf.keypoints[i].angle;
  }
  const PinholeK Kq{camera.fx * s, camera.fy * s, (camera.cx + 0.5) * s - 0.5,
                    (camera.cy + 0.5) * s - 0.5};
  std::vector<int8_t> codes(nq * map_->descriptor_dim());
  if (nq > 0) {
    EncodeDescriptors(map_->codec(), sf.descriptors.ptr<float>(0), nq, codes.data());
  }
  result->times.extract_ms = lap.LapMs();

  // 2. Nearest neighbours in the kd-forest.
  const uint32_t dim = map_->descriptor_dim();
  std::vector<std::vector<Neighbour>> nn(nq);
  if (map_->has_index()) {
    const KdSearchOptions so{kNeighbours, opt_.kd_max_checks};
    for (size_t i = 0; i < nq; ++i) searcher_.Search(&codes[i * dim], so, &nn[i]);
  } else {
    for (size_t i = 0; i < nq; ++i) LinearSearch(map_->descriptor_set(), &codes[i * dim], kNeighbours, &nn[i]);
  }
  result->times.search_ms = lap.LapMs();

  // 3. Votes: a query descriptor votes for an image when its best neighbour there
  // passes the ratio test against the second best there (or, when the search
  // found only one there, against the farthest neighbour found at all).
  std::unordered_map<uint32_t, std::vector<Match>> tentative;
  for (size_t i = 0; i < nq; ++i) {
    const std::vector<Neighbour>& n = nn[i];
    if (n.empty()) continue;
    const float far = float(n.back().distance2);
    for (size_t a = 0; a < n.size(); ++a) {
      const uint32_t img = map_->image_of_keypoint(n[a].index);
      bool first_in_image = true;
      for (size_t b = 0; b < a && first_in_image; ++b) {
        first_in_image = map_->image_of_keypoint(n[b].index) != img;
      }
      if (!first_in_image) continue;
      float second = far;
      bool found_second = false;
      for (size_t b = a + 1; b < n.size(); ++b) {
        if (map_->image_of_keypoint(n[b].index) == img) {
          second = float(n[b].distance2);
          found_second = true;
          break;
        }
      }
      const float d1 = float(n[a].distance2);
      const bool pass = found_second || n.size() >= kNeighbours ? d1 < kRatio2 * second
                                                                : a == 0;
      if (pass) {
        tentative[img].push_back({uint32_t(i), n[a].index - map_->image_keypoint_begin(img)});
      }
    }
  }
  std::vector<std::pair<uint32_t, uint32_t>> ranked;  // (votes, image)
  uint32_t total_votes = 0;
  for (const auto& [img, m] : tentative) {
    if (img < excluded_.size() && excluded_[img]) continue;
    ranked.emplace_back(uint32_t(m.size()), img);
    total_votes += uint32_t(m.size());
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  if (ranked.size() > opt_.num_candidates) ranked.resize(opt_.num_candidates);
  if (details) details->total_votes = total_votes;
  if (!ranked.empty()) result->db_image_index = ranked[0].second;
  result->times.vote_ms = lap.LapMs();

  // 4. Geometric verification per candidate.
  struct Verified {
    CandidateReport report;
    std::vector<Match> matches;  // F-inliers
  };
  std::vector<Verified> cands;
  for (const auto& [votes, img] : ranked) {
    Verified v;
    v.report.image = img;
    v.report.votes = votes;
    const std::vector<Match>& m = tentative[img];
    v.report.matches = uint32_t(m.size());
    const double gate = std::max<double>(kMinVotes, kMinVoteShare * ranked[0].first);
    if (votes >= gate) {
      const std::vector<DbKeypoint>* db_keypoints = nullptr;
      const Status st = Keypoints(img, &db_keypoints);
      if (!st.ok()) return st;
      const std::vector<DbKeypoint>& db = *db_keypoints;
      const std::vector<Match> oc = OrientationConsistent(m, q_angle, db, kOrientationTol);
      v.report.orientation_ok = uint32_t(oc.size());
      if (oc.size() >= kMinVerified) {
        std::vector<cv::Point2f> a, b;
        for (const Match& x : oc) {
          a.emplace_back(float(q_work[x.query].x()), float(q_work[x.query].y()));
          b.emplace_back(db[x.db_local].x, db[x.db_local].y);
        }
        std::vector<uchar> mask;
        cv::Mat F = cv::findFundamentalMat(a, b, cv::USAC_FAST, kVerifyPx, 0.999,
                                           kVerifyIterations, mask);
        if (!F.empty() && mask.size() == oc.size()) {
          for (size_t k = 0; k < oc.size(); ++k) {
            if (mask[k]) v.matches.push_back(oc[k]);
          }
        }
        v.report.verified = uint32_t(v.matches.size());
      }
    }
    cands.push_back(std::move(v));
  }
  std::stable_sort(cands.begin(), cands.end(), [](const Verified& a, const Verified& b) {
    return a.report.verified > b.report.verified;
  });
  if (!cands.empty() && cands[0].report.verified > 0) result->db_image_index = cands[0].report.image;
  result->num_verified = cands.empty() ? 0 : cands[0].report.verified;
  result->times.verify_ms = lap.LapMs();

  // 5. Pose: 2D-3D from the sparse depth; where a matched database keypoint has
  // none, the nearest keypoint with depth lends it (seed 000), within a radius.
  AbsolutePoseOptions po;
  po.max_reprojection_error_px = opt_.reprojection_error_px;
  po.max_iterations = opt_.ransac_max_iterations;
  po.seed = opt_.random_seed;
  const bool can_use_gravity = map_->gravity_known() && have_gravity;
  Solver solver = opt_.solver;
  if (solver == Solver::kAuto) solver = AutoSolver(can_use_gravity);
  if (can_use_gravity) {
    po.gravity_cam = g_cam;
    po.gravity_world = map_->gravity_world();
  }
  // Rotation hypotheses from gravity and vanishing points (seed 000 III),
  // computed on first use: line detection costs 10-30 ms.
  std::vector<YawCandidate> yaws;
  bool have_yaws = false;
  auto yaw_candidates = [&]() -> const std::vector<YawCandidate>& {
    if (have_yaws) return yaws;
    have_yaws = true;
    const PinholeK Korig{camera.fx, camera.fy, camera.cx, camera.cy};
    const VanishingPoints vps = DetectVanishingPoints(gray, Korig, g_cam);
    const Eigen::Vector3d down = vps.vertical.refined ? vps.down : g_cam;
    YawFromVpOptions yo;
    yo.manhattan = building_.manhattan;
    yaws = YawCandidatesFromVanishingPoints(down, vps, building_, map_->gravity_world(), yo);
    if (yaws.size() > kMaxYawCandidates) yaws.resize(kMaxYawCandidates);
    return yaws;
  };
  // 2D-3D correspondences with where each came from.
  struct Correspondences {
    std::vector<Eigen::Vector2d> p2;  // query, working pixels
    std::vector<Eigen::Vector3d> p3;  // world
    std::vector<uint32_t> query;      // query keypoint
    std::vector<uint32_t> db_image;
    std::vector<Eigen::Vector2f> db_px;
    std::vector<double> db_depth;     // own or lent sparse depth
    void Add(const Eigen::Vector2d& q, const Eigen::Vector3d& X, uint32_t qi, uint32_t img,
             float x, float y, double depth) {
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
  auto correspondences = [&](const Verified& v, Correspondences* out) -> Status {
    const std::vector<DbKeypoint>* db_keypoints = nullptr;
    const Status st = Keypoints(v.report.image, &db_keypoints);
    if (!st.ok()) return st;
    const std::vector<DbKeypoint>& db = *db_keypoints;
    const Pose pose = map_->image_pose(v.report.image);
    const PinholeCamera cam = map_->image_camera(v.report.image);
    const double radius = kBorrowRadiusFrac * std::hypot(double(cam.width), double(cam.height));
    for (const Match& m : v.matches) {
      const DbKeypoint& k = db[m.db_local];
      if (k.point_id != kNoPoint) {
        out->Add(q_work[m.query], map_->point(k.point_id).cast<double>(), m.query,
                 v.report.image, k.x, k.y, k.depth);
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
  };
  Pose best_pose;
  AbsolutePoseStats best_stats;
  Solver best_solver = Solver::kAuto;
  bool have_pose = false;
  uint32_t tried = 0;
  // The pool holds one correspondence per query keypoint: the one from the
  // best-ranked candidate that has it, so no inlier is counted twice.
  Correspondences pool;
  const std::vector<Eigen::Vector2d>& pool2 = pool.p2;
  const std::vector<Eigen::Vector3d>& pool3 = pool.p3;
  std::vector<char> in_pool(nq, 0);
  for (Verified& v : cands) {
    if (v.report.verified < kMinVerified) break;
    Correspondences c;
    {
      const Status st = correspondences(v, &c);
      if (!st.ok()) return st;
    }
    const std::vector<Eigen::Vector2d>& p2 = c.p2;
    const std::vector<Eigen::Vector3d>& p3 = c.p3;
    for (size_t k = 0; k < p2.size(); ++k) {
      if (in_pool[c.query[k]]) continue;
      in_pool[c.query[k]] = 1;
      pool.AddFrom(c, k);
    }
    if (tried >= opt_.num_pose_candidates) continue;  // still pooled below
    ++tried;
    Pose pose;
    AbsolutePoseStats stats;
    Solver produced_by = Solver::kAuto;
    bool solved = false;
    // One solver's attempt on this candidate's correspondences.
    auto attempt = [&](Solver which) {
      if (p2.size() < 4) return;
      Pose cp;
      AbsolutePoseStats cs;
      bool ok = false;
      if (which == Solver::kPnp || which == Solver::kUpright) {
        AbsolutePoseOptions o = po;
        o.use_gravity = which == Solver::kUpright;
        ok = EstimateAbsolutePose(p2, p3, Kq, o, &cp, &cs);
      } else {
        // Each yaw candidate fixes the rotation; the feature matches pick one.
        const Pose db_pose = map_->image_pose(v.report.image);
        const PinholeCamera dc = map_->image_camera(v.report.image);
        const PinholeK Kdb{dc.fx, dc.fy, dc.cx, dc.cy};
        std::vector<Eigen::Vector2d> db2(c.db_px.size());
        for (size_t k = 0; k < db2.size(); ++k) db2[k] = c.db_px[k].cast<double>();
        for (const YawCandidate& y : yaw_candidates()) {
          Pose yp;
          AbsolutePoseStats ys;
          const bool yok = which == Solver::kVpHomography
                               ? EstimateTranslationConstrainedHomography(p2, db2, c.db_depth, Kq, Kdb,
                                                                          y.R, db_pose, po, &yp, &ys)
                               : EstimateTranslationKnownRotation(p2, p3, Kq, y.R, po, &yp, &ys);
          if (yok && (!ok || ys.num_inliers > cs.num_inliers)) {
            cp = yp;
            cs = ys;
            ok = true;
          }
        }
      }
      if (ok && (!solved || cs.num_inliers > stats.num_inliers)) {
        pose = cp;
        stats = cs;
        produced_by = which;
        solved = true;
      }
    };
    attempt(solver);
    // AUTO falls back when the first choice finds too little support: a bad
    // accelerometer reading (a phone in motion) can mislead the upright
    // solver, and vanishing points can rescue a query with very few matches.
    if (opt_.solver == Solver::kAuto && (!solved || stats.num_inliers < opt_.min_inliers)) {
      if (solver == Solver::kUpright) attempt(Solver::kPnp);
      if ((!solved || stats.num_inliers < opt_.min_inliers) && can_use_gravity && has_building_) {
        attempt(Solver::kVpTranslation);
      }
    }
    if (solved) {
      v.report.pose_inliers = stats.num_inliers;
      if (!have_pose || stats.num_inliers > best_stats.num_inliers) {
        best_pose = pose;
        best_stats = stats;
        best_solver = produced_by;
        have_pose = true;
        result->num_matches = uint32_t(p2.size());
      }
    }
  }
  // Re-score the best pose on the matches of every verified candidate and refine
  // on the union of inliers (seed 001 re-ranks candidate poses the same way).
  if (have_pose && pool2.size() > result->num_matches) {
    const double thr2 = po.max_reprojection_error_px * po.max_reprojection_error_px;
    std::vector<char> mask(pool2.size(), 0);
    uint32_t count = 0;
    for (size_t i = 0; i < pool2.size(); ++i) {
      const Eigen::Vector3d xc = best_pose.Transform(pool3[i]);
      if (xc.z() > 0 && (Kq.Project(xc) - pool2[i]).squaredNorm() < thr2) { mask[i] = 1; ++count; }
    }
    Pose refined = best_pose;
    if (count > best_stats.num_inliers &&
        RefineAbsolutePose(pool2, pool3, mask, Kq, po.max_reprojection_error_px, &refined)) {
      uint32_t n2 = 0;
      double err = 0;
      for (size_t i = 0; i < pool2.size(); ++i) {
        const Eigen::Vector3d xc = refined.Transform(pool3[i]);
        if (xc.z() <= 0) continue;
        const double e2 = (Kq.Project(xc) - pool2[i]).squaredNorm();
        if (e2 < thr2) { ++n2; err += std::sqrt(e2); }
      }
      if (n2 >= count) {
        best_pose = refined;
        best_stats.num_inliers = n2;
        best_stats.mean_reprojection_error_px = n2 ? err / n2 : 0;
        result->num_matches = uint32_t(pool2.size());
      }
    }
  }
  result->times.pose_ms = lap.LapMs();
  if (details) {
    details->candidates.clear();
    for (const Verified& v : cands) details->candidates.push_back(v.report);
    // The final inliers, in original query pixels, for match overlays.
    details->inliers.clear();
    const double thr2 = po.max_reprojection_error_px * po.max_reprojection_error_px;
    for (size_t i = 0; have_pose && i < pool2.size(); ++i) {
      const Eigen::Vector3d xc = best_pose.Transform(pool3[i]);
      if (xc.z() <= 0 || (Kq.Project(xc) - pool2[i]).squaredNorm() >= thr2) continue;
      const cv::Point2f& qo = sf.keypoints[pool.query[i]].pt;
      details->inliers.push_back({Eigen::Vector2f(qo.x, qo.y), pool.db_image[i], pool.db_px[i],
                                  pool3[i].cast<float>()});
    }
  }

  // Confidence features (seed 000 section IV), cheap: everything is at hand.
  RetrievalFeatures rf{};
  PoseFeatures pf{};
  if (!cands.empty()) {
    const CandidateReport& a = cands[0].report;
    rf[0] = std::log1p(double(a.votes));
    rf[1] = std::log1p(double(a.verified));
    rf[2] = double(a.verified) / std::max(1.0, double(a.votes));
    rf[3] = double(a.votes) / std::max(1.0, double(total_votes));
    const double second = cands.size() > 1 ? double(cands[1].report.verified) : 0.0;
    rf[4] = (double(a.verified) - second) / std::max(1.0, double(a.verified));
    if (cands.size() > 1) {
      const double d = (map_->image_pose(a.image).Centre() -
                        map_->image_pose(cands[1].report.image).Centre()).norm();
      rf[5] = std::log1p(d / camera_spacing_);
    }
  }
  if (have_pose) {
    pf[0] = std::log1p(double(best_stats.num_inliers));
    pf[1] = best_stats.mean_reprojection_error_px;
    pf[2] = std::log1p(double(result->num_matches));
    pf[3] = double(best_stats.num_inliers) / std::max(1.0, double(result->num_matches));
    pf[4] = std::log1p(double(best_stats.iterations));
    if (have_gravity && map_->gravity_known()) {
      const Eigen::Vector3d g_est = best_pose.R * map_->gravity_world();
      pf[5] = std::acos(std::clamp(g_est.normalized().dot(g_cam), -1.0, 1.0)) * 180.0 / M_PI;
      pf[6] = 1.0;
    }
    // Share of a 4x4 grid over the working image holding at least one inlier.
    const double thr2 = po.max_reprojection_error_px * po.max_reprojection_error_px;
    const double W = gray.cols * s, H = gray.rows * s;
    bool cell[16] = {};
    for (size_t i = 0; i < pool2.size(); ++i) {
      const Eigen::Vector3d xc = best_pose.Transform(pool3[i]);
      if (xc.z() <= 0 || (Kq.Project(xc) - pool2[i]).squaredNorm() >= thr2) continue;
      const int cx = std::clamp(int(4 * pool2[i].x() / W), 0, 3);
      const int cy = std::clamp(int(4 * pool2[i].y() / H), 0, 3);
      cell[cy * 4 + cx] = true;
    }
    pf[7] = double(std::count(cell, cell + 16, true)) / 16.0;
  }
  if (details) {
    details->retrieval_features = rf;
    details->pose_features = pf;
    details->have_pose = have_pose;
    details->pose = best_pose;
  }

  result->ransac_iterations = best_stats.iterations;
  result->num_inliers = have_pose ? best_stats.num_inliers : 0;
  // The solver that produced the pose: AUTO's P3P fallback uses no gravity.
  result->solver = have_pose ? best_solver : Solver::kAuto;
  result->used_gravity = have_pose && SolverUsesGravity(best_solver);
  bool localised = have_pose && best_stats.num_inliers >= opt_.min_inliers;
  ConfidenceOutput conf;
  const bool calibrated = !model_.empty();
  if (localised && calibrated) {
    conf = Evaluate(model_, rf, pf);
    localised = conf.overall >= model_.threshold;
  } else if (localised) {
    // Uncalibrated map: monotone in the inlier count, 0.5 at twice the minimum.
    const double x = (double(best_stats.num_inliers) - 2.0 * opt_.min_inliers) / (0.5 * opt_.min_inliers);
    conf.overall = 1.0 / (1.0 + std::exp(-x));
  }
  if (localised) {
    result->pose = best_pose;
    result->mean_reprojection_error_px = best_stats.mean_reprojection_error_px;
    result->confidence = conf.overall;
    if (calibrated) {
      result->retrieval_confidence = conf.retrieval;
      result->pose_confidence = conf.pose;
      result->predicted_position_error = conf.predicted_error;
      result->has_calibrated_confidence = true;
    }
  }
  result->status = localised ? StatusCode::kOk : StatusCode::kNotLocalised;
  result->times.total_ms = total.ElapsedMs();
  return Status::Ok();
}

}  // namespace vloc
