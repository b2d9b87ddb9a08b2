// A caller's image as the core sees it: borrowed pixels, any supported format.
// In common/ rather than localize/ because features/ (the layer below
// localize/) converts it; the localizer's own types are in localize/types.h.
#ifndef VLOC_COMMON_IMAGE_H_
#define VLOC_COMMON_IMAGE_H_

#include <cstdint>

namespace vloc {

// Values mirror vloc_pixel_format (capi/ checks them with static_asserts).
enum class PixelFormat : uint32_t {
  kGray8 = 0,
  kRgb8 = 1,
  kBgr8 = 2,
  kRgba8 = 3,
  kNv12 = 4,  // Y plane (stride bytes/row) then the interleaved UV plane
  kYuyv = 5,
};
constexpr uint32_t kNumPixelFormats = 6;

// Borrowed for the duration of one call.
struct ImageView {
  PixelFormat format = PixelFormat::kGray8;
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t stride = 0;  // bytes per row of the first plane; 0: tightly packed
  const uint8_t* data = nullptr;
  const uint8_t* uv_data = nullptr;  // NV12: NULL means it follows the Y plane
  uint32_t uv_stride = 0;            // 0: same as stride
};

}  // namespace vloc

#endif  // VLOC_COMMON_IMAGE_H_
