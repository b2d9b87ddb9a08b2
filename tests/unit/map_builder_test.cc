// The map builder's bounded memory (vloc-map build --max-memory-mb): the
// descriptors' scratch file gives back every block as it was put, within a
// bounded cache, and a build that spills them builds the same map as one that
// does not; a limit too small is refused with what the build needs.
#include "mapping/map_builder.h"
#include "mapping/sift_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "localize/correspondences.h"  // BorrowRadius
#include "map/map_format.h"
#include "mapping/kapture.h"
#include "mapping/map_writer.h"
#include "map/map_reader.h"
#include "map/vloc_map_generated.h"
#include "support/test_util.h"
#include "util/memory.h"

namespace {

namespace fs = std::filesystem;
using vloc::SiftStore;
using vloc::testing_util::TempDir;

std::vector<uint8_t> RandomBlock(std::mt19937& rng, size_t n) {
  std::vector<uint8_t> b(n * 128);
  for (uint8_t& v : b) v = uint8_t(rng());
  return b;
}

TEST(SiftStore, SpillsPastItsBudgetAndReadsEveryBlockBack) {
  TempDir tmp;
  std::mt19937 rng(3);
  std::vector<std::vector<uint8_t>> blocks;
  for (int i = 0; i < 40; ++i) blocks.push_back(RandomBlock(rng, 50 + rng() % 200));
  SiftStore store(blocks.size(), /*ram=*/100000, /*cache=*/200000, tmp.str());
  for (size_t i = 0; i < blocks.size(); ++i) {
    store.Put(uint32_t(i), blocks[i]);
    if (i == 0) EXPECT_FALSE(store.spilled());
  }
  EXPECT_TRUE(store.spilled());
  // The scratch file is unlinked at once: nothing is left in the folder.
  EXPECT_TRUE(fs::is_empty(tmp.str()));
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < blocks.size(); ++i) {
      const SiftStore::Block b = store.Get(uint32_t(i));
      ASSERT_EQ(*b, blocks[i]) << "block " << i;
    }
  }
  // 40 blocks of ~19 KB through a 200 KB cache: the second pass reads again.
  EXPECT_EQ(store.reads(), 2 * blocks.size());
  // Neighbours in order hit the cache.
  const uint64_t before = store.reads();
  for (int k = 0; k < 5; ++k) store.Get(39), store.Get(38);
  EXPECT_EQ(store.reads(), before);
  store.Drop(39);
  store.Get(39);
  EXPECT_EQ(store.reads(), before + 1);
}

TEST(SiftStore, KeepsEverythingInMemoryWithinItsBudget) {
  std::mt19937 rng(4);
  SiftStore store(3, SIZE_MAX, 0, "/nonexistent");
  const std::vector<uint8_t> a = RandomBlock(rng, 10);
  store.Put(2, a);
  EXPECT_FALSE(store.spilled());
  EXPECT_EQ(*store.Get(2), a);
  EXPECT_TRUE(store.Get(0)->empty());
  store.Drop(2);
  EXPECT_TRUE(store.Get(2)->empty());
}

TEST(SiftStore, AnUnwritableScratchFolderIsAnError) {
  SiftStore store(2, 1, 1, "/nonexistent/folder");
  try {
    store.Put(0, std::vector<uint8_t>(128, 1));
    FAIL() << "no error";
  } catch (const vloc::Error& e) {
    EXPECT_EQ(e.code(), vloc::StatusCode::kIo);
    EXPECT_NE(std::string(e.what()).find("scratch file"), std::string::npos) << e.what();
  }
}

const std::string kVg = VLOC_DATASETS_DIR "/virtual-gallery/mapping";

// The virtual gallery built small (800 px, 1,000 features), so that a test can
// build it several times.
vloc::MapBuildOptions SmallVgBuild() {
  vloc::MapBuildOptions opt;
  opt.max_image_size = 800;
  opt.max_features = 1000;
  opt.quiet = true;
  return opt;
}

