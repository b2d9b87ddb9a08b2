// Tests of the randomised kd-forest (sdk/src/index/kd_forest.h): exactness when the check
// budget covers the forest, recall at a realistic budget, deterministic builds, structural
// invariants (depth, leaves, split sides), and robustness against malformed forests.
#include "index/kd_forest.h"
#include "mapping/kd_forest_builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <vector>

namespace {

using vloc::BuildKdForest;
using vloc::DescriptorSet;
using vloc::Distance2;
using vloc::KdForestBuildOptions;
using vloc::KdForestData;
using vloc::KdForestView;
using vloc::KdNode;
using vloc::KdSearcher;
using vloc::KdSearchOptions;
using vloc::LinearSearch;
using vloc::Neighbour;
using vloc::ViewOf;

int8_t Clamp8(double v) {
  return static_cast<int8_t>(std::clamp(std::lround(v), -127l, 127l));
}

// `n` points around `clusters` random centres (spread `sigma`), like PCA-reduced SIFT
// codes: a few dense modes with a broad tail.
std::vector<int8_t> ClusteredData(size_t n, uint32_t dim, uint32_t clusters, double sigma,
                                  uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> centre(0.0, 40.0), noise(0.0, sigma);
  std::vector<double> centres(size_t(clusters) * dim);
  for (double& c : centres) c = centre(rng);
  std::vector<int8_t> out(n * dim);
  for (size_t i = 0; i < n; ++i) {
    const size_t c = rng() % clusters;
    for (uint32_t d = 0; d < dim; ++d) out[i * dim + d] = Clamp8(centres[c * dim + d] + noise(rng));
  }
  return out;
}

// Queries near (not at) database points: a random point plus noise.
std::vector<int8_t> NearbyQueries(const std::vector<int8_t>& data, uint32_t dim, size_t n,
                                  double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  const size_t num = data.size() / dim;
  std::vector<int8_t> out(n * dim);
  for (size_t i = 0; i < n; ++i) {
    const size_t p = rng() % num;
    for (uint32_t d = 0; d < dim; ++d) out[i * dim + d] = Clamp8(data[p * dim + d] + noise(rng));
  }
  return out;
}

DescriptorSet SetOf(const std::vector<int8_t>& data, uint32_t dim) {
  return DescriptorSet{data.data(), data.size() / dim, dim};
}

int32_t NaiveDistance2(const int8_t* a, const int8_t* b, uint32_t dim) {
  int64_t s = 0;
  for (uint32_t i = 0; i < dim; ++i) s += (int64_t(a[i]) - b[i]) * (int64_t(a[i]) - b[i]);
  return int32_t(std::min<int64_t>(s, std::numeric_limits<int32_t>::max()));
}

void ExpectSameNeighbours(const std::vector<Neighbour>& a, const std::vector<Neighbour>& b,
                          size_t query) {
  ASSERT_EQ(a.size(), b.size()) << "query " << query;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index, b[i].index) << "query " << query << " rank " << i;
    EXPECT_EQ(a[i].distance2, b[i].distance2) << "query " << query << " rank " << i;
  }
}

// Checks what any search result must satisfy, malformed forest or not.
void ExpectValidResult(const std::vector<Neighbour>& r, const DescriptorSet& points,
                       const int8_t* query, uint32_t k) {
  ASSERT_LE(r.size(), size_t(k));
  std::set<uint32_t> seen;
  for (size_t i = 0; i < r.size(); ++i) {
    ASSERT_LT(r[i].index, points.num_points);
    ASSERT_TRUE(seen.insert(r[i].index).second) << "duplicate index " << r[i].index;
    ASSERT_EQ(r[i].distance2,
              NaiveDistance2(query, points.data + size_t(r[i].index) * points.dim, points.dim));
    if (i > 0) {
      ASSERT_LE(r[i - 1].distance2, r[i].distance2);
    }
  }
}

