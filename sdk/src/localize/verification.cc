#include "localize/verification.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace vloc {
namespace {

constexpr uint32_t kMinVotes = 6;
// A candidate with fewer votes than this share of the best one's is not worth a
// RANSAC: on real data it never out-verified the leader, and wrong candidates
// (low inlier ratios) are exactly where RANSAC runs to its iteration cap.
constexpr double kMinVoteShare = 0.15;
constexpr int kVerifyIterations = 500;
constexpr double kVerifyPx = 3.0;  // F-RANSAC threshold, working pixels

}  // namespace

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

Status VerifyCandidates(const RetrievalVotes& votes, const std::vector<Eigen::Vector2d>& q_work,
                        const std::vector<float>& q_angle, KeypointCache* keypoints,
                        std::vector<VerifiedCandidate>* out) {
  std::vector<VerifiedCandidate>& cands = *out;
  cands.clear();
  const auto& ranked = votes.ranked;
  for (const auto& [n_votes, img] : ranked) {
    VerifiedCandidate v;
    v.report.image = img;
    v.report.votes = n_votes;
    const std::vector<Match>& m = votes.tentative.at(img);
    v.report.matches = uint32_t(m.size());
    const double gate = std::max<double>(kMinVotes, kMinVoteShare * ranked[0].first);
    if (n_votes >= gate) {
      const std::vector<DbKeypoint>* db_keypoints = nullptr;
      const Status st = keypoints->Get(img, &db_keypoints);
      if (!st.ok()) return st;
      const std::vector<DbKeypoint>& db = *db_keypoints;
      const std::vector<Match> oc = OrientationConsistent(m, q_angle, db, kOrientationTolerance);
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
      } else {
        v.consistent = oc;
      }
    }
    cands.push_back(std::move(v));
  }
  std::stable_sort(cands.begin(), cands.end(), [](const VerifiedCandidate& a,
                                                  const VerifiedCandidate& b) {
    return a.report.verified > b.report.verified;
  });
  return Status::Ok();
}

}  // namespace vloc