TEST(BuildMapMemory, SpilledDescriptorsBuildTheSameMap) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  vloc::MapBuildOptions opt = SmallVgBuild();
  vloc::MapData ref, spilled;
  vloc::MapBuildReport ref_rep, rep;
  ASSERT_TRUE(vloc::BuildMap(ds, opt, &ref, &ref_rep).ok());
  EXPECT_FALSE(ref_rep.spilled);
  TempDir tmp;
  opt.max_memory_mb = 4096;
  opt.descriptor_memory_bytes = 1;  // every block to the scratch file
  opt.scratch_dir = tmp.str();
  const vloc::Status st = vloc::BuildMap(ds, opt, &spilled, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_TRUE(rep.spilled);
  EXPECT_GE(rep.scratch_reads, ds.images.size());
  EXPECT_EQ(rep.descriptor_bytes, (ref_rep.keypoints + ref_rep.keypoints_left_out) * 128);  // all extracted
  ASSERT_EQ(spilled.images.size(), ref.images.size());
  for (size_t i = 0; i < ref.images.size(); ++i) {
    EXPECT_EQ(spilled.images[i].descriptors, ref.images[i].descriptors) << i;
    ASSERT_EQ(spilled.images[i].keypoints.size(), ref.images[i].keypoints.size());
    for (size_t k = 0; k < ref.images[i].keypoints.size(); ++k) {
      ASSERT_EQ(spilled.images[i].keypoints[k].point_id, ref.images[i].keypoints[k].point_id);
    }
  }
  EXPECT_EQ(spilled.points, ref.points);
  EXPECT_EQ(spilled.index.permutation, ref.index.permutation);
  EXPECT_EQ(spilled.codec.basis, ref.codec.basis);
  EXPECT_EQ(rep.points, ref_rep.points);
  // Each stage reported its memory.
  ASSERT_GE(rep.memory.size(), 4u);
  for (const auto& m : rep.memory) EXPECT_GT(m.resident_kb, 0u) << m.stage;
}

TEST(BuildMapKeep, UntrackedKeypointsLeftOutAreExactlyTheWeakestWithoutAPoint) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  vloc::MapBuildOptions opt = SmallVgBuild();
  opt.keep_untracked = vloc::kKeepAllKeypoints;
  vloc::MapData all;
  vloc::MapBuildReport all_rep;
  ASSERT_TRUE(vloc::BuildMap(ds, opt, &all, &all_rep).ok());
  EXPECT_EQ(all_rep.keypoints_left_out, 0u);
  // (keep_untracked, borrowers, keypoint budget). Budget 0 keeps only the
  // keypoints with a point; the last budget leaves some room on about half the
  // images (the median image's keypoints with a point, plus 20).
  std::vector<uint32_t> with_points;
  for (const auto& img : all.images) {
    with_points.push_back(uint32_t(std::count_if(img.keypoints.begin(), img.keypoints.end(),
                                                 [](const vloc::DbKeypoint& k) { return k.point_id != vloc::kNoPoint; })));
  }
  std::nth_element(with_points.begin(), with_points.begin() + long(with_points.size() / 2), with_points.end());
  const uint32_t some_room = with_points[with_points.size() / 2] + 20;
  const std::tuple<uint32_t, bool, uint32_t> settings[] = {
      {0u, false, vloc::kKeepAllKeypoints}, {25u, false, vloc::kKeepAllKeypoints},
      {0u, true, vloc::kKeepAllKeypoints},  {25u, true, vloc::kKeepAllKeypoints},
      {25u, true, 0u},                      {25u, true, some_room}};
  bool budget_bound = false;
  for (const auto& [keep, borrowers, budget] : settings) {
    SCOPED_TRACE("keep " + std::to_string(keep) + (borrowers ? " with borrowers" : "") + ", budget " +
                 std::to_string(budget));
    opt.keep_untracked = keep;
    opt.keep_borrowers = borrowers;
    opt.keypoint_budget = budget;
    vloc::MapData m;
    vloc::MapBuildReport rep;
    ASSERT_TRUE(vloc::BuildMap(ds, opt, &m, &rep).ok());
    // The same points, and per image exactly the full map's keypoints with a
    // point, with borrowers those without one within the query's borrowing
    // radius of one with depth, plus the first `keep` of the others, in order,
    // with their codes.
    EXPECT_EQ(m.points, all.points);
    EXPECT_EQ(rep.keypoints + rep.keypoints_left_out, all_rep.keypoints);
    EXPECT_GT(rep.keypoints_left_out, 0u);
    ASSERT_EQ(m.images.size(), all.images.size());
    const uint32_t dim = opt.descriptor_dim;
    uint64_t total = 0;
    for (size_t i = 0; i < all.images.size(); ++i) {
      const auto& a = all.images[i];
      const auto& b = m.images[i];
      const double r = vloc::BorrowRadius(a.camera);
      auto near_depth = [&](const vloc::DbKeypoint& k) {
        for (const vloc::DbKeypoint& o : a.keypoints) {
          const double dx = o.x - k.x, dy = o.y - k.y;  // as the builder computes it
          if (o.has_depth() && dx * dx + dy * dy < r * r) return true;
        }
        return false;
      };
      // Every keypoint with a point; the others while the budget lasts.
      uint32_t with_point = 0;
      for (const vloc::DbKeypoint& y : a.keypoints) with_point += y.point_id != vloc::kNoPoint;
      uint32_t room = budget > with_point ? budget - with_point : 0;
      std::vector<size_t> want;
      uint32_t untracked = 0;
      for (size_t k = 0; k < a.keypoints.size(); ++k) {
        const vloc::DbKeypoint& y = a.keypoints[k];
        if (y.point_id != vloc::kNoPoint) {
          want.push_back(k);
        } else if ((borrowers && near_depth(y)) || untracked++ < keep) {
          if (room > 0) {
            --room;
            want.push_back(k);
          } else {
            budget_bound = true;
          }
        }
      }
      if (budget == 0) EXPECT_EQ(b.keypoints.size(), with_point) << i;
      ASSERT_EQ(b.keypoints.size(), want.size()) << i;
      ASSERT_EQ(b.descriptors.size(), want.size() * dim) << i;
      for (size_t j = 0; j < want.size(); ++j) {
        const vloc::DbKeypoint &x = b.keypoints[j], &y = a.keypoints[want[j]];
        ASSERT_EQ(x.x, y.x);
        ASSERT_EQ(x.point_id, y.point_id);
        ASSERT_EQ(x.depth, y.depth);
        // The codec is fitted on every keypoint extracted, so codes agree too.
        ASSERT_TRUE(std::equal(b.descriptors.begin() + long(j * dim), b.descriptors.begin() + long((j + 1) * dim),
                               a.descriptors.begin() + long(want[j] * dim)))
            << "image " << i << " keypoint " << j;
      }
      total += b.keypoints.size();
    }
    EXPECT_EQ(total, rep.keypoints);
    EXPECT_EQ(m.index.permutation.size(), size_t(opt.index.num_trees) * rep.keypoints);
  }
  EXPECT_TRUE(budget_bound);  // the budgets left keypoints out that the rest kept
}

