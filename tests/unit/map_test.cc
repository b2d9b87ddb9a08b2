// The map file: write/read round trip and every corruption class.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "map/map_format.h"
#include "map/map_reader.h"
#include "mapping/map_writer.h"
#include "map/sections.h"
#include "map/vloc_map_generated.h"
#include "index/kd_forest.h"
#include "support/synthetic_map.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

// Map bytes in 8-byte aligned storage, as mmap would give.
struct AlignedBytes {
  std::vector<uint64_t> storage;
  size_t size = 0;
  explicit AlignedBytes(const std::vector<uint8_t>& b) : storage((b.size() + 7) / 8 + 1), size(b.size()) {
    // An empty vector's data() may be NULL, which memcpy must not get even for 0 bytes.
    if (!b.empty()) std::memcpy(storage.data(), b.data(), b.size());
  }
  uint8_t* data() { return reinterpret_cast<uint8_t*>(storage.data()); }
};

Status OpenBytes(const std::vector<uint8_t>& bytes) {
  AlignedBytes a(bytes);
  MapView v;
  return MapView::Open(a.data(), a.size, &v);
}

class MapFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7);
    bytes_ = SerializeMap(map_);
  }
  MapData map_;
  std::vector<uint8_t> bytes_;
};

TEST_F(MapFileTest, RoundTripPreservesEverything) {
  AlignedBytes a(bytes_);
  MapView v;
  const Status st = MapView::Open(a.data(), a.size, &v);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(v.num_images(), map_.images.size());
  ASSERT_EQ(v.num_points(), map_.points.size());
  EXPECT_EQ(v.schema_version(), kSchemaVersion);
  EXPECT_EQ(v.descriptor_dim(), 32u);
  EXPECT_TRUE(v.gravity_known());
  EXPECT_TRUE(v.has_index());
  uint32_t kp_total = 0, with_depth = 0;
  for (uint32_t i = 0; i < v.num_images(); ++i) {
    const MapImageData& im = map_.images[i];
    EXPECT_EQ(std::string(v.image_name(i)), im.name);
    const Pose p = v.image_pose(i);
    EXPECT_LT((p.R - im.pose.R).norm(), 1e-12);
    EXPECT_LT((p.t - im.pose.t).norm(), 1e-12);
    EXPECT_EQ(v.image_camera(i).fx, im.camera.fx);
    EXPECT_EQ(v.image_keypoint_begin(i), kp_total);
    std::vector<DbKeypoint> kps;
    ASSERT_TRUE(v.DecodeKeypoints(i, &kps).ok());
    ASSERT_EQ(kps.size(), im.keypoints.size());
    for (size_t k = 0; k < kps.size(); ++k) {
      const DbKeypoint q = QuantiseKeypoint(im.keypoints[k]);
      EXPECT_EQ(kps[k].x, q.x);
      EXPECT_EQ(kps[k].y, q.y);
      EXPECT_EQ(kps[k].size, q.size);
      EXPECT_EQ(kps[k].angle_deg, q.angle_deg);
      EXPECT_EQ(kps[k].depth, q.depth);
      EXPECT_EQ(kps[k].point_id, im.keypoints[k].point_id);
      // Quantisation bounds: 1/16 px, 2.2% in size, half a step in angle, half-float depth.
      EXPECT_LE(std::fabs(kps[k].x - im.keypoints[k].x), 1.0f / 16 + 1e-6f);
      if (im.keypoints[k].depth > 0) {
        EXPECT_NEAR(kps[k].depth, im.keypoints[k].depth, 1e-3f * im.keypoints[k].depth);
      }
      with_depth += kps[k].has_depth();
      EXPECT_EQ(v.image_of_keypoint(kp_total + uint32_t(k)), i);
    }
    EXPECT_EQ(0, std::memcmp(v.descriptors() + size_t(kp_total) * 32, im.descriptors.data(),
                             im.descriptors.size()));
    kp_total += uint32_t(kps.size());
  }
  EXPECT_EQ(v.num_keypoints(), kp_total);
  EXPECT_EQ(v.num_keypoints_with_depth(), with_depth);
  for (uint32_t p = 0; p < v.num_points(); ++p) EXPECT_EQ(v.point(p), map_.points[p]);
  // The stored forest is the built one, searchable in place.
  ASSERT_EQ(v.index().num_nodes, map_.index.nodes.size());
  EXPECT_EQ(0, std::memcmp(v.index().permutation, map_.index.permutation.data(),
                           map_.index.permutation.size() * 4));
  KdSearcher searcher(v.index());
  std::vector<Neighbour> nn;
  searcher.Search(v.descriptors() + 5 * 32, {1, 1000}, &nn);
  ASSERT_FALSE(nn.empty());
  EXPECT_EQ(nn[0].distance2, 0);
}

