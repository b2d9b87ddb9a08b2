#include "localize/place_verification.h"

#include <algorithm>
#include <deque>
#include <vector>

#include "localize/correspondences.h"
#include "localize/refinement.h"
#include "localize/verification.h"

namespace vloc {
namespace {

// The map around `pose` projected into the query there (the guided
// matches, within a window of the place's small uncertainty), and the pose
// those matches give (LO-RANSAC from the same solvers), which projects the
// map's points more exactly than the candidate's pose from its one image.
Status ExplainAt(const MapView& map, const PlaceQuery& q, const PoseProblem& problem,
                 double camera_spacing, const PlaceVerificationOptions& o,
                 const std::vector<char>& excluded, const std::vector<DatabaseView>& views,
                 KeypointCache* keypoints, const Pose& pose, Correspondences* matches,
                 CandidatePose* refit, GuidedStats* projected) {
  std::vector<uint32_t> images;
  GuidedStats gs;
  gs.keep_projected = true;
  const Status st = MatchMapAroundPose(map, views, camera_spacing, pose, o.around, q.features,
                                       excluded, keypoints, matches, &images, &gs);
  if (!st.ok()) return st;
  *projected = std::move(gs);
  *refit = CandidatePose();
  if (matches->size() >= problem.min_inliers && !images.empty()) {
    *refit = EstimateCandidatePose(map, problem, *matches, images[0]);
  }
  // Again from the refit pose: each place is then judged at about the best
  // pose its map gives, not at whatever its candidate's pose was. A place
  // found on a weak candidate otherwise loses to one whose candidate had more
  // of the map's matches (vloc-sim's look-alike mall: one query went to a
  // look-alike 17 m away with confidence 0.95 in a single round).
  for (uint32_t round = 1; round < o.explain_rounds && refit->solved; ++round) {
    Correspondences again;
    std::vector<uint32_t> again_images;
    GuidedStats again_stats;
    again_stats.keep_projected = true;
    const Status s2 = MatchMapAroundPose(map, views, camera_spacing, refit->pose, o.around,
                                         q.features, excluded, keypoints, &again, &again_images,
                                         &again_stats);
    if (!s2.ok()) return s2;
    if (again.size() < problem.min_inliers || again_images.empty()) break;
    const CandidatePose r = EstimateCandidatePose(map, problem, again, again_images[0]);
    if (!r.solved) break;
    *matches = std::move(again);
    *refit = r;
    *projected = std::move(again_stats);
  }
  return Status::Ok();
}

}  // namespace

bool PlacesAmbiguous(const std::vector<PlaceScore>& best_first, const PlaceVerificationOptions& o) {
  if (best_first.size() < 2) return false;
  const PlaceScore& w = best_first[0];
  // A winner whose refit failed explains nothing at its place (a copy's
  // moved pose carries its source's stats).
  if (!w.refit || w.evidence < o.min_evidence ||
      w.evidence - best_first[1].evidence < o.evidence_margin) {
    return true;
  }
  const auto cells = [](uint64_t m) { return double(__builtin_popcountll(m)); };
  for (size_t k = 1; k < best_first.size(); ++k) {
    const PlaceScore& p = best_first[k];
    if (p.evidence <= o.plausible_evidence) continue;  // the query refutes it
    // What its map explains where the winner's predicts nothing.
    if (cells(p.agree_mask & w.silent_mask) >= o.unanswered_min) return true;
    // The winner's lead on what both maps can speak to: the cells they both
    // predict or explain, and every refuted cell (a map that refutes a cell
    // predicts it, whatever the other's says there).
    const uint64_t both = ~(w.silent_mask | p.silent_mask);
    const double lead = cells(w.agree_mask & both) - cells(p.agree_mask & both) -
                        o.contradiction_weight *
                            (double(w.contradicted_cells) - double(p.contradicted_cells));
    if (lead < o.common_margin) return true;
  }
  return false;
}

Status VerifyPlaces(const MapView& map, const PlaceQuery& q, const PoseProblem& problem,
                    double camera_spacing,
                    const PlaceVerificationOptions& o, const std::vector<char>& excluded,
                    const std::vector<DatabaseView>& views, KeypointCache* keypoints,
                    const std::vector<VerifiedCandidate>& candidates,
                    CandidateCorrespondences* correspondences, CandidatesPose* poses,
                    PlaceVerification* out) {
  *out = PlaceVerification();
  if (poses->tried.empty() || (poses->tried.size() < 2 && map.num_look_alikes() == 0)) {
    return Status::Ok();
  }
  // Places: the tried poses, most inliers first, each joining the first place
  // whose pose is within the separation.
  std::vector<const CandidatesPose::Tried*> order;
  uint32_t most = 0;
  for (const CandidatesPose::Tried& t : poses->tried) most = std::max(most, t.pose.stats.num_inliers);
  for (const CandidatesPose::Tried& t : poses->tried) {
    const uint32_t n = t.pose.stats.num_inliers;
    if (n >= o.min_inliers && n >= o.min_support_share * most) order.push_back(&t);
  }
  std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
    return a->pose.stats.num_inliers > b->pose.stats.num_inliers;
  });
  const double sep = o.place_separation * camera_spacing;
  std::vector<std::vector<const CandidatesPose::Tried*>> places;
  // The place whose first pose is within the separation of `c`, if any.
  const auto place_at = [&](const Eigen::Vector3d& c) -> std::vector<const CandidatesPose::Tried*>* {
    for (auto& p : places) {
      if ((p[0]->pose.pose.Centre() - c).norm() <= sep) return &p;
    }
    return nullptr;
  };
  // A pose joins the place it falls at, or makes a new one.
  const auto add = [&](const CandidatesPose::Tried* t) {
    if (auto* p = place_at(t->pose.pose.Centre())) {
      p->push_back(t);
    } else {
      places.push_back({t});
    }
  };
  for (const CandidatesPose::Tried* t : order) add(t);
  // The verified candidates not tried yet whose database image is at none of
  // the places found: each gets a pose on its group, and one with the support
  // asked for (`min_share` of the best tried pose's inliers, and min_inliers)
  // joins the place it falls at, or makes a new one. At most `max_tries` of
  // them get a pose (0: no limit).
  std::vector<char> was_tried(candidates.size(), 0);
  for (const CandidatesPose::Tried& t : poses->tried) was_tried[t.candidate] = 1;
  std::deque<CandidatesPose::Tried> extra;  // stable addresses for `places`
  // At a known place: near its pose, or near the camera of a candidate whose
  // pose is there (a front seen from a few metres puts the mapping cameras
  // farther from the pose than the separation).
  const auto at_known_place = [&](const Eigen::Vector3d& c) {
    for (const auto& p : places) {
      if ((p[0]->pose.pose.Centre() - c).norm() <= sep) return true;
      for (const CandidatesPose::Tried* m : p) {
        if ((views[candidates[m->candidate].report.image].centre - c).norm() <= sep) return true;
      }
    }
    return false;
  };
  auto pose_untried = [&](double min_share, size_t max_tries) -> Status {
    size_t tries = 0;
    for (uint32_t i = 0; i < candidates.size(); ++i) {
      if (max_tries > 0 && tries >= max_tries) break;
      const VerifiedCandidate& v = candidates[i];
      if (v.report.verified < kMinVerified) break;
      if (was_tried[i]) continue;
      if (at_known_place(views[v.report.image].centre)) continue;
      was_tried[i] = 1;
      ++tries;
      Correspondences corr;
      uint32_t members = 0;
      const Status st = correspondences->Group(i, &corr, &members);
      if (!st.ok()) return st;
      // Fewer correspondences than the inliers asked for: no pose could have
      // them, and AUTO's fallbacks would try every solver first, the
      // vanishing points' line segments (30 ms the first time) included.
      if (corr.size() < o.min_inliers) continue;
      const CandidatePose cp = EstimateCandidatePose(map, problem, corr, v.report.image);
      if (!cp.solved || cp.stats.num_inliers < o.min_inliers ||
          cp.stats.num_inliers < min_share * most) {
        continue;
      }
      CandidatesPose::Tried t;
      t.candidate = i;
      t.pose.pose = cp.pose;
      t.pose.stats = cp.stats;
      t.pose.num_matches = uint32_t(corr.size());
      t.solver = cp.solver;
      t.members = members;
      extra.push_back(t);
      add(&extra.back());
    }
    return Status::Ok();
  };
  // One place among the tried poses, but verified candidates elsewhere: a
  // front repeated at another place that the mapping walk saw head-on, while
  // it saw the true one only obliquely, verifies the tried candidates at the
  // look-alike, and the true place's candidates rank below them with a
  // fraction of their matches. Their poses, held to min_inliers only, make
  // the places that are compared.
  if (places.size() == 1 && poses->tried.size() >= 2 && o.probe_untried_places > 0) {
    const Status st = pose_untried(0.0, o.probe_untried_places);
    if (!st.ok()) return st;
  }
  // The map's own copies of what the places' images show (look-alike links,
  // found at build): each place's poses moved to each copy's place make the
  // places that retrieval may not have surfaced.
  if (map.num_look_alikes() > 0 && o.max_linked_places > 0) {
    std::vector<const CandidatesPose::Tried*> sources;  // every pose of the places found
    for (const auto& p : places) sources.insert(sources.end(), p.begin(), p.end());
    std::vector<LookAlikeLink> links;
    for (const CandidatesPose::Tried* t : sources) {
      map.LookAlikesOf(candidates[t->candidate].report.image, &links);
      for (const LookAlikeLink& l : links) {
        if (out->linked >= o.max_linked_places) break;
        // x_cam = R X + t for X at this place, and X' = S X at the copy.
        CandidatesPose::Tried c = *t;
        c.pose.pose = t->pose.pose * l.transform.Inverse();
        c.linked = true;
        if (place_at(c.pose.pose.Centre())) continue;
        extra.push_back(c);
        places.push_back({&extra.back()});
        ++out->linked;
      }
    }
  }
  if (places.size() < 2) return Status::Ok();
  out->ran = true;
  // Look-alikes: the other untried candidates at none of the places found
  // may be the true one's.
  {
    const Status st = pose_untried(o.min_support_share, 0);
    if (!st.ok()) return st;
  }
  std::vector<Correspondences> explained(places.size());
  std::vector<CandidatePose> refits(places.size());
  std::vector<GuidedStats> projected(places.size());
  std::vector<char> refit_ok(places.size(), 0);  // the refit stayed at its place
  // Which query features each place's map explains at its pose.
  std::vector<std::vector<char>> explains(places.size(), std::vector<char>(q.features.work_px->size(), 0));
  // A copy's place is refit with the first-choice solver alone: AUTO's
  // fallbacks (the vanishing points' line segments, 30 ms the first time) are
  // for a query's own pose, and a copy whose map does not support that solver
  // explains nothing there.
  PoseProblem at_copy = problem;
  at_copy.requested = problem.first_choice;
  for (size_t k = 0; k < places.size(); ++k) {
    const CandidatesPose::Tried& t = *places[k][0];
    const Status st = ExplainAt(map, q, t.linked ? at_copy : problem, camera_spacing, o, excluded,
                                views, keypoints, t.pose.pose, &explained[k], &refits[k],
                                &projected[k]);
    if (!st.ok()) return st;
    const CandidatePose& r = refits[k];
    // A refit that left its place explains nothing there.
    if (!r.solved || (r.pose.Centre() - t.pose.pose.Centre()).norm() > sep) continue;
    refit_ok[k] = 1;
    const Correspondences& g = explained[k];
    for (size_t i = 0; i < g.size(); ++i) {
      if (i < r.stats.inlier_mask.size() && r.stats.inlier_mask[i]) explains[k][g.query[i]] = 1;
    }
  }
  // A place's evidence, cell by cell of the query's grid: a cell where its
  // map explains a query feature confirms it; one where its map predicts
  // content (predicted_min projected keypoints) and the query has features
  // (contradict_min), none explained, refutes it; a cell where its map
  // predicts nothing says nothing. The repeated front confirms every copy
  // alike, so only the cells around it tell them apart.
  const int num_cells = std::min(o.grid_cols * o.grid_rows, 64);
  const auto cell_of = [&](double x, double y) {
    const int cx = std::clamp(int(x / q.features.width * o.grid_cols), 0, o.grid_cols - 1);
    const int cy = std::clamp(int(y / q.features.height * o.grid_rows), 0, o.grid_rows - 1);
    return std::min(cy * o.grid_cols + cx, num_cells - 1);
  };
  std::vector<uint32_t> query_in_cell(size_t(num_cells), 0);
  for (const Eigen::Vector2d& p : *q.features.work_px) ++query_in_cell[size_t(cell_of(p.x(), p.y()))];
  for (size_t k = 0; k < places.size(); ++k) {
    PlaceScore s;
    s.pose = refit_ok[k] ? refits[k].pose : places[k][0]->pose.pose;
    s.candidate = places[k][0]->candidate;
    s.linked = places[k][0]->linked;
    s.refit = refit_ok[k] != 0;
    for (size_t i = 0; i < q.features.work_px->size(); ++i) {
      if (!explains[k][i]) continue;
      ++s.agreeing;
      const Eigen::Vector2d& p = (*q.features.work_px)[i];
      s.agree_mask |= uint64_t(1) << cell_of(p.x(), p.y());
    }
    std::vector<uint32_t> predicted(size_t(num_cells), 0);
    for (const Eigen::Vector2f& p : projected[k].projected_px) {
      if (p.x() < 0 || p.y() < 0 || p.x() >= q.features.width || p.y() >= q.features.height) continue;
      ++predicted[size_t(cell_of(p.x(), p.y()))];
    }
    for (int c = 0; c < num_cells; ++c) {
      const uint64_t bit = uint64_t(1) << c;
      const bool agrees = (s.agree_mask & bit) != 0;
      if (predicted[size_t(c)] < o.predicted_min) {
        if (!agrees) s.silent_mask |= bit;
        continue;
      }
      ++s.predicted_cells;
      if (!agrees && query_in_cell[size_t(c)] >= o.contradict_min) s.contradicted_mask |= bit;
    }
    s.contradicted_cells = uint32_t(__builtin_popcountll(s.contradicted_mask));
    s.agreeing_cells = uint32_t(__builtin_popcountll(s.agree_mask));
    s.consistency = 1.0 - double(s.contradicted_cells) / double(std::max<uint32_t>(s.predicted_cells, 1));
    s.evidence = double(s.agreeing_cells) - o.contradiction_weight * double(s.contradicted_cells);
    s.projected = projected[k].projected;
    out->places.push_back(s);
  }
  std::vector<size_t> rank(places.size());
  for (size_t k = 0; k < rank.size(); ++k) rank[k] = k;
  std::stable_sort(rank.begin(), rank.end(), [&](size_t a, size_t b) {
    return out->places[a].evidence > out->places[b].evidence;
  });
  std::vector<PlaceScore> sorted;
  for (size_t k : rank) sorted.push_back(out->places[k]);
  out->places = sorted;
  // Ambiguous: no place is confirmed well enough, or the runner-up nearly as
  // well, or a place the query confirms more than it refutes has confirmed
  // cells where the winner's map predicts nothing (what the winner cannot
  // answer may be what tells the places apart).
  out->ambiguous = PlacesAmbiguous(sorted, o);
  poses->ambiguous_place = out->ambiguous;

  // The winner's pose as its map's matches refit it, and its place's pool:
  // those matches (which the pose's stats count), then its candidates'
  // correspondences in rank order.
  const size_t w = rank[0];
  const CandidatesPose::Tried& best = *places[w][0];
  if (refit_ok[w]) {
    poses->best.pose = refits[w].pose;
    poses->best.stats = refits[w].stats;
    poses->best.num_matches = uint32_t(explained[w].size());
    poses->solver = refits[w].solver;
  } else {
    poses->best = best.pose;
    poses->solver = best.solver;
  }
  Correspondences pool;
  std::vector<char> in_pool(q.features.work_px->size(), 0);
  AddToPool(explained[w], &in_pool, &pool);  // what the winning pose's stats count
  std::vector<uint32_t> members;
  for (const CandidatesPose::Tried* t : places[w]) {
    if (!t->linked) members.push_back(t->candidate);  // a moved pose's are at its own place
  }
  std::sort(members.begin(), members.end());
  for (uint32_t m : members) {
    const Correspondences* c = nullptr;
    const Status st = correspondences->Own(m, &c);
    if (!st.ok()) return st;
    AddToPool(*c, &in_pool, &pool);
  }
  poses->pool = std::move(pool);
  return Status::Ok();
}

}  // namespace vloc