TEST(BuildMapMemory, ALimitTooSmallIsRefusedWithWhatItNeeds) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset ds;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &ds).ok());
  vloc::MapBuildOptions opt;
  opt.quiet = true;
  opt.max_memory_mb = 64;
  vloc::MapData m;
  vloc::Status st = vloc::BuildMap(ds, opt, &m, nullptr);
  EXPECT_EQ(st.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("--max-memory-mb 64 is too small"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("lower --max-image-size"), std::string::npos) << st.message;
}

TEST(BuildMapMemory, CalibrationThreadsFitBesideTheFile) {
  const uint64_t file = uint64_t(41) << 20;  // the 1,000-image mall's map
  EXPECT_EQ(vloc::CalibrationThreadsFor(0, file, 2), 2u);    // no limit
  EXPECT_EQ(vloc::CalibrationThreadsFor(300, file, 2), 2u);  // (300 - 64 - 41) / 48 = 4
  EXPECT_EQ(vloc::CalibrationThreadsFor(300, file, 8), 4u);
  EXPECT_EQ(vloc::CalibrationThreadsFor(200, file, 2), 1u);  // 95 / 48 = 1
  EXPECT_EQ(vloc::CalibrationThreadsFor(100, file, 2), 1u);  // nothing fits: still one
  EXPECT_EQ(vloc::CalibrationThreadsFor(300, file, 0), 1u);
}

// Every point is seen by two images or more, and every point id a keypoint
// holds names a point whose depth it carries.
void ExpectConsistentTracks(const vloc::MapData& m) {
  std::vector<uint32_t> views(m.points.size(), 0);
  for (const vloc::MapImageData& im : m.images) {
    ASSERT_EQ(im.descriptors.size(), im.keypoints.size() * m.descriptor_dim) << im.name;
    for (const vloc::DbKeypoint& k : im.keypoints) {
      if (k.point_id == vloc::kNoPoint) {
        EXPECT_FALSE(k.has_depth());
        continue;
      }
      ASSERT_LT(k.point_id, m.points.size()) << im.name;
      ++views[k.point_id];
      const Eigen::Vector3d X = m.points[k.point_id].cast<double>();
      EXPECT_NEAR(k.depth, im.pose.Transform(X).z(), 1e-3 * (1 + k.depth)) << im.name;
    }
  }
  for (size_t p = 0; p < views.size(); ++p) ASSERT_GE(views[p], 2u) << "point " << p;
}

