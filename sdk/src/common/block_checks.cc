#include "common/block_checks.h"

#include <algorithm>
#include <cstring>

#include "common/hash.h"

namespace vloc {

const char* BlockRegionName(BlockRegion r) {
  switch (r) {
    case BlockRegion::kImages: return "images";
    case BlockRegion::kNames: return "names";
    case BlockRegion::kDescriptors: return "descriptors";
    case BlockRegion::kKeypointBlocks: return "keypoint_blocks";
    case BlockRegion::kPoints: return "points";
    case BlockRegion::kIndexNodes: return "index_nodes";
    case BlockRegion::kIndexPermutation: return "index_permutation";
  }
  return "unknown";
}

uint64_t BlockLayout::Blocks(int r) const {
  const uint64_t size = uint64_t(1) << block_shift;
  return (regions[r].bytes + size - 1) >> block_shift;
}

uint64_t BlockLayout::TotalBlocks() const {
  uint64_t n = 0;
  for (int r = 0; r < kNumBlockRegions; ++r) n += Blocks(r);
  return n;
}

void ComputeBlockHashes(const BlockLayout& layout, uint64_t* hashes, uint64_t* groups) {
  const uint64_t size = uint64_t(1) << layout.block_shift;
  uint64_t b = 0;
  for (int r = 0; r < kNumBlockRegions; ++r) {
    const BlockLayout::Region& g = layout.regions[r];
    for (uint64_t at = 0; at < g.bytes; at += size) {
      hashes[b++] = Hash64(g.data + at, size_t(std::min(size, g.bytes - at)));
    }
  }
  for (uint64_t k = 0; k < layout.Groups(); ++k) {
    const uint64_t first = k * kBlockGroup, n = std::min<uint64_t>(kBlockGroup, b - first);
    groups[k] = Hash64(hashes + first, size_t(n * sizeof(uint64_t)));
  }
}

BlockChecks::BlockChecks(const BlockLayout& layout, const uint8_t* hashes, const uint8_t* groups)
    : shift_(layout.block_shift), hashes_(hashes), groups_(groups) {
  uint64_t first = 0;
  for (int r = 0; r < kNumBlockRegions; ++r) {
    regions_[r] = {layout.regions[r].data, layout.regions[r].bytes, first};
    first += layout.Blocks(r);
  }
  num_blocks_ = first;
  num_groups_ = layout.Groups();
  state_.reset(new std::atomic<uint8_t>[std::max<uint64_t>(num_blocks_, 1)]());
  group_state_.reset(new std::atomic<uint8_t>[std::max<uint64_t>(num_groups_, 1)]());
}

// The file's hashes are little-endian uint64 at any alignment.
uint64_t BlockChecks::StoredHash(const uint8_t* base, uint64_t i) const {
  uint64_t v;
  std::memcpy(&v, base + i * sizeof(uint64_t), sizeof(v));
  return v;
}

bool BlockChecks::CheckGroup(uint64_t k) const {
  const uint8_t s = group_state_[k].load(std::memory_order_relaxed);
  if (s != kUnchecked) return s == kGood;
  const uint64_t first = k * kBlockGroup, n = std::min<uint64_t>(kBlockGroup, num_blocks_ - first);
  const bool good =
      Hash64(hashes_ + first * sizeof(uint64_t), size_t(n * sizeof(uint64_t))) == StoredHash(groups_, k);
  group_state_[k].store(good ? kGood : kBad, std::memory_order_relaxed);
  return good;
}

bool BlockChecks::CheckBlock(uint64_t b) const {
  const uint8_t s = state_[b].load(std::memory_order_relaxed);
  if (s != kUnchecked) return s == kGood;
  int r = 0;
  while (r + 1 < kNumBlockRegions && b >= regions_[r + 1].first_block) ++r;
  const Region& g = regions_[r];
  const uint64_t size = uint64_t(1) << shift_;
  const uint64_t at = (b - g.first_block) << shift_;
  const bool good = CheckGroup(b / kBlockGroup) &&
                    Hash64(g.data + at, size_t(std::min(size, g.bytes - at))) == StoredHash(hashes_, b);
  state_[b].store(good ? kGood : kBad, std::memory_order_relaxed);
  return good;
}

Status BlockChecks::BlockFailure(uint64_t b) const {
  int r = 0;
  while (r + 1 < kNumBlockRegions && b >= regions_[r + 1].first_block) ++r;
  const uint64_t local = b - regions_[r].first_block;
  const uint64_t begin = local << shift_;
  const uint64_t end = std::min(begin + (uint64_t(1) << shift_), regions_[r].bytes);
  const bool table = !CheckGroup(b / kBlockGroup);
  return {StatusCode::kMapChecksum,
          std::string("map section '") + BlockRegionName(BlockRegion(r)) + "' block " +
              std::to_string(local) + " (bytes " + std::to_string(begin) + ".." +
              std::to_string(end) + ") fails its checksum" +
              (table ? " (its entry in the block hash table is damaged)" : "") +
              ": the file is damaged; copy it again or rebuild it (vloc-map verify checks every "
              "block)"};
}

Status BlockChecks::Failure(BlockRegion r, uint64_t offset) const {
  const Region& g = regions_[int(r)];
  if (offset >= g.bytes) {
    return {StatusCode::kMapCorrupt, std::string("map is corrupt: a reference past the end of '") +
                                         BlockRegionName(r) + "'; rebuild it with vloc-map build"};
  }
  return BlockFailure(g.first_block + (offset >> shift_));
}

Status BlockChecks::CheckStatus(BlockRegion r, uint64_t offset, uint64_t n) const {
  if (Check(r, offset, n)) return Status::Ok();
  const Region& g = regions_[int(r)];
  if (offset >= g.bytes || n > g.bytes - offset) return Failure(r, g.bytes);
  for (uint64_t at = offset; at < offset + n; at = ((at >> shift_) + 1) << shift_) {
    if (!Check(r, at, 1)) return Failure(r, at);
  }
  return Failure(r, offset);  // not reached: some block failed
}

Status BlockChecks::CheckAll() const {
  for (uint64_t b = 0; b < num_blocks_; ++b) {
    if (!CheckBlock(b)) return BlockFailure(b);
  }
  return Status::Ok();
}

}  // namespace vloc
