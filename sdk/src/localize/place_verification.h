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
// may rank below its look-alikes). The map's own look-alike links (found at
// build, mapping/look_alikes.h) add the places retrieval may not surface:
// each place's poses moved by its images' links to the copies, up to
// `max_linked_places`; a query whose pose has links is compared with its
// copies even when its candidates agree on one place.
//
// Each place is then judged by how well the map around it explains the whole
// query at that pose: the database images that overlap the predicted view
// (guided.h's selection, `max_images` of them) have their keypoints with
// depth projected into the query and matched there (descriptor agreement
// within a window of the place's small uncertainty, Lowe's ratio among the
// features in it), the pose is refit on those matches, and the query
// features it then explains count, cell by cell of a grid over the image. A
// cell where the place's map explains a feature confirms it; a cell where its
// map predicts content (`predicted_min` projected keypoints) and the query
// has features (`contradict_min`), none explained, refutes it; a cell where
// its map predicts nothing says nothing. A place's evidence is its confirmed
// cells less `contradiction_weight` times its refuted ones: the repeated
// front confirms every copy alike, and its surroundings refute a look-alike,
// whose map predicts its own. The place with the most evidence wins: its
// refit pose, and a pool of its matches and its candidates' correspondences,
// go on to refinement. The answer is NOT_LOCALISED instead when the query
// cannot tell the places apart (PlacesAmbiguous): the winner was not refit
// at its place, or its evidence is below `min_evidence`, or the runner-up's within `evidence_margin` of it;
// or a place the query could be at (evidence above `plausible_evidence`)
// has `unanswered_min` confirmed cells where the winner's map predicts
// nothing, or the winner's lead over it on what both maps can speak to (the
// confirmed cells where both predict something, and the refuted cells of
// each) is below `common_margin`. A denser map's copy of the front confirms cells
// a sparse true map cannot, which says nothing about the place.
// When the tried candidates' poses agree on one place, up to
// `probe_untried_places` verified candidates elsewhere get a pose first, and
// the places are compared when one of them makes a second place; queries with
// neither such a candidate nor a link (most) skip all of it.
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
  // A cell predicted by a place: this many of its map's keypoints project
  // there. Refuted: the query has this many features there, none explained
  // by the place.
  uint32_t predicted_min = 5;
  uint32_t contradict_min = 3;
  // A place's evidence: the cells where its map explains a query feature,
  // less this weight times the cells that refute it. It and the four rules
  // below were chosen by replaying the places' cells, logged for every query
  // of vloc-sim's look-alike malls, seeds 1 to 6, with the maps' look-alike
  // links (README, "Look-alike places"): a refuted cell is about twice as
  // telling as a confirmed one, since a wrong place's repeated front confirms
  // many cells.
  double contradiction_weight = 2.0;
  // The winner's evidence, at least (a place refuted more than confirmed is
  // no answer), and its lead over the runner-up's, in cells; else ambiguous.
  // A winner must also have been refit at its place.
  double min_evidence = 0.0;
  double evidence_margin = 6.0;
  // Ambiguous too when another place the query could be at has this many
  // confirmed cells where the winner's map predicts nothing: the winner cannot
  // answer what that place's map explains.
  uint32_t unanswered_min = 3;
  // That rule, and the next, ask only about places the query could be at:
  // evidence above this (a sparse true map is refuted in a few cells).
  double plausible_evidence = -3.0;
  // The winner's evidence less such a place's, counting only the cells the
  // other map can speak to (the winner's confirmed cells where the other
  // predicts nothing are left out), at least this; else ambiguous. A denser
  // map's copy of the repeated front confirms cells the other cannot, and
  // that says nothing about which place the query is at. 0, the neutral
  // value: on seed 8 (held out) 2 refused one more wrong place, and cost 2
  // true answers over seeds 1 to 6 (both on seed 4).
  double common_margin = 0.0;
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
  // Places added by the map's look-alike links (map_reader.h LookAlikesOf):
  // each place's poses, moved by its images' links to the copies, at most
  // this many (0: the links are not used).
  uint32_t max_linked_places = 4;
};

// A place's explanation of the query (tests and details). The cells are
// those of the query's grid (grid_cols x grid_rows, at most 64).
struct PlaceScore {
  Pose pose;
  uint32_t candidate = 0;   // index into the candidates whose pose it is
  bool linked = false;      // added by a look-alike link of the map
  bool refit = false;       // its map's matches refit the pose at the place
  uint32_t agreeing = 0;    // query features its map explains at the pose
  uint32_t agreeing_cells = 0;      // cells holding one (agree_mask's bits)
  uint32_t predicted_cells = 0;     // cells where its map predicts content
  uint32_t contradicted_cells = 0;  // of those, where the query refutes it
  double consistency = 1;   // 1 - contradicted / predicted (1 when none is predicted)
  double evidence = 0;      // agreeing_cells - contradiction_weight * contradicted_cells
  uint64_t agree_mask = 0;  // bit c: cell c holds a feature its map explains
  uint64_t silent_mask = 0; // bit c: its map predicts nothing in cell c, nor explains any
  uint64_t contradicted_mask = 0;  // bit c: cell c refutes it
  uint32_t projected = 0;   // the map's keypoints with depth that fell in the query there
};

struct PlaceVerification {
  bool ran = false;        // the candidates fell at two or more places
  bool ambiguous = false;  // the runner-up explained nearly as much
  uint32_t linked = 0;     // places added by the map's look-alike links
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