TEST_F(MapFileTest, EveryStoredPointReprojectsToItsKeypoints) {
  AlignedBytes a(bytes_);
  MapView v;
  ASSERT_TRUE(MapView::Open(a.data(), a.size, &v).ok());
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < v.num_images(); ++i) {
    ASSERT_TRUE(v.DecodeKeypoints(i, &kps).ok());
    const Pose pose = v.image_pose(i);
    const Camera c = v.image_camera(i);
    for (const DbKeypoint& k : kps) {
      if (k.point_id == kNoPoint) continue;
      const Eigen::Vector3d xc = pose.Transform(v.point(k.point_id).cast<double>());
      EXPECT_NEAR(c.fx * xc.x() / xc.z() + c.cx, k.x, 0.07);
      EXPECT_NEAR(c.fy * xc.y() / xc.z() + c.cy, k.y, 0.07);
      EXPECT_NEAR(xc.z(), k.depth, 2e-3 * xc.z());
    }
  }
}

TEST_F(MapFileTest, TruncationAtAnyLengthIsReported) {
  for (size_t n = 0; n < bytes_.size(); n += (n < 64 ? 1 : 97)) {
    std::vector<uint8_t> cut(bytes_.begin(), bytes_.begin() + long(n));
    const Status st = OpenBytes(cut);
    EXPECT_EQ(st.code, vloc::StatusCode::kMapTruncated) << "length " << n << ": " << st.message;
  }
}

// Found by fuzz_map_blocks (tests/fuzz/corpus/fuzz_map_blocks/crash-codec-nan):
// a NaN in the descriptor codec, with checksums that match, made every query
// descriptor NaN, and its conversion to int8 undefined behaviour.
TEST_F(MapFileTest, NonFiniteDescriptorCodecIsCorrupt) {
  for (int which = 0; which < 2; ++which) {
    MapData m = map_;
    (which == 0 ? m.codec.mean[5] : m.codec.basis[7]) = std::numeric_limits<float>::quiet_NaN();
    const Status st = OpenBytes(SerializeMap(m));
    EXPECT_EQ(st.code, vloc::StatusCode::kMapCorrupt) << st.message;
    EXPECT_NE(st.message.find("codec"), std::string::npos) << st.message;
  }
}

TEST_F(MapFileTest, WrongIdentifier) {
  std::vector<uint8_t> b = bytes_;
  b[3] ^= 0x20;
  const Status st = OpenBytes(b);
  EXPECT_EQ(st.code, vloc::StatusCode::kMapBadIdentifier);
  EXPECT_NE(st.message.find("vloc-map build"), std::string::npos);
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.resize(4096, 0);
  EXPECT_EQ(OpenBytes(png).code, vloc::StatusCode::kMapBadIdentifier);
}

TEST_F(MapFileTest, FutureAndPastSchemaVersions) {
  for (uint32_t version : {kSchemaVersion + 1, 1000u, 0u}) {
    std::vector<uint8_t> b = bytes_;
    std::memcpy(b.data() + offsetof(MapHeader, schema_version), &version, 4);
    const Status st = OpenBytes(b);
    EXPECT_EQ(st.code, vloc::StatusCode::kMapUnsupportedVersion) << version;
    EXPECT_NE(st.message.find(version > kSchemaVersion ? "upgrade" : "rebuild"), std::string::npos)
        << st.message;
  }
}

