#include "mapping/map_writer.h"

#include <cerrno>
#include <cstdlib>
#include <ctime>
#include <cstring>

#include "util/atomic_file.h"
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

// Gives the FlatBuffers builder its memory from vectors with room for the
// file header in front, so that the finished buffer becomes the file where it
// lies (one memmove) instead of being copied beside itself: twice the file at
// the end of every serialisation otherwise.
class FileBufferAllocator : public flatbuffers::Allocator {
 public:
  uint8_t* allocate(size_t size) override {
    bufs_.emplace_back(kMapHeaderSize + size);
    return bufs_.back().data() + kMapHeaderSize;
  }
  void deallocate(uint8_t* p, size_t) override {
    for (size_t i = 0; i < bufs_.size(); ++i) {
      if (bufs_[i].data() + kMapHeaderSize == p) {
        bufs_.erase(bufs_.begin() + long(i));
        return;
      }
    }
  }
  // The file from the builder's released buffer `raw`, whose `size` bytes of
  // payload start at `offset`: the payload moved to just after the header.
  std::vector<uint8_t> TakeFile(uint8_t* raw, size_t size, size_t offset) {
    for (std::vector<uint8_t>& b : bufs_) {
      if (b.data() + kMapHeaderSize != raw) continue;
      std::vector<uint8_t> file = std::move(b);
      std::memmove(file.data() + kMapHeaderSize, raw + offset, size);
      file.resize(kMapHeaderSize + size);
      return file;
    }
    throw Error(StatusCode::kInternal, "map: serialiser buffer lost");
  }

 private:
  std::vector<std::vector<uint8_t>> bufs_;  // moving a vector keeps its data where it is
};

}  // namespace

