#include "map/map_reader.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>

#include "common/hash.h"
#include "map/map_format.h"
#include "map/sections.h"
#include "map/vloc_map_generated.h"

namespace vloc {
namespace {

Status Corrupt(const std::string& what) {
  return {StatusCode::kMapCorrupt,
          "map is corrupt: " + what + "; rebuild it with vloc-map build or copy it again"};
}

template <typename T>
uint64_t Bytes(const flatbuffers::Vector<T>* v) {
  return v ? uint64_t(v->size()) * flatbuffers::IndirectHelper<T>::element_stride : 0;
}

bool Finite(double v) { return std::isfinite(v); }

// O(links), at open: the query side trusts each link's images and transform.
Status CheckLookAlikes(const flatbuffers::Vector<const fb::LookAlike*>& links, size_t num_images) {
  for (flatbuffers::uoffset_t i = 0; i < links.size(); ++i) {
    const fb::LookAlike* l = links.Get(i);
    const std::string which = "look-alike link " + std::to_string(i);
    if (l->from() >= num_images || l->to() >= num_images || l->from() == l->to()) {
      return Corrupt(which + " names a missing image");
    }
    if (i > 0) {
      const fb::LookAlike* p = links.Get(i - 1);
      if (p->from() > l->from() || (p->from() == l->from() && p->to() >= l->to())) {
        return Corrupt(which + " is out of order (sorted by image, then copy)");
      }
    }
    const double qn = double(l->qw()) * l->qw() + double(l->qx()) * l->qx() +
                      double(l->qy()) * l->qy() + double(l->qz()) * l->qz();
    if (!Finite(qn) || std::fabs(qn - 1.0) > 1e-3 || !Finite(l->tx()) || !Finite(l->ty()) ||
        !Finite(l->tz())) {
      return Corrupt(which + " is not a rotation and a finite translation");
    }
  }
  return Status::Ok();
}

template <typename Table>
bool ReadLinear(const Table* t, LinearModel* m) {
  if (!t) return false;
  m->bias = t->bias();
  m->weights.clear();
  if (t->weights()) m->weights.assign(t->weights()->begin(), t->weights()->end());
  return true;
}

// The image records (O(images)): ranges that tile the keypoints, names inside
// the name table and NUL-terminated, keypoint blocks inside theirs, finite unit
// poses and valid cameras.
Status ValidateImages(const fb::Map* root) {
  const auto* images = root->images();
  const auto bad = [](flatbuffers::uoffset_t i, const char* what) {
    return Corrupt("image " + std::to_string(i) + " " + what);
  };
  const uint64_t names_size = root->names()->size();
  const uint64_t blocks_size = root->keypoint_blocks()->size();
  uint64_t expect_begin = 0;
  for (flatbuffers::uoffset_t i = 0; i < images->size(); ++i) {
    const fb::ImageRecord* im = images->Get(i);
    const fb::Pose& p = im->pose();
    const fb::PinholeCamera& c = im->camera();
    if (im->keypoint_begin() != expect_begin) return bad(i, "keypoint range");
    expect_begin += im->keypoint_count();
    if (uint64_t(im->name_begin()) + im->name_length() >= names_size ||
        root->names()->Get(im->name_begin() + im->name_length()) != 0) {
      return bad(i, "name range");
    }
    // block_begin is 64-bit: begin + size could wrap, so compare against what is left.
    if (im->block_begin() > blocks_size || im->block_size() > blocks_size - im->block_begin()) {
      return bad(i, "keypoint block range");
    }
    if (im->num_with_depth() > im->keypoint_count()) return bad(i, "depth count");
    const double qn = p.qw() * p.qw() + p.qx() * p.qx() + p.qy() * p.qy() + p.qz() * p.qz();
    if (!Finite(qn) || std::fabs(qn - 1.0) > 1e-3 || !Finite(p.tx()) || !Finite(p.ty()) ||
        !Finite(p.tz())) {
      return bad(i, "pose");
    }
    if (!(c.fx() > 0) || !(c.fy() > 0) || !Finite(c.fx()) || !Finite(c.fy()) || !Finite(c.cx()) ||
        !Finite(c.cy()) || c.width() == 0 || c.height() == 0) {
      return bad(i, "camera");
    }
  }
  if (expect_begin != root->num_keypoints()) return Corrupt("images do not cover every keypoint");
  return Status::Ok();
}

Status SectionFailure(const std::string& name) {
  return {StatusCode::kMapChecksum, "map section '" + name +
                                       "' fails its checksum: the file is damaged; copy it "
                                       "again or rebuild it"};
}

}  // namespace

// What Open leaves to first use, shared by a view's copies.
struct MapView::Lazy {
  std::unique_ptr<BlockChecks> blocks;  // null: every section was checked at open
  std::once_flag images_once;
  Status images_status;
  std::atomic<bool> images_ok{false};
};

Status ReadConfidenceModel(const fb::ConfidenceModel& t, ConfidenceModel* out) {
  ConfidenceModel m;
  m.feature_set = t.feature_set();
  if (!ReadLinear(t.retrieval(), &m.retrieval)) return Corrupt("confidence model: no retrieval model");
  if (!ReadLinear(t.pose(), &m.pose)) return Corrupt("confidence model: no pose model");
  if (!ReadLinear(t.log_error(), &m.log_error)) return Corrupt("confidence model: no error model");
  m.combination = Combination(int(t.combination()));
  m.threshold = t.threshold();
  const std::string problem = m.Problem();
  if (!problem.empty()) return Corrupt("confidence model: " + problem);
  *out = std::move(m);
  return Status::Ok();
}

const char* SectionName(uint8_t s) {
  switch (fb::Section(s)) {
    case fb::Section::Images: return "images";
    case fb::Section::Names: return "names";
    case fb::Section::Descriptors: return "descriptors";
    case fb::Section::KeypointBlocks: return "keypoint_blocks";
    case fb::Section::Points: return "points";
    case fb::Section::CodecMean: return "codec_mean";
    case fb::Section::CodecBasis: return "codec_basis";
    case fb::Section::IndexNodes: return "index_nodes";
    case fb::Section::IndexTreeBegin: return "index_tree_begin";
    case fb::Section::IndexPermutation: return "index_permutation";
    case fb::Section::ConfidenceRetrieval: return "confidence_retrieval";
    case fb::Section::ConfidencePose: return "confidence_pose";
    case fb::Section::Meta: return "meta";
  }
  return "unknown";
}

bool MapView::OpenReadsFewPages(const uint8_t* data, size_t size) {
  MapHeader header;
  if (data == nullptr || size < sizeof(header)) return false;
  std::memcpy(&header, data, sizeof(header));
  return std::memcmp(header.magic, kMapMagic, sizeof(kMapMagic)) == 0 &&
         header.schema_version >= 5 && header.schema_version <= kSchemaVersion;
}

Status MapView::Open(const uint8_t* data, size_t size, MapView* out) {
  *out = MapView();
  if (data == nullptr) return {StatusCode::kInvalidArgument, "map buffer is NULL"};
  // 1. Identifier.
  const size_t magic_len = std::min(size, sizeof(kMapMagic));
  if (size == 0) return {StatusCode::kMapTruncated, "map is empty (0 bytes)"};
  if (std::memcmp(data, kMapMagic, magic_len) != 0) {
    return {StatusCode::kMapBadIdentifier,
            "not a vloc map (bad identifier); build one with vloc-map build"};
  }
  if (size < kMapHeaderSize) {
    return {StatusCode::kMapTruncated, "map is truncated: " + std::to_string(size) +
                                          " bytes, shorter than its 32-byte header"};
  }
  MapHeader header;
  std::memcpy(&header, data, sizeof(header));
  // 2. Schema version.
  if (header.schema_version < kOldestSchemaVersion || header.schema_version > kSchemaVersion) {
    const bool newer = header.schema_version > kSchemaVersion;
    return {StatusCode::kMapUnsupportedVersion,
            "map schema version " + std::to_string(header.schema_version) + " is " +
                (newer ? "newer" : "older") + " than this library's (" +
                std::to_string(kSchemaVersion) + "); " +
                (newer ? "upgrade vloc" : "rebuild the map with this vloc-map")};
  }
  if (Hash64(&header, offsetof(MapHeader, header_hash)) != header.header_hash ||
      header.header_size != kMapHeaderSize) {
    return {StatusCode::kMapChecksum, "map header checksum mismatch: the file is damaged"};
  }
  // 3. Size.
  if (header.payload_size > size - kMapHeaderSize) {
    return {StatusCode::kMapTruncated,
            "map is truncated: header says " + std::to_string(header.payload_size + kMapHeaderSize) +
                " bytes, file has " + std::to_string(size) + "; copy it again"};
  }
  if (header.payload_size < size - kMapHeaderSize) {
    return Corrupt("trailing bytes after the payload");
  }
  if (header.payload_size > FLATBUFFERS_MAX_BUFFER_SIZE) return Corrupt("payload too large");
  const uint8_t* payload = data + kMapHeaderSize;
  if (reinterpret_cast<uintptr_t>(payload) % 8 != 0) {
    return {StatusCode::kInvalidArgument, "map buffer must be 8-byte aligned"};
  }
  // 4. FlatBuffers verifier.
  if (!fb::MapBufferHasIdentifier(payload)) return Corrupt("payload identifier is not VLOC");
  flatbuffers::Verifier verifier(payload, size_t(header.payload_size), 64, 1000000);
  if (!fb::VerifyMapBuffer(verifier)) return Corrupt("the FlatBuffers verifier rejected it");
  const fb::Map* root = fb::GetMap(payload);

  // 5. Required sections and consistency (O(images), never O(keypoints)).
  if (!root->images() || !root->names() || !root->descriptors() || !root->keypoint_blocks() ||
      !root->points() || !root->codec() || !root->codec()->mean() || !root->codec()->basis() ||
      !root->checksums() || !root->info()) {
    return Corrupt("a required section is missing");
  }
  if (root->info()->feature_extractor() > kMaxFeatureExtractor) {
    return Corrupt("unknown feature extractor " + std::to_string(root->info()->feature_extractor()));
  }
  const uint32_t dim = root->descriptor_dim();
  const uint32_t nkp = root->num_keypoints();
  if (dim == 0 || dim > 1024) return Corrupt("descriptor dimension " + std::to_string(dim));
  if (uint64_t(nkp) * dim != root->descriptors()->size()) {
    return Corrupt("descriptor section size does not match keypoint count");
  }
  const fb::DescriptorCodec* codec = root->codec();
  if (codec->input_dim() != kSiftDim || codec->output_dim() != dim ||
      codec->mean()->size() != kSiftDim || codec->basis()->size() != size_t(dim) * kSiftDim ||
      !std::isfinite(codec->scale()) || codec->scale() <= 0) {
    return Corrupt("descriptor codec does not match the descriptors");
  }
  // 128 x dim floats at most: cheap, and a NaN there would turn every query
  // descriptor into NaN.
  for (const float v : *codec->mean()) {
    if (!std::isfinite(v)) return Corrupt("descriptor codec mean is not finite");
  }
  for (const float v : *codec->basis()) {
    if (!std::isfinite(v)) return Corrupt("descriptor codec basis is not finite");
  }
  if (root->num_keypoints_with_depth() > nkp) return Corrupt("keypoints-with-depth count");
  if (const fb::BuildingDirections* b = root->building_directions()) {
    if (!b->directions() || !b->weights() || b->directions()->size() != b->weights()->size() ||
        b->directions()->size() > 16) {
      return Corrupt("building directions");
    }
    for (flatbuffers::uoffset_t i = 0; i < b->directions()->size(); ++i) {
      const fb::Vec3d* d = b->directions()->Get(i);
      const double n = d->x() * d->x() + d->y() * d->y() + d->z() * d->z();
      if (!Finite(n) || std::fabs(n - 1) > 1e-3 || !Finite(b->weights()->Get(i))) {
        return Corrupt("building direction " + std::to_string(i));
      }
    }
  }
  if (const auto* la = root->look_alikes()) {
    const Status st = CheckLookAlikes(*la, root->images()->size());
    if (!st.ok()) return st;
  }
  if (const fb::ConfidenceModel* c = root->confidence_model()) {
    ConfidenceModel model;
    const Status st = ReadConfidenceModel(*c, &model);
    if (!st.ok()) return st;
  }
  const fb::KdForest* index = root->index();
  if (index) {
    if (!index->nodes() || !index->tree_node_begin() || !index->permutation() ||
        index->num_trees() == 0 || index->tree_node_begin()->size() != index->num_trees() ||
        uint64_t(index->num_trees()) * nkp != index->permutation()->size()) {
      return Corrupt("kd-forest sections do not match the descriptors");
    }
    for (uint32_t t = 0; t < index->num_trees(); ++t) {
      if (index->tree_node_begin()->Get(t) >= index->nodes()->size()) {
        return Corrupt("kd-forest tree root out of range");
      }
    }
  }

  // 6. The block hash table (schema 5): its shape here, its groups through
  // Meta below; the blocks themselves when first used.
  const fb::BlockHashes* bh = root->blocks();
  const bool lazy = header.schema_version >= 5;
  BlockLayout layout;
  if (lazy) {
    if (!bh || !bh->hashes() || !bh->groups() || bh->block_shift() < kMinBlockShift ||
        bh->block_shift() > kMaxBlockShift) {
      return Corrupt("the block hash table is missing or malformed");
    }
    layout = BlockLayoutOf(root, bh->block_shift());
    if (bh->hashes()->size() != layout.TotalBlocks() || bh->groups()->size() != layout.Groups()) {
      return Corrupt("the block hash table has " + std::to_string(bh->hashes()->size()) +
                     " entries, expected " + std::to_string(layout.TotalBlocks()));
    }
  } else if (bh) {
    return Corrupt("a schema-4 map with a block hash table");
  }

  // 7. Section checksums: every section present must have one; those not
  // checked by blocks must match, and Meta covers every other byte of the
  // payload (the block table's groups included).
  const std::vector<SectionRange> sections = EnumerateSections(root);
  const auto* sums = root->checksums();
  if (sums->size() != sections.size() + 1) {
    return Corrupt("checksum table has " + std::to_string(sums->size()) + " entries, expected " +
                   std::to_string(sections.size() + 1));
  }
  for (size_t i = 0; i < sections.size(); ++i) {
    const SectionRange& s = sections[i];
    const fb::SectionChecksum* sum = sums->Get(flatbuffers::uoffset_t(i));
    if (sum->section() != s.section) {
      return Corrupt(std::string("checksum table out of order at '") + SectionName(s.section) + "'");
    }
    if (lazy && IsBlockedSection(s.section)) continue;
    if (Hash64(s.data, s.bytes) != sum->xxh3()) return SectionFailure(SectionName(s.section));
  }
  const fb::SectionChecksum* meta = sums->Get(flatbuffers::uoffset_t(sections.size()));
  if (meta->section() != uint64_t(fb::Section::Meta)) return Corrupt("no metadata checksum");
  if (MetaChecksum(payload, size_t(header.payload_size), root, sections) != meta->xxh3()) {
    return {StatusCode::kMapChecksum,
            "map section 'meta' (tables and counts) fails its checksum: the file is damaged; "
            "copy it again or rebuild it"};
  }
  // Schema 4: the image table now, as every other section was.
  if (!lazy) {
    const Status st = ValidateImages(root);
    if (!st.ok()) return st;
  }

  const auto* images = root->images();
  MapView v;
  v.lazy_ = std::make_shared<Lazy>();
  if (lazy) {
    v.lazy_->blocks = std::make_unique<BlockChecks>(
        layout, reinterpret_cast<const uint8_t*>(bh->hashes()->Data()),
        reinterpret_cast<const uint8_t*>(bh->groups()->Data()));
  } else {
    std::call_once(v.lazy_->images_once, [] {});
    v.lazy_->images_ok = true;
  }
  v.data_ = data;
  v.size_ = size;
  v.root_ = root;
  v.schema_version_ = header.schema_version;
  v.num_images_ = images->size();
  v.images_ = images->Data() ? reinterpret_cast<const fb::ImageRecord*>(images->Data()) : nullptr;
  v.num_keypoints_ = nkp;
  v.descriptor_dim_ = dim;
  v.descriptors_ = reinterpret_cast<const int8_t*>(root->descriptors()->Data());
  v.num_points_ = root->points()->size();
  v.codec_ = {codec->input_dim(), codec->output_dim(), codec->scale(), codec->mean()->data(),
              codec->basis()->data()};
  if (index) {
    v.index_.num_trees = index->num_trees();
    v.index_.nodes = reinterpret_cast<const KdNode*>(index->nodes()->Data());
    v.index_.num_nodes = index->nodes()->size();
    v.index_.tree_node_begin = index->tree_node_begin()->data();
    v.index_.permutation = index->permutation()->data();
    v.index_.permutation_size = index->permutation()->size();
    v.index_.points = v.descriptor_set();
    v.index_.blocks = v.lazy_->blocks.get();
  }
  *out = v;
  return Status::Ok();
}

Status MapView::CheckImages() const {
  if (!lazy_) return {StatusCode::kInvalidArgument, "the map is not open"};
  std::call_once(lazy_->images_once, [this] {
    const BlockChecks& b = *lazy_->blocks;  // schema 4 ran the call at open
    Status st = b.CheckStatus(BlockRegion::kImages, 0, Bytes(root_->images()));
    if (st.ok()) st = b.CheckStatus(BlockRegion::kNames, 0, Bytes(root_->names()));
    if (st.ok()) st = ValidateImages(root_);
    lazy_->images_status = st;
    lazy_->images_ok.store(st.ok(), std::memory_order_release);
  });
  return lazy_->images_status;
}

bool MapView::ImagesOk() const {
  return lazy_ && (lazy_->images_ok.load(std::memory_order_acquire) || CheckImages().ok());
}

const BlockChecks* MapView::blocks() const { return lazy_ ? lazy_->blocks.get() : nullptr; }

Status MapView::CheckRange(BlockRegion r, uint64_t offset, uint64_t n) const {
  const BlockChecks* b = blocks();
  return b ? b->CheckStatus(r, offset, n) : Status::Ok();
}

Status MapView::VerifyAll() const {
  Status st = CheckImages();
  if (!st.ok()) return st;
  if (const BlockChecks* b = blocks()) {
    st = b->CheckAll();
    if (!st.ok()) return st;
  }
  const std::vector<SectionRange> sections = EnumerateSections(root_);
  for (size_t i = 0; i < sections.size(); ++i) {
    const SectionRange& r = sections[i];
    if (Hash64(r.data, r.bytes) != root_->checksums()->Get(flatbuffers::uoffset_t(i))->xxh3()) {
      return SectionFailure(SectionName(r.section));
    }
  }
  return Status::Ok();
}

std::string_view MapView::image_name(uint32_t i) const {
  if (!ImagesOk()) return {};
  const fb::ImageRecord& im = images_[i];
  return {reinterpret_cast<const char*>(root_->names()->Data()) + im.name_begin(),
          im.name_length()};
}

Pose MapView::image_pose(uint32_t i) const {
  if (!ImagesOk()) return Pose();
  const fb::Pose& p = images_[i].pose();
  return Pose::FromQuaternion(p.qw(), p.qx(), p.qy(), p.qz(),
                              Eigen::Vector3d(p.tx(), p.ty(), p.tz()));
}

Camera MapView::image_camera(uint32_t i) const {
  if (!ImagesOk()) return Camera();
  const fb::PinholeCamera& c = images_[i].camera();
  return MakeCamera(c.width(), c.height(), c.fx(), c.fy(), c.cx(), c.cy());
}

// Until the image table has passed its checks, the accessors below give what
// an image without keypoints would: no caller uses a record unchecked.
uint32_t MapView::image_keypoint_begin(uint32_t i) const {
  return ImagesOk() ? images_[i].keypoint_begin() : 0;
}
uint32_t MapView::image_keypoint_count(uint32_t i) const {
  return ImagesOk() ? images_[i].keypoint_count() : 0;
}
uint32_t MapView::image_num_with_depth(uint32_t i) const {
  return ImagesOk() ? images_[i].num_with_depth() : 0;
}
uint32_t MapView::num_keypoints_with_depth() const { return root_->num_keypoints_with_depth(); }

uint32_t MapView::image_of_keypoint(uint32_t g) const {
  if (!ImagesOk()) return 0;
  uint32_t lo = 0, hi = num_images_;
  while (hi - lo > 1) {
    const uint32_t mid = (lo + hi) / 2;
    if (images_[mid].keypoint_begin() <= g) lo = mid; else hi = mid;
  }
  return lo;
}

Status MapView::DecodeKeypoints(uint32_t i, std::vector<DbKeypoint>* out) const {
  if (i >= num_images_) return {StatusCode::kInvalidArgument, "image index out of range"};
  Status st = CheckImages();
  if (!st.ok()) return st;
  const fb::ImageRecord& im = images_[i];
  // The image's block and descriptors before they are used, and (below) the
  // points its keypoints refer to: whatever localises against image i reaches
  // its data through here.
  const BlockChecks* b = blocks();
  if (b) {
    st = b->CheckStatus(BlockRegion::kKeypointBlocks, im.block_begin(), im.block_size());
    if (st.ok()) {
      st = b->CheckStatus(BlockRegion::kDescriptors, uint64_t(im.keypoint_begin()) * descriptor_dim_,
                          uint64_t(im.keypoint_count()) * descriptor_dim_);
    }
    if (!st.ok()) return st;
  }
  st = DecodeKeypointBlock(root_->keypoint_blocks()->Data() + im.block_begin(), im.block_size(),
                           im.keypoint_count(), num_points_, out);
  if (!st.ok() || !b) return st;
  for (const DbKeypoint& k : *out) {
    if (k.point_id == kNoPoint) continue;
    const uint64_t at = uint64_t(k.point_id) * sizeof(fb::Point3);
    if (!b->Check(BlockRegion::kPoints, at, sizeof(fb::Point3))) {
      out->clear();
      return b->Failure(BlockRegion::kPoints, at);
    }
  }
  return st;
}

Eigen::Vector3f MapView::point(uint32_t i) const {
  const fb::Point3* p = root_->points()->Get(i);
  return {p->x(), p->y(), p->z()};
}

bool MapView::calibrated() const { return root_->confidence_model() != nullptr; }

ConfidenceModel MapView::confidence_model() const {
  ConfidenceModel m;
  if (const fb::ConfidenceModel* c = root_->confidence_model()) ReadConfidenceModel(*c, &m);
  return m;
}

bool MapView::building_directions(std::vector<Eigen::Vector3d>* directions,
                                  std::vector<double>* weights, bool* manhattan) const {
  const fb::BuildingDirections* b = root_->building_directions();
  directions->clear();
  weights->clear();
  *manhattan = false;
  if (!b || !b->directions() || b->directions()->size() == 0) return false;
  for (flatbuffers::uoffset_t i = 0; i < b->directions()->size(); ++i) {
    const fb::Vec3d* d = b->directions()->Get(i);
    directions->emplace_back(d->x(), d->y(), d->z());
    weights->push_back(b->weights()->Get(i));
  }
  *manhattan = b->manhattan();
  return true;
}

uint32_t MapView::num_look_alikes() const {
  return root_->look_alikes() ? root_->look_alikes()->size() : 0;
}

LookAlikeLink MapView::look_alike(uint32_t k) const {
  const fb::LookAlike* l = root_->look_alikes()->Get(k);
  LookAlikeLink link;
  link.from = l->from();
  link.to = l->to();
  link.inliers = l->inliers();
  link.transform = Pose::FromQuaternion(l->qw(), l->qx(), l->qy(), l->qz(),
                                        Eigen::Vector3d(l->tx(), l->ty(), l->tz()));
  return link;
}

void MapView::LookAlikesOf(uint32_t from, std::vector<LookAlikeLink>* out) const {
  out->clear();
  const auto* links = root_->look_alikes();
  if (!links) return;
  // Sorted by `from` (checked at open): the first link from `from`.
  const auto first = std::lower_bound(links->begin(), links->end(), from,
                                      [](const fb::LookAlike* l, uint32_t f) { return l->from() < f; });
  for (uint32_t k = uint32_t(first - links->begin()); k < links->size() && links->Get(k)->from() == from; ++k) {
    out->push_back(look_alike(k));
  }
}

bool MapView::gravity_known() const { return root_->info()->gravity_known(); }
uint8_t MapView::feature_extractor() const { return root_->info()->feature_extractor(); }
uint32_t MapView::sift_max_image_size() const { return root_->info()->max_image_size(); }
uint32_t MapView::sift_max_features() const { return root_->info()->max_features(); }
double MapView::sift_contrast_threshold() const { return root_->info()->contrast_threshold(); }
Eigen::Vector3d MapView::gravity_world() const {
  const fb::Vec3d* g = root_->info()->gravity_world();
  return g ? Eigen::Vector3d(g->x(), g->y(), g->z()) : Eigen::Vector3d(0, 1, 0);
}
Eigen::Vector3d MapView::bounds_min() const {
  const fb::Vec3d* b = root_->info()->bounds_min();
  return b ? Eigen::Vector3d(b->x(), b->y(), b->z()) : Eigen::Vector3d::Zero();
}
Eigen::Vector3d MapView::bounds_max() const {
  const fb::Vec3d* b = root_->info()->bounds_max();
  return b ? Eigen::Vector3d(b->x(), b->y(), b->z()) : Eigen::Vector3d::Zero();
}

std::vector<std::pair<std::string, uint64_t>> MapView::SectionSizes() const {
  std::vector<std::pair<std::string, uint64_t>> s = {
      {"images", Bytes(root_->images())},
      {"names", Bytes(root_->names())},
      {"descriptors", Bytes(root_->descriptors())},
      {"keypoint_blocks", Bytes(root_->keypoint_blocks())},
      {"points", Bytes(root_->points())},
      {"codec", Bytes(root_->codec()->mean()) + Bytes(root_->codec()->basis())},
  };
  if (const fb::KdForest* ix = root_->index()) {
    s.push_back({"index_nodes", Bytes(ix->nodes()) + Bytes(ix->tree_node_begin())});
    s.push_back({"index_permutation", Bytes(ix->permutation())});
  }
  if (const fb::ConfidenceModel* c = root_->confidence_model()) {
    uint64_t bytes = 0;
    if (c->retrieval()) bytes += Bytes(c->retrieval()->weights());
    if (c->pose()) bytes += Bytes(c->pose()->weights());
    if (c->log_error()) bytes += Bytes(c->log_error()->weights());
    s.push_back({"confidence", bytes});
  }
  return s;
}

}  // namespace vloc