// Walks every tree of a freshly built forest and checks the documented layout: relative
// node indices, depth < kKdMaxDepth, leaves that tile the tree's permutation section,
// each point exactly once per tree, and left <= split <= right on every internal node.
void ExpectWellFormed(const KdForestData& f, const DescriptorSet& points, uint32_t leaf_size) {
  const size_t n = points.num_points;
  ASSERT_EQ(f.tree_node_begin.size(), f.num_trees);
  ASSERT_EQ(f.permutation.size(), size_t(f.num_trees) * n);
  for (uint32_t t = 0; t < f.num_trees; ++t) {
    const uint32_t begin = f.tree_node_begin[t];
    const uint32_t end = t + 1 < f.num_trees ? f.tree_node_begin[t + 1] : uint32_t(f.nodes.size());
    ASSERT_LT(begin, end);
    std::vector<int> covered(n, 0);
    std::vector<int> reached(end - begin, 0);
    std::vector<std::pair<uint32_t, uint32_t>> stack{{0, 0}};
    size_t leaf_points = 0;
    while (!stack.empty()) {
      const auto [node, depth] = stack.back();
      stack.pop_back();
      ASSERT_LT(depth, uint32_t(vloc::kKdMaxDepth));
      ASSERT_LT(node, end - begin);
      ASSERT_EQ(reached[node]++, 0) << "node reached twice";
      const KdNode& nd = f.nodes[begin + node];
      if (nd.leaf_count > 0) {
        ASSERT_LE(size_t(nd.left) + nd.leaf_count, n);
        for (uint32_t i = 0; i < nd.leaf_count; ++i) {
          const uint32_t p = f.permutation[size_t(t) * n + nd.left + i];
          ASSERT_LT(p, n);
          ++covered[p];
        }
        leaf_points += nd.leaf_count;
        continue;
      }
      ASSERT_LT(nd.dim, points.dim);
      stack.push_back({nd.left, depth + 1});
      stack.push_back({nd.right, depth + 1});
    }
    EXPECT_EQ(leaf_points, n);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(covered[i], 1) << "point " << i << " tree " << t;
    // Split sides: collect each subtree's permutation range by a second walk.
    std::vector<std::pair<uint32_t, uint32_t>> range(end - begin, {UINT32_MAX, 0});
    std::vector<uint32_t> order;  // post-order
    std::vector<std::pair<uint32_t, bool>> s2{{0, false}};
    while (!s2.empty()) {
      auto [node, done] = s2.back();
      s2.pop_back();
      const KdNode& nd = f.nodes[begin + node];
      if (nd.leaf_count > 0) {
        range[node] = {nd.left, nd.left + nd.leaf_count};
      } else if (!done) {
        s2.push_back({node, true});
        s2.push_back({nd.left, false});
        s2.push_back({nd.right, false});
      } else {
        const auto l = range[nd.left], r = range[nd.right];
        EXPECT_EQ(l.second, r.first) << "children's ranges not adjacent";
        range[node] = {std::min(l.first, r.first), std::max(l.second, r.second)};
        for (uint32_t i = l.first; i < l.second; ++i) {
          const uint32_t p = f.permutation[size_t(t) * n + i];
          ASSERT_LE(float(points.data[size_t(p) * points.dim + nd.dim]), nd.split);
        }
        for (uint32_t i = r.first; i < r.second; ++i) {
          const uint32_t p = f.permutation[size_t(t) * n + i];
          ASSERT_GE(float(points.data[size_t(p) * points.dim + nd.dim]), nd.split);
        }
      }
    }
  }
  (void)leaf_size;
}

TEST(KdForestDistance, MatchesNaiveForAllDims) {
  std::mt19937_64 rng(1);
  for (uint32_t dim : {1u, 2u, 15u, 16u, 17u, 31u, 32u, 33u, 48u, 64u, 100u, 128u}) {
    std::vector<int8_t> a(dim), b(dim);
    for (int rep = 0; rep < 50; ++rep) {
      for (uint32_t i = 0; i < dim; ++i) {
        a[i] = int8_t(int(rng() % 256) - 128);
        b[i] = int8_t(int(rng() % 256) - 128);
      }
      ASSERT_EQ(Distance2(a.data(), b.data(), dim), NaiveDistance2(a.data(), b.data(), dim))
          << "dim " << dim;
    }
  }
  // Extremes: -128 against 127 in every lane; and a dim long enough to saturate.
  std::vector<int8_t> lo(40000, -128), hi(40000, 127);
  EXPECT_EQ(Distance2(lo.data(), hi.data(), 32), 32 * 255 * 255);
  EXPECT_EQ(Distance2(lo.data(), hi.data(), 33000), 33000 * 255 * 255);
  EXPECT_EQ(Distance2(lo.data(), hi.data(), 40000), std::numeric_limits<int32_t>::max());
}

