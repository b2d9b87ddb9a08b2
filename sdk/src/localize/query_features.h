// Stage 1: the query's SIFT features, undistorted, in working pixels, with
// their codes in the map's descriptor space.
#ifndef VLOC_LOCALIZE_QUERY_FEATURES_H_
#define VLOC_LOCALIZE_QUERY_FEATURES_H_

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/image.h"
#include "common/status.h"
#include "features/sift.h"
#include "geometry/absolute_pose.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

// Extraction that adapts to frames with little to hold on to (blurred, dark,
// mostly a blank wall): when the default contrast threshold leaves fewer than
// trigger_ratio * max_features features, SIFT runs again at the threshold
// times `step`, and again, at most `max_redetections` times and never below
// `floor`; the last run, which has the most features, is kept. Each run is
// one SiftOptions call, so the cost of a poor frame is bounded by
// 1 + max_redetections extractions and a normal frame pays nothing.
//
// The defaults were measured (issue 10, section 3) with vloc's SIFT at the
// 960 px working size: the shared datasets' queries give 303 features and
// more at 0.04 (fox, 1500 asked for), the sim mall's 686 and more, so a
// trigger at 0.15 x 1500 = 225 leaves them alone with a third to spare; the
// dark hard frames give 0 to 60 and the mostly-blank ones 100 to 450. On
// vloc-sim's hard frames (seeds 3, 5, 7) trigger ratios 0.1, 0.15 and 0.2,
// steps 0.35 and 0.5 and floors 0.005 and 0.01 localised 73 to 76 of 120
// within (0.25 m, 2 deg); 0.04 -> 0.02 -> 0.01 is among the best and costs
// at most two more extractions.
struct AdaptiveContrast {
  double trigger_ratio = 0.15;
  double step = 0.5;
  double floor = 0.01;
  uint32_t max_redetections = 2;
};

struct QueryFeatures {
  double scale = 1;                          // working pixels per original pixel
  std::vector<cv::Point2f> original_px;      // as passed (distorted), for overlays
  std::vector<Eigen::Vector2d> work_px;      // undistorted, working pixels
  std::vector<float> angle_deg;              // SIFT orientation
  std::vector<int8_t> codes;                 // size() x map descriptor_dim
  Camera K;                                // intrinsics in working pixels
  double contrast_threshold = 0;           // of the run kept (SiftOptions convention)
  uint32_t extractions = 0;                // SIFT runs: 1, or more when it adapted
  size_t size() const { return work_px.size(); }
};

// Extracts from the grey query image `*gray`, which it releases as soon as the
// working image is made: the full-size grey frame (2 MB at 1080p when it was
// converted from colour) is not alive while the SIFT pyramid is, the query's
// memory peak (bench_memory). The features equal ExtractSift's on `*gray` at
// the contrast threshold reported. `sift.contrast_threshold` is where
// extraction starts; `adapt` (nullptr: never) says when and how far it may go
// lower, each run on the same working image.
void ExtractQueryFeatures(cv::Mat* gray, const Camera& camera, const MapView& map,
                          const SiftOptions& sift, const AdaptiveContrast* adapt,
                          QueryFeatures* out);

// ExtractQueryFeatures in its two halves, for a query localised in several
// maps (MultiLocalizer): the map-independent extraction, which leaves
// out->codes empty and the SIFT descriptors (one float row per feature) in
// *descriptors, then the codes in one map's descriptor space.
void ExtractQueryKeypoints(cv::Mat* gray, const Camera& camera, const SiftOptions& sift,
                           const AdaptiveContrast* adapt, QueryFeatures* out,
                           cv::Mat* descriptors);
void EncodeQueryCodes(const cv::Mat& descriptors, const MapView& map, QueryFeatures* out);

// The SIFT options a localizer extracts a query with: the global path's
// working size and feature count, or the prior path's (`for_prior`), with
// the map's extractor `impl` and the localizer's `scratch`.
SiftOptions QuerySiftOptions(const LocalizerOptions& o, bool for_prior, SiftImpl impl,
                             SiftScratch* scratch);

// What a localizer runs first on a query: `image` to grey, then
// ExtractQueryKeypoints with the adaptive contrast. Accumulates into *result
// its convert and extract times, extractions, and sets num_features and
// contrast_threshold. `stage(user, name)` (when not nullptr) is called after
// "convert" and after "extract". A pixel buffer that does not convert is
// kInvalidArgument.
Status ExtractQuery(const ImageView& image, const Camera& camera, const SiftOptions& sift,
                    QueryFeatures* out, cv::Mat* descriptors, LocalizeResult* result,
                    void (*stage)(void* user, const char* name) = nullptr,
                    void* stage_user = nullptr);

// Appends keypoints found in the working image (working pixels, as SIFT
// returns them at scale 1) to `out`: original pixels, undistorted working
// pixels and orientations; sets out->scale (`s`) and out->K.
void AppendWorkingKeypoints(const std::vector<cv::KeyPoint>& keypoints, double s,
                            const Camera& camera, QueryFeatures* out);

// The query seen from an oblique camera, for a query that found no answer
// (LocalizerOptions::oblique_retry). A wall or shop front seen at a grazing
// angle from a corridor is foreshortened across the image, and SIFT matches
// it poorly to the mapping cameras that faced it; ASIFT (Morel and Yu, SIAM
// J. Imaging Sciences, 2009) simulates the views such a camera would see by
// squashing the image along one direction. This is ASIFT's first tilt,
// 1/sqrt(2) (a view 45 degrees more oblique), along the world's vertical in
// the image (`axis`), which undoes part of the foreshortening of the walls on
// both sides at once.
//
// Measured on the generated malls (issue 12 part 3, issue 13 part 3) as a
// retry of the refused queries: tilts 0.4, 0.5, 0.6 and 0.71 all added
// answers; 0.71 the most, with none wrong; two tilts (0.71 and 0.5) added a
// wrong place with confidence over 0.5 on a look-alike mall; at 0.5,
// max_features or half of it for the tilted view gave the same answers.
constexpr double kTilt = 0.70710678118654752;
enum class TiltAxis { kRows, kColumns };  // squash the image's height, or its width

// The world's vertical in the image: the rows, unless gravity says the camera
// is on its side (no gravity: the rows).
inline TiltAxis TiltAxisFor(const GravityReading* gravity) {
  if (gravity == nullptr) return TiltAxis::kRows;
  return std::abs(gravity->v[0]) > std::abs(gravity->v[1]) ? TiltAxis::kColumns : TiltAxis::kRows;
}

// Extracts features of `image` squashed by kTilt along `axis`, at the working
// size of `sift` and the contrast threshold `q` was extracted at, with half of
// sift.max_features, and appends them to `q` (keypoints mapped back to the
// unsquashed image, codes in `map`'s space). Adds to result->num_features,
// extractions and extract_ms. A pixel buffer that does not convert is
// kInvalidArgument.
//
// ExtractTiltedKeypoints is its map-independent half, for a query localised
// in several maps (MultiLocalizer): it appends the keypoints to `q` and
// leaves their SIFT descriptors (one float row each) in *descriptors, for
// EncodeQueryCodes per map.
Status ExtractTiltedKeypoints(const ImageView& image, const Camera& camera,
                              const SiftOptions& sift, TiltAxis axis, QueryFeatures* q,
                              cv::Mat* descriptors, LocalizeResult* result);
Status AppendTiltedFeatures(const ImageView& image, const Camera& camera, const SiftOptions& sift,
                            TiltAxis axis, const MapView& map, QueryFeatures* q,
                            LocalizeResult* result);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_QUERY_FEATURES_H_