namespace vloc {

Status LoadMapData(const MapView& v, MapData* out) {
  // Every byte is copied: every byte is checked first.
  const Status checked = v.VerifyAll();
  if (!checked.ok()) return checked;
  MapData m;
  const fb::CreationInfo* info = v.root()->info();
  if (info->tool()) m.tool = info->tool()->str();
  if (info->source()) m.source = info->source()->str();
  if (info->units()) m.units = info->units()->str();
  m.created_unix_s = info->created_unix_s();
  m.gravity_known = v.gravity_known();
  m.gravity_world = v.gravity_world();
  m.max_image_size = info->max_image_size();
  m.max_features = info->max_features();
  m.feature_extractor = info->feature_extractor();
  m.contrast_threshold = info->contrast_threshold();
  m.descriptor_dim = v.descriptor_dim();
  const DescriptorCodecView c = v.codec();
  m.codec.input_dim = c.input_dim;
  m.codec.output_dim = c.output_dim;
  m.codec.scale = c.scale;
  m.codec.mean.assign(c.mean, c.mean + c.input_dim);
  m.codec.basis.assign(c.basis, c.basis + size_t(c.input_dim) * c.output_dim);
  m.images.resize(v.num_images());
  for (uint32_t i = 0; i < v.num_images(); ++i) {
    MapImageData& im = m.images[i];
    im.name = std::string(v.image_name(i));
    im.pose = v.image_pose(i);
    im.camera = v.image_camera(i);
    const Status st = v.DecodeKeypoints(i, &im.keypoints);
    if (!st.ok()) return st;
    const int8_t* d = v.descriptors() + size_t(v.image_keypoint_begin(i)) * v.descriptor_dim();
    im.descriptors.assign(d, d + size_t(v.image_keypoint_count(i)) * v.descriptor_dim());
  }
  m.points.reserve(v.num_points());
  for (uint32_t p = 0; p < v.num_points(); ++p) m.points.push_back(v.point(p));
  if (v.has_index()) {
    const KdForestView& ix = v.index();
    m.index.num_trees = ix.num_trees;
    m.index.leaf_size = v.root()->index()->leaf_size();
    m.index.nodes.assign(ix.nodes, ix.nodes + ix.num_nodes);
    m.index.tree_node_begin.assign(ix.tree_node_begin, ix.tree_node_begin + ix.num_trees);
    m.index.permutation.assign(ix.permutation, ix.permutation + ix.permutation_size);
  }
  v.building_directions(&m.building_directions, &m.building_weights, &m.building_manhattan);
  m.confidence = v.confidence_model();
  for (uint32_t k = 0; k < v.num_look_alikes(); ++k) m.look_alikes.push_back(v.look_alike(k));
  *out = std::move(m);
  return Status::Ok();
}

}  // namespace vloc
