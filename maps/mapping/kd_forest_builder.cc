#include "mapping/kd_forest_builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace vloc {
namespace {

constexpr uint32_t kMaxLeafCount = std::numeric_limits<uint16_t>::max();

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform-ish integer in [0, n), n > 0. Not std::uniform_int_distribution, whose output
// differs between standard libraries: the same seed must give the same forest everywhere.
inline uint64_t Draw(std::mt19937_64& rng, uint64_t n) { return rng() % n; }

// Builds one tree: appends its nodes to `nodes` and fills `perm` (num_points entries).
class TreeBuilder {
 public:
  TreeBuilder(const DescriptorSet& points, const KdForestBuildOptions& o, uint32_t leaf_size,
              uint64_t seed, uint32_t* perm, std::vector<KdNode>* nodes)
      : p_(points),
        leaf_size_(leaf_size),
        top_dims_(std::clamp<uint32_t>(o.top_variance_dims, 1, points.dim)),
        sample_(std::max<uint32_t>(o.variance_sample, 1)),
        rng_(seed),
        perm_(perm),
        nodes_(nodes),
        sum_(points.dim),
        mean_(points.dim),
        var_(points.dim),
        order_(points.dim) {}

  void Build() {
    const uint32_t n = static_cast<uint32_t>(p_.num_points);
    for (uint32_t i = 0; i < n; ++i) perm_[i] = i;
    base_ = nodes_->size();
    nodes_->push_back(KdNode{});
    struct Task {
      uint32_t node, begin, end, depth;
    };
    // Depth-first, left first; the stack never holds more than kKdMaxDepth + 1 tasks.
    std::vector<Task> stack;
    stack.push_back({0, 0, n, 0});
    while (!stack.empty()) {
      const Task t = stack.back();
      stack.pop_back();
      uint32_t dim = 0, mid = 0;
      float split = 0;
      if (!ChooseSplit(t.begin, t.end, t.depth, &dim, &split, &mid)) {
        KdNode& leaf = (*nodes_)[base_ + t.node];
        leaf = KdNode{};
        leaf.leaf_count = static_cast<uint16_t>(t.end - t.begin);
        leaf.left = t.begin;
        continue;
      }
      const uint32_t left = static_cast<uint32_t>(nodes_->size() - base_);
      nodes_->push_back(KdNode{});
      nodes_->push_back(KdNode{});
      KdNode& node = (*nodes_)[base_ + t.node];
      node.split = split;
      node.dim = static_cast<uint16_t>(dim);
      node.leaf_count = 0;
      node.left = left;
      node.right = left + 1;
      stack.push_back({left + 1, mid, t.end, t.depth + 1});
      stack.push_back({left, t.begin, mid, t.depth + 1});
    }
  }

 private:
  int Value(uint32_t point, uint32_t dim) const {
    return p_.data[size_t(point) * p_.dim + dim];
  }

  // Largest size a node at `depth` may have so that halving it at every level reaches
  // leaf_size by depth kKdMaxDepth - 1. Mean splits that would exceed it become median
  // splits, so no node is ever deeper than the search follows.
  uint64_t MaxSize(uint32_t depth) const {
    const uint32_t levels = uint32_t(kKdMaxDepth - 1) - depth;
    if (levels >= 40) return std::numeric_limits<uint64_t>::max();
    return uint64_t(leaf_size_) << levels;
  }

  // Per-dimension mean and variance over the points perm_[begin..end): all of them, or
  // (sample) up to sample_ drawn at random with replacement. Two passes in double, so any
  // node whose points are not all equal on a dimension gets a positive variance there.
  // Returns the number of points used.
  uint32_t Moments(uint32_t begin, uint32_t end, bool sample) {
    const uint32_t n = end - begin;
    const uint32_t m = sample ? std::min(n, sample_) : n;
    const uint32_t dim = p_.dim;
    rows_.clear();
    if (m < n) {
      for (uint32_t s = 0; s < m; ++s) rows_.push_back(perm_[begin + uint32_t(Draw(rng_, n))]);
    }
    const auto row = [&](uint32_t s) {
      return p_.data + size_t(m < n ? rows_[s] : perm_[begin + s]) * dim;
    };
    std::fill(sum_.begin(), sum_.end(), 0);
    for (uint32_t s = 0; s < m; ++s) {
      const int8_t* r = row(s);
      for (uint32_t d = 0; d < dim; ++d) sum_[d] += r[d];
    }
    for (uint32_t d = 0; d < dim; ++d) {
      mean_[d] = double(sum_[d]) / double(m);
      var_[d] = 0;
    }
    for (uint32_t s = 0; s < m; ++s) {
      const int8_t* r = row(s);
      for (uint32_t d = 0; d < dim; ++d) {
        const double c = double(r[d]) - mean_[d];
        var_[d] += c * c;
      }
    }
    return m;
  }

  // Dimensions with nonzero variance, highest first (ties: lower dimension first).
  uint32_t RankDims() {
    uint32_t count = 0;
    for (uint32_t d = 0; d < p_.dim; ++d)
      if (var_[d] > 0) order_[count++] = d;
    const uint32_t top = std::min(top_dims_, count);
    std::partial_sort(order_.begin(), order_.begin() + top, order_.begin() + count,
                      [&](uint32_t a, uint32_t b) {
                        return var_[a] > var_[b] || (var_[a] == var_[b] && a < b);
                      });
    return top;
  }

