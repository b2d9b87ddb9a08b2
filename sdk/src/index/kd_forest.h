// A forest of randomised kd-trees over int8 descriptors, searched in place.
//
// The design is FLANN's (Muja & Lowe, VISAPP 2009; Silpa-Anan & Hartley 2008):
// each tree splits on a dimension drawn at random among the few of highest
// variance, at the mean; the search is best-bin-first across all trees sharing
// one priority queue, stopping after `max_checks` descriptor comparisons.
//
// Unlike FLANN, the trees are flat arrays of plain structs (KdNode) that a map
// file stores and the search reads directly from the memory-mapped file: there
// is no build or copy at open. Because a map is untrusted input, the search
// bounds-checks every node, child, leaf range and permutation entry it reads
// and never descends deeper than kKdMaxDepth, so a malformed forest can only
// give poor results, never a crash or a hang.
#ifndef VLOC_INDEX_KD_FOREST_H_
#define VLOC_INDEX_KD_FOREST_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/block_checks.h"
#include "common/status.h"

namespace vloc {

constexpr int kKdMaxDepth = 64;

// Layout matches vloc.fb.KdNode in the map schema (static_assert in map/).
struct KdNode {
  float split;          // internal: threshold on descriptor[dim]
  uint16_t dim;         // internal: split dimension
  uint16_t leaf_count;  // > 0 for a leaf
  uint32_t left;        // internal: node index of child (value < split); leaf: permutation offset
  uint32_t right;       // internal: node index of child (value >= split)
};
static_assert(sizeof(KdNode) == 16, "KdNode is stored in map files");

// Descriptors: num_points rows of `dim` int8 values, row-major, contiguous.
struct DescriptorSet {
  const int8_t* data = nullptr;
  size_t num_points = 0;
  uint32_t dim = 0;
};

struct KdForestBuildOptions {
  uint32_t num_trees = 4;
  uint32_t leaf_size = 16;     // max points per leaf (bench_kd_forest: best recall per microsecond)
  uint32_t top_variance_dims = 5;  // split dimension drawn among this many
  uint32_t variance_sample = 128;  // points sampled to estimate mean/variance per node
  uint64_t seed = 42;
};

// An owning forest, as built; what a map writer stores.
struct KdForestData {
  uint32_t num_trees = 0;
  uint32_t leaf_size = 0;
  std::vector<KdNode> nodes;             // all trees' nodes, concatenated
  std::vector<uint32_t> tree_node_begin; // first node (the root) of each tree
  std::vector<uint32_t> permutation;     // num_trees * num_points point indices
};

// A non-owning view, e.g. into a memory-mapped map file.
struct KdForestView {
  uint32_t num_trees = 0;
  const KdNode* nodes = nullptr;
  size_t num_nodes = 0;
  const uint32_t* tree_node_begin = nullptr;  // num_trees entries
  const uint32_t* permutation = nullptr;
  size_t permutation_size = 0;
  DescriptorSet points;
  // When set (a map file whose blocks are checked on first use), the search
  // checks each node, leaf range and descriptor it reads against its block's
  // hash before using it: the regions kIndexNodes, kIndexPermutation and
  // kDescriptors. Null: the arrays were checked already, or are in memory.
  const BlockChecks* blocks = nullptr;
  bool empty() const { return num_trees == 0 || points.num_points == 0; }
};

KdForestView ViewOf(const KdForestData& forest, const DescriptorSet& points);

struct Neighbour {
  uint32_t index;     // row in the DescriptorSet
  int32_t distance2;  // squared L2 distance
};

struct KdSearchOptions {
  uint32_t k = 2;
  uint32_t max_checks = 64;  // descriptor comparisons per query
};

// Per-thread scratch so repeated searches allocate nothing.
class KdSearcher {
 public:
  explicit KdSearcher(const KdForestView& forest) : forest_(forest) {}
  // Up to options.k distinct nearest neighbours of `query` (dim int8 values),
  // sorted by distance, written to `out` (cleared first). False when a block of
  // the forest's file failed its check (`out` is then empty; failure() says
  // which block); the searcher stays usable.
  bool Search(const int8_t* query, const KdSearchOptions& options, std::vector<Neighbour>* out);
  // The last failed Search's reason (kMapChecksum naming the block).
  Status failure() const;

 private:
  struct Branch {
    int32_t bound;  // lower bound on distance2 of anything in that subtree (its split distance)
    uint32_t tree;
    uint32_t node;  // node index within tree (relative to tree_node_begin[tree])
    uint32_t depth;
  };
  KdForestView forest_;
  std::vector<Branch> heap_;
  BlockRegion failed_region_ = BlockRegion::kIndexNodes;
  uint64_t failed_offset_ = 0;
};

// Exact k nearest neighbours by linear scan, for tests and benchmarks.
void LinearSearch(const DescriptorSet& points, const int8_t* query, uint32_t k,
                  std::vector<Neighbour>* out);

// Squared L2 distance between two int8 descriptors.
int32_t Distance2(const int8_t* a, const int8_t* b, uint32_t dim);

}  // namespace vloc

#endif  // VLOC_INDEX_KD_FOREST_H_