// Every way the library uses an open map's large sections, as a localisation
// does: the image table, each image's keypoints (its block, descriptors and
// points), and a search for every stored descriptor, which descends every
// tree to that descriptor's leaf and so reads every node, every permutation
// entry and every descriptor. The first failure, or Ok.
Status UseEverything(const MapView& v, const MapData& original) {
  Status st = v.CheckImages();
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; st.ok() && i < v.num_images(); ++i) st = v.DecodeKeypoints(i, &kps);
  if (!st.ok() || !v.has_index()) return st;
  KdSearcher searcher(v.index());
  std::vector<Neighbour> nn;
  for (const MapImageData& im : original.images) {
    for (size_t k = 0; k < im.keypoints.size(); ++k) {
      if (!searcher.Search(im.descriptors.data() + k * v.descriptor_dim(), {1, 64}, &nn)) {
        return searcher.failure();
      }
    }
  }
  return Status::Ok();
}

TEST_F(MapFileTest, BitFlipInEachSectionNamesTheSection) {
  AlignedBytes a(bytes_);
  const fb::Map* root = fb::GetMap(a.data() + kMapHeaderSize);
  const std::vector<SectionRange> sections = EnumerateSections(root);
  ASSERT_GE(sections.size(), 10u);  // images .. index permutation
  int lazy = 0;
  for (const SectionRange& s : sections) {
    if (s.bytes == 0) continue;
    const size_t offset = size_t(s.data - a.data()) + s.bytes / 2;
    std::vector<uint8_t> b = bytes_;
    b[offset] ^= 0x10;
    AlignedBytes ab(b);
    MapView v;
    Status st = MapView::Open(ab.data(), ab.size, &v);
    const std::string name = SectionName(s.section);
    if (st.ok()) {
      // A section checked by blocks: open leaves it, its first use and verify
      // catch it, naming the section and the block.
      ++lazy;
      st = UseEverything(v, map_);
      EXPECT_EQ(st.code, vloc::StatusCode::kMapChecksum) << name << ": " << st.message;
      EXPECT_NE(st.message.find("'" + name + "' block"), std::string::npos) << st.message;
      st = v.VerifyAll();
    }
    EXPECT_EQ(st.code, vloc::StatusCode::kMapChecksum) << name << ": " << st.message;
    EXPECT_NE(st.message.find("'" + name + "'"), std::string::npos) << st.message;
  }
  EXPECT_EQ(lazy, 7);  // images, names, descriptors, keypoint blocks, points, nodes, permutation
}

