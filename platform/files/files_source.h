// Frames from files, played as if they came from a camera: what tests and demos
// use. Three kinds of input:
//   - a folder of images (.jpg .jpeg .png .bmp .pgm .ppm .pnm .tif .tiff .webp),
//     read in sorted file-name order; timestamps are index * frame_period_ns;
//   - a kapture query folder (the split holding sensors/, the sensors/ folder
//     itself, or a dataset holding query/sensors/): the images of
//     records_camera.txt in order, their timestamps, and their intrinsics from
//     sensors.txt, scaled to the decoded size (read with kapture_text.h);
//   - a video file (anything cv::VideoCapture opens), timestamps from
//     CAP_PROP_POS_MSEC (index / fps where the container gives none).
// Decoded frames are BGR8 (GRAY8 with `gray`, or for a single-channel file).
// Registered as files:PATH (any of the three) and kapture:PATH (kapture only).
#ifndef VLOC_PLATFORM_FILES_FILES_SOURCE_H_
#define VLOC_PLATFORM_FILES_FILES_SOURCE_H_

#include <memory>
#include <string>
#include <vector>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {

struct FilesOptions {
  enum class Kind { kAuto, kImageFolder, kKapture, kVideo };
  std::string path;
  Kind kind = Kind::kAuto;  // kAuto: a folder with kapture sensors -> kKapture,
                            // another folder -> kImageFolder, a file -> kVideo
  // Image folders: the time between frames (default 30 frames a second).
  int64_t frame_period_ns = 33333333;
  // kapture leaves the unit of its integer timestamps to the dataset (frame
  // numbers, microseconds, nanoseconds...). Frame::timestamp_ns is the kapture
  // timestamp times this; keep it equal to the IMU replay's so they pair.
  int64_t kapture_time_unit_ns = 1;
  // Deliver frames at the pace of their timestamps (as a camera would) instead
  // of as fast as they are read.
  bool realtime = false;
  // Decode to GRAY8 (what the localizer uses) instead of BGR8.
  bool gray = false;
  // Intrinsics for every frame; for kapture they replace sensors.txt. Given for
  // `camera_width` x `camera_height` pixels (0: the decoded size) and scaled to
  // the decoded size.
  bool has_camera = false;
  vloc_camera camera{};
  uint32_t camera_width = 0, camera_height = 0;
};

class FilesSource : public FrameSource {
 public:
  explicit FilesSource(FilesOptions options);
  ~FilesSource() override;

  Status Open() override;
  Status Start() override;
  Status Next(Frame* out, int timeout_ms, NextResult* result) override;
  void Stop() override;
  bool live() const override { return false; }
  std::string Describe() const override;

  // After Open: the kind found, and the number of frames (-1 for a video whose
  // container does not say).
  FilesOptions::Kind kind() const { return kind_; }
  long frame_count() const;

 private:
  struct Impl;
  FilesOptions options_;
  FilesOptions::Kind kind_ = FilesOptions::Kind::kAuto;
  std::unique_ptr<Impl> impl_;
};

// The file names FilesSource reads in an image folder, sorted; empty if none.
std::vector<std::string> ListImageFiles(const std::string& dir);

}  // namespace platform
}  // namespace vloc

#endif  // VLOC_PLATFORM_FILES_FILES_SOURCE_H_
