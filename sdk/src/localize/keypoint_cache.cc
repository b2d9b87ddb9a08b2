#include "localize/keypoint_cache.h"

namespace vloc {

Status KeypointCache::Get(uint32_t image, const std::vector<DbKeypoint>** out) {
  auto it = index_.find(image);
  if (it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    *out = &it->second->second;
    return Status::Ok();
  }
  std::vector<DbKeypoint> kps;
  const Status st = map_->DecodeKeypoints(image, &kps);
  if (!st.ok()) return st;
  lru_.emplace_front(image, std::move(kps));
  index_[image] = lru_.begin();
  if (lru_.size() > capacity_) {
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
  *out = &lru_.front().second;
  return Status::Ok();
}

}  // namespace vloc