// The virtual gallery's 12 mapping images, its first 8 and its last 4.
void SplitVg(vloc::ImageDataset* all, vloc::ImageDataset* first, vloc::ImageDataset* rest) {
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, all).ok());
  ASSERT_EQ(all->images.size(), 12u);
  first->images.assign(all->images.begin(), all->images.begin() + 8);
  rest->images.assign(all->images.begin() + 8, all->images.end());
}

// vloc-map update: the virtual gallery's first 8 images, then its last 4 added.
TEST(UpdateMap, AddedImagesJoinTheKeptImagesTracksAndTheKeptImagesStayAsStored) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset all, first, rest;
  ASSERT_NO_FATAL_FAILURE(SplitVg(&all, &first, &rest));
  // Every keypoint kept, so that the added images' keypoints do not depend on
  // their tracks and compare with a fresh build's.
  vloc::MapBuildOptions opt = SmallVgBuild();
  opt.keep_untracked = vloc::kKeepAllKeypoints;
  vloc::MapData base, fresh, updated;
  vloc::MapBuildReport base_rep, fresh_rep, rep;
  ASSERT_TRUE(vloc::BuildMap(first, opt, &base, &base_rep).ok());
  ASSERT_TRUE(vloc::BuildMap(all, opt, &fresh, &fresh_rep).ok());
  std::vector<uint32_t> keep(8);
  std::iota(keep.begin(), keep.end(), 0u);
  vloc::MapBuildOptions other = opt;
  other.max_features = 300;  // ignored: the base's extraction settings win
  const vloc::Status st = vloc::UpdateMap(base, keep, rest, other, &updated, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(updated.images.size(), 12u);
  EXPECT_EQ(updated.max_features, base.max_features);
  EXPECT_EQ(updated.codec.basis, base.codec.basis);
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(updated.images[i].name, all.images[i].name);
    // Kept images: their keypoints and codes as stored; added ones: extracted
    // as a fresh build extracts them.
    const vloc::MapImageData& want = i < 8 ? base.images[i] : fresh.images[i];
    ASSERT_EQ(updated.images[i].keypoints.size(), want.keypoints.size()) << i;
    if (i < 8) EXPECT_EQ(updated.images[i].descriptors, want.descriptors) << i;
    for (size_t k = 0; k < want.keypoints.size(); ++k) {
      ASSERT_EQ(updated.images[i].keypoints[k].x, want.keypoints[k].x) << i;
    }
  }
  ExpectConsistentTracks(updated);
  // Only pairs with an added image were matched, and the added images were
  // tied in: they have depth, and some of the kept images' points gained views.
  EXPECT_LT(rep.pairs, fresh_rep.pairs);
  EXPECT_GT(rep.pairs, 0u);
  uint64_t added_depth = 0;
  for (size_t i = 8; i < 12; ++i) {
    for (const vloc::DbKeypoint& k : updated.images[i].keypoints) added_depth += k.has_depth();
  }
  EXPECT_GT(added_depth, 100u);
  EXPECT_GT(rep.points, base_rep.points);
  EXPECT_EQ(updated.index.permutation.size(), size_t(base.index.num_trees) * rep.keypoints);
}

TEST(UpdateMap, RemovedImagesTakeThePointsOnlyTheySawAndBadInputIsRefused) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset all, one;
  ASSERT_TRUE(vloc::ReadKapture(kVg, true, &all).ok());
  vloc::MapData base, updated;
  vloc::MapBuildReport base_rep, rep;
  ASSERT_TRUE(vloc::BuildMap(all, SmallVgBuild(), &base, &base_rep).ok());
  // Images 0 to 5 leave; image 0 comes back (a replacement).
  std::vector<uint32_t> keep;
  for (uint32_t i = 6; i < 12; ++i) keep.push_back(i);
  one.images.push_back(all.images[0]);
  const vloc::Status st = vloc::UpdateMap(base, keep, one, SmallVgBuild(), &updated, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(updated.images.size(), 7u);
  EXPECT_EQ(updated.images[0].name, all.images[6].name);
  EXPECT_EQ(updated.images[6].name, all.images[0].name);
  ExpectConsistentTracks(updated);
  EXPECT_LT(rep.points, base_rep.points);

  vloc::MapData out;
  EXPECT_EQ(vloc::UpdateMap(base, keep, vloc::ImageDataset(), SmallVgBuild(), &out, nullptr).code,
            vloc::StatusCode::kInvalidArgument);
  const std::vector<uint32_t> twice = {1, 1}, outside = {12};
  EXPECT_EQ(vloc::UpdateMap(base, twice, one, SmallVgBuild(), &out, nullptr).code,
            vloc::StatusCode::kInvalidArgument);
  EXPECT_EQ(vloc::UpdateMap(base, outside, one, SmallVgBuild(), &out, nullptr).code,
            vloc::StatusCode::kInvalidArgument);
}

