// Video4Linux2 capture through its ioctls (linux/videodev2.h), single-planar
// video capture devices with memory-mapped streaming (what UVC webcams and most
// SoC camera drivers offer).
//
//   Open():  open(O_RDWR | O_NONBLOCK), VIDIOC_QUERYCAP (needs VIDEO_CAPTURE and
//            STREAMING), VIDIOC_ENUM_FMT, pick the first of the preferred formats
//            the device offers, VIDIOC_S_FMT then VIDIOC_G_FMT (the driver may
//            adjust size and stride), optional frame rate with VIDIOC_S_PARM,
//            VIDIOC_REQBUFS / VIDIOC_QUERYBUF / mmap.
//   Start(): VIDIOC_QBUF every buffer, VIDIOC_STREAMON.
//   Next():  re-queue the buffer of the previous frame, poll() with the timeout,
//            VIDIOC_DQBUF. Timestamps are the buffer's (CLOCK_MONOTONIC when the
//            driver sets V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, which UVC does).
//   Stop():  VIDIOC_STREAMOFF.
//
// Pixel formats: GREY -> GRAY8, NV12 -> NV12, YUYV -> YUYV wrap the mmap'ed
// buffer directly (no copy; the frame is valid until the next Next/Stop).
// MJPEG (and JPEG) are decoded with cv::imdecode into a buffer the source owns.
// Default preference: GREY, NV12, YUYV, MJPEG (least work per frame first).
// Multi-planar devices (V4L2_CAP_VIDEO_CAPTURE_MPLANE only) are not supported.
#ifndef VLOC_PLATFORM_V4L2_V4L2_SOURCE_H_
#define VLOC_PLATFORM_V4L2_V4L2_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vloc/platform.hpp"

namespace cv {
class Mat;
}

namespace vloc {
namespace platform {

// --------------------------------------------------------------- formats

// The four-character code as text ("YUYV"); unprintable bytes become '?'.
std::string FourccToString(uint32_t fourcc);
// "YUYV" -> the code; 0 if `text` is not four characters.
uint32_t FourccFromString(const std::string& text);

// How a V4L2 format becomes a vloc_image.
enum class V4l2Conversion { kUnsupported, kWrap, kDecodeJpeg };
struct V4l2FormatMapping {
  uint32_t fourcc;
  V4l2Conversion conversion;
  vloc_pixel_format format;  // for kWrap; for kDecodeJpeg what decoding gives (BGR8)
};
// The formats this backend reads, in default preference order.
const std::vector<V4l2FormatMapping>& V4l2FormatTable();
// The row of the table for `fourcc`, or {fourcc, kUnsupported, GRAY8}.
V4l2FormatMapping MapV4l2Format(uint32_t fourcc);

// The first of `preference` (fourccs; empty means the table's order) that the
// device offers; 0 when none is offered.
uint32_t ChooseV4l2Format(const std::vector<uint32_t>& offered,
                          const std::vector<uint32_t>& preference);

// Makes a vloc_image of one dequeued buffer. Wrapped formats point into `data`
// (no copy); JPEG is decoded into *decoded (BGR8, or GRAY8 when `gray`). Checks
// that the buffer holds a whole frame of the negotiated size.
Status ConvertV4l2Buffer(uint32_t fourcc, const uint8_t* data, size_t bytes_used, uint32_t width,
                         uint32_t height, uint32_t bytes_per_line, bool gray, cv::Mat* decoded,
                         vloc_image* out);

// ----------------------------------------------------------- enumeration

struct V4l2FormatInfo {
  uint32_t fourcc = 0;
  std::string description;
  bool compressed = false;
};

struct V4l2DeviceInfo {
  std::string path;  // /dev/videoN
  std::string driver, card, bus_info;
  uint32_t capabilities = 0;  // the node's (device_caps where the driver sets it)
  std::vector<V4l2FormatInfo> formats;
};

// Every video capture node among `dev_dir`/video*, in numeric order. Nodes that
// cannot be opened, are not V4L2 devices, or do not capture (metadata nodes,
// output devices) are left out. Empty when there is none.
std::vector<V4l2DeviceInfo> EnumerateV4l2Devices(const std::string& dev_dir = "/dev");

// Queries one node. Errors: VLOC_ERROR_IO (cannot open), VLOC_ERROR_UNSUPPORTED
// (not a V4L2 device, or not a single-planar streaming capture device).
Status QueryV4l2Device(const std::string& path, V4l2DeviceInfo* info);

// -------------------------------------------------------------- capture

struct V4l2Options {
  std::string device = "/dev/video0";
  // Requested size; the driver picks the nearest it supports. 0 x 0 keeps the
  // device's current size.
  uint32_t width = 1280, height = 720;
  // Fourccs in order of preference; empty: GREY, NV12, YUYV, MJPEG.
  std::vector<uint32_t> formats;
  uint32_t buffer_count = 4;
  uint32_t fps = 0;  // 0: the driver's default
  bool gray = false;  // decode MJPEG to GRAY8 rather than BGR8
  // Intrinsics to attach to every frame, given for width x height as requested
  // (scaled if the driver settles on another size; for the actual size when
  // width x height is 0 x 0).
  bool has_camera = false;
  vloc_camera camera{};
};

struct V4l2ControlInfo {
  uint32_t id = 0;
  std::string name;
  uint32_t type = 0;  // V4L2_CTRL_TYPE_*
  int32_t minimum = 0, maximum = 0, step = 0, default_value = 0;
  bool disabled = false, read_only = false;
};

class V4l2Source : public FrameSource {
 public:
  explicit V4l2Source(V4l2Options options);
  ~V4l2Source() override;

  Status Open() override;
  Status Start() override;
  Status Next(Frame* out, int timeout_ms, NextResult* result) override;
  void Stop() override;
  bool live() const override { return true; }
  std::string Describe() const override;

  // After Open: what was negotiated.
  uint32_t fourcc() const;
  uint32_t width() const;
  uint32_t height() const;
  uint32_t bytes_per_line() const;

  // Controls (after Open). Values are checked against VIDIOC_QUERYCTRL's range
  // first so that an out-of-range value gets a message, not ERANGE.
  Status QueryControl(uint32_t id, V4l2ControlInfo* info) const;
  Status GetControl(uint32_t id, int32_t* value) const;
  Status SetControl(uint32_t id, int32_t value);
  // V4L2_CID_EXPOSURE_AUTO: auto (V4L2_EXPOSURE_AUTO, or APERTURE_PRIORITY, the
  // auto mode UVC cameras have) or V4L2_EXPOSURE_MANUAL.
  Status SetAutoExposure(bool on);
  // V4L2_CID_EXPOSURE_ABSOLUTE, in units of 100 microseconds; needs manual exposure.
  Status SetExposure100us(int32_t value);
  // V4L2_CID_GAIN, in the driver's units.
  Status SetGain(int32_t value);

 private:
  struct Impl;
  V4l2Options options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_V4L2_V4L2_SOURCE_H_
