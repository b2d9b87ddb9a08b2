// Stage 3: geometric verification of each retrieval candidate, as InLoc
// (Taira et al., CVPR 2018) and the SPRING D2.1 report apply it: the
// orientation-consistency test (0.2 rad) on the tentative matches, then a
// fundamental-matrix RANSAC; the candidates are re-ranked by verified matches.
#ifndef VLOC_LOCALIZE_VERIFICATION_H_
#define VLOC_LOCALIZE_VERIFICATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/status.h"
#include "localize/keypoint_cache.h"
#include "localize/retrieval.h"

namespace vloc {

struct CandidateReport {
  uint32_t image = 0;
  uint32_t votes = 0;
  uint32_t matches = 0;        // tentative matches to this image
  uint32_t orientation_ok = 0; // after the orientation-consistency test
  uint32_t verified = 0;       // fundamental-matrix inliers
  uint32_t pose_inliers = 0;   // 0 when no pose was tried
};

struct VerifiedCandidate {
  CandidateReport report;
  std::vector<Match> matches;  // fundamental-matrix inliers
  // A candidate with too few orientation-consistent matches for a fundamental
  // matrix (fewer than kMinVerified, but votes past the gate): those matches,
  // for a pose from several such candidates at one place (pose_estimation.h).
  std::vector<Match> consistent;
};

constexpr double kOrientationTolerance = 0.2;  // radians
constexpr uint32_t kMinVerified = 12;          // fewer verified matches: no pose is tried

// Keeps the matches whose orientation change agrees, within `tol`, with the
// most common change (the mode, so that the test holds when the phone is
// rolled relative to the database camera).
std::vector<Match> OrientationConsistent(const std::vector<Match>& matches,
                                         const std::vector<float>& query_angle_deg,
                                         const std::vector<DbKeypoint>& db, double tol);

// Verifies `votes.ranked` in order (a candidate with too few votes, absolutely
// or against the leader, is reported unverified) and sorts the result by
// verified matches, stably. Errors: a keypoint block that does not decode.
Status VerifyCandidates(const RetrievalVotes& votes, const std::vector<Eigen::Vector2d>& query_px,
                        const std::vector<float>& query_angle_deg, KeypointCache* keypoints,
                        std::vector<VerifiedCandidate>* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_VERIFICATION_H_
