#include "mapping/map_writer.h"

#include <cerrno>
#include <cstdlib>
#include <ctime>
#include <cstring>

#include "util/atomic_file.h"
#include "util/memory.h"
#include "common/hash.h"
#include "map/map_format.h"
#include "map/sections.h"
#include "map/vloc_map_generated.h"

namespace vloc {
namespace {

constexpr int kZstdLevel = 19;

fb::Vec3d ToFb(const Eigen::Vector3d& v) { return fb::Vec3d(v.x(), v.y(), v.z()); }

// The model in floats, as the schema stores it; written as given (the reader
// refuses a malformed one), so the tests can write malformed ones too.
template <typename Table>
flatbuffers::Offset<Table> CreateLinear(flatbuffers::FlatBufferBuilder& fbb, const LinearModel& m) {
  std::vector<float> w(m.weights.begin(), m.weights.end());
  const auto v = fbb.CreateVector(w);
  typename Table::Builder b(fbb);
  b.add_bias(float(m.bias));
  b.add_weights(v);
  return b.Finish();
}

flatbuffers::Offset<fb::ConfidenceModel> CreateConfidence(flatbuffers::FlatBufferBuilder& fbb,
                                                          const ConfidenceModel& m) {
  const auto retrieval = CreateLinear<fb::LogisticModel>(fbb, m.retrieval);
  const auto pose = CreateLinear<fb::LogisticModel>(fbb, m.pose);
  const auto log_error = CreateLinear<fb::LinearModel>(fbb, m.log_error);
  return fb::CreateConfidenceModel(fbb, m.feature_set, retrieval, pose, log_error,
                                   fb::ConfidenceCombination(uint8_t(m.combination)),
                                   float(m.threshold));
}

// Now, or SOURCE_DATE_EPOCH when set (reproducible-builds.org): the same data
// and flags then give the same bytes on every machine and every run.
int64_t CreationTime() {
  const char* epoch = std::getenv("SOURCE_DATE_EPOCH");
  if (epoch && *epoch) {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(epoch, &end, 10);
    if (errno == 0 && end && *end == '\0' && v >= 0) return int64_t(v);
  }
  return int64_t(std::time(nullptr));
}

// Gives the FlatBuffers builder its memory with room for the file header in
// front, so that the finished buffer becomes the file where it lies (one
// memmove) instead of being copied beside itself, which held the file twice.
// The memory is not zeroed: pages the builder never writes are never resident.
class FileBufferAllocator : public flatbuffers::Allocator {
 public:
  uint8_t* allocate(size_t size) override {
    bufs_.emplace_back(new uint8_t[kMapHeaderSize + size]);
    return bufs_.back().get() + kMapHeaderSize;
  }
  void deallocate(uint8_t* p, size_t) override {
    for (size_t i = 0; i < bufs_.size(); ++i) {
      if (bufs_[i].get() + kMapHeaderSize == p) {
        bufs_.erase(bufs_.begin() + long(i));
        return;
      }
    }
  }
  // The file from the builder's released buffer `raw`, whose `size` bytes of
  // payload start at `offset`: the payload moved to just after the header.
  MapBytes TakeFile(uint8_t* raw, size_t size, size_t offset) {
    for (std::unique_ptr<uint8_t[]>& b : bufs_) {
      if (b.get() + kMapHeaderSize != raw) continue;
      MapBytes file;
      file.data = std::move(b);
      file.size = kMapHeaderSize + size;
      std::memmove(file.data.get() + kMapHeaderSize, raw + offset, size);
      return file;
    }
    throw Error(StatusCode::kInternal, "map: serialiser buffer lost");
  }

