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

uint64_t MetaChecksum(const uint8_t* payload, size_t payload_size, const fb::Map* root,
                      const std::vector<SectionRange>& sections) {
  std::vector<std::pair<const uint8_t*, size_t>> skip;
  for (const SectionRange& s : sections) skip.emplace_back(s.data, s.bytes);
  if (root->checksums()) {
    skip.emplace_back(reinterpret_cast<const uint8_t*>(root->checksums()->Data()),
                      size_t(root->checksums()->size()) * sizeof(fb::SectionChecksum));
  }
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
