// libFuzzer target: a mutated map whose header and section checksums are
// recomputed before it is opened (fuzz_util.h), so the mutations reach what
// the hashes guard: the per-image keypoint blocks (map/keypoint_block.cc), the
// section table (map/sections.cc) and the kd-forest (index/kd_forest.cc). A
// map that opens is then used as an app would: a localizer localises a small
// textured query image through the C API (keypoint blocks decoded, the forest
// searched), and every block is decoded and the forest searched directly.
// The localisation, a SIFT extraction per call, costs ten times the rest, so it
// runs for one input in kLocalizeEvery (chosen by a hash of the input, so a
// replay does the same): coverage still guides the fuzzer into the localizer,
// and the decoders get ten times the executions. Seeds: make_seed_map's maps.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string_view>
#include <vector>

#include "fuzz_util.h"
#include "index/kd_forest.h"
#include "map/map_reader.h"
#include "vloc/vloc.h"

namespace {

constexpr uint32_t kQueryWidth = 96, kQueryHeight = 72;
constexpr size_t kLocalizeEvery = 16;

// Grey blobs on a gradient: enough corners and blobs for SIFT to keep features.
std::vector<uint8_t> MakeQuery() {
  std::vector<uint8_t> px(kQueryWidth * kQueryHeight);
  for (uint32_t y = 0; y < kQueryHeight; ++y) {
    for (uint32_t x = 0; x < kQueryWidth; ++x) {
      const double v = 128 + 60 * std::sin(0.31 * x) * std::cos(0.23 * y) + ((x / 12 + y / 12) % 2) * 40;
      px[y * kQueryWidth + x] = uint8_t(std::fmin(255, std::fmax(0, v)));
    }
  }
  return px;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::vector<uint8_t> query = MakeQuery();
  if (size > (1u << 20)) return 0;
  // The API requires 8-byte alignment; libFuzzer's buffer has no such promise.
  std::vector<uint64_t> aligned(size / 8 + 1);
  if (size) std::memcpy(aligned.data(), data, size);
  uint8_t* bytes = reinterpret_cast<uint8_t*>(aligned.data());
  vloc::fuzz::FixMapChecksums(bytes, size);

  vloc_map* map = nullptr;
  char message[256];
  if (vloc_map_open_buffer(bytes, size, &map, message, sizeof(message)) != VLOC_OK) return 0;

  vloc_localizer_options options;
  options.struct_size = sizeof(options);
  vloc_localizer_options_default(&options);
  options.max_image_size = 96;
  options.prior_max_image_size = 96;
  options.max_features = 64;
  options.prior_max_features = 64;
  options.ransac_max_iterations = 50;
  vloc_localizer* loc = nullptr;
  const bool localize =
      std::hash<std::string_view>{}(std::string_view(reinterpret_cast<const char*>(data), size)) %
          kLocalizeEvery == 0;
  if (localize && vloc_localizer_create(map, &options, &loc, message, sizeof(message)) == VLOC_OK) {
    vloc_image image;
    std::memset(&image, 0, sizeof(image));
    image.struct_size = sizeof(image);
    image.format = VLOC_PIXEL_GRAY8;
    image.width = kQueryWidth;
    image.height = kQueryHeight;
    image.data = query.data();
    vloc_camera camera;
    std::memset(&camera, 0, sizeof(camera));
    camera.struct_size = sizeof(camera);
    camera.fx = camera.fy = 80;
    camera.cx = 47.5;
    camera.cy = 35.5;
    vloc_result result;
    std::memset(&result, 0, sizeof(result));
    result.struct_size = sizeof(result);
    (void)vloc_localize(loc, &image, &camera, nullptr, &result);
    // The prior path reads the blocks' depths and 3D points of every image
    // the prior sees; the map seeds' cameras sit on a unit circle.
    vloc_pose_prior prior;
    std::memset(&prior, 0, sizeof(prior));
    prior.struct_size = sizeof(prior);
    prior.qw = 1;
    prior.tz = -1;
    prior.position_sigma = 1;
    prior.rotation_sigma_deg = 30;
    (void)vloc_localize_with_prior(loc, &image, &camera, nullptr, &prior, &result);
    vloc_localizer_destroy(loc);
  }
  vloc_map_close(map);

  vloc::MapView view;
  if (!vloc::MapView::Open(bytes, size, &view).ok()) std::abort();  // the C API opened it
  std::vector<vloc::DbKeypoint> kps;
  for (uint32_t i = 0; i < view.num_images() && i < 256; ++i) (void)view.DecodeKeypoints(i, &kps);
  if (view.has_index() && view.num_keypoints() > 0) {
    vloc::KdSearcher searcher(view.index());
    std::vector<vloc::Neighbour> nn;
    const uint32_t n = view.num_keypoints() < 32 ? view.num_keypoints() : 32;
    for (uint32_t i = 0; i < n; ++i) {
      searcher.Search(view.descriptors() + size_t(i) * view.descriptor_dim(), {4, 64}, &nn);
    }
  }
  return 0;
}
