// The one interface every capture backend implements (after libcamera's
// pipeline handlers: one small contract, one folder per backend).
//
//   FrameSource* src = ...;              // files/, v4l2/ or libcamera/
//   src->Open();                         // find the device, negotiate the format
//   src->Start();                        // buffers queued, streaming
//   for (;;) {
//     Frame f; NextResult r;
//     Status st = src->Next(&f, 1000, &r);
//     if (!st.ok()) break;               // an error, with a message saying what
//     if (r == NextResult::kEndOfStream) break;
//     if (r == NextResult::kTimeout) continue;
//     vloc_localize(loc, &f.image, ...); // f.image borrows the source's buffer
//   }
//   src->Stop();
//
// Ownership: a Frame's pixels belong to the source. They stay valid until the
// next call to Next() or Stop() on that source (a camera buffer goes back to the
// driver then), so a consumer on another thread copies them (ImageBuffer).
//
// Thread safety: a source belongs to one thread at a time (libcamera's
// "reentrant"); different sources may be used on different threads.
//
// Timestamps are nanoseconds. Cameras give CLOCK_MONOTONIC (the kernel's clock
// for V4L2 buffers); files give recorded or synthetic times. To pair frames with
// IMU samples both must use the same clock (see imu.h).
#ifndef VLOC_PLATFORM_CAPTURE_H_
#define VLOC_PLATFORM_CAPTURE_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "vloc/vloc.h"

namespace vloc {
namespace platform {

// What Next() produced when it did not fail.
enum class NextResult {
  kFrame,        // *out holds a frame
  kTimeout,      // nothing arrived within timeout_ms; try again
  kEndOfStream,  // a finite source (files) has no more frames
};

struct Frame {
  int64_t timestamp_ns = 0;
  uint64_t sequence = 0;  // the source's frame counter (gaps mean dropped frames)
  // A view of the pixels; see "Ownership" above. struct_size is set.
  vloc_image image{};
  // Intrinsics for `image` at its size, when the source knows them (kapture
  // sensors.txt, or intrinsics given to the source's options).
  bool has_camera = false;
  vloc_camera camera{};
  // The file or kapture image name for file sources; empty for cameras.
  std::string name;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Finds the device or files and fixes the format; no streaming yet.
  virtual Status Open() = 0;
  // Starts streaming (buffers queued). Open() must have succeeded.
  virtual Status Start() = 0;
  // Waits at most timeout_ms (0: do not wait, < 0: wait as long as it takes) for
  // the next frame. Returns an error status, or Ok with *result saying what came.
  virtual Status Next(Frame* out, int timeout_ms, NextResult* result) = 0;
  // Stops streaming; the last frame's pixels are released. Safe to call twice.
  virtual void Stop() = 0;
  // True for cameras: frames keep coming whether or not they are read, so a slow
  // consumer must drop some. False for files: frames wait to be read.
  virtual bool live() const = 0;
  // One line saying what the source is, e.g. "v4l2 /dev/video0 YUYV 1280x720".
  virtual std::string Describe() const = 0;
};

// "GRAY8", "NV12", ... ; "unknown" for a value outside the enum.
const char* PixelFormatName(vloc_pixel_format format);

// Bytes per pixel of the first plane (NV12: 1, YUYV: 2, RGB8: 3, ...); 0 if unknown.
uint32_t BytesPerPixel(vloc_pixel_format format);

// A vloc_camera with struct_size set, no distortion.
vloc_camera MakeCamera(double fx, double fy, double cx, double cy);

// Scales intrinsics given for a `from_w` x `from_h` image to `to_w` x `to_h`
// (pixel centres at integer coordinates, as vloc-localize does). A zero `from`
// size means "already at the target size".
vloc_camera ScaleCamera(const vloc_camera& camera, uint32_t from_w, uint32_t from_h, uint32_t to_w,
                        uint32_t to_h);

// Parses "fx,fy,cx,cy" or "fx,fy,cx,cy,k1,k2,p1,p2" (OPENCV order). Focal
// lengths must be positive and every value finite.
Status ParseIntrinsics(const std::string& text, vloc_camera* camera);

// A copy of a frame's pixels that the caller owns, tightly packed: for handing a
// frame to another thread while the source recycles its buffer.
class ImageBuffer {
 public:
  Status CopyFrom(const vloc_image& image);
  // Valid until the next CopyFrom or the buffer's destruction.
  const vloc_image& view() const { return view_; }
  bool empty() const { return view_.data == nullptr; }

 private:
  std::vector<uint8_t> bytes_;
  vloc_image view_{};
};

// Monotonic clock in nanoseconds: what V4L2, libcamera and the IIO sources here
// stamp with, so they can be paired.
int64_t MonotonicNowNs();

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_CAPTURE_H_