TEST(KdForestLinear, SortedByDistanceThenIndex) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(3000, dim, 10, 12, 7);
  const auto points = SetOf(data, dim);
  const auto queries = NearbyQueries(data, dim, 20, 8, 8);
  for (uint32_t k : {1u, 5u, 64u, 65u, 500u, 5000u}) {
    for (size_t q = 0; q < 20; ++q) {
      const int8_t* query = queries.data() + q * dim;
      std::vector<Neighbour> all(points.num_points), got;
      for (size_t i = 0; i < points.num_points; ++i)
        all[i] = {uint32_t(i), NaiveDistance2(query, data.data() + i * dim, dim)};
      std::sort(all.begin(), all.end(), [](const Neighbour& a, const Neighbour& b) {
        return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.index < b.index);
      });
      all.resize(std::min<size_t>(k, all.size()));
      LinearSearch(points, query, k, &got);
      ExpectSameNeighbours(all, got, q);
    }
  }
}

TEST(KdForestBuild, WellFormedOnClusteredData) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(20000, dim, 50, 10, 11);
  const auto points = SetOf(data, dim);
  for (uint32_t leaf : {1u, 8u, 32u}) {
    KdForestBuildOptions o;
    o.num_trees = 3;
    o.leaf_size = leaf;
    const KdForestData f = BuildKdForest(points, o);
    EXPECT_EQ(f.num_trees, 3u);
    EXPECT_EQ(f.leaf_size, leaf);
    ExpectWellFormed(f, points, leaf);
    for (const KdNode& nd : f.nodes) {
      if (nd.leaf_count > 0) {
        EXPECT_LE(nd.leaf_count, leaf);
      }
    }
  }
}

TEST(KdForestBuild, DeterministicForSeed) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(20000, dim, 50, 10, 12);
  const auto points = SetOf(data, dim);
  KdForestBuildOptions o;
  o.seed = 1234;
  const KdForestData a = BuildKdForest(points, o), b = BuildKdForest(points, o);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  EXPECT_EQ(0, std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(KdNode)));
  EXPECT_EQ(a.tree_node_begin, b.tree_node_begin);
  EXPECT_EQ(a.permutation, b.permutation);
  EXPECT_EQ(a.num_trees, b.num_trees);
  // Another seed gives another forest, and the trees of one forest differ from each other.
  o.seed = 1235;
  const KdForestData c = BuildKdForest(points, o);
  EXPECT_NE(a.permutation, c.permutation);
  const size_t n = points.num_points;
  EXPECT_FALSE(std::equal(a.permutation.begin(), a.permutation.begin() + n,
                          a.permutation.begin() + n));
}

