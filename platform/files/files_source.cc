#include "platform/files/files_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <thread>

#include "platform/kapture_text.h"
#include "platform/source_util.h"

namespace vloc {
namespace platform {
namespace {

namespace fs = std::filesystem;

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// An image of a folder or a kapture: its file, name, time and intrinsics.
struct FilesItem {
  std::string path, name;
  int64_t timestamp_ns = 0;
  bool has_camera = false;
  vloc_camera camera{};
  uint32_t camera_w = 0, camera_h = 0;  // size the intrinsics are given for
};

// records_camera.txt for a kapture path, with sensors.txt beside it; "" if
// `dir` is not a kapture folder.
std::string KaptureRecords(const std::string& dir) {
  const std::string records = kapture::FindSensorsFile(dir, "records_camera.txt");
  if (records.empty() || !IsFile(fs::path(records).parent_path() / "sensors.txt")) return "";
  return records;
}

// The images of a kapture folder, with their intrinsics from sensors.txt.
Status ReadKaptureImages(const std::string& records_path, int64_t time_unit_ns,
                         std::vector<FilesItem>* items) {
  const fs::path sensors_dir = fs::path(records_path).parent_path();
  const std::string sensors_path = (sensors_dir / "sensors.txt").string();
  std::string error;
  std::vector<kapture::SensorRecord> sensors;
  vloc_status st = kapture::ReadSensors(sensors_path, &sensors, &error);
  if (st != VLOC_OK) return {st, error};
  std::vector<kapture::CameraRecord> records;
  st = kapture::ReadRecordsCamera(records_path, &records, &error);
  if (st != VLOC_OK) return {st, error};
  for (const kapture::CameraRecord& r : records) {
    const std::string at = records_path + ":" + std::to_string(r.line) + ": ";
    const kapture::SensorRecord* sensor = nullptr;
    for (const kapture::SensorRecord& s : sensors) {
      if (s.id == r.device_id) sensor = &s;
    }
    if (!sensor || sensor->type != "camera") {
      return {VLOC_ERROR_INVALID_ARGUMENT, at + "device '" + r.device_id + "' is not a camera in " +
                                               sensors_path};
    }
    FilesItem it;
    it.path = (sensors_dir / "records_data" / r.image_path).string();
    if (!IsFile(it.path)) return {VLOC_ERROR_IO, at + "image file " + it.path + " not found"};
    it.name = r.image_path;
    it.timestamp_ns = r.timestamp * time_unit_ns;
    const std::string where = sensors_path + ":" + std::to_string(sensor->line) + ": ";
    st = kapture::CameraFromSensor(*sensor, where, &it.camera, &it.camera_w, &it.camera_h, &error);
    if (st != VLOC_OK) return {st, error};
    it.has_camera = true;
    items->push_back(std::move(it));
  }
  return Status::Ok();
}

const char* KindName(FilesOptions::Kind k) {
  switch (k) {
    case FilesOptions::Kind::kImageFolder: return "image folder";
    case FilesOptions::Kind::kKapture: return "kapture";
    case FilesOptions::Kind::kVideo: return "video";
    case FilesOptions::Kind::kAuto: break;
  }
  return "auto";
}

}  // namespace

std::vector<std::string> ListImageFiles(const std::string& dir) {
  static const char* kExt[] = {".jpg", ".jpeg", ".png", ".bmp", ".pgm", ".ppm",
                               ".pnm", ".tif", ".tiff", ".webp"};
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    std::string ext = it->path().extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (std::find_if(std::begin(kExt), std::end(kExt), [&](const char* e) { return ext == e; }) !=
        std::end(kExt)) {
      names.push_back(it->path().filename().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

struct FilesSource::Impl {
  std::vector<FilesItem> items;
  size_t next = 0;
  cv::VideoCapture video;
  double fps = 0;
  long video_frames = -1;
  uint64_t sequence = 0;
  int64_t last_video_ts = -1;
  cv::Mat current;  // the pixels the last Frame points at
  bool started = false;
  // Real-time pacing.
  bool pacing_started = false;
  int64_t first_ts = 0;
  std::chrono::steady_clock::time_point first_wall;
  // A frame read but not yet due (real-time pacing with a short timeout).
  bool pending = false;
  Frame pending_frame;
};

FilesSource::FilesSource(FilesOptions options) : options_(std::move(options)) {}
FilesSource::~FilesSource() { Stop(); }

long FilesSource::frame_count() const {
  if (!impl_) return 0;
  if (kind_ == FilesOptions::Kind::kVideo) return impl_->video_frames;
  return long(impl_->items.size());
}

std::string FilesSource::Describe() const {
  std::string d = std::string("files (") + KindName(kind_) + ") " + options_.path;
  if (impl_) d += ", " + std::to_string(frame_count()) + " frames";
  return d;
}

Status FilesSource::Open() {
  impl_ = std::make_unique<Impl>();
  const std::string& path = options_.path;
  if (path.empty()) return {VLOC_ERROR_INVALID_ARGUMENT, "no file or folder given"};
  std::error_code ec;
  if (!fs::exists(path, ec)) return {VLOC_ERROR_IO, path + " does not exist"};
  kind_ = options_.kind;
  std::string records;
  if (kind_ == FilesOptions::Kind::kAuto) {
    if (IsDir(path)) {
      records = KaptureRecords(path);
      kind_ = records.empty() ? FilesOptions::Kind::kImageFolder : FilesOptions::Kind::kKapture;
    } else {
      kind_ = FilesOptions::Kind::kVideo;
    }
  }
  switch (kind_) {
    case FilesOptions::Kind::kKapture: {
      if (records.empty()) records = KaptureRecords(path);
      if (records.empty()) {
        return {VLOC_ERROR_IO, path + " is not a kapture folder (no sensors/records_camera.txt "
                                      "with sensors.txt beside it)"};
      }
      Status st = ReadKaptureImages(records, options_.kapture_time_unit_ns, &impl_->items);
      if (!st.ok()) return st;
      if (impl_->items.empty()) return {VLOC_ERROR_IO, records + " lists no images"};
      break;
    }
    case FilesOptions::Kind::kImageFolder: {
      if (!IsDir(path)) return {VLOC_ERROR_IO, path + " is not a folder"};
      const std::vector<std::string> names = ListImageFiles(path);
      if (names.empty()) {
        return {VLOC_ERROR_IO, "no images (.jpg .jpeg .png .bmp .pgm .ppm .pnm .tif .tiff .webp) in " +
                                   path};
      }
      for (size_t i = 0; i < names.size(); ++i) {
        FilesItem it;
        it.path = (fs::path(path) / names[i]).string();
        it.name = names[i];
        it.timestamp_ns = int64_t(i) * options_.frame_period_ns;
        impl_->items.push_back(std::move(it));
      }
      break;
    }
    case FilesOptions::Kind::kVideo: {
      if (!IsFile(path)) return {VLOC_ERROR_IO, path + " is not a file"};
      // FFmpeg where OpenCV has it: CAP_ANY tries every backend in turn, and
      // the gphoto2 and FireWire ones probe the USB bus for cameras first
      // (0.8 s here, and libgphoto2's port module leaks what it finds).
      const int api =
          cv::videoio_registry::hasBackend(cv::CAP_FFMPEG) ? int(cv::CAP_FFMPEG) : int(cv::CAP_ANY);
      if (!impl_->video.open(path, api)) {
        return {VLOC_ERROR_IO, "cannot open " + path +
                                   " as a video (cv::VideoCapture: unknown container or codec)"};
      }
      impl_->fps = impl_->video.get(cv::CAP_PROP_FPS);
      const double n = impl_->video.get(cv::CAP_PROP_FRAME_COUNT);
      impl_->video_frames = n > 0 ? long(n) : -1;
      break;
    }
    case FilesOptions::Kind::kAuto: break;
  }
  if (options_.has_camera) {
    if (!(options_.camera.fx > 0) || !(options_.camera.fy > 0)) {
      return {VLOC_ERROR_INVALID_ARGUMENT, "intrinsics need positive focal lengths"};
    }
    for (FilesItem& it : impl_->items) {
      it.has_camera = true;
      it.camera = options_.camera;
      it.camera.struct_size = sizeof(it.camera);
      it.camera_w = options_.camera_width;
      it.camera_h = options_.camera_height;
    }
  }
  return Status::Ok();
}

Status FilesSource::Start() {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "Start() before a successful Open()"};
  impl_->started = true;
  return Status::Ok();
}

Status FilesSource::Next(Frame* out, int timeout_ms, NextResult* result) {
  *result = NextResult::kTimeout;
  if (!impl_ || !impl_->started) return {VLOC_ERROR_INVALID_ARGUMENT, "Next() before Start()"};
  Impl& s = *impl_;
  Frame f;
  if (s.pending) {
    f = s.pending_frame;
    s.pending = false;
  } else {
    // The pixels as stored, as kapture's intrinsics describe them: EXIF
    // orientation is never applied (IMREAD_UNCHANGED does not apply it either).
    const int flags = options_.gray ? cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION
                                    : cv::IMREAD_UNCHANGED;
    FilesItem camera;  // the intrinsics for this frame, and the size they are given for
    if (kind_ == FilesOptions::Kind::kVideo) {
      cv::Mat m;
      if (!s.video.read(m) || m.empty()) {
        *result = NextResult::kEndOfStream;
        return Status::Ok();
      }
      // CAP_PROP_POS_MSEC is the time of the frame just read; where a container
      // does not advance it, fall back to index / fps.
      const double ms = s.video.get(cv::CAP_PROP_POS_MSEC);
      int64_t ts = int64_t(ms * 1e6);
      if (!(ms >= 0) || (s.sequence > 0 && ts <= s.last_video_ts)) {
        const double period = s.fps > 0 ? 1e9 / s.fps : double(options_.frame_period_ns);
        ts = int64_t(double(s.sequence) * period);
      }
      s.last_video_ts = ts;
      if (options_.gray && m.channels() == 3) {
        cv::Mat g;
        cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
        m = g;
      }
      s.current = m;
      f.timestamp_ns = ts;
      f.name = "frame " + std::to_string(s.sequence);
      camera.has_camera = options_.has_camera;
      camera.camera = options_.camera;
      camera.camera_w = options_.camera_width;
      camera.camera_h = options_.camera_height;
    } else {
      if (s.next >= s.items.size()) {
        *result = NextResult::kEndOfStream;
        return Status::Ok();
      }
      const FilesItem& it = s.items[s.next++];
      cv::Mat m = cv::imread(it.path, flags);
      if (m.empty()) return {VLOC_ERROR_IO, "cannot read the image " + it.path};
      if (m.depth() != CV_8U) {
        return {VLOC_ERROR_UNSUPPORTED, it.path + " is not 8 bits per channel"};
      }
      if (m.channels() == 4) {
        cv::Mat bgr;
        cv::cvtColor(m, bgr, cv::COLOR_BGRA2BGR);
        m = bgr;
      }
      s.current = m;
      f.timestamp_ns = it.timestamp_ns;
      f.name = it.name;
      camera = it;
    }
    const cv::Mat& m = s.current;
    if (m.channels() != 1 && m.channels() != 3) {
      return {VLOC_ERROR_UNSUPPORTED, "frame has " + std::to_string(m.channels()) + " channels"};
    }
    f.sequence = s.sequence++;
    f.image.struct_size = sizeof(f.image);
    f.image.format = m.channels() == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_BGR8;
    f.image.width = uint32_t(m.cols);
    f.image.height = uint32_t(m.rows);
    f.image.stride = uint32_t(m.step[0]);
    f.image.data = m.data;
    const Status cs = AttachCamera(camera.has_camera, camera.camera, camera.camera_w, camera.camera_h, &f);
    if (!cs.ok()) return cs;
  }
  if (options_.realtime) {
    using Clock = std::chrono::steady_clock;
    if (!s.pacing_started) {
      s.pacing_started = true;
      s.first_ts = f.timestamp_ns;
      s.first_wall = Clock::now();
    }
    const auto due = s.first_wall + std::chrono::nanoseconds(f.timestamp_ns - s.first_ts);
    const auto now = Clock::now();
    if (due > now) {
      if (timeout_ms >= 0 && due - now > std::chrono::milliseconds(timeout_ms)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
        s.pending = true;
        s.pending_frame = f;
        *result = NextResult::kTimeout;
        return Status::Ok();
      }
      std::this_thread::sleep_until(due);
    }
  }
  *out = f;
  *result = NextResult::kFrame;
  return Status::Ok();
}

void FilesSource::Stop() {
  if (!impl_) return;
  impl_->started = false;
  impl_->pending = false;
  impl_->current.release();
}

namespace {

Status CreateFiles(FilesOptions::Kind kind, const std::string& location, const SourceOptions& o,
                   std::unique_ptr<FrameSource>* out) {
  FilesOptions f;
  f.path = location;
  f.kind = kind;
  f.frame_period_ns = o.frame_period_ns;
  f.kapture_time_unit_ns = o.time_unit_ns;
  f.realtime = o.realtime;
  f.gray = o.gray;
  f.has_camera = o.has_camera;
  f.camera = o.camera;
  *out = std::make_unique<FilesSource>(f);
  return Status::Ok();
}

const FrameBackendRegistrar kFiles({
    "files", "a folder of images, a kapture folder or a video file (files:PATH)",
    [](const std::string& location, const SourceOptions& o, std::unique_ptr<FrameSource>* out) {
      return CreateFiles(FilesOptions::Kind::kAuto, location, o, out);
    },
    nullptr});

const FrameBackendRegistrar kKapture({
    "kapture", "a kapture query folder: records_camera.txt, sensors.txt (kapture:DIR)",
    [](const std::string& location, const SourceOptions& o, std::unique_ptr<FrameSource>* out) {
      return CreateFiles(FilesOptions::Kind::kKapture, location, o, out);
    },
    nullptr});

}  // namespace

}  // namespace platform
}  // namespace vloc
