// Builds the randomised kd-forest that a map stores for retrieval (offline:
// vloc-map build). The layout conventions the searcher relies on are written at
// the top of sdk/src/index/kd_forest.cc.
#ifndef VLOC_MAPPING_KD_FOREST_BUILDER_H_
#define VLOC_MAPPING_KD_FOREST_BUILDER_H_

#include "index/kd_forest.h"

namespace vloc {

// Randomised trees (FLANN's scheme: the split dimension drawn among the
// highest-variance ones, mean split). Deterministic for a given options.seed on
// every platform.
KdForestData BuildKdForest(const DescriptorSet& points, const KdForestBuildOptions& options);

}  // namespace vloc

#endif  // VLOC_MAPPING_KD_FOREST_BUILDER_H_