TEST_F(MapFileTest, StructSectionsSpanTheirWholeVector) {
  // FlatBuffers types a vector of structs as Vector<const S*>: a section is
  // count * sizeof(S) bytes, on 32-bit targets as on 64-bit ones, or a map
  // written on one fails its section checksums on the other.
  AlignedBytes a(bytes_);
  const fb::Map* root = fb::GetMap(a.data() + kMapHeaderSize);
  int checked = 0;
  for (const SectionRange& s : EnumerateSections(root)) {
    size_t expect = 0;
    switch (fb::Section(s.section)) {
      case fb::Section::Images: expect = root->images()->size() * sizeof(fb::ImageRecord); break;
      case fb::Section::Points: expect = root->points()->size() * sizeof(fb::Point3); break;
      case fb::Section::IndexNodes: expect = root->index()->nodes()->size() * sizeof(fb::KdNode); break;
      default: continue;
    }
    EXPECT_EQ(s.bytes, expect) << SectionName(s.section);
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST_F(MapFileTest, EverySingleBitFlipAnywhereIsCaught) {
  // No byte of the file is unchecked: header, tables, counts and small
  // sections at open; the large sections' blocks, and the table of their
  // hashes, before their first use. verify catches every flip.
  // The one exception: a blocked section's whole-section checksum, in the
  // checksum table, which only verify reads, so no use can meet its flip.
  AlignedBytes a(bytes_);
  const fb::Map* root = fb::GetMap(a.data() + kMapHeaderSize);
  const size_t sums_begin = size_t(reinterpret_cast<const uint8_t*>(root->checksums()->Data()) - a.data());
  const size_t sums_end = sums_begin + root->checksums()->size() * sizeof(fb::SectionChecksum);
  std::mt19937 rng(3);
  size_t by_code[16] = {};
  size_t at_open = 0, at_use = 0, by_verify = 0;
  for (size_t i = 0; i < bytes_.size(); ++i) {
    std::vector<uint8_t> b = bytes_;
    b[i] ^= uint8_t(1u << (rng() % 8));
    AlignedBytes ab(b);
    MapView v;
    Status st = MapView::Open(ab.data(), ab.size, &v);
    if (st.ok()) {
      const Status verified = v.VerifyAll();
      ASSERT_FALSE(verified.ok()) << "verify missed a flip at byte " << i;
      st = UseEverything(v, map_);
      if (st.ok()) {
        ASSERT_TRUE(i >= sums_begin && i < sums_end) << "a flip at byte " << i << " went unnoticed";
        st = verified;
        ++by_verify;
      } else {
        ++at_use;
      }
    } else {
      ++at_open;
    }
    ASSERT_FALSE(st.message.empty());
    by_code[size_t(st.code)]++;
  }
  EXPECT_GT(by_code[VLOC_ERROR_MAP_CHECKSUM], 0u);
  EXPECT_GT(at_open, 0u);
  EXPECT_GT(at_use, 0u);
  std::printf("single-bit flips over %zu bytes: caught at open %zu, at first use %zu, by verify "
              "alone %zu; checksum %zu, corrupt %zu, identifier %zu, version %zu, truncated %zu\n",
              bytes_.size(), at_open, at_use, by_verify, by_code[VLOC_ERROR_MAP_CHECKSUM],
              by_code[VLOC_ERROR_MAP_CORRUPT], by_code[VLOC_ERROR_MAP_BAD_IDENTIFIER],
              by_code[VLOC_ERROR_MAP_UNSUPPORTED_VERSION], by_code[VLOC_ERROR_MAP_TRUNCATED]);
}

TEST(MapFile, EveryBitFlipInACalibratedMapIsCaught) {
  // The confidence model's tables are covered by the Meta checksum (or fail
  // their consistency checks first).
  MapData m = MakeSyntheticMap(2, 10, 8, false, 9);
  m.confidence.retrieval.weights.assign(kRetrievalFeatures, 0.5);
  m.confidence.pose.weights.assign(kPoseFeatures, -0.25);
  m.confidence.log_error.weights.assign(kPoseFeatures, 0.125);
  m.confidence.threshold = 0.7;
  const std::vector<uint8_t> bytes = SerializeMap(m);
  {
    AlignedBytes a(bytes);
    MapView v;
    ASSERT_TRUE(MapView::Open(a.data(), a.size, &v).ok());
    ASSERT_TRUE(v.calibrated());
    EXPECT_EQ(v.SectionSizes().back().first, "confidence");
    EXPECT_EQ(v.SectionSizes().back().second, 4u * (kRetrievalFeatures + 2 * kPoseFeatures));
  }
  std::mt19937 rng(5);
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<uint8_t> b = bytes;
    b[i] ^= uint8_t(1u << (rng() % 8));
    AlignedBytes ab(b);
    MapView v;
    Status st = MapView::Open(ab.data(), ab.size, &v);
    if (st.ok()) st = UseEverything(v, m);
    if (st.ok()) st = v.VerifyAll();  // a blocked section's whole checksum (see above)
    ASSERT_FALSE(st.ok()) << "a flip at byte " << i << " went unnoticed";
  }
}

TEST(MapFile, ASchema4MapStillOpensCheckedInFull) {
  // The previous writer's file (tests/unit/data/README.md): it opens, with
  // every section checked at open and no blocks left to first use, and reads
  // back what today's schema-5 file of the same map reads back.
  std::FILE* f = std::fopen(VLOC_UNIT_DATA_DIR "/schema4_synthetic.vloc", "rb");
  ASSERT_NE(f, nullptr);
  std::vector<uint8_t> old_bytes(1 << 16);
  old_bytes.resize(std::fread(old_bytes.data(), 1, old_bytes.size(), f));
  std::fclose(f);
  ASSERT_EQ(old_bytes.size(), 10968u);
  MapData m = MakeSyntheticMap(3, 20, 16, true, 1);
  m.created_unix_s = 1700000000;
  AlignedBytes a4(old_bytes), a5(SerializeMap(m));
  MapView v4, v5;
  Status st = MapView::Open(a4.data(), a4.size, &v4);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_TRUE(MapView::Open(a5.data(), a5.size, &v5).ok());
  EXPECT_EQ(v4.schema_version(), 4u);
  EXPECT_EQ(v5.schema_version(), kSchemaVersion);
  EXPECT_EQ(v4.blocks(), nullptr);
  EXPECT_NE(v5.blocks(), nullptr);
  EXPECT_TRUE(v4.VerifyAll().ok());
  ASSERT_EQ(v4.num_images(), v5.num_images());
  ASSERT_EQ(v4.num_keypoints(), v5.num_keypoints());
  EXPECT_EQ(std::memcmp(v4.descriptors(), v5.descriptors(), size_t(v4.num_keypoints()) * v4.descriptor_dim()), 0);
  for (uint32_t i = 0; i < v4.num_images(); ++i) {
    std::vector<DbKeypoint> k4, k5;
    ASSERT_TRUE(v4.DecodeKeypoints(i, &k4).ok());
    ASSERT_TRUE(v5.DecodeKeypoints(i, &k5).ok());
    ASSERT_EQ(k4.size(), k5.size());
    for (size_t k = 0; k < k4.size(); ++k) {
      EXPECT_EQ(k4[k].x, k5[k].x);
      EXPECT_EQ(k4[k].point_id, k5[k].point_id);
    }
    EXPECT_EQ(v4.image_name(i), v5.image_name(i));
  }
  // Schema 4 checks every section at open: a flip in its descriptors fails there.
  const fb::Map* root = fb::GetMap(a4.data() + kMapHeaderSize);
  const size_t at = size_t(reinterpret_cast<const uint8_t*>(root->descriptors()->Data()) - a4.data()) +
                    root->descriptors()->size() / 2;
  std::vector<uint8_t> flipped = old_bytes;
  flipped[at] ^= 0x10;
  st = OpenBytes(flipped);
  EXPECT_EQ(st.code, StatusCode::kMapChecksum) << st.message;
  EXPECT_NE(st.message.find("'descriptors'"), std::string::npos) << st.message;
}

TEST(MapFile, SerialisingByConsumingGivesTheSameBytesAndEmptiesTheMap) {
  // vloc-map build serialises its map by consuming it (SerializeMapFile), so
  // that the map and its file are not both held whole.
  for (const bool with_index : {false, true}) {
    MapData m = MakeSyntheticMap(4, 30, 16, with_index, 3);
    m.created_unix_s = 1700000000;
    m.building_directions = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1)};
    m.building_weights = {2.0, 1.0};
    MapWriteStats s1, s2;
    const std::vector<uint8_t> expected = SerializeMap(m, &s1);
    const MapBytes file = SerializeMapFile(std::move(m), &s2);
    ASSERT_EQ(file.size, expected.size());
    EXPECT_EQ(std::memcmp(file.data.get(), expected.data(), file.size), 0) << with_index;
    EXPECT_EQ(s2.file_bytes, s1.file_bytes);
    EXPECT_EQ(s2.index_bytes, s1.index_bytes);
    EXPECT_TRUE(m.images.empty());  // NOLINT(bugprone-use-after-move): emptied on purpose
    EXPECT_TRUE(m.points.empty());
    EXPECT_EQ(m.index.num_trees, 0u);
  }
  // A map it cannot store is refused before anything is freed.
  MapData bad = MakeSyntheticMap(2, 10, 16, false, 3);
  bad.images[1].descriptors.pop_back();
  const size_t kept = bad.images[0].keypoints.size();
  EXPECT_THROW(SerializeMapFile(std::move(bad)), Error);
  EXPECT_EQ(bad.images[0].keypoints.size(), kept);  // NOLINT(bugprone-use-after-move)
}