 private:
  std::vector<std::unique_ptr<uint8_t[]>> bufs_;
};

}  // namespace

namespace {

// SerializeMap's work. With `consume` (== &map), each part of the map is freed
// once it is in the builder, so that the map and its file are not both held
// whole; an Error then leaves the map partly freed.
MapBytes Serialize(const MapData& map, MapData* consume, MapWriteStats* stats) {
  const uint32_t dim = map.descriptor_dim;
  if (dim == 0 || map.codec.output_dim != dim || map.codec.input_dim != kSiftDim ||
      map.codec.mean.size() != kSiftDim || map.codec.basis.size() != size_t(dim) * kSiftDim) {
    throw Error(StatusCode::kInvalidArgument, "map: descriptor codec does not match descriptor_dim");
  }
  // Everything checked before anything is freed.
  uint64_t kp_all = 0;
  for (const MapImageData& im : map.images) {
    if (im.descriptors.size() != im.keypoints.size() * dim) {
      throw Error(StatusCode::kInvalidArgument, "map: image '" + im.name + "' descriptor count");
    }
    for (const DbKeypoint& k : im.keypoints) {
      if (k.point_id != kNoPoint && k.point_id >= map.points.size()) {
        throw Error(StatusCode::kInvalidArgument, "map: keypoint refers to a missing 3D point");
      }
    }
    kp_all += im.keypoints.size();
  }
  if (map.index.num_trees > 0 &&
      (map.index.permutation.size() != size_t(map.index.num_trees) * kp_all ||
       map.index.tree_node_begin.size() != map.index.num_trees)) {
    throw Error(StatusCode::kInvalidArgument, "map: kd-forest does not match the descriptors");
  }
  if (map.building_weights.size() != map.building_directions.size() ||
      map.building_directions.size() > 16) {
    throw Error(StatusCode::kInvalidArgument, "map: building directions and weights differ");
  }
  for (size_t i = 0; i < map.look_alikes.size(); ++i) {
    const LookAlikeLink& l = map.look_alikes[i];
    const bool ordered = i == 0 || map.look_alikes[i - 1].from < l.from ||
                         (map.look_alikes[i - 1].from == l.from && map.look_alikes[i - 1].to < l.to);
    if (l.from >= map.images.size() || l.to >= map.images.size() || l.from == l.to || !ordered ||
        !l.transform.R.allFinite() || !l.transform.t.allFinite()) {
      throw Error(StatusCode::kInvalidArgument, "map: look-alike links out of range or order");
    }
  }
  MapWriteStats st;
  // Freed arrays stay resident in malloc's heap until handed back (most are
  // under glibc's mmap threshold, which rises as big blocks are freed), and the
  // builder's pages would come on top of them: handed back every 4 MB.
  size_t pending = 0;
  auto freed = [&](size_t bytes) {
    pending += bytes;
    if (pending < (size_t(4) << 20)) return;
    ReleaseFreedMemory();
    pending = 0;
  };

  // Images, names, keypoint blocks, descriptors: global keypoint order = image order.
  std::vector<fb::ImageRecord> records;
  std::vector<uint8_t> names, blocks;
  // Room for every block at zstd's bound, untouched until written: grown by
  // doubling, it would hold two copies at each step.
  blocks.reserve(kp_all * kKeypointRawBytes + kp_all * kKeypointRawBytes / 128 + map.images.size() * 256);
  uint32_t kp_total = 0, with_depth_total = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (size_t i = 0; i < map.images.size(); ++i) {
    const MapImageData& im = map.images[i];
    const uint32_t n = uint32_t(im.keypoints.size());
    uint32_t with_depth = 0;
    for (const DbKeypoint& k : im.keypoints) with_depth += k.has_depth();
    const uint64_t block_begin = blocks.size();
    const Status encoded = EncodeKeypointBlock(im.keypoints.data(), n, kZstdLevel, &blocks);
    if (!encoded.ok()) throw Error(encoded.code, "map: image " + im.name + ": " + encoded.message);
    if (consume) {
      FreeStorage(&consume->images[i].keypoints);
      freed(size_t(n) * sizeof(DbKeypoint));
    }
    const Eigen::Quaterniond q = im.pose.Quaternion();
    const fb::Pose pose(q.w(), q.x(), q.y(), q.z(), im.pose.t.x(), im.pose.t.y(), im.pose.t.z());
    const fb::PinholeCamera cam(im.camera.width, im.camera.height, im.camera.fx, im.camera.fy,
                                im.camera.cx, im.camera.cy);
    records.emplace_back(pose, cam, kp_total, n, uint32_t(names.size()), uint32_t(im.name.size()),
                         block_begin, uint32_t(blocks.size() - block_begin), with_depth);
    names.insert(names.end(), im.name.begin(), im.name.end());
    names.push_back(0);  // NUL-terminated, so the C API can hand out pointers in place
    kp_total += n;
    with_depth_total += with_depth;
    lo = lo.cwiseMin(im.pose.Centre());
    hi = hi.cwiseMax(im.pose.Centre());
  }
  std::vector<fb::Point3> points;
  points.reserve(map.points.size());
  for (const Eigen::Vector3f& p : map.points) {
    points.emplace_back(p.x(), p.y(), p.z());
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  if (map.images.empty()) lo = hi = Eigen::Vector3d::Zero();
  if (consume) {
    freed(map.points.size() * sizeof(Eigen::Vector3f));
    FreeStorage(&consume->points);
  }

  // The builder sized for the whole file up front (the blocks are compressed
  // by now, so only the tables' overhead is estimated, within 1 MB): grown by
  // doubling, it would hold the old and the new buffer at once. The bytes
  // written do not depend on it.
  size_t estimate = (size_t(1) << 20) + blocks.size() + names.size() +
                    records.size() * sizeof(fb::ImageRecord) + points.size() * sizeof(fb::Point3) +
                    kp_all * dim + map.index.nodes.size() * sizeof(KdNode) +
                    (map.index.permutation.size() + map.index.tree_node_begin.size()) * 4 +
                    (map.codec.mean.size() + map.codec.basis.size()) * 4;
  FileBufferAllocator alloc;
  flatbuffers::FlatBufferBuilder fbb(std::min<size_t>(estimate, size_t(1) << 31), &alloc);

  st.descriptor_bytes = size_t(kp_total) * dim;
  st.keypoint_raw_bytes = uint64_t(kp_total) * kKeypointRawBytes;
  st.keypoint_compressed_bytes = blocks.size();
  st.points_bytes = points.size() * sizeof(fb::Point3);

  // The block hash table's size, from the blocked vectors' sizes (SealMapFile
  // fills it in).
  BlockLayout layout;
  layout.block_shift = kDefaultBlockShift;
  layout.regions[int(BlockRegion::kImages)].bytes = records.size() * sizeof(fb::ImageRecord);
  layout.regions[int(BlockRegion::kNames)].bytes = names.size();
  layout.regions[int(BlockRegion::kDescriptors)].bytes = st.descriptor_bytes;
  layout.regions[int(BlockRegion::kKeypointBlocks)].bytes = blocks.size();
  layout.regions[int(BlockRegion::kPoints)].bytes = points.size() * sizeof(fb::Point3);
  if (map.index.num_trees > 0) {
    layout.regions[int(BlockRegion::kIndexNodes)].bytes = map.index.nodes.size() * sizeof(KdNode);
    layout.regions[int(BlockRegion::kIndexPermutation)].bytes = map.index.permutation.size() * 4;
  }

  const auto v_images = fbb.CreateVectorOfStructs(records);
  const auto v_names = fbb.CreateVector(names);
  // The descriptors straight from each image into the builder (the same bytes
  // as one CreateVector of their concatenation, without that copy).
  int8_t* desc = nullptr;
  const auto v_desc = fbb.CreateUninitializedVector(st.descriptor_bytes, &desc);
  for (size_t i = 0; i < map.images.size(); ++i) {
    const std::vector<int8_t>& d = map.images[i].descriptors;
    if (!d.empty()) std::memcpy(desc, d.data(), d.size());
    desc += d.size();
    if (!consume) continue;
    freed(d.size());
    FreeStorage(&consume->images[i].descriptors);
  }
  const auto v_blocks = fbb.CreateVector(blocks);
  freed(blocks.capacity());
  FreeStorage(&blocks);
  const auto v_points = fbb.CreateVectorOfStructs(points);
  FreeStorage(&points);
  // Nested vectors are created one statement each, last argument first: the
  // order GCC evaluated them in when they were arguments (unspecified in C++),
  // so the bytes are those earlier builds wrote, and other compilers agree.
  const auto v_basis = fbb.CreateVector(map.codec.basis);
  const auto v_mean = fbb.CreateVector(map.codec.mean);
  const auto codec = fb::CreateDescriptorCodec(fbb, map.codec.input_dim, map.codec.output_dim,
                                               map.codec.scale, v_mean, v_basis);
  flatbuffers::Offset<fb::KdForest> index;
  if (map.index.num_trees > 0) {
    static_assert(sizeof(fb::KdNode) == sizeof(KdNode), "KdNode layout");
    st.index_bytes = map.index.nodes.size() * sizeof(KdNode) +
                     map.index.permutation.size() * 4 + map.index.tree_node_begin.size() * 4;
    const uint32_t num_trees = map.index.num_trees, leaf_size = map.index.leaf_size;
    // One array at a time in the builder, each freed once copied.
    const auto v_nodes = fbb.CreateVectorOfStructs(
        reinterpret_cast<const fb::KdNode*>(map.index.nodes.data()), map.index.nodes.size());
    if (consume) {
      freed(map.index.nodes.size() * sizeof(KdNode));
      FreeStorage(&consume->index.nodes);
    }
    const auto v_perm = fbb.CreateVector(map.index.permutation);
    const auto v_begin = fbb.CreateVector(map.index.tree_node_begin);
    if (consume) {
      freed(map.index.permutation.size() * 4);
      consume->index = KdForestData();
    }
    index = fb::CreateKdForest(fbb, num_trees, leaf_size, v_nodes, v_begin, v_perm);
  }
  flatbuffers::Offset<fb::ConfidenceModel> confidence;
  const ConfidenceModel& cm = map.confidence;
  if (!cm.retrieval.empty() || !cm.pose.empty() || !cm.log_error.empty()) {
    // Every field stored, defaults too, so that PatchConfidenceModel can
    // overwrite any model in place with one of the same shape.
    fbb.ForceDefaults(true);
    confidence = CreateConfidence(fbb, cm);
    fbb.ForceDefaults(false);
  }
  const fb::Vec3d g = ToFb(map.gravity_world), blo = ToFb(lo), bhi = ToFb(hi);
  const int64_t created = map.created_unix_s ? map.created_unix_s : CreationTime();
  const auto v_units = fbb.CreateString(map.units);
  const auto v_source = fbb.CreateString(map.source);
  const auto v_tool = fbb.CreateString(map.tool);
  const auto info = fb::CreateCreationInfo(fbb, v_tool, created, v_source, v_units, map.gravity_known,
                                           &g, &blo, &bhi, map.max_image_size, map.max_features,
                                           map.feature_extractor, map.contrast_threshold);

  flatbuffers::Offset<fb::BuildingDirections> building;
  if (!map.building_directions.empty()) {
    std::vector<fb::Vec3d> dirs;
    for (const Eigen::Vector3d& d : map.building_directions) dirs.push_back(ToFb(d));
    const auto v_weights = fbb.CreateVector(map.building_weights);
    const auto v_dirs = fbb.CreateVectorOfStructs(dirs);
    building = fb::CreateBuildingDirections(fbb, v_dirs, v_weights, map.building_manhattan);
  }
  flatbuffers::Offset<flatbuffers::Vector<const fb::LookAlike*>> look_alikes;
  if (!map.look_alikes.empty()) {
    std::vector<fb::LookAlike> links;
    links.reserve(map.look_alikes.size());
    for (const LookAlikeLink& l : map.look_alikes) {
      const Eigen::Quaterniond q = l.transform.Quaternion();
      links.emplace_back(l.from, l.to, l.inliers, float(q.w()), float(q.x()), float(q.y()),
                         float(q.z()), float(l.transform.t.x()), float(l.transform.t.y()),
                         float(l.transform.t.z()));
    }
    look_alikes = fbb.CreateVectorOfStructs(links);
  }
  // Checksums are patched in after Finish, once every section's bytes are final:
  // one slot per section present, plus Meta.
  const size_t num_sections = 7 + (index.IsNull() ? 0 : 3);
  std::vector<fb::SectionChecksum> sums(num_sections + 1, fb::SectionChecksum(0, 0));
  const auto v_sums = fbb.CreateVectorOfStructs(sums);
  // Zeros for SealMapFile to fill (the groups first, as nested vectors are above).
  const auto zeros = [&fbb](uint64_t n) {
    uint64_t* data = nullptr;
    const auto v = fbb.CreateUninitializedVector(size_t(n), &data);
    if (n) std::memset(data, 0, size_t(n) * sizeof(uint64_t));
    return v;
  };
  const auto v_groups = zeros(layout.Groups());
  const auto v_hashes = zeros(layout.TotalBlocks());
  const auto block_hashes = fb::CreateBlockHashes(fbb, layout.block_shift, v_hashes, v_groups);

  fb::MapBuilder mb(fbb);
  mb.add_info(info);
  mb.add_images(v_images);
  mb.add_names(v_names);
  mb.add_descriptor_dim(dim);
  mb.add_descriptors(v_desc);
  mb.add_keypoint_blocks(v_blocks);
  mb.add_points(v_points);
  mb.add_codec(codec);
  if (!index.IsNull()) mb.add_index(index);
  mb.add_checksums(v_sums);
  mb.add_num_keypoints(kp_total);
  mb.add_num_keypoints_with_depth(with_depth_total);
  if (!building.IsNull()) mb.add_building_directions(building);
  if (!confidence.IsNull()) mb.add_confidence_model(confidence);
  mb.add_blocks(block_hashes);
  if (!look_alikes.IsNull()) mb.add_look_alikes(look_alikes);
  fb::FinishMapBuffer(fbb, mb.Finish());

  const size_t payload = fbb.GetSize();
  size_t reserved = 0, offset = 0;  // ReleaseRaw: the allocation's size, and where the payload starts
  uint8_t* raw = fbb.ReleaseRaw(reserved, offset);
  MapBytes file = alloc.TakeFile(raw, payload, offset);
  if (EnumerateSections(fb::GetMap(file.data.get() + kMapHeaderSize)).size() != num_sections) {
    throw Error(StatusCode::kInternal, "map: section count");
  }
  SealMapFile(file.data.get(), file.size);
  st.file_bytes = file.size;
  if (stats) *stats = st;
  return file;
}

}  // namespace

std::vector<uint8_t> SerializeMap(const MapData& map, MapWriteStats* stats) {
  const MapBytes file = Serialize(map, nullptr, stats);
  return std::vector<uint8_t>(file.data.get(), file.data.get() + file.size);
}

MapBytes SerializeMapFile(MapData&& map, MapWriteStats* stats) {
  MapBytes file = Serialize(map, &map, stats);
  map = MapData();
  return file;
}

void SealMapFile(uint8_t* file, size_t size) {
  uint8_t* payload = file + kMapHeaderSize;
  const size_t payload_size = size - kMapHeaderSize;
  fb::Map* root = fb::GetMutableMap(payload);
  // Every table is read before any byte is written: in a fuzzer's mutated map
  // (FixMapChecksums) a vector may overlap a table, and a write there would
  // change what a later read follows. The writes stay inside their vectors.
  const std::vector<SectionRange> sections = EnumerateSections(root);
  const std::vector<std::pair<const uint8_t*, size_t>> skips = MetaSkips(root, sections);
  auto* sums = root->mutable_checksums();
  if (sums == nullptr || sums->size() != sections.size() + 1) return;  // not a sealable map
  // The block table, where it has the layout's size (a mutated map's may not:
  // that map then fails at open).
  BlockLayout layout;
  uint64_t* hashes = nullptr;
  uint64_t* groups = nullptr;
  if (fb::BlockHashes* b = root->mutable_blocks()) {
    layout = BlockLayoutOf(root, b->block_shift());
    if (b->block_shift() >= kMinBlockShift && b->block_shift() <= kMaxBlockShift &&
        b->hashes() && b->groups() && b->hashes()->size() == layout.TotalBlocks() &&
        b->groups()->size() == layout.Groups()) {
      hashes = b->mutable_hashes()->data();
      groups = b->mutable_groups()->data();
    }
  }
  // The block hashes first (Meta covers their groups), then the sections'.
  if (hashes) ComputeBlockHashes(layout, hashes, groups);
  flatbuffers::uoffset_t slot = 0;
  for (const SectionRange& r : sections) {
    fb::SectionChecksum* c = sums->GetMutableObject(slot++);
    c->mutate_section(r.section);
    c->mutate_xxh3(Hash64(r.data, r.bytes));
  }
  // Meta last: it skips the checksum vector, so patching that does not change it.
  fb::SectionChecksum* meta = sums->GetMutableObject(slot);
  meta->mutate_section(uint8_t(fb::Section::Meta));
  meta->mutate_xxh3(MetaChecksum(payload, payload_size, skips));

  MapHeader header;
  std::memcpy(header.magic, kMapMagic, sizeof(header.magic));
  header.schema_version = kSchemaVersion;
  header.header_size = kMapHeaderSize;
  header.payload_size = payload_size;
  header.header_hash = Hash64(&header, offsetof(MapHeader, header_hash));
  std::memcpy(file, &header, sizeof(header));
}

ConfidenceModel ConfidenceModelSlot() {
  ConfidenceModel m;
  m.feature_set = kConfidenceFeatureSet;
  m.retrieval.weights.assign(kRetrievalFeatures, 0.0);
  m.pose.weights.assign(kPoseFeatures, 0.0);
  m.log_error.weights.assign(kPoseFeatures, 0.0);
  m.combination = Combination::kProduct;
  m.threshold = 0.5;
  return m;
}

namespace {

// Whether a table stores `field` (the generated tables inherit Table privately).
template <typename T>
bool Stores(const T* t, flatbuffers::voffset_t field) {
  return reinterpret_cast<const flatbuffers::Table*>(t)->CheckField(field);
}

template <typename Table>
bool SameShape(const Table* t, const LinearModel& m) {
  return t && Stores(t, Table::VT_BIAS) && t->weights() && t->weights()->size() == m.weights.size();
}

template <typename Table>
void Overwrite(Table* t, const LinearModel& m) {
  t->mutate_bias(float(m.bias));
  flatbuffers::Vector<float>* w = t->mutable_weights();
  for (flatbuffers::uoffset_t i = 0; i < w->size(); ++i) w->Mutate(i, float(m.weights[i]));
}

}  // namespace

Status PatchConfidenceModel(uint8_t* file, size_t size, const ConfidenceModel& model) {
  const std::string problem = model.Problem();
  if (!problem.empty()) return {StatusCode::kInvalidArgument, "confidence model: " + problem};
  if (size <= kMapHeaderSize) return {StatusCode::kInvalidArgument, "not a map file"};
  fb::Map* root = fb::GetMutableMap(file + kMapHeaderSize);
  fb::ConfidenceModel* c = root->mutable_confidence_model();
  // Everything checked before the first byte changes.
  using T = fb::ConfidenceModel;
  if (!c || !Stores(c, T::VT_FEATURE_SET) || !Stores(c, T::VT_COMBINATION) ||
      !Stores(c, T::VT_THRESHOLD) || !SameShape(c->retrieval(), model.retrieval) ||
      !SameShape(c->pose(), model.pose) || !SameShape(c->log_error(), model.log_error)) {
    return {StatusCode::kInvalidArgument,
            "the map has no confidence model of this shape to overwrite (serialise it with "
            "ConfidenceModelSlot)"};
  }
  c->mutate_feature_set(model.feature_set);
  Overwrite(c->mutable_retrieval(), model.retrieval);
  Overwrite(c->mutable_pose(), model.pose);
  Overwrite(c->mutable_log_error(), model.log_error);
  c->mutate_combination(fb::ConfidenceCombination(uint8_t(model.combination)));
  c->mutate_threshold(float(model.threshold));
  SealMapFile(file, size);
  return Status::Ok();
}

Status WriteMap(const MapData& map, const std::string& path, MapWriteStats* stats) {
  MapBytes bytes;
  try {
    bytes = Serialize(map, nullptr, stats);
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  const ByteSpan part{bytes.data.get(), bytes.size};
  return WriteFileAtomic(path, &part, 1);
}

}  // namespace vloc
