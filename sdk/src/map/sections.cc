#include "map/sections.h"

#include <algorithm>

#include "common/hash.h"
#include "map/vloc_map_generated.h"

namespace vloc {
namespace {

// A vector of structs is a Vector<const S*>: its elements are sizeof(S) bytes,
// not sizeof(const S*) (8 on 64-bit targets, 4 on 32-bit ones); element_stride
// is the element size for every kind of vector.
template <typename T>
void Add(std::vector<SectionRange>* out, fb::Section s, const flatbuffers::Vector<T>* v) {
  if (v) {
    out->push_back({uint8_t(s), v->Data(),
                    size_t(v->size()) * flatbuffers::IndirectHelper<T>::element_stride});
  }
}

}  // namespace

std::vector<SectionRange> EnumerateSections(const fb::Map* root) {
  std::vector<SectionRange> out;
  Add(&out, fb::Section::Images, root->images());
  Add(&out, fb::Section::Names, root->names());
  Add(&out, fb::Section::Descriptors, root->descriptors());
  Add(&out, fb::Section::KeypointBlocks, root->keypoint_blocks());
  Add(&out, fb::Section::Points, root->points());
  if (const fb::DescriptorCodec* c = root->codec()) {
    Add(&out, fb::Section::CodecMean, c->mean());
    Add(&out, fb::Section::CodecBasis, c->basis());
  }
  if (const fb::KdForest* ix = root->index()) {
    Add(&out, fb::Section::IndexNodes, ix->nodes());
    Add(&out, fb::Section::IndexTreeBegin, ix->tree_node_begin());
    Add(&out, fb::Section::IndexPermutation, ix->permutation());
  }
  // The confidence model's tables are a few dozen floats: Meta covers them.
  return out;
}

namespace {

template <typename T>
BlockLayout::Region RegionOf(const flatbuffers::Vector<T>* v) {
  if (!v) return {};
  return {v->Data(), uint64_t(v->size()) * flatbuffers::IndirectHelper<T>::element_stride};
}

}  // namespace

BlockLayout BlockLayoutOf(const fb::Map* root, uint32_t block_shift) {
  BlockLayout l;
  l.block_shift = block_shift;
  l.regions[int(BlockRegion::kImages)] = RegionOf(root->images());
  l.regions[int(BlockRegion::kNames)] = RegionOf(root->names());
  l.regions[int(BlockRegion::kDescriptors)] = RegionOf(root->descriptors());
  l.regions[int(BlockRegion::kKeypointBlocks)] = RegionOf(root->keypoint_blocks());
  l.regions[int(BlockRegion::kPoints)] = RegionOf(root->points());
  if (const fb::KdForest* ix = root->index()) {
    l.regions[int(BlockRegion::kIndexNodes)] = RegionOf(ix->nodes());
    l.regions[int(BlockRegion::kIndexPermutation)] = RegionOf(ix->permutation());
  }
  return l;
}

bool IsBlockedSection(uint8_t s) {
  switch (fb::Section(s)) {
    case fb::Section::Images:
    case fb::Section::Names:
    case fb::Section::Descriptors:
    case fb::Section::KeypointBlocks:
    case fb::Section::Points:
    case fb::Section::IndexNodes:
    case fb::Section::IndexPermutation: return true;
    default: return false;
  }
}

std::vector<std::pair<const uint8_t*, size_t>> MetaSkips(const fb::Map* root,
                                                         const std::vector<SectionRange>& sections) {
  std::vector<std::pair<const uint8_t*, size_t>> skip;
  for (const SectionRange& s : sections) skip.emplace_back(s.data, s.bytes);
  if (root->checksums()) {
    skip.emplace_back(reinterpret_cast<const uint8_t*>(root->checksums()->Data()),
                      size_t(root->checksums()->size()) * sizeof(fb::SectionChecksum));
  }
  if (root->blocks() && root->blocks()->hashes()) {
    skip.emplace_back(reinterpret_cast<const uint8_t*>(root->blocks()->hashes()->Data()),
                      size_t(root->blocks()->hashes()->size()) * sizeof(uint64_t));
  }
  return skip;
}

uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size, const fb::Map* root,
                      const std::vector<SectionRange>& sections) {
  return MetaChecksum(payload, payload_size, MetaSkips(root, sections));
}

uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size,
                      std::vector<std::pair<const uint8_t*, size_t>> skip) {
  std::sort(skip.begin(), skip.end());
  Hasher h;
  const uint8_t* pos = payload;
  const uint8_t* end = payload + payload_size;
  for (const auto& [p, n] : skip) {
    // Verified vectors lie inside the payload; distinct vectors never overlap,
    // but empty ones may share an address, so clamp rather than assume.
    if (p > pos) h.Update(pos, size_t(p - pos));
    pos = std::max(pos, std::min(end, p + n));
  }
  if (end > pos) h.Update(pos, size_t(end - pos));
  return h.Digest();
}

}  // namespace vloc