TEST(KdForestBuild, DepthBoundedOnAdversarialData) {
  const uint32_t dim = 8;
  // (a) Heavily skewed: the mean split peels off a few points at a time.
  {
    std::vector<int8_t> data;
    for (int i = 0; i < 30000; ++i) {
      for (uint32_t d = 0; d < dim; ++d)
        data.push_back(int8_t(i % 1000 == 0 ? 127 - (i / 1000) % 50 : (d == 0 ? i % 3 : 0)));
    }
    KdForestBuildOptions o;
    o.num_trees = 2;
    o.leaf_size = 1;
    o.top_variance_dims = 1;
    const auto points = SetOf(data, dim);
    const KdForestData f = BuildKdForest(points, o);
    ExpectWellFormed(f, points, o.leaf_size);
  }
  // (b) More identical points than a leaf can count (65535): forced index splits.
  {
    std::vector<int8_t> data(size_t(70000) * dim, 5);
    for (uint32_t d = 0; d < dim; ++d) data[d] = -5;  // one different point
    const auto points = SetOf(data, dim);
    KdForestBuildOptions o;
    o.num_trees = 1;
    const KdForestData f = BuildKdForest(points, o);
    ExpectWellFormed(f, points, o.leaf_size);
    size_t big = 0;
    for (const KdNode& nd : f.nodes) big = std::max<size_t>(big, nd.leaf_count);
    EXPECT_GT(big, o.leaf_size);  // identical points stay together (degenerate leaf)
    KdSearcher searcher(ViewOf(f, points));
    std::vector<Neighbour> r;
    searcher.Search(data.data(), KdSearchOptions{1, 64}, &r);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].index, 0u);
    EXPECT_EQ(r[0].distance2, 0);
  }
  // (c) Geometric values on one dimension at leaf_size 1.
  {
    std::vector<int8_t> data;
    for (int i = 0; i < 4000; ++i) {
      const int v = int(127.0 * std::pow(0.97, i % 300)) - (i % 2);
      for (uint32_t d = 0; d < dim; ++d) data.push_back(int8_t(d == 0 ? v : (i / 300) % 2));
    }
    KdForestBuildOptions o;
    o.num_trees = 2;
    o.leaf_size = 1;
    const auto points = SetOf(data, dim);
    ExpectWellFormed(BuildKdForest(points, o), points, o.leaf_size);
  }
}

TEST(KdForestBuild, EmptyAndTinyInputs) {
  KdForestBuildOptions o;
  const KdForestData empty = BuildKdForest(DescriptorSet{}, o);
  EXPECT_EQ(empty.num_trees, 0u);
  const KdForestView v = ViewOf(empty, DescriptorSet{});
  EXPECT_TRUE(v.empty());
  KdSearcher s(v);
  std::vector<Neighbour> r{{1, 1}};
  const int8_t q[32] = {};
  s.Search(q, KdSearchOptions{}, &r);
  EXPECT_TRUE(r.empty());

  const std::vector<int8_t> one(32, 3);
  const auto points = SetOf(one, 32);
  const KdForestData f = BuildKdForest(points, o);
  ExpectWellFormed(f, points, o.leaf_size);
  KdSearcher s1(ViewOf(f, points));
  s1.Search(q, KdSearchOptions{5, 64}, &r);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].index, 0u);
  EXPECT_EQ(r[0].distance2, 32 * 9);
}

// With a budget that covers every leaf of every tree (num_trees * N checks), the search is
// exhaustive up to its exact pruning, so it must equal the linear scan, ties included.
TEST(KdForestSearch, ExactWithFullBudget) {
  const uint32_t dim = 32;
  struct Case {
    size_t n;
    uint32_t trees, leaf, k;
  };
  for (const Case& c : {Case{20000, 4, 8, 5}, Case{20000, 1, 8, 2}, Case{300, 4, 8, 3},
                        Case{300, 2, 1, 10}, Case{50, 8, 16, 4}}) {
    const auto data = ClusteredData(c.n, dim, 20, 10, 21 + c.n);
    const auto points = SetOf(data, dim);
    KdForestBuildOptions o;
    o.num_trees = c.trees;
    o.leaf_size = c.leaf;
    const KdForestData f = BuildKdForest(points, o);
    KdSearcher searcher(ViewOf(f, points));
    const auto queries = NearbyQueries(data, dim, 200, 6, 22);
    std::vector<Neighbour> got, want;
    const KdSearchOptions so{c.k, uint32_t(c.trees * c.n)};
    for (size_t q = 0; q < 200; ++q) {
      searcher.Search(queries.data() + q * dim, so, &got);
      LinearSearch(points, queries.data() + q * dim, c.k, &want);
      ExpectSameNeighbours(want, got, q);
    }
  }
}

