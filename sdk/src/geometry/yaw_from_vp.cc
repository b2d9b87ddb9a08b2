#include "geometry/yaw_from_vp.h"

#include <algorithm>
#include <cmath>

#include "geometry/gravity.h"

namespace vloc {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct Hypothesis {
  double yaw;
  double weight;
};

}  // namespace

std::vector<YawCandidate> YawCandidatesFromVanishingPoints(
    const Eigen::Vector3d& g_cam, const std::vector<WeightedDirection>& query_directions,
    const std::vector<WeightedDirection>& world_directions, const Eigen::Vector3d& g_world,
    const YawFromVpOptions& options) {
  std::vector<YawCandidate> out;
  const Eigen::Vector3d gc = g_cam.normalized();
  const Eigen::Vector3d gw = g_world.normalized();
  const Eigen::Matrix3d R_tilt = TiltRotationFromGravity(gc);
  const Eigen::Matrix3d A_w = WorldLevelRotation(gw);

  // Azimuths and weight shares of both sides; near-vertical directions dropped.
  auto azimuths = [](const std::vector<WeightedDirection>& dirs, const Eigen::Matrix3d& level,
                     std::vector<std::pair<double, double>>* az) {
    double total = 0;
    for (const WeightedDirection& d : dirs) {
      const Eigen::Vector3d l = level * d.direction;
      if (!(std::hypot(l.x(), l.z()) > 0.5 * d.direction.norm()) || !(d.weight > 0)) continue;
      az->emplace_back(std::atan2(l.x(), l.z()), d.weight);
      total += d.weight;
    }
    for (auto& a : *az) a.second /= total;
  };
  std::vector<std::pair<double, double>> q_az, w_raw;
  azimuths(query_directions, R_tilt, &q_az);
  azimuths(world_directions, A_w, &w_raw);
  if (q_az.empty() || w_raw.empty()) return out;

  const int turns = options.manhattan ? 4 : 2;
  const double step = 2.0 * kPi / turns;
  const double merge = options.merge_deg * kDeg;

  // World directions folded modulo `step` and merged (weighted circular mean
  // of turns * phi), so that w and w + 180 (and w + 90 for Manhattan) count once.
  std::vector<std::pair<double, double>> w_az;  // (folded azimuth, weight share)
  {
    std::vector<char> taken(w_raw.size(), 0);
    for (size_t i = 0; i < w_raw.size(); ++i) {
      if (taken[i]) continue;
      double c = 0, s = 0, weight = 0;
      for (size_t j = i; j < w_raw.size(); ++j) {
        if (taken[j]) continue;
        const double d = std::remainder(w_raw[j].first - w_raw[i].first, step);
        if (std::abs(d) > merge) continue;
        taken[j] = 1;
        c += w_raw[j].second * std::cos(turns * w_raw[j].first);
        s += w_raw[j].second * std::sin(turns * w_raw[j].first);
        weight += w_raw[j].second;
      }
      w_az.emplace_back(std::atan2(s, c) / turns, weight);
    }
  }
  std::vector<Hypothesis> hyps;
  for (const auto& q : q_az) {
    for (const auto& w : w_az) {
      for (int k = 0; k < turns; ++k) {
        hyps.push_back({WrapAngle(w.first + k * step - q.first), q.second * w.second});
      }
    }
  }

  // Greedy merging: the heaviest unassigned hypothesis seeds a candidate that
  // takes every unassigned one within merge_deg of the running mean.
  std::vector<int> order(hyps.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return hyps[a].weight > hyps[b].weight; });
  std::vector<char> used(hyps.size(), 0);
  for (int seed : order) {
    if (used[seed]) continue;
    double c = 0, s = 0, weight = 0;
    int pairs = 0;
    double mean = hyps[seed].yaw;
    for (int pass = 0; pass < 2; ++pass) {  // second pass around the refined mean
      for (int i : order) {
        if (used[i]) continue;
        if (std::abs(WrapAngle(hyps[i].yaw - mean)) > merge) continue;
        used[i] = 1;
        c += hyps[i].weight * std::cos(hyps[i].yaw);
        s += hyps[i].weight * std::sin(hyps[i].yaw);
        weight += hyps[i].weight;
        ++pairs;
      }
      if (c != 0 || s != 0) mean = std::atan2(s, c);
    }
    YawCandidate cand;
    cand.yaw = WrapAngle(mean);
    cand.R = RotationFromGravityAndYaw(gc, gw, cand.yaw);
    cand.support = weight;
    cand.num_pairs = pairs;
    out.push_back(cand);
  }
  std::stable_sort(out.begin(), out.end(), [](const YawCandidate& a, const YawCandidate& b) {
    return a.support > b.support;
  });
  return out;
}

std::vector<YawCandidate> YawCandidatesFromVanishingPoints(const Eigen::Vector3d& g_cam,
                                                           const VanishingPoints& query,
                                                           const DominantDirections& world,
                                                           const Eigen::Vector3d& g_world,
                                                           const YawFromVpOptions& options) {
  std::vector<WeightedDirection> q;
  for (const HorizontalVanishingPoint& h : query.horizontal) {
    WeightedDirection d;
    d.direction = h.direction;
    d.weight = h.total_length;
    q.push_back(d);
  }
  return YawCandidatesFromVanishingPoints(g_cam, q, world.directions, g_world, options);
}

}  // namespace vloc
