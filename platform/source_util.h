// What the capture backends share at the end of Next(): intrinsics given for
// the requested size, scaled to the frame's, and the frame handed out.
// Private to platform/.
#ifndef VLOC_PLATFORM_SOURCE_UTIL_H_
#define VLOC_PLATFORM_SOURCE_UTIL_H_

#include <string>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

// Sets f's intrinsics from `camera`, given for `given_w` x `given_h` (0 x 0:
// the frame's own size), when `has_camera`. A frame of another size with the
// same aspect ratio (a camera mode that bins or skips pixels) takes the
// intrinsics scaled uniformly; any other size is an error, never a stretch
// (one axis scaled more than the other gives a confident wrong pose).
inline Status AttachCamera(bool has_camera, const vloc_camera& camera, uint32_t given_w,
                           uint32_t given_h, Frame* f) {
  if (!has_camera) return Status::Ok();
  const uint64_t w = f->image.width, h = f->image.height;
  if (given_w && given_h && (w != given_w || h != given_h) && w * given_h != h * given_w) {
    return {VLOC_ERROR_INVALID_ARGUMENT,
            "the frame " + (f->name.empty() ? std::string() : "'" + f->name + "' ") + "is " +
                std::to_string(w) + "x" + std::to_string(h) + " but its intrinsics are for " +
                std::to_string(given_w) + "x" + std::to_string(given_h) +
                ", another aspect ratio: give the intrinsics of this size (vloc never stretches "
                "an image to its camera)"};
  }
  f->has_camera = true;
  f->camera = ScaleCamera(camera, given_w, given_h, f->image.width, f->image.height);
  f->camera.struct_size = sizeof(f->camera);
  return Status::Ok();
}

// AttachCamera, then *out = f and *result = kFrame.
inline Status DeliverFrame(Frame&& f, bool has_camera, const vloc_camera& camera, uint32_t given_w,
                           uint32_t given_h, Frame* out, NextResult* result) {
  const Status st = AttachCamera(has_camera, camera, given_w, given_h, &f);
  if (!st.ok()) return st;
  *out = std::move(f);
  *result = NextResult::kFrame;
  return Status::Ok();
}

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_SOURCE_UTIL_H_