// Recall@1 (the top-1 distance equals the exact one) at the default-sized budget.
TEST(KdForestSearch, RecallAt64Checks) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(20000, dim, 50, 12, 31);
  const auto points = SetOf(data, dim);
  const auto queries = NearbyQueries(data, dim, 1000, 10, 32);
  for (uint32_t trees : {1u, 4u}) {
    KdForestBuildOptions o;
    o.num_trees = trees;
    o.leaf_size = 8;  // the bounds below were measured with leaf 8
    const KdForestData f = BuildKdForest(points, o);
    KdSearcher searcher(ViewOf(f, points));
    std::vector<Neighbour> got, want;
    size_t hits = 0;
    for (size_t q = 0; q < 1000; ++q) {
      searcher.Search(queries.data() + q * dim, KdSearchOptions{2, 64}, &got);
      LinearSearch(points, queries.data() + q * dim, 1, &want);
      ASSERT_FALSE(got.empty());
      if (got[0].distance2 == want[0].distance2) ++hits;
    }
    const double recall = hits / 1000.0;
    std::printf("[ recall@1 ] N=20000 D=32 trees=%u leaf=8 max_checks=64: %.3f\n", trees, recall);
    // Measured 0.742 (1 tree) and 0.833 (4 trees) with these seeds (GCC 12, libstdc++);
    // the bounds leave a margin for other standard libraries' normal_distribution.
    EXPECT_GT(recall, trees == 1 ? 0.70 : 0.80);
  }
}

TEST(KdForestSearch, KLargerThanN) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(10, dim, 3, 10, 41);
  const auto points = SetOf(data, dim);
  const KdForestData f = BuildKdForest(points, KdForestBuildOptions{});
  KdSearcher searcher(ViewOf(f, points));
  std::vector<Neighbour> got, want;
  const auto queries = NearbyQueries(data, dim, 20, 5, 42);
  for (size_t q = 0; q < 20; ++q) {
    searcher.Search(queries.data() + q * dim, KdSearchOptions{25, 1000}, &got);
    LinearSearch(points, queries.data() + q * dim, 25, &want);
    ASSERT_EQ(want.size(), 10u);
    ExpectSameNeighbours(want, got, q);
  }
  // k = 0 gives nothing.
  searcher.Search(queries.data(), KdSearchOptions{0, 1000}, &got);
  EXPECT_TRUE(got.empty());
}

TEST(KdForestSearch, DuplicatePointsGiveDistinctIndices) {
  const uint32_t dim = 32;
  // Every point three times, at indices i, i + n, i + 2n.
  const size_t n = 2000;
  const auto base = ClusteredData(n, dim, 10, 10, 51);
  std::vector<int8_t> data;
  for (int c = 0; c < 3; ++c) data.insert(data.end(), base.begin(), base.end());
  const auto points = SetOf(data, dim);
  KdForestBuildOptions o;
  o.num_trees = 4;
  const KdForestData f = BuildKdForest(points, o);
  ExpectWellFormed(f, points, o.leaf_size);
  KdSearcher searcher(ViewOf(f, points));
  std::vector<Neighbour> got, want;
  for (size_t i = 0; i < 100; ++i) {
    const int8_t* query = data.data() + (i * 17 % n) * dim;
    searcher.Search(query, KdSearchOptions{3, 64}, &got);
    ExpectValidResult(got, points, query, 3);
    ASSERT_EQ(got.size(), 3u);
    EXPECT_EQ(got[0].distance2, 0);
    // Exhaustive: exactly the three copies, in index order.
    searcher.Search(query, KdSearchOptions{4, uint32_t(4 * data.size() / dim)}, &got);
    LinearSearch(points, query, 4, &want);
    ExpectSameNeighbours(want, got, i);
    EXPECT_EQ(got[2].distance2, 0);
    EXPECT_EQ(got[0].index % n, got[2].index % n);
  }
}

