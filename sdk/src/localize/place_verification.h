// Stage 5b: pose verification against look-alikes (issue 13, part 3; the
// sparse counterpart of InLoc's view synthesis, Taira et al., CVPR 2018, as
// the SPRING D2.1 report applies it). Chain stores repeat their fronts, and
// doors, railings and signs repeat along a corridor, so a query can verify
// geometrically against the wrong place: the candidates' poses then lie at
// different places, each explaining the repeated part equally well.
//
// When the tried candidates' well-supported poses fall at two or more places
// (centres more than `place_separation` camera spacings apart), the other
// verified candidates at none of those places get a pose too (the true place
// may rank below its look-alikes), and each place is scored by how well the
// map around it explains the whole query at that pose: the database images
// that overlap the predicted view (guided.h's selection, `max_images` of
// them) have their keypoints with depth projected into the query and matched
// there (descriptor agreement within a window of the place's small
// uncertainty, Lowe's ratio among the features in it), the pose is refit on
// those matches, and the query features it then explains count. A place's
// score is the features only its map explains (the repeated front is
// explained everywhere and tells nothing), times the share of the image's
// cells they cover, times its consistency squared (both factors discounted):
// the share of the cells where its map predicts content (`predicted_min`
// projected keypoints or more) that the query does not contradict. A cell
// contradicts a place when the query has features there (`contradict_min` or
// more) and the place's map explains none of them: a look-alike's map
// predicts its own surroundings around the repeated front, where the query
// shows the true place's. The best-scoring place wins: its refit pose, and a pool
// of its matches and its candidates' correspondences, go on to refinement.
// The answer is NOT_LOCALISED instead when the query cannot tell the places
// apart: the runner-up scores `ambiguous_ratio` of the winner or more, the
// winner has fewer than `min_distinct` features of its own, or another
// place's map agrees with the query at a larger share of the keypoints it
// projects there, by more than `agreement_margin` (`agreement`: the two
// measures disagree; the margin is its noise: a dense map's place projects
// more keypoints than the query can match, and agrees at a lower share).
// That rule is waived for a place when both maps speak to nearly the whole
// query (each is `silent`, predicting no content, in cells holding at most
// `waive_silent_max` of the query's features) and the winner's map is the
// more consistent by `waive_consistency` or more: the other's higher share
// is then its sparser map, and the query contradicts it more. A place whose
// map is silent on much of the query stays a reason to refuse, since what it
// does not predict may be the part that tells the places apart.
// When the tried candidates' poses agree on one place, up to
// `probe_untried_places` verified candidates elsewhere get a pose first, and
// the places are compared when one of them makes a second place; queries with
// no such candidate (most) skip all of it.
#ifndef VLOC_LOCALIZE_PLACE_VERIFICATION_H_
#define VLOC_LOCALIZE_PLACE_VERIFICATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/camera.h"
#include "common/status.h"
#include "localize/guided.h"
#include "localize/keypoint_cache.h"
#include "localize/pose_estimation.h"
#include "map/map_reader.h"

