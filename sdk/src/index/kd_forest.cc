// Randomised kd-forest over int8 descriptors: in-place search and exact scan. The
// forest is built offline (maps/mapping/kd_forest_builder.cc).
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

namespace vloc {
namespace {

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

Status KdSearcher::failure() const {
  if (forest_.blocks == nullptr) return Status::Ok();
  return forest_.blocks->Failure(failed_region_, failed_offset_);
}

bool KdSearcher::Search(const int8_t* query, const KdSearchOptions& options,
                        std::vector<Neighbour>* out) {
  out->clear();
  heap_.clear();
  const KdForestView& f = forest_;
  const uint32_t k = options.k;
  if (f.empty() || k == 0 || query == nullptr || f.points.data == nullptr ||
      f.points.dim == 0 || f.nodes == nullptr || f.tree_node_begin == nullptr ||
      f.permutation == nullptr || f.points.num_points >= std::numeric_limits<uint32_t>::max()) {
    return true;
  }
  const BlockChecks* blocks = f.blocks;
  bool failed = false;
  // Whether bytes [offset, offset + n) of region r may be used; records the
  // first that may not.
  const auto usable = [&](BlockRegion r, uint64_t offset, uint64_t n) {
    if (blocks == nullptr || blocks->Check(r, offset, n)) return true;
    failed = true;
    failed_region_ = r;
    failed_offset_ = offset;
    return false;
  };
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
      if (at >= f.num_nodes || !usable(BlockRegion::kIndexNodes, at * sizeof(KdNode), sizeof(KdNode))) {
        return;
      }
      const KdNode& nd = f.nodes[at];
      if (nd.leaf_count > 0) {
        // Tree `tree`'s section of the permutation, intersected with what is there.
        const uint64_t section = uint64_t(tree) * num_points;
        if (nd.left >= num_points || section + nd.left >= f.permutation_size) return;
        const uint64_t begin = section + nd.left;
        const uint64_t end = std::min<uint64_t>(
            {begin + nd.leaf_count, section + num_points, uint64_t(f.permutation_size)});
        if (!usable(BlockRegion::kIndexPermutation, begin * 4, (end - begin) * 4)) return;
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
          if (!usable(BlockRegion::kDescriptors, uint64_t(index) * dim, dim)) return;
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
  for (uint32_t t = 0; t < f.num_trees && visits < max_visits && !failed; ++t) descend(t, 0, 0);
  while (!heap_.empty() && checks < max_checks && visits < max_visits && !failed) {
    std::pop_heap(heap_.begin(), heap_.end(), heap_greater);
    const Branch b = heap_.back();
    heap_.pop_back();
    // The heap is a min-heap on bounds: nothing left can beat the current k-th.
    if (int64_t(b.bound) > worst_bound()) break;
    descend(b.tree, b.node, b.depth);
  }
  if (failed) out->clear();
  return !failed;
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