TEST(MapOpenBuffer, RandomBytesNeverCrash) {
  std::mt19937_64 rng(11);
  const std::vector<uint8_t> valid = SerializeMap(MakeSyntheticMap(3, 20, 16, true, 1));
  for (int trial = 0; trial < 3000; ++trial) {
    const size_t n = rng() % 4096;
    std::vector<uint64_t> storage(n / 8 + 1);
    uint8_t* p = reinterpret_cast<uint8_t*>(storage.data());
    for (size_t i = 0; i < n; ++i) p[i] = uint8_t(rng());
    // Half the trials keep a valid header so the verifier and checksums are reached.
    if (trial % 2 && n >= kMapHeaderSize) std::memcpy(p, valid.data(), kMapHeaderSize);
    vloc_map* map = reinterpret_cast<vloc_map*>(1);
    char msg[256];
    const vloc_status st = vloc_map_open_buffer(p, n, &map, msg, sizeof(msg));
    ASSERT_NE(st, VLOC_OK);
    EXPECT_EQ(map, nullptr);
    EXPECT_GT(std::strlen(msg), 0u);
  }
}

TEST(MapOpenBuffer, NullAndMisalignedArguments) {
  vloc_map* map = nullptr;
  char msg[128];
  EXPECT_EQ(vloc_map_open_buffer(nullptr, 10, &map, msg, sizeof(msg)), VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vloc_map_open_buffer(msg, 10, nullptr, msg, sizeof(msg)), VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vloc_map_open(nullptr, &map, msg, sizeof(msg)), VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(map, nullptr);
  EXPECT_EQ(vloc_map_open("/nonexistent/x.vloc", &map, msg, sizeof(msg)), VLOC_ERROR_IO);
  EXPECT_NE(std::string(msg).find("/nonexistent/x.vloc"), std::string::npos);
  const std::vector<uint8_t> valid = SerializeMap(MakeSyntheticMap(3, 20, 16, true, 1));
  std::vector<uint64_t> storage(valid.size() / 8 + 2);
  uint8_t* odd = reinterpret_cast<uint8_t*>(storage.data()) + 1;
  std::memcpy(odd, valid.data(), valid.size());
  EXPECT_EQ(vloc_map_open_buffer(odd, valid.size(), &map, msg, sizeof(msg)),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(msg).find("aligned"), std::string::npos);
  std::memcpy(storage.data(), valid.data(), valid.size());
  ASSERT_EQ(vloc_map_open_buffer(storage.data(), valid.size(), &map, msg, sizeof(msg)), VLOC_OK);
  vloc_map_info info;
  info.struct_size = sizeof(info);
  ASSERT_EQ(vloc_map_get_info(map, &info), VLOC_OK);
  EXPECT_EQ(info.num_images, 3u);
  EXPECT_EQ(info.schema_version, kSchemaVersion);
  EXPECT_STREQ(vloc_map_image_name(map, 1), "images/synthetic_1.png");
  EXPECT_EQ(vloc_map_image_name(map, 3), nullptr);
  info.struct_size = 4;
  EXPECT_EQ(vloc_map_get_info(map, &info), VLOC_ERROR_INVALID_ARGUMENT);
  vloc_map_close(map);
  vloc_map_close(nullptr);
}

TEST(MapWriter, AtomicWriteLeavesNoTemporaryAndRefusesBadDirectories) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("vloc_map_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const MapData m = MakeSyntheticMap(4, 30, 32, true, 5);
  const std::string path = (dir / "a.vloc").string();
  ASSERT_TRUE(WriteMap(m, path).ok());
  // Overwrite in place: the old file stays valid until the rename.
  ASSERT_TRUE(WriteMap(m, path).ok());
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) { (void)e; ++files; }
  EXPECT_EQ(files, 1u);
  vloc_map* map = nullptr;
  char msg[256];
  EXPECT_EQ(vloc_map_open(path.c_str(), &map, msg, sizeof(msg)), VLOC_OK) << msg;
  vloc_map_close(map);
  const Status st = WriteMap(m, (dir / "missing" / "b.vloc").string());
  EXPECT_EQ(st.code, vloc::StatusCode::kIo);
  EXPECT_FALSE(fs::exists(dir / "missing"));
  fs::remove_all(dir);
}

TEST(MapWriter, RefusesKeypointsOutOfRange) {
  MapData m = MakeSyntheticMap(2, 10, 16, false, 2);
  m.images[0].keypoints[0].x = 5000;
  EXPECT_THROW(SerializeMap(m), Error);
  m = MakeSyntheticMap(2, 10, 16, false, 2);
  m.images[0].keypoints[0].point_id = 100000;
  EXPECT_THROW(SerializeMap(m), Error);
}

TEST(StatusStrings, AreStaticAndDistinct) {
  std::set<std::string> seen;
  for (int s = VLOC_OK; s <= VLOC_ERROR_INTERNAL; ++s) {
    const char* t = vloc_status_str(vloc_status(s));
    ASSERT_NE(t, nullptr);
    EXPECT_TRUE(seen.insert(t).second) << t;
  }
  EXPECT_STREQ(vloc_status_str(vloc_status(999)), "unknown status");
  EXPECT_EQ(vloc_version_number(), VLOC_VERSION_NUMBER);
}

}  // namespace
}  // namespace vloc