namespace vloc {

struct PlaceVerificationOptions {
  double place_separation = 5.0;  // camera spacings between two places' centres, at least
  // The map around each place projected into the query (guided.h).
  NeighbourhoodOptions around;
  int grid_cols = 8, grid_rows = 6;  // cells of the coverage
  double ambiguous_ratio = 0.8;   // runner-up's score over the winner's above this: ambiguous
  // The winner's distinct features, at least (else ambiguous): a floor under
  // the score's ratio. 20 refused true winners with 15 to 19 (look-alike
  // malls, seeds 1 and 4); of the wrong winners logged in seeds 1 to 5, the
  // fewest had 26.
  uint32_t min_distinct = 15;
  // A cell predicted by a place: this many of its map's keypoints project
  // there. Contradicted: the query has this many features there, none
  // explained by the place.
  uint32_t predicted_min = 5;
  uint32_t contradict_min = 3;
  // Another place's agreement above the winner's times this: ambiguous. In
  // vloc-sim's look-alike malls the rule refused two true winners whose
  // look-alike agreed at 1.09 (seed 1, query 14) and 1.04 (seed 2, query 20)
  // times their share; the look-alikes that it must refuse agreed at 1.26 to
  // 2.3 times the winner's.
  double agreement_margin = 1.15;
  // The agreement rule's waiver (above). In vloc-sim's look-alike malls
  // (seeds 1, 2 and 4), of the true winners it refused, those whose own map
  // spoke to the whole query had the places agreeing at the larger share
  // silent on 1% to 24% of it, and were 0.03 to 0.17 more consistent than
  // each; 0.20 waives those up to 16%. Of the wrong winners it
  // must still refuse, each had a place agreeing at the larger share that was
  // at least as consistent (0.01 to 0.18 more), or silent on 48% to 57% of
  // the query (the sparse map of a true place), or was silent on 28% itself.
  double waive_consistency = 0.05;
  double waive_silent_max = 0.20;
  // A tried pose makes a place only with this share of the best tried pose's
  // inliers, and min_inliers: a stray candidate's weak pose elsewhere is no
  // look-alike, and leaves the answer as it was. Since candidate poses come
  // from their groups (CandidateGroupOptions), a place that the mapping walk
  // passed often has a pose on several images' matches, against the true
  // place's one: 0.5 then dropped a true place at 31 inliers against a
  // look-alike's 80 (vloc-sim look-alike mall, seed 2), and 0.3 kept it.
  double min_support_share = 0.3;
  uint32_t min_inliers = 20;
  // Rounds of matching the map around a place and refitting its pose there.
  uint32_t explain_rounds = 2;
  // When the tried poses agree on one place, the first this many verified
  // candidates at other places get a pose (held to min_inliers only), and
  // the places are compared when one does: a front repeated at a place the
  // mapping walk saw head-on verifies every tried candidate there, while the
  // true place, seen only obliquely, ranks below them (vloc-sim's look-alike
  // mall, seed 2: three wrong places at confidence 0.97 to 0.99, its true
  // place's candidate 10th). 0: such queries skip verification.
  uint32_t probe_untried_places = 2;
};

// A place's explanation of the query (tests and details).
struct PlaceScore {
  Pose pose;
  uint32_t candidate = 0;   // index into the candidates whose pose it is
  uint32_t agreeing = 0;    // query features its map explains at the pose
  uint32_t distinct = 0;    // of those, explained at no other place
  double coverage = 0;      // share of grid cells holding a distinct one
  uint32_t predicted_cells = 0;     // cells where its map predicts content
  uint32_t contradicted_cells = 0;  // of those, where the query contradicts it
  double consistency = 1;   // 1 - contradicted / predicted (1 when none is predicted)
  double score = 0;         // distinct * coverage * consistency^2
  uint32_t projected = 0;   // the map's keypoints with depth that fell in the query there
  double agreement = 0;     // agreeing / projected
  // Share of the query's features in cells where its map predicts nothing
  // (fewer than predicted_min projected keypoints).
  double silent = 0;
};

struct PlaceVerification {
  bool ran = false;        // the candidates fell at two or more places
  bool ambiguous = false;  // the runner-up explained nearly as much
  std::vector<PlaceScore> places;  // best first
};

struct PlaceQuery {
  GuidedQuery features;     // the query's features, codes, intrinsics and working size
  double threshold_px = 8;  // the pose's inlier threshold
};

// The answer's rule over the places' scores, best first: true when the query
// cannot tell the places apart (see above). Fewer than two places: false.
bool PlacesAmbiguous(const std::vector<PlaceScore>& best_first, const PlaceVerificationOptions& o);

// `tried` are the candidates' poses (CandidatesPose::tried); `candidates`
// their candidates, and `correspondences` theirs. A verified candidate not
// tried, at none of the places, gets a pose on its group's correspondences as
// a tried one did. When the places differ, *poses gets the winner's pose (its
// own stats) and the winner's pool. `views` is the map's DatabaseViews.
Status VerifyPlaces(const MapView& map, const PlaceQuery& q, const PoseProblem& problem,
                    double camera_spacing,
                    const PlaceVerificationOptions& o, const std::vector<char>& excluded,
                    const std::vector<DatabaseView>& views, KeypointCache* keypoints,
                    const std::vector<VerifiedCandidate>& candidates,
                    CandidateCorrespondences* correspondences, CandidatesPose* poses,
                    PlaceVerification* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_PLACE_VERIFICATION_H_
