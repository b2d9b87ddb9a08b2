// A small, fully synthetic map with exact geometry, for tests and fuzz seeds:
// cameras on a circle looking at random 3D points; every point's keypoints are
// its exact projections, so depth and point ids are ground truth.
#ifndef VLOC_TESTS_SUPPORT_SYNTHETIC_MAP_H_
#define VLOC_TESTS_SUPPORT_SYNTHETIC_MAP_H_

#include <cstdint>

#include "map/map_data.h"

namespace vloc {

MapData MakeSyntheticMap(uint32_t num_images, uint32_t points_per_image, uint32_t descriptor_dim,
                         bool with_index, uint64_t seed);

}  // namespace vloc

#endif  // VLOC_TESTS_SUPPORT_SYNTHETIC_MAP_H_
