// Warm-up at localizer creation (issue 10, section 4). The first query of a
// process cost about 5 to 6 times the median one (bench_first_query on
// virtual-gallery, one thread): its SIFT call page-faulted the pyramid into
// memory that had never held it (9,100 faults for vloc's buffers, 34 MB then, at
// 960 px; 14,800 for OpenCV's 54 MB at 640 px), and OpenCV's filters, USAC and
// zstd initialised on first use. What the first query still faults in (about
// 600 pages at 1080p) is the full-size grey frame and the resize copies: the
// warm-up cannot know the frame size.
// Localizer::WarmUp runs a synthetic query, and the stages a synthetic query
// may not reach, so those costs fall on vloc_localizer_create. vloc's SIFT
// keeps its pyramid in the localizer's scratch, so one run sizes and faults
// it for good. OpenCV's SIFT (maps built with it) allocates its pyramid anew
// each call, and glibc serves a process's first large blocks with mmap and
// returns them at free: only a second run leaves the whole pyramid's worth in
// the heap (one run left the first query 1,000 faults, 4 MB, to make), so
// such maps get two.
//
// Nothing here changes a result: a query's stages keep no state across calls
// (RANSAC seeds come from the options), and the keypoint cache only saves
// decoding. What stays is what a first query would have left: the allocator's
// grown heap (glibc keeps it), OpenCV's thread pool, initialised code.
#ifndef VLOC_LOCALIZE_WARM_UP_H_
#define VLOC_LOCALIZE_WARM_UP_H_

#include <opencv2/core.hpp>

#include <cstdint>

#include "common/camera.h"
#include "common/image.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

// A grey 16:9 frame whose longer side is `longer_side`: smoothed noise (fixed
// seed), so SIFT finds keypoints at every octave and describes them. 16:9,
// the aspect of video and of the 1080p frames (and, turned, of
// portrait ones): a 4:3 frame's first query still grows the heap by a third.
// 4:3 would cover both but keep a third more heap for 16:9 streams.
cv::Mat WarmUpFrame(uint32_t longer_side);

// The synthetic query a warm-up localises: WarmUpFrame at the working size
// (at most 1024 px: above that, the first query grows the heap for the rest
// itself), a camera with a 90-degree field of view, and the gravity of an
// upright camera, so every solver option passes the input checks. `image`
// borrows `frame`.
struct WarmUpQuery {
  cv::Mat frame;
  ImageView image;
  Camera camera;
  GravityReading down;
};
void MakeWarmUpQuery(uint32_t max_image_size, WarmUpQuery* out);

// How many synthetic queries a map's extractor needs (two for OpenCV's, see above).
int WarmUpRuns(const MapView& map);

// The fundamental-matrix RANSAC of verification on an exact synthetic two-view
// set: initialises OpenCV's USAC, which a synthetic query rarely reaches.
void WarmUpVerification();

// Decodes the first database image's keypoint block into a scratch vector (the
// localizer's cache is not touched): initialises the decompressor.
void WarmUpKeypointDecoding(const MapView& map);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_WARM_UP_H_
