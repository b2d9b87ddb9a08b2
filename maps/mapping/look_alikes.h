// Look-alike links: where the map shows the same thing at two places (issue
// 13, part 3). Chain stores repeat their fronts, signs and window displays; a
// query that sees one can verify against every copy, and retrieval, which
// keeps two nearest neighbours per query feature, may surface none of the
// true copy's images. The map knows its own copies, so the build finds them
// once: each database image's 3D points are matched by descriptor across the
// map (a wide k-nearest-neighbour search of the kd-forest), the matches to
// points at another place (more than `separation` camera spacings from both
// the image and the point) are grouped by the image they land in, and a rigid
// 3D transform is fitted to each group by RANSAC (Umeyama's least squares on
// three pairs, refit on the inliers). A group with `min_inliers` consistent
// pairs spread over a surface, and a rotation about the vertical, is a link
// from the image to the copy's image, with the transform that takes a point
// to its copy. Each image keeps its best link per copy's place, `max_links`
// of them. Only maps whose gravity is known get links: a copy of a store
// front stands upright as the original does, and without the vertical a
// rotation could be anything, an object's own symmetry included (the shared
// fox dataset, mapped around a statue without gravity, gave 34 such links,
// and two of its queries were refused for them).
//
// The query side (localize/place_verification.h) moves a candidate's pose by
// its image's links and scores the map around each copy too.
#ifndef VLOC_MAPPING_LOOK_ALIKES_H_
#define VLOC_MAPPING_LOOK_ALIKES_H_

#include <cstdint>
#include <vector>

#include "index/kd_forest.h"
#include "map/map_data.h"

namespace vloc {

struct LookAlikeOptions {
  double separation = 5.0;     // camera spacings: as place_verification.h's place_separation
  uint32_t neighbours = 12;    // per 3D point's descriptor (the query side keeps 2)
  uint32_t max_checks = 256;   // kd-forest comparisons per search
  uint32_t min_inliers = 20;   // pairs the transform explains, at least
  double inlier_spacings = 0.25;  // a pair's residual, at most, in camera spacings
  uint32_t ransac_iterations = 200;
  double max_tilt_deg = 5.0;   // the rotation keeps the vertical within this
  uint32_t max_links = 4;      // per image, one per copy's place
  uint64_t seed = 7;
};

struct LookAlikeReport {
  // Why none were looked for (null when the search ran), for the tools to print.
  const char* not_searched = nullptr;
  uint32_t links = 0;
  uint32_t images_with_links = 0;
  double seconds = 0;
};

// Links of every image of `map` (its index built over `codes`, every image's
// descriptors in image order; its keypoints' point ids and points set),
// sorted by image, then copy's image: what MapData::look_alikes holds. None
// without an index or without the map's gravity. `threads` as ParallelFor; progress on stderr unless `quiet`.
std::vector<LookAlikeLink> FindLookAlikes(const MapData& map, const DescriptorSet& codes,
                                          const LookAlikeOptions& o,
                                          unsigned threads, bool quiet,
                                          LookAlikeReport* report = nullptr);

}  // namespace vloc

#endif  // VLOC_MAPPING_LOOK_ALIKES_H_
