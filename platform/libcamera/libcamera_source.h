// Capture through libcamera's C++ API, as Debian bookworm ships it (0.0.3):
// CameraManager -> Camera::acquire -> generateConfiguration({Viewfinder} or
// {StillCapture}) -> validate/configure -> FrameBufferAllocator -> one Request
// per buffer -> Camera::start -> requestCompleted -> re-queue.
//
// Frames: the completed buffer's planes are mmap'ed once at Open and wrapped
// without a copy for R8 (GRAY8), NV12, YUYV, BGR888/RGB888 (libcamera's names
// follow DRM: RGB888 is B,G,R in memory, so it is vloc's BGR8) and
// XBGR8888/ABGR8888 (R,G,B,X: RGBA8). MJPEG is decoded. A frame stays valid
// until the next Next() or Stop(), when its request is re-queued.
// Timestamps: FrameMetadata::timestamp, ns, CLOCK_MONOTONIC (from the V4L2
// buffer underneath), the clock the V4L2 and IIO sources use too.
//
// Intrinsics: libcamera 0.0.3 has no property for the focal length, the
// principal point or lens distortion (no LensFocalLength, no calibration). What
// it gives, where the pipeline handler fills them, is in CameraInfo: Model,
// Location, Rotation, PixelArraySize, PixelArrayActiveAreas, UnitCellSize (the
// pixel pitch, nm) and ScalerCropMaximum. So frames carry intrinsics only when
// they are given in the options (from a calibration).
//
// libcamera allows one CameraManager per process; this backend shares one
// between every LibcameraSource and ListLibcameraCameras().
#ifndef VLOC_PLATFORM_LIBCAMERA_LIBCAMERA_SOURCE_H_
#define VLOC_PLATFORM_LIBCAMERA_LIBCAMERA_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

struct LibcameraCameraInfo {
  std::string id;
  std::string model;        // properties::Model, "" if absent
  int32_t location = -1;    // properties::Location (0 front, 1 back, 2 external), -1 if absent
  int32_t rotation = -1;    // properties::Rotation, degrees, -1 if absent
  uint32_t pixel_array_width = 0, pixel_array_height = 0;  // properties::PixelArraySize
  uint32_t active_x = 0, active_y = 0, active_width = 0, active_height = 0;  // first active area
  uint32_t unit_cell_width_nm = 0, unit_cell_height_nm = 0;  // properties::UnitCellSize
};

// The cameras libcamera finds, or an error if the camera manager does not start.
// Empty (and Ok) when there is none.
Status ListLibcameraCameras(std::vector<LibcameraCameraInfo>* cameras);

// libcamera's name of a pixel format ("NV12"), and how it maps to vloc: true and
// *format when it is wrapped without a copy; *decode = true for MJPEG.
bool MapLibcameraFormat(const std::string& name, vloc_pixel_format* format, bool* decode);

struct LibcameraOptions {
  std::string camera_id;  // "" : the first camera
  enum class Role { kViewfinder, kStillCapture } role = Role::kViewfinder;
  uint32_t width = 1280, height = 720;  // 0 x 0: the role's default size
  // libcamera format names in order of preference; empty: NV12, YUYV, R8,
  // XBGR8888, BGR888, RGB888, MJPEG.
  std::vector<std::string> formats;
  uint32_t buffer_count = 0;  // 0: the role's default
  bool gray = false;          // MJPEG decoded to GRAY8
  // Controls applied at start where the camera has them.
  int auto_exposure = -1;      // -1: leave, 0: off, 1: on (controls::AeEnable)
  int32_t exposure_time_us = 0;  // controls::ExposureTime when > 0
  float analogue_gain = 0;       // controls::AnalogueGain when > 0
  // Intrinsics to attach to every frame, given for width x height as requested
  // (scaled if validate() adjusts the size; for the actual size at 0 x 0).
  bool has_camera = false;
  vloc_camera camera{};
};

class LibcameraSource : public FrameSource {
 public:
  explicit LibcameraSource(LibcameraOptions options);
  ~LibcameraSource() override;

  Status Open() override;
  Status Start() override;
  Status Next(Frame* out, int timeout_ms, NextResult* result) override;
  void Stop() override;
  bool live() const override { return true; }
  std::string Describe() const override;

  // After Open.
  const LibcameraCameraInfo& info() const;

 private:
  struct Impl;
  LibcameraOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_LIBCAMERA_LIBCAMERA_SOURCE_H_
