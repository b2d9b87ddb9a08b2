// Decoded keypoint blocks of database images, least recently used first out.
// A candidate's keypoints are decoded once per query and usually stay for the
// next queries (consecutive frames see the same images).
#ifndef VLOC_LOCALIZE_KEYPOINT_CACHE_H_
#define VLOC_LOCALIZE_KEYPOINT_CACHE_H_

#include <cstddef>
#include <cstdint>
#include <list>
#include <unordered_map>
#include <utility>
#include <vector>

#include "common/status.h"
#include "map/keypoint_block.h"
#include "map/map_reader.h"

namespace vloc {

class KeypointCache {
 public:
  // `map` must outlive the cache.
  explicit KeypointCache(const MapView* map, size_t capacity = 64) : map_(map), capacity_(capacity) {}

  // The keypoints of database image `image`; *keypoints stays valid until the
  // next Get. A block that does not decode gives its Status (kMapCorrupt).
  Status Get(uint32_t image, const std::vector<DbKeypoint>** keypoints);

 private:
  const MapView* map_;
  size_t capacity_;
  std::list<std::pair<uint32_t, std::vector<DbKeypoint>>> lru_;  // most recent first
  std::unordered_map<uint32_t, decltype(lru_)::iterator> index_;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_KEYPOINT_CACHE_H_
