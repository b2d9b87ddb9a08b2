// Builds a map from posed images, after Liang et al., IPIN 2013, section II: SIFT per image,
// pairs of overlapping images chosen from the known poses, ratio-test matching,
// epipolar filtering, multi-view midpoint triangulation (eq. 1, extended to every
// view of a track), and sparse depth per keypoint. Then the descriptor codec and
// the retrieval kd-forest.
#ifndef VLOC_MAPPING_MAP_BUILDER_H_
#define VLOC_MAPPING_MAP_BUILDER_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "features/sift.h"
#include "index/kd_forest.h"
#include "map/map_data.h"
#include "mapping/kapture.h"
#include "mapping/look_alikes.h"

namespace vloc {

constexpr uint32_t kKeepAllKeypoints = UINT32_MAX;

// The kd-trees of a map's retrieval forest (vloc-map build --trees).
constexpr uint32_t kDefaultMapTrees = 2;
inline KdForestBuildOptions DefaultMapIndexOptions() {
  KdForestBuildOptions o;
  o.num_trees = kDefaultMapTrees;
  return o;
}

// The range of MapBuildOptions::contrast_threshold.
constexpr double kMinMapContrastThreshold = 0.001;
constexpr double kMaxMapContrastThreshold = 0.5;
inline bool MapContrastThresholdOk(double t) {
  return t >= kMinMapContrastThreshold && t <= kMaxMapContrastThreshold;  // false for NaN
}

struct MapBuildOptions {
  uint32_t max_image_size = 1600;  // longer side of the working image (COLMAP's default)
  uint32_t max_features = 2000;
  // SIFT's contrast threshold for the map's images (SiftOptions' convention),
  // in [kMinMapContrastThreshold, kMaxMapContrastThreshold]. Lower finds more
  // keypoints on faint texture (plain walls, shutters, floor coverings), and so
  // more 3D points where a query that sees mostly such a surface needs them:
  // on vloc-sim's hard frames 0.005 localised 34/40 against the default's 30
  // (README, "Maps of plain surfaces"). The default stays, because on the
  // shared datasets 0.01 made virtual-gallery's median four times worse and
  // cost strecha-castle a query. The map records it, and vloc-map update
  // extracts its new images with the map's.
  double contrast_threshold = 0.04;
  // Query and map descriptors must come from the same extractor: the map
  // records it and the localiser follows (vloc-map build --sift).
  SiftImpl sift_impl = SiftImpl::kVloc;
  uint32_t threads = 0;            // 0: all cores
  bool quiet = false;
  uint32_t descriptor_dim = 32;
  // Keypoints without a 3D point kept per image, strongest first (SIFT's
  // order); the rest are left out of the map (issue 12's size lever: they only
  // vote in retrieval). kKeepAllKeypoints: every keypoint, whatever the
  // borrowers and the budget. The default, none, no borrowers and the index's
  // two trees (kDefaultMapTrees) were chosen by tests/bench/map_levers.sh and
  // tests/bench/holdout.sh (README, "Map size"): under 40 KB per image on the
  // shared datasets and the generated mall, with their recall and medians kept.
  uint32_t keep_untracked = 0;
  // Also keep every keypoint without depth within the query's borrowing radius
  // of one with depth (localize/correspondences.h): a match on it borrows that
  // depth and becomes a 2D-3D correspondence. Off by default: on the shared
  // datasets they cost a third to half of the map for no accuracy that a
  // hold-out of their mapping images can measure.
  bool keep_borrowers = false;
  // Keypoints per image, at most, once those without a 3D point are counted:
  // every keypoint with a point stays, and the borrowers and keep_untracked's
  // fill what is left of the budget, strongest first. kKeepAllKeypoints (the
  // default): no budget.
  uint32_t keypoint_budget = kKeepAllKeypoints;
  // Pairs: each image is matched with up to this many others, nearest first, whose
  // optical axes are within max_pair_angle_deg of its own.
  uint32_t pair_neighbours = 10;
  double max_pair_angle_deg = 75.0;
  double ratio = 0.8;               // Lowe's ratio test
  double epipolar_px = 2.0;         // Sampson distance to the exact F, working pixels
  double max_reprojection_px = 1.5; // per observation, working pixels
  double min_triangulation_angle_deg = 1.5;
  // Peak resident memory to stay under, MB (0: no limit; vloc-map build's
  // default is kDefaultMaxMemoryMb). Past a quarter of it the raw descriptors
  // go to a scratch file in `scratch_dir` (the output's folder), extraction
  // threads are cut to what fits, and a map too big for it is refused after
  // extraction with what it would need.
  uint32_t max_memory_mb = 0;
  std::string scratch_dir;
  // Descriptor bytes kept in memory before the spill (0: a quarter of
  // max_memory_mb, or all without a limit); for tests and tuning.
  uint64_t descriptor_memory_bytes = 0;
  bool gravity_known = false;
  Eigen::Vector3d gravity_world = Eigen::Vector3d(0, 1, 0);
  KdForestBuildOptions index = DefaultMapIndexOptions();
  // Find the map's look-alike places (mapping/look_alikes.h) after the index:
  // vloc-map build --no-look-alikes leaves them out.
  bool look_alikes = true;
  LookAlikeOptions look_alike;
};

// vloc-map build's default --max-memory-mb: half this machine's memory.
uint32_t DefaultMaxMemoryMb();
// What a build needs besides the images in flight (the estimate behind
// --max-memory-mb's refusals), measured on the 1,000-image generated mall
// (609,931 keypoints, 2,000 features at 640x480, 32-D codes, four trees):
//  * a base for the program and OpenCV (64 MB resident before any work);
//  * per keypoint, after extraction: its position, track, map entry
//    (keypoint, code, index) and the file it becomes, 120 B above the base at
//    the highest stage (the index) with the raw descriptors spilled: 130;
//  * the calibration: the map's file (68 B per keypoint: 75) and, per thread, a
//    Localizer's own buffers (30 MB, bench_memory) and the mapping image it
//    localises (48 MB); the threads are cut to what fits;
//  * not the raw descriptors (128 B per keypoint): SiftStore keeps them within
//    a quarter of the limit and spills the rest to a scratch file.
constexpr size_t kBuildBaseBytes = size_t(64) << 20;
constexpr size_t kBuildBytesPerKeypoint = 130;
constexpr size_t kFileBytesPerKeypoint = 75;
constexpr size_t kCalibrationThreadBytes = size_t(48) << 20;
// The most a build of `keypoints` keypoints needs after extraction, with one
// calibration thread.
inline uint64_t BuildMemoryNeed(uint64_t keypoints) {
  const uint64_t build = keypoints * kBuildBytesPerKeypoint;
  const uint64_t calibration = kCalibrationThreadBytes + keypoints * kFileBytesPerKeypoint;
  return kBuildBaseBytes + (build > calibration ? build : calibration);
}
// The calibration threads (at most `threads`, at least one) that fit under
// `max_memory_mb` (0: no limit) beside the base and a map file of `file_bytes`.
unsigned CalibrationThreadsFor(uint32_t max_memory_mb, uint64_t file_bytes, unsigned threads);
// Memory of one extraction or calibration thread on a width x height image:
// its decoding (and the calibration's altered copies) and the SIFT pyramid of
// the working image, measured at about 64 bytes per working pixel.
size_t PerThreadBuildBytes(uint32_t width, uint32_t height, uint32_t max_image_size);

struct MapBuildReport;
// Ends a build stage: under a limit (`limited`) hands freed memory back, then
// records the stage's peak and resident size in `report` and restarts the
// high-water mark, so that each stage's peak is its own. vloc-map build ends
// its serialisation and calibration stages with it too.
void EndBuildStage(bool limited, const char* stage, MapBuildReport* report);

struct MapBuildReport {
  uint32_t images = 0;
  uint64_t keypoints = 0;           // in the map
  uint64_t keypoints_left_out = 0;  // extracted, without a point, past keep_untracked
  uint32_t pairs = 0;
  uint64_t matches_ratio = 0;     // after the ratio test and cross-check
  uint64_t matches_epipolar = 0;  // after the epipolar filter
  uint64_t tracks = 0;
  uint64_t points = 0;
  uint64_t keypoints_with_depth = 0;
  uint32_t building_directions = 0;  // dominant horizontal directions found (gravity known)
  bool building_manhattan = false;
  LookAlikeReport look_alikes;
  double extract_s = 0, match_s = 0, triangulate_s = 0, index_s = 0, total_s = 0;
  // Per stage: its peak and what stays resident at its end (KB; the peak is
  // the process's so far where /proc/self/clear_refs cannot reset it).
  struct StageMemory {
    const char* stage;
    size_t peak_kb, resident_kb;
  };
  std::vector<StageMemory> memory;
  bool spilled = false;
  uint32_t threads = 0;  // worker threads used (--max-memory-mb may cut them)
  uint64_t scratch_reads = 0, descriptor_bytes = 0;
};

Status BuildMap(const ImageDataset& dataset, const MapBuildOptions& options, MapData* map,
                MapBuildReport* report);

// vloc-map update: the map `base` with the images `keep` (indices into
// base.images, in the order they stay) and the posed images of `added`, built
// as BuildMap would build their union, without re-reading, re-extracting or
// re-matching a kept image:
//  * the added images are extracted as the base was (its working size,
//    feature count and SIFT; `options`' own are ignored) and coded with its codec;
//  * pairs are chosen over the union as BuildMap chooses them, and only those
//    with an added image are matched: added with added on RootSIFT, added with
//    kept on the stored codes (the kept images' raw SIFT is not in the map);
//  * the kept images' tracks (their shared point ids) are joined by the new
//    matches and every track is triangulated again, so a point seen only by
//    removed images goes, and one seen again gains its new views;
//  * the kd-forest is rebuilt over every code; the building directions, the
//    confidence model and the header's settings are the base's.
// `report` counts the union; report->pairs counts the pairs matched.
Status UpdateMap(const MapData& base, const std::vector<uint32_t>& keep, const ImageDataset& added,
                 const MapBuildOptions& options, MapData* map, MapBuildReport* report);

}  // namespace vloc

#endif  // VLOC_MAPPING_MAP_BUILDER_H_