// vloc-map build --contrast-threshold: a lower threshold finds more keypoints
// on faint texture, the file records it (a default map's bytes do not hold
// the field), vloc-map update extracts with the map's threshold whatever it
// is given, and a threshold outside the range is refused, from the options or
// from a damaged file.
TEST(BuildMapContrast, ALowerThresholdFindsMoreAndTheMapRecordsIt) {
  if (!fs::exists(kVg)) GTEST_SKIP() << "dataset folder " << kVg << " not found; skipping";
  vloc::ImageDataset all, first, rest;
  ASSERT_NO_FATAL_FAILURE(SplitVg(&all, &first, &rest));
  vloc::MapBuildOptions plain = SmallVgBuild(), faint = SmallVgBuild();
  plain.keep_untracked = faint.keep_untracked = vloc::kKeepAllKeypoints;
  faint.contrast_threshold = 0.01;
  vloc::MapData a, b;
  vloc::MapBuildReport ra, rb;
  ASSERT_TRUE(vloc::BuildMap(all, plain, &a, &ra).ok());
  ASSERT_TRUE(vloc::BuildMap(all, faint, &b, &rb).ok());
  EXPECT_GT(rb.keypoints, ra.keypoints + ra.keypoints / 10);
  EXPECT_EQ(a.contrast_threshold, 0.04);
  EXPECT_EQ(b.contrast_threshold, 0.01);
  // Through the file: the faint map reads back its threshold; the default
  // map's file is byte for byte what it was before the field existed (a
  // default is not written), so it reads 0.04.
  for (const vloc::MapData* m : {&a, &b}) {
    const std::vector<uint8_t> bytes = vloc::SerializeMap(*m);
    vloc::MapView view;
    ASSERT_TRUE(vloc::MapView::Open(bytes.data(), bytes.size(), &view).ok());
    vloc::MapData back;
    ASSERT_TRUE(vloc::LoadMapData(view, &back).ok());
    EXPECT_EQ(back.contrast_threshold, m->contrast_threshold);
    EXPECT_EQ(view.sift_contrast_threshold(), m->contrast_threshold);
    // Written only when it is not the default.
    const auto* info = reinterpret_cast<const flatbuffers::Table*>(view.root()->info());
    EXPECT_EQ(info->CheckField(vloc::fb::CreationInfo::VT_CONTRAST_THRESHOLD), m == &b);
  }
  // An update extracts the new images at the base's threshold.
  vloc::MapData base, updated;
  ASSERT_TRUE(vloc::BuildMap(first, faint, &base, nullptr).ok());
  std::vector<uint32_t> keep(8);
  std::iota(keep.begin(), keep.end(), 0u);
  const vloc::Status st = vloc::UpdateMap(base, keep, rest, plain, &updated, nullptr);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(updated.contrast_threshold, 0.01);
  for (size_t i = 8; i < 12; ++i) {
    EXPECT_EQ(updated.images[i].keypoints.size(), b.images[i].keypoints.size()) << i;
  }
  // Out of range: refused before any image is read, with the option's name.
  for (double bad : {0.0, -0.04, 0.6, double(NAN)}) {
    vloc::MapBuildOptions o = plain;
    o.contrast_threshold = bad;
    vloc::MapData out;
    const vloc::Status s = vloc::BuildMap(all, o, &out, nullptr);
    EXPECT_EQ(s.code, vloc::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message.find("--contrast-threshold"), std::string::npos) << s.message;
  }
  base.contrast_threshold = NAN;  // as a damaged file would give it
  vloc::MapData out;
  const vloc::Status s = vloc::UpdateMap(base, keep, rest, plain, &out, nullptr);
  EXPECT_EQ(s.code, vloc::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message.find("rebuild the map"), std::string::npos) << s.message;
}

TEST(ProcessMemory, ReadsResidentAndPeak) {
  // Resident first: it may grow between the two reads (it did under ASan), and
  // the high-water mark read after it is at least what it was then.
  const size_t rss = vloc::ResidentKb();
  EXPECT_GT(rss, 0u);
  EXPECT_GE(vloc::PeakResidentKb(), rss);
}

}  // namespace
