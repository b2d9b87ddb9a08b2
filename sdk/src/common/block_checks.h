// Blocks of a memory-mapped file's large arrays, each checked against its own
// XXH3-64 the first time any of its bytes is used, so that opening a file costs
// the same whatever its size and only the pages a query reads are ever read.
//
// A file stores one hash per block of `block_size` bytes (the last block of an
// array may be shorter), the arrays' blocks one after another in region order,
// and one hash per group of kBlockGroup block hashes. The group hashes are few
// (one per 32 MB of file at 16 KiB blocks), so whoever opens the file checks
// them at open; a block's own hash is checked against its group the first time
// the group is needed. Every check is done once per open file and remembered
// (a MapView's copies share one BlockChecks). Checks are thread-safe: two
// threads may hash the same block at once, and both get the same answer.
#ifndef VLOC_COMMON_BLOCK_CHECKS_H_
#define VLOC_COMMON_BLOCK_CHECKS_H_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/status.h"

namespace vloc {

// The arrays of a .vloc map that are checked by blocks, in the file's order
// (the schema's Section enum lists the same arrays with other numbers).
enum class BlockRegion : uint8_t {
  kImages = 0,
  kNames,
  kDescriptors,
  kKeypointBlocks,
  kPoints,
  kIndexNodes,
  kIndexPermutation,
};
constexpr int kNumBlockRegions = 7;
constexpr uint32_t kBlockGroup = 2048;            // block hashes per group hash
constexpr uint32_t kDefaultBlockShift = 14;       // 16 KiB blocks
constexpr uint32_t kMinBlockShift = 12, kMaxBlockShift = 20;

const char* BlockRegionName(BlockRegion r);

struct BlockLayout {
  struct Region {
    const uint8_t* data = nullptr;
    uint64_t bytes = 0;
  };
  uint32_t block_shift = kDefaultBlockShift;
  Region regions[kNumBlockRegions];
  // Blocks of region r, and of all regions.
  uint64_t Blocks(int r) const;
  uint64_t TotalBlocks() const;
  uint64_t Groups() const { return (TotalBlocks() + kBlockGroup - 1) / kBlockGroup; }
};

// Fills `hashes` (TotalBlocks() entries) and `groups` (Groups() entries) for
// `layout`: what a writer stores.
void ComputeBlockHashes(const BlockLayout& layout, uint64_t* hashes, uint64_t* groups);

class BlockChecks {
 public:
  // `hashes` and `groups` point into the file: layout.TotalBlocks() and
  // layout.Groups() entries (the caller checked both counts and that the
  // groups' hashes are the file's, i.e. that they pass the file's own metadata
  // checksum). Nothing is hashed here.
  BlockChecks(const BlockLayout& layout, const uint8_t* hashes, const uint8_t* groups);

  // True when bytes [offset, offset + n) of region r are all in blocks that
  // match their hashes, hashing those not checked before. A range outside the
  // region is never true. n == 0 is true.
  bool Check(BlockRegion r, uint64_t offset, uint64_t n) const {
    if (n == 0) return true;
    const Region& g = regions_[int(r)];
    if (offset >= g.bytes || n > g.bytes - offset) return false;
    const uint64_t last = g.first_block + ((offset + n - 1) >> shift_);
    for (uint64_t b = g.first_block + (offset >> shift_); b <= last; ++b) {
      if (state_[b].load(std::memory_order_relaxed) != kGood && !CheckBlock(b)) return false;
    }
    return true;
  }
  // Check() as a Status: kMapChecksum naming the region and the block.
  Status CheckStatus(BlockRegion r, uint64_t offset, uint64_t n) const;
  // The kMapChecksum status for the block holding byte `offset` of region r.
  Status Failure(BlockRegion r, uint64_t offset) const;
  // Every block, first to last (vloc-map verify): the first failure.
  Status CheckAll() const;
  uint64_t num_blocks() const { return num_blocks_; }
  uint32_t block_size() const { return 1u << shift_; }

 private:
  enum : uint8_t { kUnchecked = 0, kGood = 1, kBad = 2 };
  struct Region {
    const uint8_t* data = nullptr;
    uint64_t bytes = 0;
    uint64_t first_block = 0;
  };
  bool CheckBlock(uint64_t block) const;
  bool CheckGroup(uint64_t group) const;
  uint64_t StoredHash(const uint8_t* base, uint64_t i) const;
  Status BlockFailure(uint64_t block) const;

  uint32_t shift_;
  Region regions_[kNumBlockRegions];
  uint64_t num_blocks_, num_groups_;
  const uint8_t* hashes_;
  const uint8_t* groups_;
  std::unique_ptr<std::atomic<uint8_t>[]> state_;
  std::unique_ptr<std::atomic<uint8_t>[]> group_state_;
};

}  // namespace vloc

#endif  // VLOC_COMMON_BLOCK_CHECKS_H_
