// The localizer's stages one at a time on tests/support's synthetic map, whose
// geometry is exact: a query camera between two database cameras sees the
// map's points at their true projections, with the descriptors the map stores
// for them, so every stage has a ground truth to meet.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common/pose.h"
#include "localize/confidence_features.h"
#include "localize/correspondences.h"
#include "localize/keypoint_cache.h"
#include "localize/localizer.h"
#include "features/sift.h"
#include "localize/database_views.h"
#include "localize/place_verification.h"
#include "localize/pose_estimation.h"
#include "localize/query_features.h"
#include "localize/refinement.h"
#include "localize/rematch.h"
#include "localize/retrieval.h"
#include "localize/verification.h"
#include "map/map_format.h"
#include "map/map_reader.h"
#include "mapping/map_writer.h"
#include "support/synthetic_map.h"

namespace vloc {
namespace {

constexpr uint32_t kImages = 8;
constexpr uint32_t kTarget = 3;  // the database image the query is taken beside
const Camera kK{500, 500, 319.5, 239.5};

class LocalizeStages : public ::testing::Test {
 protected:
  void SetUp() override {
    data_ = MakeSyntheticMap(kImages, 150, 32, /*with_index=*/true, 11);
    bytes_ = SerializeMap(data_);
    ASSERT_TRUE(MapView::Open(bytes_.data(), bytes_.size(), &map_).ok());
    // The query: database camera kTarget turned 4 degrees about the vertical
    // and moved 5 cm sideways.
    const Pose& db = data_.images[kTarget].pose;
    truth_.R = Eigen::AngleAxisd(4 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * db.R;
    truth_.t = -truth_.R * (db.Centre() + db.R.transpose() * Eigen::Vector3d(0.05, 0, 0));
    const MapImageData& im = data_.images[kTarget];
    const uint32_t dim = data_.descriptor_dim;
    for (size_t k = 0; k < im.keypoints.size(); ++k) {
      const DbKeypoint& kp = im.keypoints[k];
      if (kp.point_id == kNoPoint) continue;
      const Eigen::Vector3d xc = truth_.Transform(data_.points[kp.point_id].cast<double>());
      if (xc.z() < 0.5) continue;
      const Eigen::Vector2d px = kK.Project(xc);
      if (px.x() < 0 || px.y() < 0 || px.x() > 639 || px.y() > 479) continue;
      query_px_.push_back(px);
      // A constant orientation change of 30 degrees (the query is rolled).
      query_angle_.push_back(kp.angle_deg + 30.f);
      query_point_.push_back(kp.point_id);
      codes_.insert(codes_.end(), im.descriptors.begin() + long(k * dim),
                    im.descriptors.begin() + long((k + 1) * dim));
    }
    ASSERT_GT(query_px_.size(), 60u);
  }

  // Retrieval and verification, as the localizer runs them.
  void Verified(RetrievalVotes* votes, std::vector<VerifiedCandidate>* cands) {
    KdSearcher searcher(map_.index());
    std::vector<std::vector<Neighbour>> nn;
    SearchNeighbours(map_, &searcher, codes_.data(), query_px_.size(), 64, &nn);
    VoteForImages(map_, nn, {}, 10, votes);
    ASSERT_TRUE(VerifyCandidates(*votes, query_px_, query_angle_, &cache_, cands).ok());
    ASSERT_FALSE(cands->empty());
  }

  // The best verified candidate's 2D-3D correspondences (`cands` as
  // Verified leaves them).
  void BestCandidateCorrespondences(std::vector<VerifiedCandidate>* cands, Correspondences* c) {
    RetrievalVotes votes;
    Verified(&votes, cands);
    ASSERT_TRUE(BuildCorrespondences(map_, (*cands)[0], query_px_, &cache_, c).ok());
  }

  static PoseProblem Problem(Solver requested, Solver first_choice) {
    PoseProblem p;
    p.K = kK;
    p.requested = requested;
    p.first_choice = first_choice;
    return p;
  }

  MapData data_;
  std::vector<uint8_t> bytes_;
  MapView map_;
  KeypointCache cache_{&map_};
  Pose truth_;
  std::vector<Eigen::Vector2d> query_px_;
  std::vector<float> query_angle_;
  std::vector<uint32_t> query_point_;  // true 3D point of each query keypoint
  std::vector<int8_t> codes_;
};

TEST_F(LocalizeStages, KeypointCacheGivesTheMapsKeypointsAndEvicts) {
  KeypointCache cache(&map_, /*capacity=*/2);
  for (uint32_t round = 0; round < 2; ++round) {
    for (uint32_t i = 0; i < kImages; ++i) {
      const std::vector<DbKeypoint>* kps = nullptr;
      ASSERT_TRUE(cache.Get(i, &kps).ok());
      std::vector<DbKeypoint> direct;
      ASSERT_TRUE(map_.DecodeKeypoints(i, &direct).ok());
      ASSERT_EQ(kps->size(), direct.size());
      for (size_t k = 0; k < direct.size(); ++k) EXPECT_EQ((*kps)[k].point_id, direct[k].point_id);
    }
  }
  const std::vector<DbKeypoint>* kps = nullptr;
  EXPECT_FALSE(cache.Get(kImages, &kps).ok());  // out of range: a status, not a throw
}

TEST_F(LocalizeStages, RetrievalRanksTheImageBesideTheQueryFirst) {
  KdSearcher searcher(map_.index());
  std::vector<std::vector<Neighbour>> nn;
  SearchNeighbours(map_, &searcher, codes_.data(), query_px_.size(), 64, &nn);
  RetrievalVotes votes;
  VoteForImages(map_, nn, {}, 3, &votes);
  ASSERT_FALSE(votes.ranked.empty());
  EXPECT_LE(votes.ranked.size(), 3u);
  EXPECT_EQ(votes.ranked[0].second, kTarget);
  EXPECT_GE(votes.ranked[0].first, uint32_t(0.9 * query_px_.size()));
  // Excluded (as calibration holds an image out), it is not a candidate.
  std::vector<char> excluded(kImages, 0);
  excluded[kTarget] = 1;
  VoteForImages(map_, nn, excluded, 3, &votes);
  for (const auto& r : votes.ranked) EXPECT_NE(r.second, kTarget);
}

TEST_F(LocalizeStages, VerificationKeepsTheTrueMatches) {
  RetrievalVotes votes;
  std::vector<VerifiedCandidate> cands;
  Verified(&votes, &cands);
  const VerifiedCandidate& best = cands[0];
  EXPECT_EQ(best.report.image, kTarget);
  EXPECT_GE(best.report.verified, uint32_t(0.9 * query_px_.size()));
  const std::vector<DbKeypoint>& db = data_.images[kTarget].keypoints;
  for (const Match& m : best.matches) EXPECT_EQ(db[m.db_local].point_id, query_point_[m.query]);
  for (size_t i = 1; i < cands.size(); ++i) {
    EXPECT_LE(cands[i].report.verified, cands[i - 1].report.verified);  // re-ranked
  }
}

TEST_F(LocalizeStages, OrientationTestDropsMatchesThatTurnTheOtherWay) {
  const std::vector<DbKeypoint>& db = data_.images[kTarget].keypoints;
  std::vector<Match> m;
  std::vector<float> angle;
  for (uint32_t i = 0; i < 40; ++i) {
    m.push_back({i, i});
    // 30 turn by 30 degrees; 10 by 90 degrees, outside the 0.2 rad tolerance.
    angle.push_back(db[i].angle_deg + (i < 30 ? 30.f : 90.f));
  }
  const std::vector<Match> kept = OrientationConsistent(m, angle, db, kOrientationTolerance);
  ASSERT_EQ(kept.size(), 30u);
  for (const Match& k : kept) EXPECT_LT(k.query, 30u);
}

TEST_F(LocalizeStages, CorrespondencesGiveTheTrue3DPoints) {
  std::vector<VerifiedCandidate> cands;
  Correspondences c;
  BestCandidateCorrespondences(&cands, &c);
  ASSERT_EQ(c.size(), cands[0].matches.size());
  for (size_t k = 0; k < c.size(); ++k) {
    EXPECT_EQ(c.p3[k], data_.points[query_point_[c.query[k]]].cast<double>());
    EXPECT_EQ(c.p2[k], query_px_[c.query[k]]);
    EXPECT_EQ(c.db_image[k], kTarget);
  }
}

TEST_F(LocalizeStages, DepthIsLentByTheNearestKeypointWithDepth) {
  // Image kTarget with one keypoint's point removed: it borrows the depth of
  // the nearest keypoint that has one, back-projected through its own pixel.
  MapData d = data_;
  MapImageData& im = d.images[kTarget];
  // The keypoint with the closest neighbour, so that one lies within the radius.
  size_t k0 = 0;
  double closest = 1e300;
  for (size_t i = 0; i < im.keypoints.size(); ++i) {
    for (size_t j = 0; j < im.keypoints.size(); ++j) {
      const DbKeypoint &a = im.keypoints[i], &b = im.keypoints[j];
      if (i == j || a.point_id == kNoPoint || b.point_id == kNoPoint) continue;
      const double d2 = (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y);
      if (d2 < closest) { closest = d2; k0 = i; }
    }
  }
  ASSERT_LT(closest, 8.0 * 8.0);
  im.keypoints[k0].point_id = kNoPoint;
  im.keypoints[k0].depth = 0;
  const std::vector<uint8_t> bytes = SerializeMap(d);
  MapView map;
  ASSERT_TRUE(MapView::Open(bytes.data(), bytes.size(), &map).ok());
  KeypointCache cache(&map);
  const std::vector<DbKeypoint>* kps = nullptr;
  ASSERT_TRUE(cache.Get(kTarget, &kps).ok());
  const DbKeypoint& k = (*kps)[k0];
  const DbKeypoint* lender = nullptr;
  double best = 1e300;
  for (const DbKeypoint& o : *kps) {
    if (!o.has_depth()) continue;
    const double d2 = (o.x - k.x) * (o.x - k.x) + (o.y - k.y) * (o.y - k.y);
    if (d2 < best) { best = d2; lender = &o; }
  }
  ASSERT_NE(lender, nullptr);
  const double radius = kBorrowRadiusFrac * std::hypot(640.0, 480.0);
  VerifiedCandidate v;
  v.report.image = kTarget;
  v.matches.push_back({0, uint32_t(k0)});
  Correspondences c;
  ASSERT_TRUE(BuildCorrespondences(map, v, {Eigen::Vector2d(1, 2)}, &cache, &c).ok());
  ASSERT_LT(best, radius * radius);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c.db_depth[0], double(lender->depth));
  const Eigen::Vector3d xc = map.image_pose(kTarget).Transform(c.p3[0]);
  EXPECT_NEAR(xc.z(), lender->depth, 1e-9);
  EXPECT_NEAR(kK.Project(xc).x(), k.x, 1e-6);
}

TEST_F(LocalizeStages, PoseRecoversTheTruePoseAndRefinementKeepsIt) {
  std::vector<VerifiedCandidate> cands;
  Correspondences c;
  BestCandidateCorrespondences(&cands, &c);
  for (Solver s : {Solver::kPnp, Solver::kUpright}) {
    PoseProblem p = Problem(s, s);
    p.can_use_gravity = true;
    p.ransac.gravity_cam = truth_.R * data_.gravity_world;
    p.ransac.gravity_world = data_.gravity_world;
    const CandidatePose cp = EstimateCandidatePose(map_, p, c, cands[0].report.image);
    ASSERT_TRUE(cp.solved);
    EXPECT_EQ(cp.solver, s);
    EXPECT_LT(RotationErrorDeg(cp.pose, truth_), 0.05);
    EXPECT_LT(PositionError(cp.pose, truth_), 0.005);
    EXPECT_GE(cp.stats.num_inliers, uint32_t(0.95 * c.size()));

    RefinedPose rp{cp.pose, cp.stats, uint32_t(c.size() / 2)};
    const RefinedPose out = RescoreAndRefine(rp, c, kK, 4.0);
    EXPECT_LT(PositionError(out.pose, truth_), 0.005);
    EXPECT_GE(out.stats.num_inliers, cp.stats.num_inliers);
  }
}

TEST_F(LocalizeStages, AutoFallsBackToP3PWhenGravityMisleadsAndSaysSo) {
  std::vector<VerifiedCandidate> cands;
  Correspondences c;
  BestCandidateCorrespondences(&cands, &c);
  PoseProblem p = Problem(Solver::kAuto, Solver::kUpright);  // AUTO's pick with gravity
  p.can_use_gravity = true;
  p.min_inliers = 20;
  // Gravity pointing the wrong way (sideways in the camera, as from a phone
  // swung hard): no upright hypothesis explains the matches.
  p.ransac.gravity_cam = (truth_.R * data_.gravity_world).cross(Eigen::Vector3d::UnitZ()).normalized();
  p.ransac.gravity_world = data_.gravity_world;
  const CandidatePose cp = EstimateCandidatePose(map_, p, c, cands[0].report.image);
  ASSERT_TRUE(cp.solved);
  EXPECT_EQ(cp.solver, Solver::kPnp);
  EXPECT_FALSE(SolverUsesGravity(cp.solver));  // LocalizeResult::used_gravity
  EXPECT_LT(PositionError(cp.pose, truth_), 0.005);
  // With the true gravity AUTO keeps the upright solver, which does use it.
  p.ransac.gravity_cam = truth_.R * data_.gravity_world;
  const CandidatePose up = EstimateCandidatePose(map_, p, c, cands[0].report.image);
  EXPECT_EQ(up.solver, Solver::kUpright);
  EXPECT_TRUE(SolverUsesGravity(up.solver));
}

TEST(CorrespondencePool, HoldsEachQueryKeypointOnceFromTheFirstCandidateThatHasIt) {
  Correspondences a, b, pool;
  for (uint32_t q : {0u, 2u, 4u}) a.Add(Eigen::Vector2d(q, 0), Eigen::Vector3d(q, 0, 1), q, 7, 0, 0, 1);
  for (uint32_t q : {2u, 3u, 4u, 5u}) b.Add(Eigen::Vector2d(q, 1), Eigen::Vector3d(q, 1, 1), q, 9, 0, 0, 2);
  std::vector<char> in_pool(6, 0);
  AddToPool(a, &in_pool, &pool);
  AddToPool(b, &in_pool, &pool);
  EXPECT_EQ(pool.query, (std::vector<uint32_t>{0, 2, 4, 3, 5}));
  EXPECT_EQ(pool.db_image, (std::vector<uint32_t>{7, 7, 7, 9, 9}));
  EXPECT_EQ(pool.p3[1], Eigen::Vector3d(2, 0, 1));  // a's, not b's
  EXPECT_EQ(pool.db_depth[3], 2.0);
  EXPECT_EQ(in_pool, (std::vector<char>{1, 0, 1, 1, 1, 1}));
}

TEST_F(LocalizeStages, PoseOverCandidatesKeepsTheBestAndPoolsEveryVerifiedCandidate) {
  RetrievalVotes votes;
  std::vector<VerifiedCandidate> verified;
  Verified(&votes, &verified);
  // Candidates cut from the true one, so each has an exact pose to find: A
  // holds 40% of its matches, B all of them (more inliers, ranked after A), C
  // too few to try a pose, which ends the walk before D.
  const VerifiedCandidate& full = verified[0];
  auto cut = [&](size_t n) {
    VerifiedCandidate v = full;
    v.matches.resize(n);
    v.report.verified = uint32_t(n);
    return v;
  };
  const std::vector<VerifiedCandidate> ranked = {cut(full.matches.size() * 2 / 5),
                                                 cut(full.matches.size()), cut(kMinVerified - 1),
                                                 cut(full.matches.size())};
  std::vector<Correspondences> own(2);
  Correspondences expect_pool;
  std::vector<char> in_pool(query_px_.size(), 0);
  for (size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(BuildCorrespondences(map_, ranked[i], query_px_, &cache_, &own[i]).ok());
    AddToPool(own[i], &in_pool, &expect_pool);
  }
  ASSERT_GE(own[0].size(), 30u);  // enough for a pose on its own
  const PoseProblem p = Problem(Solver::kPnp, Solver::kPnp);
  const std::vector<DatabaseView> views = DatabaseViews(map_);
  // Every candidate is the same image, so groups would join them all; each
  // is tried alone here (grouping: PoseOverCandidatesTriesEachOnItsGroup).
  CandidateGroupOptions alone;
  alone.radius_spacings = 0;
  for (uint32_t max_tried : {1u, 3u}) {
    std::vector<VerifiedCandidate> cands = ranked;
    CandidatesPose out;
    CandidateCorrespondences cc(map_, cands, query_px_, &cache_, views, 1.0, alone);
    ASSERT_TRUE(EstimatePoseOverCandidates(map_, p, max_tried, &cc, &cands, &out).ok());
    ASSERT_TRUE(out.solved);
    EXPECT_EQ(out.solver, Solver::kPnp);
    EXPECT_LT(RotationErrorDeg(out.best.pose, truth_), 0.05);
    EXPECT_LT(PositionError(out.best.pose, truth_), 0.005);
    // A and B pooled, tried or not, one entry per query keypoint; not D.
    EXPECT_EQ(out.pool.query, expect_pool.query);
    EXPECT_EQ(out.pool.p3, expect_pool.p3);
    EXPECT_EQ(out.pool.size(), own[1].size());
    // Tried candidates report their inliers; the kept pose is the one with
    // the most, scored on its own candidate's correspondences.
    const size_t kept = max_tried == 1 ? 0 : 1;
    EXPECT_GT(cands[0].report.pose_inliers, 0u);
    EXPECT_EQ(cands[1].report.pose_inliers > 0, max_tried > 1);
    EXPECT_EQ(cands[2].report.pose_inliers, 0u);
    EXPECT_EQ(cands[3].report.pose_inliers, 0u);
    EXPECT_EQ(out.best.stats.num_inliers, cands[kept].report.pose_inliers);
    EXPECT_EQ(out.best.num_matches, own[kept].size());
    if (max_tried > 1) EXPECT_GT(cands[1].report.pose_inliers, cands[0].report.pose_inliers);
  }
  // No candidate with enough verified matches: nothing walked, no pose.
  std::vector<VerifiedCandidate> weak = {cut(kMinVerified - 1), cut(full.matches.size())};
  CandidatesPose none;
  CandidateCorrespondences cc(map_, weak, query_px_, &cache_, views, 1.0, alone);
  ASSERT_TRUE(EstimatePoseOverCandidates(map_, p, 3, &cc, &weak, &none).ok());
  EXPECT_FALSE(none.solved);
  EXPECT_EQ(none.pool.size(), 0u);
  EXPECT_EQ(none.best.num_matches, 0u);
}

TEST(LocalizerOptionsCheck, CandidateGroupSpacingsMustBeFiniteAndNotNegative) {
  LocalizerOptions o;
  EXPECT_TRUE(Localizer::ValidateOptions(o).ok());
  o.candidate_group_spacings = 0;  // each candidate alone
  EXPECT_TRUE(Localizer::ValidateOptions(o).ok());
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.candidate_group_spacings = bad;
    const Status st = Localizer::ValidateOptions(o);
    EXPECT_EQ(st.code, StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(st.message.find("candidate_group_spacings"), std::string::npos) << st.message;
  }
}

// Candidates at one place (CandidateGroupOptions): a verified candidate's pose
// is found on its group's correspondences, and candidates each too weak to
// verify give a pose together when no verified one does, but not alone.
TEST_F(LocalizeStages, PoseOverCandidatesTriesEachOnItsGroup) {
  RetrievalVotes votes;
  std::vector<VerifiedCandidate> verified;
  Verified(&votes, &verified);
  const VerifiedCandidate& full = verified[0];
  const size_t n = full.matches.size();
  ASSERT_GE(n, 4 * (kMinVerified - 1));
  const PoseProblem p = Problem(Solver::kPnp, Solver::kPnp);
  const std::vector<DatabaseView> views = DatabaseViews(map_);
  // A with 40% of the true candidate's matches, B with the rest: A's pose
  // uses B's too.
  VerifiedCandidate a = full, b = full;
  a.matches.resize(n * 2 / 5);
  b.matches.erase(b.matches.begin(), b.matches.begin() + long(n * 2 / 5));
  a.report.verified = uint32_t(a.matches.size());
  b.report.verified = uint32_t(b.matches.size());
  Correspondences all;
  ASSERT_TRUE(BuildCorrespondences(map_, full, query_px_, &cache_, &all).ok());
  {
    std::vector<VerifiedCandidate> cands = {a, b};
    CandidateCorrespondences cc(map_, cands, query_px_, &cache_, views, 1.0,
                                CandidateGroupOptions());
    CandidatesPose out;
    ASSERT_TRUE(EstimatePoseOverCandidates(map_, p, 1, &cc, &cands, &out).ok());
    ASSERT_TRUE(out.solved);
    ASSERT_EQ(out.tried.size(), 1u);
    EXPECT_EQ(out.tried[0].members, 2u);
    EXPECT_EQ(out.best.num_matches, all.size());
    EXPECT_LT(PositionError(out.best.pose, truth_), 0.005);
  }
  // Four candidates of kMinVerified - 1 consistent matches each, none
  // verified: one pose from all four, near the truth, and their matches pooled.
  std::vector<VerifiedCandidate> weak;
  for (size_t k = 0; k < 4; ++k) {
    VerifiedCandidate w;
    w.report = full.report;
    w.report.verified = 0;
    w.consistent.assign(full.matches.begin() + long(k * (kMinVerified - 1)),
                        full.matches.begin() + long((k + 1) * (kMinVerified - 1)));
    weak.push_back(w);
  }
  {
    std::vector<VerifiedCandidate> cands = weak;
    CandidateCorrespondences cc(map_, cands, query_px_, &cache_, views, 1.0,
                                CandidateGroupOptions());
    CandidatesPose out;
    ASSERT_TRUE(EstimatePoseOverCandidates(map_, p, 3, &cc, &cands, &out).ok());
    ASSERT_TRUE(out.solved);
    EXPECT_EQ(out.tried[0].members, 4u);
    EXPECT_LT(PositionError(out.best.pose, truth_), 0.05);
    EXPECT_LT(RotationErrorDeg(out.best.pose, truth_), 0.5);
    EXPECT_GE(out.pool.size(), 3 * (kMinVerified - 1));
  }
  // Alone (grouping off, or a single weak candidate): no pose.
  CandidateGroupOptions alone;
  alone.radius_spacings = 0;
  for (const auto& [cands0, group] : {std::pair{weak, alone},
                                      std::pair{std::vector<VerifiedCandidate>{weak[0]},
                                                CandidateGroupOptions()}}) {
    std::vector<VerifiedCandidate> cands = cands0;
    CandidateCorrespondences cc(map_, cands, query_px_, &cache_, views, 1.0, group);
    CandidatesPose out;
    ASSERT_TRUE(EstimatePoseOverCandidates(map_, p, 3, &cc, &cands, &out).ok());
    EXPECT_FALSE(out.solved);
    EXPECT_TRUE(out.tried.empty());
  }
}

// The second look (rematch.h): a right pose found on a few correspondences
// gains every query feature the map around it explains, each matched to its
// true 3D point, and stays exact; a wrong pose gains next to nothing.
TEST_F(LocalizeStages, SecondLookGainsTheMapsMatchesForARightPoseOnly) {
  std::vector<VerifiedCandidate> cands;
  Correspondences all;
  BestCandidateCorrespondences(&cands, &all);
  ASSERT_GE(all.size(), 60u);
  Correspondences few;
  for (size_t i = 0; i < 25; ++i) few.AddFrom(all, i);
  const PoseProblem p = Problem(Solver::kPnp, Solver::kPnp);
  const CandidatePose cp = EstimateCandidatePose(map_, p, few, cands[0].report.image);
  ASSERT_TRUE(cp.solved);
  const std::vector<DatabaseView> views = DatabaseViews(map_);
  double spacing = 1e9;  // the nearest two cameras' distance
  for (size_t i = 0; i < views.size(); ++i) {
    for (size_t j = i + 1; j < views.size(); ++j) spacing = std::min(spacing, (views[i].centre - views[j].centre).norm());
  }
  GuidedQuery q;
  q.work_px = &query_px_;
  q.codes = codes_.data();
  q.K = kK;
  q.width = 640;
  q.height = 480;
  const NeighbourhoodOptions o;
  const double thr = 4.0;

  CandidatesPose right;
  right.solved = true;
  right.best = {cp.pose, cp.stats, uint32_t(few.size())};
  right.pool = few;
  RematchStats rs;
  ASSERT_TRUE(RematchAroundPose(map_, views, spacing, q, {}, o, thr, &cache_, &right, &rs).ok());
  EXPECT_TRUE(rs.ran);
  EXPECT_EQ(rs.inliers_before, cp.stats.num_inliers);
  // A window with one query feature in it has no ratio test to pass, so a
  // few features stay unmatched.
  EXPECT_GE(rs.inliers_after, uint32_t(0.8 * query_px_.size()));
  EXPECT_GE(rs.inliers_after, 2 * rs.inliers_before);
  EXPECT_EQ(right.best.stats.num_inliers, rs.inliers_after);
  EXPECT_LT(PositionError(right.best.pose, truth_), 0.005);
  EXPECT_LT(RotationErrorDeg(right.best.pose, truth_), 0.05);
  std::vector<char> seen(query_px_.size(), 0);
  for (size_t i = 0; i < right.pool.size(); ++i) {
    const uint32_t f = right.pool.query[i];
    EXPECT_FALSE(seen[f]) << "query feature " << f << " twice in the pool";
    seen[f] = 1;
    EXPECT_LT((right.pool.p3[i] - data_.points[query_point_[f]].cast<double>()).norm(), 1e-3) << f;
  }

  // Turned 20 degrees and a metre off: the map projects where the query
  // shows other features.
  CandidatesPose wrong;
  wrong.solved = true;
  wrong.best.pose.R = Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * truth_.R;
  wrong.best.pose.t = -wrong.best.pose.R * (truth_.Centre() + Eigen::Vector3d(1.0, 0, 0));
  wrong.best.num_matches = uint32_t(few.size());
  wrong.pool = few;
  ASSERT_TRUE(RematchAroundPose(map_, views, spacing, q, {}, o, thr, &cache_, &wrong, &rs).ok());
  EXPECT_TRUE(rs.ran);
  EXPECT_LT(rs.inliers_after, 20u);
  EXPECT_GT(PositionError(wrong.best.pose, truth_), 0.5);

  // No pose: nothing runs, nothing changes.
  CandidatesPose none;
  none.pool = few;
  ASSERT_TRUE(RematchAroundPose(map_, views, spacing, q, {}, o, thr, &cache_, &none, &rs).ok());
  EXPECT_FALSE(rs.ran);
  EXPECT_EQ(none.pool.size(), few.size());
}

TEST_F(LocalizeStages, ConfidenceFeaturesAreNamedAndInTheModelsOrder) {
  RetrievalVotes votes;
  std::vector<VerifiedCandidate> cands;
  Verified(&votes, &cands);
  const RetrievalFeatures rf = ComputeRetrievalFeatures(map_, cands, votes.total_votes, 1.0);
  const CandidateReport& a = cands[0].report;
  EXPECT_EQ(rf.log_votes, std::log1p(double(a.votes)));
  EXPECT_EQ(rf.log_verified, std::log1p(double(a.verified)));
  EXPECT_EQ(rf.vote_share, double(a.votes) / double(votes.total_votes));
  EXPECT_EQ(rf.Values()[0], rf.log_votes);
  EXPECT_EQ(rf.Values()[5], rf.log_runner_up_distance);

  Correspondences c;
  ASSERT_TRUE(BuildCorrespondences(map_, cands[0], query_px_, &cache_, &c).ok());
  RefinedPose best{truth_, {}, uint32_t(c.size())};
  best.stats.num_inliers = uint32_t(c.size());
  PoseEvidence e;
  e.pose = &best;
  e.pool = &c;
  e.K = kK;
  e.threshold_px = 4.0;
  e.image_width = 640;
  e.image_height = 480;
  e.gravity = true;
  e.gravity_cam = truth_.R * data_.gravity_world;
  e.gravity_world = data_.gravity_world;
  const PoseFeatures pf = ComputePoseFeatures(e);
  EXPECT_EQ(pf.inlier_ratio, 1.0);
  EXPECT_NEAR(pf.gravity_disagreement_deg, 0.0, 1e-5);
  EXPECT_EQ(pf.has_gravity, 1.0);
  EXPECT_GT(pf.inlier_coverage, 0.25);
  EXPECT_EQ(pf.Values()[7], pf.inlier_coverage);
}


// A textured frame at `contrast` times the full swing: smooth random blobs
// (fixed seed), 640 x 480.
cv::Mat BlobImage(double contrast) {
  cv::RNG rng(7);
  cv::Mat noise(480, 640, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 3.0);
  cv::normalize(noise, noise, -1, 1, cv::NORM_MINMAX);
  cv::Mat grey;
  noise.convertTo(grey, CV_8U, 127 * contrast, 128);
  return grey;
}

TEST_F(LocalizeStages, ExtractionLowersTheContrastThresholdOnlyOnFramesPoorInFeatures) {
  SiftOptions sift;  // 0.04, 1500 features
  const AdaptiveContrast adapt;
  const double enough = adapt.trigger_ratio * sift.max_features;
  // Full contrast: enough features at once, one extraction at the default.
  QueryFeatures rich;
  cv::Mat full = BlobImage(1.0);
  ExtractQueryFeatures(&full, kK, map_, sift, &adapt, &rich);
  EXPECT_TRUE(full.empty());  // released, as the localizer needs
  ASSERT_GE(double(rich.size()), enough);
  EXPECT_EQ(rich.extractions, 1u);
  EXPECT_EQ(rich.contrast_threshold, 0.04);
  // A dark frame (a tenth of the swing): the default leaves too few, so the
  // threshold steps down, at most max_redetections times, never below the floor.
  const cv::Mat dark = BlobImage(0.1);
  QueryFeatures fixed, adapted;
  cv::Mat frame = dark.clone();
  ExtractQueryFeatures(&frame, kK, map_, sift, nullptr, &fixed);
  EXPECT_EQ(fixed.extractions, 1u);
  EXPECT_EQ(fixed.contrast_threshold, 0.04);
  ASSERT_LT(double(fixed.size()), enough);
  frame = dark.clone();
  ExtractQueryFeatures(&frame, kK, map_, sift, &adapt, &adapted);
  EXPECT_GT(adapted.extractions, 1u);
  EXPECT_LE(adapted.extractions, 1 + adapt.max_redetections);
  EXPECT_LT(adapted.contrast_threshold, 0.04);
  EXPECT_GE(adapted.contrast_threshold, adapt.floor);
  EXPECT_NEAR(adapted.contrast_threshold,
              std::max(adapt.floor, 0.04 * std::pow(adapt.step, adapted.extractions - 1)), 1e-12);
  EXPECT_GT(adapted.size(), 2 * fixed.size());
  // It stopped at the first threshold that gave enough, or at the last try.
  EXPECT_TRUE(double(adapted.size()) >= enough || adapted.extractions == 1 + adapt.max_redetections ||
              adapted.contrast_threshold == adapt.floor);
  // What is kept is exactly one extraction at the threshold reported.
  SiftOptions at = sift;
  at.contrast_threshold = adapted.contrast_threshold;
  QueryFeatures direct;
  frame = dark.clone();
  ExtractQueryFeatures(&frame, kK, map_, at, nullptr, &direct);
  ASSERT_EQ(direct.size(), adapted.size());
  for (size_t i = 0; i < direct.size(); ++i) EXPECT_EQ(direct.work_px[i], adapted.work_px[i]);
  EXPECT_EQ(direct.codes, adapted.codes);
}

// The vanishing-point check of a weak pose, with the rotation it would get
// from the vanishing points given (LazyYawCandidates' preset form).
class VpCheckTest : public LocalizeStages {
 protected:
  void SetUp() override {
    LocalizeStages::SetUp();
    RetrievalVotes votes;
    std::vector<VerifiedCandidate> cands;
    Verified(&votes, &cands);
    ASSERT_TRUE(BuildCorrespondences(map_, cands[0], query_px_, &cache_, &poses_.pool).ok());
    problem_.K = kK;
    problem_.requested = Solver::kAuto;
    problem_.can_use_gravity = true;
    problem_.has_building = true;
    problem_.min_inliers = 20;
    problem_.ransac.max_reprojection_error_px = 4.0;
    problem_.ransac.gravity_cam = truth_.R * data_.gravity_world;
    problem_.ransac.gravity_world = data_.gravity_world;
    poses_.solved = true;
    poses_.solver = Solver::kUpright;
  }
  // `pose` as the refined pose, supported by `inliers` of the pool.
  void Give(const Pose& pose, uint32_t inliers) {
    poses_.best.pose = pose;
    poses_.best.stats.num_inliers = inliers;
  }
  static YawCandidate Yaw(const Eigen::Matrix3d& R) {
    YawCandidate y;
    y.R = R;
    y.support = 1;
    return y;
  }
  // The truth turned by `deg` about the vertical, about its own centre.
  Pose Turned(double deg) const {
    Pose p;
    p.R = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() * truth_.R;
    p.t = -p.R * truth_.Centre();
    return p;
  }
  PoseProblem problem_;
  CandidatesPose poses_;
};

TEST_F(VpCheckTest, APoseThatAgreesWithTheVanishingPointsStays) {
  LazyYawCandidates yaws({Yaw(Turned(0.5).R), Yaw(Turned(90.5).R)});
  problem_.yaws = &yaws;
  Give(truth_, uint32_t(poses_.pool.size()));
  double off = -1;
  EXPECT_EQ(CheckPoseWithVanishingPoints(map_, problem_, VpCheck(), &poses_, &off),
            VpCheckOutcome::kAgrees);
  EXPECT_NEAR(off, 0.5, 1e-6);
  EXPECT_EQ(poses_.solver, Solver::kUpright);
  EXPECT_LT(PositionError(poses_.best.pose, truth_), 1e-12);
}

TEST_F(VpCheckTest, ATurnedPoseIsReplacedByTheVanishingPointPose) {
  // Turned 5 degrees (a strip of inliers lets that happen) while the
  // vanishing points give the true rotation, among a Manhattan family.
  LazyYawCandidates yaws({Yaw(Turned(90).R), Yaw(truth_.R), Yaw(Turned(-90).R)});
  problem_.yaws = &yaws;
  Give(Turned(5), uint32_t(poses_.pool.size() / 3));
  EXPECT_EQ(CheckPoseWithVanishingPoints(map_, problem_, VpCheck(), &poses_),
            VpCheckOutcome::kReplaced);
  EXPECT_EQ(poses_.solver, Solver::kVpTranslation);
  EXPECT_LT(RotationErrorDeg(poses_.best.pose, truth_), 0.05);
  EXPECT_LT(PositionError(poses_.best.pose, truth_), 0.005);
  EXPECT_GE(poses_.best.stats.num_inliers, uint32_t(0.95 * poses_.pool.size()));
  EXPECT_EQ(poses_.best.num_matches, uint32_t(poses_.pool.size()));
}

TEST_F(VpCheckTest, WrongVanishingPointsDoNotReplaceAWellSupportedPose) {
  // Vanishing points 30 degrees off: their pose explains few matches.
  LazyYawCandidates yaws({Yaw(Turned(30).R)});
  problem_.yaws = &yaws;
  Give(truth_, uint32_t(poses_.pool.size()));
  EXPECT_EQ(CheckPoseWithVanishingPoints(map_, problem_, VpCheck(), &poses_),
            VpCheckOutcome::kKept);
  EXPECT_EQ(poses_.solver, Solver::kUpright);
  EXPECT_LT(PositionError(poses_.best.pose, truth_), 1e-12);
  // None at all: nothing to check against.
  LazyYawCandidates none(std::vector<YawCandidate>{});
  problem_.yaws = &none;
  EXPECT_EQ(CheckPoseWithVanishingPoints(map_, problem_, VpCheck(), &poses_),
            VpCheckOutcome::kNoVanishingPoints);
}

// Place verification's probe (place_verification.h) on a ring of 24 cameras
// whose camera `a` faces a front that the ring repeats opposite, in front of
// camera `b` and its neighbour: the same points turned 180 degrees about the
// vertical, with the same descriptors. The query stands beside `a`. The
// look-alike's two cameras rank first and are the only ones tried, so their
// poses agree on one place; the probe gives `a`, untried, a pose, and the map
// around each place decides: `a`'s explains the query's whole view, the
// look-alike's only the front.
TEST(PlaceVerification, TheProbeFindsTheTruePlaceBelowALookAlike) {
  constexpr uint32_t kRing = 24, a = 3, b = 15;  // b = a + kRing / 2: opposite
  MapData data = MakeSyntheticMap(kRing, 150, 32, /*with_index=*/false, 5);
  const uint32_t dim = data.descriptor_dim;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Pose truth = data.images[a].pose;
  truth.t = -truth.R * (truth.Centre() + truth.R.transpose() * Eigen::Vector3d(0.03, 0, 0));
  // The query: camera a's keypoints with depth, seen from the truth; its
  // front is the middle third of the image.
  std::vector<Eigen::Vector2d> query_px;
  std::vector<int8_t> codes;
  std::vector<uint32_t> db_local, front;  // a's keypoint of each query feature; the front's features
  const MapImageData& ia = data.images[a];
  for (uint32_t k = 0; k < ia.keypoints.size(); ++k) {
    const DbKeypoint& kp = ia.keypoints[k];
    if (kp.point_id == kNoPoint) continue;
    const Eigen::Vector3d xc = truth.Transform(data.points[kp.point_id].cast<double>());
    const Eigen::Vector2d px = kK.Project(xc);
    if (xc.z() < 0.5 || px.x() < 0 || px.y() < 0 || px.x() > 639 || px.y() > 479) continue;
    if (px.x() > 213 && px.x() < 426) front.push_back(uint32_t(query_px.size()));
    query_px.push_back(px);
    db_local.push_back(k);
    codes.insert(codes.end(), ia.descriptors.begin() + long(k * dim), ia.descriptors.begin() + long((k + 1) * dim));
  }
  ASSERT_GT(front.size(), 30u);
  ASSERT_GT(query_px.size(), 2 * front.size());
  // The look-alike front: each front point turned, seen by b and b + 1.
  std::vector<VerifiedCandidate> cands(3);
  for (const uint32_t f : front) {
    const uint32_t p = ia.keypoints[db_local[f]].point_id;
    const uint32_t copy = uint32_t(data.points.size());
    data.points.push_back((turn * data.points[p].cast<double>()).cast<float>());
    for (uint32_t c = 0; c < 2; ++c) {
      MapImageData& im = data.images[b + c];
      const Eigen::Vector3d xc = im.pose.Transform(data.points[copy].cast<double>());
      const Eigen::Vector2d px = kK.Project(xc);
      if (xc.z() < 0.5 || px.x() < 0 || px.y() < 0 || px.x() > 639 || px.y() > 479) continue;
      DbKeypoint k = ia.keypoints[db_local[f]];
      k.x = float(px.x());
      k.y = float(px.y());
      k.depth = float(xc.z());
      k.point_id = copy;
      cands[c].matches.push_back({f, uint32_t(im.keypoints.size())});
      im.keypoints.push_back(k);
      im.descriptors.insert(im.descriptors.end(), codes.begin() + long(f * dim), codes.begin() + long((f + 1) * dim));
    }
  }
  for (uint32_t f = 0; f < query_px.size(); ++f) cands[2].matches.push_back({f, db_local[f]});
  for (uint32_t c = 0; c < 3; ++c) {
    cands[c].report.image = c < 2 ? b + c : a;
    cands[c].report.verified = cands[c].report.votes = uint32_t(cands[c].matches.size());
  }
  ASSERT_GE(cands[1].matches.size(), 20u);
  const std::vector<uint8_t> bytes = SerializeMap(data);
  MapView map;
  ASSERT_TRUE(MapView::Open(bytes.data(), bytes.size(), &map).ok());
  KeypointCache cache(&map);
  const std::vector<DatabaseView> views = DatabaseViews(map);
  const double spacing = (views[0].centre - views[1].centre).norm();
  PoseProblem problem;
  problem.K = kK;
  problem.requested = problem.first_choice = Solver::kPnp;
  PlaceQuery pq;
  pq.features.work_px = &query_px;
  pq.features.codes = codes.data();
  pq.features.K = kK;
  pq.features.width = 640;
  pq.features.height = 480;
  pq.threshold_px = 4;
  const Pose look_alike_pose = [&] {  // where the front puts the query at b
    Pose p = truth;
    p.R = truth.R * turn.transpose();
    return p;
  }();

  for (const uint32_t probe : {0u, 2u}) {
    std::vector<VerifiedCandidate> cs = cands;
    CandidateCorrespondences cc(map, cs, query_px, &cache, views, spacing, CandidateGroupOptions());
    CandidatesPose poses;
    ASSERT_TRUE(EstimatePoseOverCandidates(map, problem, 2, &cc, &cs, &poses).ok());
    ASSERT_TRUE(poses.solved);
    ASSERT_EQ(poses.tried.size(), 2u);  // the look-alike's two cameras
    EXPECT_LT(RotationErrorDeg(poses.best.pose, look_alike_pose), 0.5);
    EXPECT_GT(PositionError(poses.best.pose, truth), 1.0);
    PlaceVerificationOptions o;
    o.probe_untried_places = probe;
    PlaceVerification out;
    ASSERT_TRUE(VerifyPlaces(map, pq, problem, spacing, o, {}, views, &cache, cs, &cc, &poses, &out).ok());
    if (probe == 0) {  // the tried poses agree: nothing to compare
      EXPECT_FALSE(out.ran);
      EXPECT_GT(PositionError(poses.best.pose, truth), 1.0);
      continue;
    }
    ASSERT_TRUE(out.ran);
    ASSERT_EQ(out.places.size(), 2u);
    EXPECT_FALSE(out.ambiguous);
    EXPECT_FALSE(poses.ambiguous_place);
    // The true place explains the view around the front, which only it has.
    EXPECT_LT(PositionError(out.places[0].pose, truth), 0.01);
    EXPECT_GT(out.places[0].agreeing_cells, out.places[1].agreeing_cells);
    EXPECT_GE(out.places[0].evidence, out.places[1].evidence + o.evidence_margin);
    // The look-alike's map predicts its own surroundings around the front,
    // in cells where the query shows the true place's: contradicted there.
    EXPECT_GT(out.places[0].predicted_cells, 0u);
    EXPECT_GT(out.places[1].predicted_cells, 0u);
    EXPECT_GT(out.places[1].contradicted_cells, 0u);
    EXPECT_GT(out.places[0].consistency, out.places[1].consistency);
    EXPECT_LE(out.places[0].contradicted_cells, out.places[0].predicted_cells / 10);
    EXPECT_LT(PositionError(poses.best.pose, truth), 0.01);
    EXPECT_LT(RotationErrorDeg(poses.best.pose, truth), 0.1);
  }

  // No probe, but the map knows its copy: a look-alike link from each of the
  // look-alike's cameras to `a`, whose transform takes the copy back
  // (X = turn^T X'). The tried poses, moved by it, make the true place.
  MapData linked_data = data;
  for (const uint32_t from : {b, b + 1}) {
    LookAlikeLink l;
    l.from = from;
    l.to = a;
    l.inliers = 50;
    l.transform.R = turn.transpose();
    linked_data.look_alikes.push_back(l);
  }
  const std::vector<uint8_t> linked_bytes = SerializeMap(linked_data);
  MapView linked;
  ASSERT_TRUE(MapView::Open(linked_bytes.data(), linked_bytes.size(), &linked).ok());
  KeypointCache linked_cache(&linked);
  std::vector<VerifiedCandidate> cs = cands;
  CandidateCorrespondences cc(linked, cs, query_px, &linked_cache, views, spacing, CandidateGroupOptions());
  CandidatesPose poses;
  ASSERT_TRUE(EstimatePoseOverCandidates(linked, problem, 2, &cc, &cs, &poses).ok());
  PlaceVerificationOptions o;
  o.probe_untried_places = 0;
  PlaceVerification out;
  ASSERT_TRUE(VerifyPlaces(linked, pq, problem, spacing, o, {}, views, &linked_cache, cs, &cc,
                           &poses, &out).ok());
  ASSERT_TRUE(out.ran);
  EXPECT_EQ(out.linked, 1u);  // both cameras' links lead to one place
  ASSERT_EQ(out.places.size(), 2u);
  EXPECT_FALSE(out.ambiguous);
  EXPECT_TRUE(out.places[0].linked);
  EXPECT_LT(PositionError(poses.best.pose, truth), 0.01);
  EXPECT_LT(RotationErrorDeg(poses.best.pose, truth), 0.1);
  // Without links the same options leave the look-alike's pose.
  o.max_linked_places = 0;
  cs = cands;
  CandidateCorrespondences cc0(linked, cs, query_px, &linked_cache, views, spacing, CandidateGroupOptions());
  poses = CandidatesPose();
  ASSERT_TRUE(EstimatePoseOverCandidates(linked, problem, 2, &cc0, &cs, &poses).ok());
  ASSERT_TRUE(VerifyPlaces(linked, pq, problem, spacing, o, {}, views, &linked_cache, cs, &cc0,
                           &poses, &out).ok());
  EXPECT_FALSE(out.ran);
  EXPECT_GT(PositionError(poses.best.pose, truth), 1.0);
}

// The answer's rule over the places' cells (place_verification.h). Each
// place is given as its grid of 8 x 6 cells, row by row: 'A' a cell its map
// explains, 'X' one the query refutes, 'p' one it predicts with little in the
// query, '.' one it is silent on.
PlaceScore PlaceOfCells(const char* grid, const PlaceVerificationOptions& o) {
  PlaceScore p;
  for (int c = 0; grid[c] != 0 && c < 64; ++c) {
    const uint64_t bit = uint64_t(1) << c;
    if (grid[c] == 'A') p.agree_mask |= bit;
    if (grid[c] == 'X') p.contradicted_mask |= bit;
    if (grid[c] == '.') p.silent_mask |= bit;
  }
  p.agreeing_cells = uint32_t(__builtin_popcountll(p.agree_mask));
  p.contradicted_cells = uint32_t(__builtin_popcountll(p.contradicted_mask));
  p.evidence = p.agreeing_cells - o.contradiction_weight * p.contradicted_cells;
  p.refit = true;
  return p;
}

TEST(PlaceVerification, TheQueryMustTellThePlacesApartCellByCell) {
  const PlaceVerificationOptions o;
  // A look-alike whose dense map explains the whole query but for its left
  // column, where its own surroundings are refuted, against the true place,
  // whose sparse map covers only the left three columns and explains them.
  const PlaceScore dense_look_alike = PlaceOfCells(
      "XAAAAAAA" "XAAAAAAA" "XAAAAAAA" "XAAAAAAA" "AAAAAAAA" "AAAAAAAA", o);
  const PlaceScore sparse_true = PlaceOfCells(
      "AAA....." "AAA....." "AAA....." "AAA....." "AAA....." "AAA.....", o);
  EXPECT_DOUBLE_EQ(dense_look_alike.evidence, 44 - 2 * 4);
  EXPECT_DOUBLE_EQ(sparse_true.evidence, 18);
  // The look-alike leads by far more than the margin, but on cells the true
  // map cannot speak to (the repeated front); on those it can, the true
  // place leads: no answer.
  EXPECT_TRUE(PlacesAmbiguous({dense_look_alike, sparse_true}, o));
  // A winner whose map is silent where another plausible place explains the
  // query cannot answer it.
  const PlaceScore left = PlaceOfCells(
      "AAAAA..." "AAAAA..." "AAAAA..." "AAAAA..." "AAAAA..." "AAAAA...", o);
  const PlaceScore right = PlaceOfCells(
      "X....AAA" "X....AAA" ".....AAA" ".....AAA" ".....AAA" ".....AAA", o);
  EXPECT_GT(right.evidence, o.plausible_evidence);
  EXPECT_GE(left.evidence - right.evidence, o.evidence_margin);
  EXPECT_TRUE(PlacesAmbiguous({left, right}, o));
  // A look-alike refuted by its surroundings across the image is no place the
  // query could be at, whatever it explains on the front.
  const PlaceScore refuted = PlaceOfCells(
      "XXXAAXXX" "XXXAAXXX" "XXAAAAXX" "XXAAAAXX" "XXXAAXXX" "XXXAAXXX", o);
  EXPECT_LE(refuted.evidence, o.plausible_evidence);
  const PlaceScore whole_true = PlaceOfCells(
      "AAAAAAAA" "AAAAAAAA" "AAAAAAAA" "AAAAAAAA" "AAAAAAAA" "AAAAAApp", o);
  EXPECT_FALSE(PlacesAmbiguous({whole_true, refuted}, o));
  // Two places that both explain the query, within the margin: no answer.
  PlaceScore close = whole_true;
  close.evidence = whole_true.evidence - o.evidence_margin + 1;
  EXPECT_TRUE(PlacesAmbiguous({whole_true, close}, o));
  // A winner whose refit failed (a copy's moved pose, whose stats are its
  // source's) is no answer, however refuted the others are.
  PlaceScore not_refit = whole_true;
  not_refit.refit = false;
  EXPECT_TRUE(PlacesAmbiguous({not_refit, refuted}, o));
  // A winner refuted more than confirmed is no answer either.
  EXPECT_TRUE(PlacesAmbiguous({refuted, PlaceOfCells("XXXXXXXX" "XXXXXXXX" "XXXXXXXX", o)}, o));
  // Every other place is asked: a plausible one the winner's map cannot
  // answer makes it ambiguous, one it answers does not.
  const PlaceScore other_side = PlaceOfCells(
      "XXXXXXAA" "......AA" "......AA" "......AA" "......AA" "......AA", o);
  const PlaceScore sees_the_middle = PlaceOfCells(
      "...AA..." "..AAAA.." "..AAAA.." "..AAAA.." "..AAAA.." "...AA...", o);
  EXPECT_GT(other_side.evidence, o.plausible_evidence);
  EXPECT_FALSE(PlacesAmbiguous({whole_true, other_side, refuted}, o));
  EXPECT_FALSE(PlacesAmbiguous({whole_true, sees_the_middle}, o));
  EXPECT_TRUE(PlacesAmbiguous({sees_the_middle, other_side, refuted}, o));
  // One place: nothing to tell apart.
  EXPECT_FALSE(PlacesAmbiguous({sparse_true}, o));
}


// The fine octave reaches the global path's extraction only: a query with a
// prior keeps its own cheaper size and features, without it.
TEST(QuerySiftOptions, FineOctaveOnTheGlobalPathOnly) {
  LocalizerOptions o;
  EXPECT_FALSE(QuerySiftOptions(o, false, SiftImpl::kVloc, nullptr).fine_octave);
  o.fine_octave = true;
  const SiftOptions global = QuerySiftOptions(o, false, SiftImpl::kVloc, nullptr);
  const SiftOptions prior = QuerySiftOptions(o, true, SiftImpl::kVloc, nullptr);
  EXPECT_TRUE(global.fine_octave);
  EXPECT_EQ(global.max_image_size, o.max_image_size);
  EXPECT_FALSE(prior.fine_octave);
  EXPECT_EQ(prior.max_image_size, o.prior_max_image_size);
  EXPECT_EQ(prior.max_features, o.prior_max_features);
}

}  // namespace
}  // namespace vloc
