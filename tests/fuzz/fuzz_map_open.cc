// libFuzzer target: arbitrary bytes to vloc_map_open_buffer, then, when a map
// opens, every accessor a localizer uses: info, names, keypoint blocks, and a
// kd-forest search over the stored index.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "index/kd_forest.h"
#include "map/map_reader.h"
#include "vloc/vloc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The API requires 8-byte alignment; libFuzzer's buffer has no such promise.
  std::vector<uint64_t> aligned(size / 8 + 1);
  if (size) std::memcpy(aligned.data(), data, size);
  vloc_map* map = nullptr;
  char message[256];
  if (vloc_map_open_buffer(aligned.data(), size, &map, message, sizeof(message)) != VLOC_OK) {
    return 0;
  }
  vloc_map_info info;
  info.struct_size = sizeof(info);
  vloc_map_get_info(map, &info);
  for (uint32_t i = 0; i < info.num_images && i < 64; ++i) (void)vloc_map_image_name(map, i);
  vloc_map_close(map);

  vloc::MapView view;
  if (!vloc::MapView::Open(reinterpret_cast<const uint8_t*>(aligned.data()), size, &view).ok()) {
    return 0;
  }
  std::vector<vloc::DbKeypoint> kps;
  for (uint32_t i = 0; i < view.num_images() && i < 64; ++i) (void)view.DecodeKeypoints(i, &kps);
  if (view.has_index() && view.num_keypoints() > 0) {
    vloc::KdSearcher searcher(view.index());
    std::vector<vloc::Neighbour> nn;
    searcher.Search(view.descriptors(), {4, 64}, &nn);
  }
  return 0;
}