// Malformed forests, as an attacker could put in a map file: random children (including
// cycles back to the root and out-of-range values), bad dims, bad leaf ranges, NaN/inf
// splits, bad permutation entries, bad tree roots and truncated arrays. The search must
// return, with only valid, distinct indices.
TEST(KdForestSearch, SurvivesCorruptForests) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(3000, dim, 10, 10, 61);
  const auto points = SetOf(data, dim);
  KdForestBuildOptions o;
  o.num_trees = 4;
  const KdForestData good = BuildKdForest(points, o);
  const auto queries = NearbyQueries(data, dim, 8, 6, 62);
  std::mt19937_64 rng(63);
  const auto any32 = [&]() -> uint32_t {
    switch (rng() % 5) {
      case 0: return 0;  // the root: a cycle
      case 1: return uint32_t(rng());
      case 2: return uint32_t(rng() % (good.nodes.size() + 4));
      case 3: return UINT32_MAX - uint32_t(rng() % 4);
      default: return uint32_t(rng() % 64);
    }
  };
  std::vector<Neighbour> got;
  for (int iter = 0; iter < 400; ++iter) {
    KdForestData f = good;
    const double rate = std::pow(10.0, -double(rng() % 4));  // 1, 0.1, 0.01, 0.001
    for (KdNode& nd : f.nodes) {
      if (double(rng() % 1000000) / 1e6 >= rate) continue;
      switch (rng() % 7) {
        case 0: nd.left = any32(); break;
        case 1: nd.right = any32(); break;
        case 2: nd.dim = uint16_t(rng()); break;
        case 3: nd.leaf_count = uint16_t(rng()); break;
        case 4: nd.left = any32(); nd.leaf_count = uint16_t(1 + rng() % 65535); break;
        case 5: {
          const float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                                    std::numeric_limits<float>::infinity(),
                                    -std::numeric_limits<float>::infinity(), 1e30f, -1e30f,
                                    std::numeric_limits<float>::denorm_min()};
          nd.split = specials[rng() % 6];
          break;
        }
        default: nd.leaf_count = 0; nd.left = 0; nd.right = 0; break;  // self/root loop
      }
    }
    for (uint32_t& p : f.permutation) {
      if (double(rng() % 1000000) / 1e6 < rate) p = any32();
    }
    if (rng() % 4 == 0) f.tree_node_begin[rng() % f.num_trees] = any32();
    KdForestView v = ViewOf(f, points);
    if (rng() % 4 == 0) v.num_nodes = rng() % (v.num_nodes + 1);
    if (rng() % 4 == 0) v.permutation_size = rng() % (v.permutation_size + 1);
    KdSearcher searcher(v);
    for (size_t q = 0; q < 8; ++q) {
      const uint32_t k = 1 + uint32_t(rng() % 8);
      const uint32_t checks = rng() % 3 == 0 ? 100000 : uint32_t(rng() % 300);
      searcher.Search(queries.data() + q * dim, KdSearchOptions{k, checks}, &got);
      ExpectValidResult(got, points, queries.data() + q * dim, k);
      if (HasFatalFailure()) return;
    }
  }
}

// A chain of nodes that all point back at the root, and a full binary DAG where both
// children are the next node (2^63 paths): both must stop promptly.
TEST(KdForestSearch, CyclesAndDagsTerminate) {
  const uint32_t dim = 32;
  const auto data = ClusteredData(100, dim, 3, 10, 71);
  const auto points = SetOf(data, dim);
  std::vector<uint32_t> perm(100);
  for (uint32_t i = 0; i < 100; ++i) perm[i] = i;
  std::vector<KdNode> dag(200);
  for (uint32_t i = 0; i + 1 < dag.size(); ++i) dag[i] = KdNode{0.f, uint16_t(i % dim), 0, i + 1, i + 1};
  dag.back() = KdNode{0.f, 0, 1, 5, 0};
  std::vector<KdNode> loop(1, KdNode{0.f, 0, 0, 0, 0});
  const uint32_t roots[1] = {0};
  for (const auto* nodes : {&dag, &loop}) {
    KdForestView v;
    v.num_trees = 1;
    v.nodes = nodes->data();
    v.num_nodes = nodes->size();
    v.tree_node_begin = roots;
    v.permutation = perm.data();
    v.permutation_size = perm.size();
    v.points = points;
    KdSearcher searcher(v);
    std::vector<Neighbour> got;
    for (uint32_t checks : {0u, 64u, 1000000u}) {
      searcher.Search(data.data(), KdSearchOptions{2, checks}, &got);
      ExpectValidResult(got, points, data.data(), 2);
    }
  }
}

}  // namespace