std::vector<uint8_t> SerializeMap(const MapData& map, MapWriteStats* stats) {
  const uint32_t dim = map.descriptor_dim;
  if (dim == 0 || map.codec.output_dim != dim || map.codec.input_dim != kSiftDim ||
      map.codec.mean.size() != kSiftDim || map.codec.basis.size() != size_t(dim) * kSiftDim) {
    throw Error(StatusCode::kInvalidArgument, "map: descriptor codec does not match descriptor_dim");
  }
  // The builder sized for the whole map up front (the descriptors, index and
  // keypoint blocks, which zstd keeps under their raw size, plus 1 MB): grown
  // by doubling it would hold the old and the new buffer at once, up to three
  // times the file. The bytes written do not depend on it.
  size_t estimate = size_t(1) << 20;
  for (const MapImageData& im : map.images) {
    estimate += im.descriptors.size() + im.keypoints.size() * kKeypointRawBytes + im.name.size() + 96;
  }
  estimate += map.points.size() * 12 + map.index.nodes.size() * sizeof(KdNode) +
              map.index.permutation.size() * 4;
  FileBufferAllocator alloc;
  flatbuffers::FlatBufferBuilder fbb(std::min<size_t>(estimate, size_t(1) << 31), &alloc);
  MapWriteStats st;

  // Images, names, keypoint blocks, descriptors: global keypoint order = image order.
  std::vector<fb::ImageRecord> records;
  std::vector<uint8_t> names, blocks;
  uint32_t kp_total = 0, with_depth_total = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const MapImageData& im : map.images) {
    const uint32_t n = uint32_t(im.keypoints.size());
    if (im.descriptors.size() != size_t(n) * dim) {
      throw Error(StatusCode::kInvalidArgument, "map: image '" + im.name + "' descriptor count");
    }
    uint32_t with_depth = 0;
    for (const DbKeypoint& k : im.keypoints) {
      with_depth += k.has_depth();
      if (k.point_id != kNoPoint && k.point_id >= map.points.size()) {
        throw Error(StatusCode::kInvalidArgument, "map: keypoint refers to a missing 3D point");
      }
    }
    const uint64_t block_begin = blocks.size();
    const Status encoded = EncodeKeypointBlock(im.keypoints.data(), n, kZstdLevel, &blocks);
    if (!encoded.ok()) throw Error(encoded.code, "map: image " + im.name + ": " + encoded.message);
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

  st.descriptor_bytes = size_t(kp_total) * dim;
  st.keypoint_raw_bytes = uint64_t(kp_total) * kKeypointRawBytes;
  st.keypoint_compressed_bytes = blocks.size();
  st.points_bytes = points.size() * sizeof(fb::Point3);

  const auto v_images = fbb.CreateVectorOfStructs(records);
  const auto v_names = fbb.CreateVector(names);
  // The descriptors straight from each image into the builder (the same bytes
  // as one CreateVector of their concatenation, without that copy).
  int8_t* desc = nullptr;
  const auto v_desc = fbb.CreateUninitializedVector(st.descriptor_bytes, &desc);
  for (const MapImageData& im : map.images) {
    if (!im.descriptors.empty()) std::memcpy(desc, im.descriptors.data(), im.descriptors.size());
    desc += im.descriptors.size();
  }
  const auto v_blocks = fbb.CreateVector(blocks);
  blocks = {};
  const auto v_points = fbb.CreateVectorOfStructs(points);
  points = {};
  const auto codec = fb::CreateDescriptorCodec(fbb, map.codec.input_dim, map.codec.output_dim,
                                               map.codec.scale, fbb.CreateVector(map.codec.mean),
                                               fbb.CreateVector(map.codec.basis));
  flatbuffers::Offset<fb::KdForest> index;
  if (map.index.num_trees > 0) {
    if (map.index.permutation.size() != size_t(map.index.num_trees) * kp_total ||
        map.index.tree_node_begin.size() != map.index.num_trees) {
      throw Error(StatusCode::kInvalidArgument, "map: kd-forest does not match the descriptors");
    }
    static_assert(sizeof(fb::KdNode) == sizeof(KdNode), "KdNode layout");
    const auto v_nodes = fbb.CreateVectorOfStructs(
        reinterpret_cast<const fb::KdNode*>(map.index.nodes.data()), map.index.nodes.size());
    index = fb::CreateKdForest(fbb, map.index.num_trees, map.index.leaf_size, v_nodes,
                               fbb.CreateVector(map.index.tree_node_begin),
                               fbb.CreateVector(map.index.permutation));
    st.index_bytes = map.index.nodes.size() * sizeof(KdNode) +
                     map.index.permutation.size() * 4 + map.index.tree_node_begin.size() * 4;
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
  const auto info = fb::CreateCreationInfo(
      fbb, fbb.CreateString(map.tool), created, fbb.CreateString(map.source),
      fbb.CreateString(map.units), map.gravity_known, &g, &blo, &bhi, map.max_image_size,
      map.max_features, map.feature_extractor);

  flatbuffers::Offset<fb::BuildingDirections> building;
  if (!map.building_directions.empty()) {
    if (map.building_weights.size() != map.building_directions.size() ||
        map.building_directions.size() > 16) {
      throw Error(StatusCode::kInvalidArgument, "map: building directions and weights differ");
    }
    std::vector<fb::Vec3d> dirs;
    for (const Eigen::Vector3d& d : map.building_directions) dirs.push_back(ToFb(d));
    building = fb::CreateBuildingDirections(fbb, fbb.CreateVectorOfStructs(dirs),
                                            fbb.CreateVector(map.building_weights),
                                            map.building_manhattan);
  }
  // Checksums are patched in after Finish, once every section's bytes are final:
  // one slot per section present, plus Meta.
  const size_t num_sections = 7 + (index.IsNull() ? 0 : 3);
  std::vector<fb::SectionChecksum> sums(num_sections + 1, fb::SectionChecksum(0, 0));
  const auto v_sums = fbb.CreateVectorOfStructs(sums);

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
  fb::FinishMapBuffer(fbb, mb.Finish());

  const size_t payload = fbb.GetSize();
  size_t reserved = 0, offset = 0;  // ReleaseRaw: the allocation's size, and where the payload starts
  uint8_t* raw = fbb.ReleaseRaw(reserved, offset);
  std::vector<uint8_t> file = alloc.TakeFile(raw, payload, offset);
  if (EnumerateSections(fb::GetMap(file.data() + kMapHeaderSize)).size() != num_sections) {
    throw Error(StatusCode::kInternal, "map: section count");
  }
  SealMapFile(file.data(), file.size());
  st.file_bytes = file.size();
  if (stats) *stats = st;
  return file;
}

void SealMapFile(uint8_t* file, size_t size) {
  uint8_t* payload = file + kMapHeaderSize;
  const size_t payload_size = size - kMapHeaderSize;
  fb::Map* root = fb::GetMutableMap(payload);
  const std::vector<SectionRange> sections = EnumerateSections(root);
  auto* sums = root->mutable_checksums();
  flatbuffers::uoffset_t slot = 0;
  for (const SectionRange& r : sections) {
    fb::SectionChecksum* c = sums->GetMutableObject(slot++);
    c->mutate_section(r.section);
    c->mutate_xxh3(Hash64(r.data, r.bytes));
  }
  // Meta last: it skips the checksum vector, so patching that does not change it.
  fb::SectionChecksum* meta = sums->GetMutableObject(slot);
  meta->mutate_section(uint8_t(fb::Section::Meta));
  meta->mutate_xxh3(MetaChecksum(payload, payload_size, root, sections));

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
  std::vector<uint8_t> bytes;
  try {
    bytes = SerializeMap(map, stats);
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  const ByteSpan part{bytes.data(), bytes.size()};
  return WriteFileAtomic(path, &part, 1);
}

}  // namespace vloc