  // Moves points with descriptor[dim] < split to the front; returns their count.
  uint32_t PartitionLess(uint32_t begin, uint32_t end, uint32_t dim, float split) {
    uint32_t i = begin, j = end;
    while (true) {
      while (i < j && float(Value(perm_[i], dim)) < split) ++i;
      while (i < j && !(float(Value(perm_[j - 1], dim)) < split)) --j;
      if (i >= j) break;
      std::swap(perm_[i], perm_[j - 1]);
      ++i;
      --j;
    }
    return i;
  }

  // Median split on `dim`: left gets exactly n / 2 points, all <= the returned split
  // value; right gets the rest, all >= it. Counting, since values are int8.
  float MedianSplit(uint32_t begin, uint32_t end, uint32_t dim, uint32_t* mid) {
    std::array<uint32_t, 256> hist{};
    for (uint32_t i = begin; i < end; ++i) ++hist[Value(perm_[i], dim) + 128];
    const uint32_t half = (end - begin) / 2;
    uint32_t below = 0;
    int m = 0;
    for (; m < 255; ++m) {
      if (below + hist[m] > half) break;
      below += hist[m];
    }
    const int value = m - 128;
    const uint32_t less_end = PartitionLess(begin, end, dim, float(value));
    // Among the rest (all >= value), move the points equal to value to the front.
    uint32_t i = less_end, j = end;
    while (true) {
      while (i < j && Value(perm_[i], dim) == value) ++i;
      while (i < j && Value(perm_[j - 1], dim) != value) --j;
      if (i >= j) break;
      std::swap(perm_[i], perm_[j - 1]);
      ++i;
      --j;
    }
    *mid = begin + half;
    return float(value);
  }

  // Returns false to make [begin, end) a leaf. Sizes obey n <= MaxSize(depth) (the root
  // trivially, children by construction), so at depth kKdMaxDepth - 1 a node has at most
  // leaf_size points, and a leaf never has more than 65535 (leaf_count is uint16).
  bool ChooseSplit(uint32_t begin, uint32_t end, uint32_t depth, uint32_t* dim, float* split,
                   uint32_t* mid) {
    const uint32_t n = end - begin;
    if (n <= leaf_size_ || depth >= uint32_t(kKdMaxDepth - 1)) return false;
    uint32_t m = Moments(begin, end, /*sample=*/true);
    uint32_t top = RankDims();
    if (top == 0 && m < n) {
      // The sample saw one point only; look at the whole node before calling it degenerate.
      m = Moments(begin, end, /*sample=*/false);
      top = RankDims();
    }
    if (top == 0) {
      // All points identical: one leaf, unless it would overflow leaf_count (uint16);
      // then halve the index range (any split satisfies the invariant here).
      if (n <= kMaxLeafCount) return false;
      *dim = 0;
      *split = float(Value(perm_[begin], 0));
      *mid = begin + n / 2;
      return true;
    }
    *dim = order_[Draw(rng_, top)];
    *split = float(mean_[*dim]);
    uint32_t lim = PartitionLess(begin, end, *dim, *split);
    const uint64_t max_child = MaxSize(depth + 1);
    if (lim == begin || lim == end || lim - begin > max_child || end - lim > max_child) {
      *split = MedianSplit(begin, end, *dim, &lim);
    }
    *mid = lim;
    return true;
  }

  const DescriptorSet& p_;
  const uint32_t leaf_size_;
  const uint32_t top_dims_;
  const uint32_t sample_;
  std::mt19937_64 rng_;
  uint32_t* perm_;
  std::vector<KdNode>* nodes_;
  size_t base_ = 0;
  std::vector<int64_t> sum_;
  std::vector<double> mean_, var_;
  std::vector<uint32_t> order_, rows_;
};

}  // namespace

KdForestData BuildKdForest(const DescriptorSet& points, const KdForestBuildOptions& options) {
  KdForestData f;
  f.leaf_size = std::clamp<uint32_t>(options.leaf_size, 1, kMaxLeafCount);
  // Inputs the format cannot represent give an empty forest (num_trees == 0): no points,
  // more than 2^31 - 1 points (node and point indices are uint32, and a tree has up to
  // 2n - 1 nodes), a dim that does not fit KdNode::dim, or more than 2^32 - 1 nodes in all.
  if (points.data == nullptr || points.num_points == 0 || points.dim == 0 ||
      points.dim > std::numeric_limits<uint16_t>::max() + 1u ||
      points.num_points > size_t(std::numeric_limits<int32_t>::max())) {
    return f;
  }
  f.num_trees = std::max<uint32_t>(options.num_trees, 1);
  const size_t n = points.num_points;
  f.permutation.resize(size_t(f.num_trees) * n);
  f.tree_node_begin.resize(f.num_trees);
  // About 2 * n / (leaf_size / 2) nodes per tree for mean splits.
  f.nodes.reserve(size_t(f.num_trees) * std::min<size_t>(2 * n, 4 * n / f.leaf_size + 16));
  for (uint32_t t = 0; t < f.num_trees; ++t) {
    f.tree_node_begin[t] = static_cast<uint32_t>(f.nodes.size());
    TreeBuilder builder(points, options, f.leaf_size, SplitMix64(options.seed + t),
                        f.permutation.data() + size_t(t) * n, &f.nodes);
    builder.Build();
    if (f.nodes.size() > std::numeric_limits<uint32_t>::max()) return KdForestData{};
  }
  f.nodes.shrink_to_fit();
  return f;
}

}  // namespace vloc
