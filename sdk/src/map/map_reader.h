// A verified, read-only view of a .vloc map held in memory (usually mmap'ed).
// Nothing is copied: accessors point into the buffer.
#ifndef VLOC_MAP_MAP_READER_H_
#define VLOC_MAP_MAP_READER_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/block_checks.h"
#include "common/pose.h"
#include "common/status.h"
#include "features/descriptor_codec.h"
#include "index/kd_forest.h"
#include "map/keypoint_block.h"
#include "map/map_data.h"

namespace vloc {
namespace fb {
struct Map;
struct ImageRecord;
struct ConfidenceModel;
}  // namespace fb

class MapView {
 public:
  // Checks, in this order: identifier, schema version, header checksum, size,
  // alignment, FlatBuffers verifier, required sections and their consistency,
  // then the section checksums. Each fault gets its own status and a message.
  //
  // Schema 5 (kSchemaVersion) opens in constant time: the large sections (the
  // image table, names, descriptors, keypoint blocks, points, the kd-forest's
  // nodes and permutation) are checked by blocks when first used, so open
  // reads a few pages whatever the map's size. Schema 4 checks every byte here.
  static Status Open(const uint8_t* data, size_t size, MapView* out);
  // Whether Open on these bytes reads only a few scattered pages (a schema-5
  // header), so that a mapped file is best read without readahead during it;
  // false for schema 4, which reads every byte, or anything else.
  static bool OpenReadsFewPages(const uint8_t* data, size_t size);

  // The image table (once per open map; O(images), 128 bytes each): its blocks,
  // then every record's ranges, pose and camera. Every image accessor runs it
  // and, until it passes, answers as for an image without keypoints; call it
  // first to get the error. A Localizer's creation does.
  Status CheckImages() const;
  // Bytes [offset, offset + n) of a blocked region, checked (kMapChecksum or
  // kMapCorrupt naming the block); Ok on a schema-4 map.
  Status CheckRange(BlockRegion r, uint64_t offset, uint64_t n) const;
  // Everything: the image table, every block, every section's own checksum.
  // What vloc-map verify and LoadMapData run.
  Status VerifyAll() const;
  // The blocks' state (null on a schema-4 map, all checked at open).
  const BlockChecks* blocks() const;

  const fb::Map* root() const { return root_; }
  uint32_t schema_version() const { return schema_version_; }
  size_t size_bytes() const { return size_; }

  uint32_t num_images() const { return num_images_; }
  std::string_view image_name(uint32_t i) const;
  Pose image_pose(uint32_t i) const;
  Camera image_camera(uint32_t i) const;
  uint32_t image_keypoint_begin(uint32_t i) const;
  uint32_t image_keypoint_count(uint32_t i) const;
  uint32_t image_num_with_depth(uint32_t i) const;
  // Image owning global keypoint `g` (binary search over keypoint_begin).
  uint32_t image_of_keypoint(uint32_t g) const;
  // Decompresses image i's keypoints (with depth and 3D point ids), after
  // checking its block, its descriptors and the points its keypoints refer to.
  Status DecodeKeypoints(uint32_t i, std::vector<DbKeypoint>* out) const;

  uint32_t num_keypoints() const { return num_keypoints_; }
  uint32_t num_keypoints_with_depth() const;
  uint32_t descriptor_dim() const { return descriptor_dim_; }
  // In place, unchecked: a caller checks what it reads (DecodeKeypoints checks
  // an image's rows; the index's search checks each row it compares).
  const int8_t* descriptors() const { return descriptors_; }
  DescriptorSet descriptor_set() const { return {descriptors_, num_keypoints_, descriptor_dim_}; }
  DescriptorCodecView codec() const { return codec_; }

  uint32_t num_points() const { return num_points_; }
  Eigen::Vector3f point(uint32_t i) const;

  bool has_index() const { return !index_.empty(); }
  const KdForestView& index() const { return index_; }

  // The calibrated confidence model (checked at Open); empty when the map is
  // not calibrated.
  bool calibrated() const;
  ConfidenceModel confidence_model() const;

  // The building's dominant horizontal directions (see the schema); false when
  // the map has none.
  bool building_directions(std::vector<Eigen::Vector3d>* directions, std::vector<double>* weights,
                           bool* manhattan) const;

  // The look-alike links from image `from` (see the schema; checked at
  // Open), appended to `out` (cleared first). None on a map built without.
  void LookAlikesOf(uint32_t from, std::vector<LookAlikeLink>* out) const;
  uint32_t num_look_alikes() const;
  LookAlikeLink look_alike(uint32_t k) const;  // k < num_look_alikes(), in file order

  bool gravity_known() const;
  // The SIFT that built the map (SiftImpl in features/sift.h), checked at open.
  uint8_t feature_extractor() const;
  // How the map's images were extracted (vloc-map build's --max-image-size,
  // --max-features and --contrast-threshold), as vloc-map update repeats it.
  uint32_t sift_max_image_size() const;
  uint32_t sift_max_features() const;
  double sift_contrast_threshold() const;
  Eigen::Vector3d gravity_world() const;
  Eigen::Vector3d bounds_min() const;
  Eigen::Vector3d bounds_max() const;

  // Bytes per section, for inspect: (name, bytes).
  std::vector<std::pair<std::string, uint64_t>> SectionSizes() const;

 private:
  struct Lazy;
  bool ImagesOk() const;
  std::shared_ptr<Lazy> lazy_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  const fb::Map* root_ = nullptr;
  uint32_t schema_version_ = 0;
  uint32_t num_images_ = 0, num_keypoints_ = 0, descriptor_dim_ = 0, num_points_ = 0;
  const fb::ImageRecord* images_ = nullptr;
  const int8_t* descriptors_ = nullptr;
  DescriptorCodecView codec_;
  KdForestView index_;
};

// Everything in `map` as an owning MapData (decodes every keypoint block), for
// tools that rewrite a map, e.g. to add a calibrated confidence model.
Status LoadMapData(const MapView& map, MapData* out);

// The map's ConfidenceModel table as a model, or kMapCorrupt saying what is
// wrong: a sub-model missing, or ConfidenceModel::Problem(). Open runs it.
Status ReadConfidenceModel(const fb::ConfidenceModel& table, ConfidenceModel* out);

// Section names as messages and inspect print them.
const char* SectionName(uint8_t section);

}  // namespace vloc

#endif  // VLOC_MAP_MAP_READER_H_
