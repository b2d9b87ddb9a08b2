// Randomised kd-forest over int8 descriptors: build, in-place search, exact scan.
//
// Conventions (the map writer and any other producer must follow them):
//  * Node indices (the root, KdNode::left/right of internal nodes, Branch::node) are
//    RELATIVE to the tree's first node: absolute node = tree_node_begin[t] + index.
//    The root of every tree is its relative node 0.
//  * A leaf's `left` is an offset RELATIVE to tree t's section of `permutation`, which is
//    permutation[t * num_points, (t + 1) * num_points): the leaf's points are
//    permutation[t * num_points + left + i] for i < leaf_count.
//  * Split invariant: every point under `left` has descriptor[dim] <= split and every point
//    under `right` has descriptor[dim] >= split (the builder's mean splits give the stricter
//    "< split" on the left; median splits on tied values need the relaxed form). The
//    search goes left first when query[dim] < split.
//  * Depth of the root is 0; no node is deeper than kKdMaxDepth - 1.
//  * Results are ordered by (distance2, index): the k best under that total order are
//    unique, so an exhaustive search equals LinearSearch exactly, ties included.
#include "index/kd_forest.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

namespace vloc {
namespace {

constexpr uint32_t kMaxLeafCount = std::numeric_limits<uint16_t>::max();

inline bool Better(int32_t d, uint32_t i, const Neighbour& n) {
  return d < n.distance2 || (d == n.distance2 && i < n.index);
}

inline bool NeighbourLess(const Neighbour& a, const Neighbour& b) {
  return Better(a.distance2, a.index, b);
}

// Inserts (index, d) into `r`, sorted by (distance2, index), keeping at most k entries.
// With `dedup`, an index already in `r` is ignored. This is exact: an index that was seen
// before and is no longer in `r` was pushed out by k better entries, so it cannot be
// better than the current worst and is rejected by the first test.
inline void Offer(std::vector<Neighbour>* r, uint32_t k, uint32_t index, int32_t d, bool dedup) {
  const size_t n = r->size();
  if (n == k && !Better(d, index, (*r)[n - 1])) return;
  if (dedup) {
    for (size_t i = 0; i < n; ++i)
      if ((*r)[i].index == index) return;
  }
  size_t pos;
  if (n < k) {
    r->push_back({index, d});
    pos = n;
  } else {
    pos = n - 1;
  }
  while (pos > 0 && Better(d, index, (*r)[pos - 1])) {
    (*r)[pos] = (*r)[pos - 1];
    --pos;
  }
  (*r)[pos] = {index, d};
}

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

// The largest dimension whose squared int8 distance always fits int32: 33025 * 255^2 < 2^31.
constexpr uint32_t kExactInt32Dim = 32768;

// Blocks of a constant 32 (or 16) lanes: GCC vectorises these at -O2 as well as -O3 (its
// -O2 "very cheap" cost model only takes loops with no scalar epilogue), e.g. as
// psubw/pmaddwd on SSE2 and vsubl/vmlal on NEON.
template <int kLanes>
inline int32_t Distance2Lanes(const int8_t* a, const int8_t* b) {
  int32_t t = 0;
  for (int j = 0; j < kLanes; ++j) {
    const int32_t d = int32_t(a[j]) - int32_t(b[j]);
    t += d * d;
  }
  return t;
}

inline int32_t Distance2Block(const int8_t* a, const int8_t* b, size_t dim) {
  int32_t s = 0;
  const int8_t* const end = a + dim;
  for (; end - a >= 32; a += 32, b += 32) s += Distance2Lanes<32>(a, b);
  if (end - a >= 16) {
    s += Distance2Lanes<16>(a, b);
    a += 16;
    b += 16;
  }
  for (; a < end; ++a, ++b) {
    const int32_t d = int32_t(*a) - int32_t(*b);
    s += d * d;
  }
  return s;
}

}  // namespace

int32_t Distance2(const int8_t* a, const int8_t* b, uint32_t dim) {
  if (dim == 32) return Distance2Lanes<32>(a, b);  // the map's usual D, straight-line
  if (dim <= kExactInt32Dim) return Distance2Block(a, b, dim);
  // Very long vectors: exact int32 chunks summed in int64, saturated to INT32_MAX.
  int64_t s = 0;
  for (uint32_t i = 0; i < dim; i += kExactInt32Dim)
    s += Distance2Block(a + i, b + i, std::min(kExactInt32Dim, dim - i));
  return int32_t(std::min<int64_t>(s, std::numeric_limits<int32_t>::max()));
}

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

KdForestView ViewOf(const KdForestData& forest, const DescriptorSet& points) {
  KdForestView v;
  v.num_trees = std::min<uint32_t>(forest.num_trees, uint32_t(forest.tree_node_begin.size()));
  v.nodes = forest.nodes.data();
  v.num_nodes = forest.nodes.size();
  v.tree_node_begin = forest.tree_node_begin.data();
  v.permutation = forest.permutation.data();
  v.permutation_size = forest.permutation.size();
  v.points = points;
  return v;
}

void KdSearcher::Search(const int8_t* query, const KdSearchOptions& options,
                        std::vector<Neighbour>* out) {
  out->clear();
  heap_.clear();
  const KdForestView& f = forest_;
  const uint32_t k = options.k;
  if (f.empty() || k == 0 || query == nullptr || f.points.data == nullptr ||
      f.points.dim == 0 || f.nodes == nullptr || f.tree_node_begin == nullptr ||
      f.permutation == nullptr || f.points.num_points >= std::numeric_limits<uint32_t>::max()) {
    return;
  }
  const uint32_t dim = f.points.dim;
  const uint64_t num_points = f.points.num_points;
  const int8_t* data = f.points.data;
  const uint64_t max_checks = options.max_checks;
  uint64_t checks = 0;
  // Node visits. In a well-formed forest every node is visited at most once, and every
  // descent visits at most kKdMaxDepth nodes and ends in a non-empty leaf (so there are at
  // most max_checks + num_trees descents): neither bound is ever reached. In a malformed
  // forest (cycles, shared children, empty or invalid leaves) they bound the time and the
  // heap, which holds at most one branch per visit.
  const uint64_t max_visits =
      std::min<uint64_t>(uint64_t(kKdMaxDepth) * (max_checks + f.num_trees + 1), f.num_nodes);
  uint64_t visits = 0;

  const auto worst_bound = [&]() -> int64_t {
    return out->size() == k ? int64_t(out->back().distance2) : std::numeric_limits<int64_t>::max();
  };
  const auto heap_greater = [](const Branch& a, const Branch& b) { return a.bound > b.bound; };

  // Follows the near side from (tree, node) down to a leaf, queuing the far sides.
  const auto descend = [&](uint32_t tree, uint32_t node, uint32_t depth) {
    const uint64_t base = f.tree_node_begin[tree];
    while (depth < uint32_t(kKdMaxDepth)) {
      if (visits >= max_visits) return;
      ++visits;
      const uint64_t at = base + node;
      if (at >= f.num_nodes) return;
      const KdNode& nd = f.nodes[at];
      if (nd.leaf_count > 0) {
        // Tree `tree`'s section of the permutation, intersected with what is there.
        const uint64_t section = uint64_t(tree) * num_points;
        if (nd.left >= num_points || section + nd.left >= f.permutation_size) return;
        const uint64_t begin = section + nd.left;
        const uint64_t end = std::min<uint64_t>(
            {begin + nd.leaf_count, section + num_points, uint64_t(f.permutation_size)});
#if defined(__GNUC__)
        // The rows are scattered: request the leaf's first few at once.
        for (uint64_t p = begin; p < end && p < begin + 16; ++p) {
          const uint32_t index = f.permutation[p];
          if (index < num_points) __builtin_prefetch(data + size_t(index) * dim);
        }
#endif
        for (uint64_t p = begin; p < end; ++p) {
          const uint32_t index = f.permutation[p];
          ++checks;
          if (index >= num_points) continue;
          Offer(out, k, index, Distance2(query, data + size_t(index) * dim, dim), true);
        }
        return;
      }
      if (nd.dim >= dim) return;
      const int q = query[nd.dim];
      float s = nd.split;
      if (!(s >= -256.0f)) s = -256.0f;  // NaN and -inf too
      if (s > 256.0f) s = 256.0f;
      uint32_t near, far;
      int gap;  // smallest |q - v| over integer v on the far side
      if (float(q) < s) {
        near = nd.left;
        far = nd.right;
        gap = int(std::ceil(s)) - q;
      } else {
        near = nd.right;
        far = nd.left;
        gap = q - int(std::floor(s));
      }
      const int32_t bound = gap * gap;
      if (int64_t(bound) <= worst_bound()) {
        heap_.push_back({bound, tree, far, depth + 1});
        std::push_heap(heap_.begin(), heap_.end(), heap_greater);
      }
      node = near;
      ++depth;
    }
  };

  // First descent of every tree, whatever max_checks says.
  for (uint32_t t = 0; t < f.num_trees && visits < max_visits; ++t) descend(t, 0, 0);
  while (!heap_.empty() && checks < max_checks && visits < max_visits) {
    std::pop_heap(heap_.begin(), heap_.end(), heap_greater);
    const Branch b = heap_.back();
    heap_.pop_back();
    // The heap is a min-heap on bounds: nothing left can beat the current k-th.
    if (int64_t(b.bound) > worst_bound()) break;
    descend(b.tree, b.node, b.depth);
  }
}

void LinearSearch(const DescriptorSet& points, const int8_t* query, uint32_t k,
                  std::vector<Neighbour>* out) {
  out->clear();
  if (k == 0 || query == nullptr || points.data == nullptr || points.dim == 0) return;
  const size_t n = std::min<size_t>(points.num_points, std::numeric_limits<uint32_t>::max());
  if (k <= 64) {
    for (size_t i = 0; i < n; ++i) {
      const int32_t d = Distance2(query, points.data + i * points.dim, points.dim);
      Offer(out, k, uint32_t(i), d, false);
    }
    return;
  }
  out->resize(n);
  for (size_t i = 0; i < n; ++i)
    (*out)[i] = {uint32_t(i), Distance2(query, points.data + i * points.dim, points.dim)};
  const size_t keep = std::min<size_t>(k, n);
  std::partial_sort(out->begin(), out->begin() + keep, out->end(), NeighbourLess);
  out->resize(keep);
}

}  // namespace vloc
