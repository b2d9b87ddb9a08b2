// Look-alike links (mapping/look_alikes.h): found at build from the map's own
// 3D points, stored in the map, and checked when it opens.
#include "mapping/look_alikes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "map/map_format.h"
#include "map/map_reader.h"
#include "mapping/kd_forest_builder.h"
#include "mapping/map_writer.h"
#include "support/synthetic_map.h"

namespace vloc {
namespace {

constexpr uint32_t kRing = 24, kA = 3, kB = 15;  // kB = kA + kRing / 2: opposite

// The synthetic ring (cameras at radius 1 looking out at a cylinder wall),
// with what camera kA sees repeated opposite, in front of cameras kB and
// kB + 1: the same points turned 180 degrees about the vertical, with the
// same descriptors. The copy of X is turn * X.
MapData RingWithACopy(Eigen::Matrix3d* turn) {
  MapData data = MakeSyntheticMap(kRing, 150, 32, /*with_index=*/false, 5);
  const uint32_t dim = data.descriptor_dim;
  *turn = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const MapImageData a = data.images[kA];
  for (uint32_t k = 0; k < a.keypoints.size(); ++k) {
    if (a.keypoints[k].point_id == kNoPoint) continue;
    const uint32_t copy = uint32_t(data.points.size());
    data.points.push_back((*turn * data.points[a.keypoints[k].point_id].cast<double>()).cast<float>());
    for (uint32_t c = 0; c < 2; ++c) {
      MapImageData& im = data.images[kB + c];
      const Eigen::Vector3d xc = im.pose.Transform(data.points[copy].cast<double>());
      const Eigen::Vector2d px(500 * xc.x() / xc.z() + 319.5, 500 * xc.y() / xc.z() + 239.5);
      if (xc.z() < 0.5 || px.x() < 0 || px.y() < 0 || px.x() > 639 || px.y() > 479) continue;
      DbKeypoint kp = a.keypoints[k];
      kp.x = float(px.x());
      kp.y = float(px.y());
      kp.depth = float(xc.z());
      kp.point_id = copy;
      im.keypoints.push_back(kp);
      im.descriptors.insert(im.descriptors.end(), a.descriptors.begin() + long(k * dim),
                            a.descriptors.begin() + long((k + 1) * dim));
    }
  }
  return data;
}

std::vector<int8_t> AllCodes(const MapData& m) {
  std::vector<int8_t> all;
  for (const MapImageData& im : m.images) all.insert(all.end(), im.descriptors.begin(), im.descriptors.end());
  return all;
}

TEST(LookAlikes, TheCopyOfACameraViewIsLinkedWithTheTransformThatMakesIt) {
  Eigen::Matrix3d turn;
  MapData data = RingWithACopy(&turn);
  const std::vector<int8_t> all = AllCodes(data);
  const DescriptorSet codes{all.data(), all.size() / data.descriptor_dim, data.descriptor_dim};
  KdForestBuildOptions fo;
  fo.num_trees = 2;
  data.index = BuildKdForest(codes, fo);
  LookAlikeReport rep;
  const std::vector<LookAlikeLink> links =
      FindLookAlikes(data, codes, LookAlikeOptions(), /*threads=*/1, /*quiet=*/true, &rep);
  EXPECT_EQ(rep.links, links.size());
  bool a_to_b = false, b_to_a = false;
  for (size_t i = 0; i < links.size(); ++i) {
    const LookAlikeLink& l = links[i];
    if (i > 0) {  // sorted by image, then copy
      EXPECT_TRUE(links[i - 1].from < l.from || (links[i - 1].from == l.from && links[i - 1].to < l.to));
    }
    // Only the cameras that see the repeated points link (kA's neighbours
    // see some of them), and only to the other side of the ring.
    const bool near_a = l.from + 3 >= kA && l.from <= kA + 3;
    const bool near_b = l.from + 3 >= kB && l.from <= kB + 4;
    EXPECT_TRUE(near_a || near_b) << "link from image " << l.from;
    const Eigen::Matrix3d expected = near_a ? turn : Eigen::Matrix3d(turn.transpose());
    EXPECT_LT((l.transform.R - expected).norm(), 1e-3) << l.from << " -> " << l.to;
    EXPECT_LT(l.transform.t.norm(), 1e-3);
    EXPECT_GE(l.inliers, LookAlikeOptions().min_inliers);
    a_to_b |= l.from == kA && (l.to == kB || l.to == kB + 1);
    b_to_a |= (l.from == kB || l.from == kB + 1) && l.to + 1 >= kA && l.to <= kA + 1;
  }
  EXPECT_TRUE(a_to_b);
  EXPECT_TRUE(b_to_a);
  // One link per copy's place: kA's copy is one place.
  uint32_t from_a = 0;
  for (const LookAlikeLink& l : links) from_a += l.from == kA;
  EXPECT_EQ(from_a, 1u);

  // Without the map's gravity a copy's rotation could be anything: none.
  MapData no_gravity = data;
  no_gravity.gravity_known = false;
  EXPECT_TRUE(FindLookAlikes(no_gravity, codes, LookAlikeOptions(), 1, true).empty());

  // Stored, read back the same, and kept by a rewrite.
  data.look_alikes = links;
  const std::vector<uint8_t> bytes = SerializeMap(data);
  MapView map;
  ASSERT_TRUE(MapView::Open(bytes.data(), bytes.size(), &map).ok());
  EXPECT_EQ(map.num_look_alikes(), links.size());
  std::vector<LookAlikeLink> got;
  map.LookAlikesOf(kA, &got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_LT((got[0].transform.R - turn).norm(), 1e-3);  // stored as floats
  map.LookAlikesOf(kA + 6, &got);  // a plain part of the ring
  EXPECT_TRUE(got.empty());
  MapData again;
  ASSERT_TRUE(LoadMapData(map, &again).ok());
  ASSERT_EQ(again.look_alikes.size(), links.size());
  for (size_t i = 0; i < links.size(); ++i) {
    EXPECT_EQ(again.look_alikes[i].from, links[i].from);
    EXPECT_EQ(again.look_alikes[i].to, links[i].to);
  }
}

TEST(LookAlikes, AMapWithoutRepeatsHasNone) {
  MapData data = MakeSyntheticMap(kRing, 150, 32, /*with_index=*/true, 5);
  const std::vector<int8_t> all = AllCodes(data);
  const DescriptorSet codes{all.data(), all.size() / data.descriptor_dim, data.descriptor_dim};
  EXPECT_TRUE(FindLookAlikes(data, codes, LookAlikeOptions(), 1, true).empty());
  // Nor without an index.
  data.index = KdForestData();
  EXPECT_TRUE(FindLookAlikes(data, codes, LookAlikeOptions(), 1, true).empty());
}

// A map file is untrusted: a link naming a missing image, out of order, or
// with no rotation is refused at open with what is wrong.
TEST(LookAlikes, ABadLinkInTheFileIsRefusedAtOpen) {
  MapData data = MakeSyntheticMap(8, 60, 32, /*with_index=*/true, 3);
  LookAlikeLink l;
  l.from = 1;
  l.to = 5;
  l.inliers = 0x5EC0DE42u;  // to find the struct in the bytes
  data.look_alikes = {l};
  l.from = 2;
  l.inliers = 0x5EC0DE43u;
  data.look_alikes.push_back(l);
  const std::vector<uint8_t> good = SerializeMap(data);
  const auto find = [&](const std::vector<uint8_t>& b, uint32_t marker) {
    for (size_t i = kMapHeaderSize; i + 4 <= b.size(); ++i) {
      uint32_t v;
      std::memcpy(&v, &b[i], 4);
      if (v == marker) return i;
    }
    return size_t(0);
  };
  const size_t first = find(good, 0x5EC0DE42u), second = find(good, 0x5EC0DE43u);
  ASSERT_GT(first, 8u);
  ASSERT_GT(second, 8u);
  const auto open = [](std::vector<uint8_t> b) {
    MapView v;
    return MapView::Open(b.data(), b.size(), &v);
  };
  ASSERT_TRUE(open(good).ok());
  const auto patched = [&](size_t at, uint32_t value) {
    std::vector<uint8_t> b = good;
    std::memcpy(&b[at], &value, 4);
    return b;
  };
  // LookAlike is {from, to, inliers, qw, ...}: `to` is 4 bytes before inliers.
  Status st = open(patched(first - 4, 9999));
  EXPECT_EQ(st.code, StatusCode::kMapCorrupt);
  EXPECT_NE(st.message.find("look-alike link 0 names a missing image"), std::string::npos) << st.message;
  st = open(patched(second - 8, 0));  // from 0 after 1: out of order
  EXPECT_EQ(st.code, StatusCode::kMapCorrupt);
  EXPECT_NE(st.message.find("out of order"), std::string::npos) << st.message;
  float nan = std::nanf("");
  uint32_t bits;
  std::memcpy(&bits, &nan, 4);
  st = open(patched(first + 4, bits));  // qw
  EXPECT_EQ(st.code, StatusCode::kMapCorrupt);
  EXPECT_NE(st.message.find("not a rotation"), std::string::npos) << st.message;
}

}  // namespace
}  // namespace vloc
