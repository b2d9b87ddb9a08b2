// What the capture backends share at the end of Next(): intrinsics given for
// the requested size, scaled to the frame's, and the frame handed out.
// Private to platform/.
#ifndef VLOC_PLATFORM_SOURCE_UTIL_H_
#define VLOC_PLATFORM_SOURCE_UTIL_H_

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

// Sets f's intrinsics from `camera`, given for `given_w` x `given_h` (0 x 0:
// the frame's own size), when `has_camera`.
inline void AttachCamera(bool has_camera, const vloc_camera& camera, uint32_t given_w,
                         uint32_t given_h, Frame* f) {
  if (!has_camera) return;
  f->has_camera = true;
  f->camera = ScaleCamera(camera, given_w, given_h, f->image.width, f->image.height);
  f->camera.struct_size = sizeof(f->camera);
}

// AttachCamera, then *out = f and *result = kFrame.
inline Status DeliverFrame(Frame&& f, bool has_camera, const vloc_camera& camera, uint32_t given_w,
                           uint32_t given_h, Frame* out, NextResult* result) {
  AttachCamera(has_camera, camera, given_w, given_h, &f);
  *out = std::move(f);
  *result = NextResult::kFrame;
  return Status::Ok();
}

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_SOURCE_UTIL_H_
