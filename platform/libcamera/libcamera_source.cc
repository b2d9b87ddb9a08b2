#include "platform/libcamera/libcamera_source.h"

#include <sys/mman.h>

#include <libcamera/libcamera.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

#include "platform/source_util.h"

namespace vloc {
namespace platform {
namespace {

namespace lc = libcamera;

// libcamera allows one CameraManager per process: share it.
std::mutex g_manager_mutex;
std::weak_ptr<lc::CameraManager> g_manager;

Status AcquireManager(std::shared_ptr<lc::CameraManager>* out) {
  std::lock_guard<std::mutex> lock(g_manager_mutex);
  std::shared_ptr<lc::CameraManager> m = g_manager.lock();
  if (!m) {
    m = std::make_shared<lc::CameraManager>();
    const int r = m->start();
    if (r != 0) {
      return {VLOC_ERROR_IO, std::string("libcamera CameraManager::start failed: ") +
                                 std::strerror(-r)};
    }
    g_manager = m;
  }
  *out = m;
  return Status::Ok();
}

LibcameraCameraInfo InfoOf(const lc::Camera& camera) {
  LibcameraCameraInfo info;
  info.id = camera.id();
  const lc::ControlList& p = camera.properties();
  if (auto v = p.get(lc::properties::Model)) info.model = *v;
  if (auto v = p.get(lc::properties::Location)) info.location = *v;
  if (auto v = p.get(lc::properties::Rotation)) info.rotation = *v;
  if (auto v = p.get(lc::properties::PixelArraySize)) {
    info.pixel_array_width = v->width;
    info.pixel_array_height = v->height;
  }
  if (auto v = p.get(lc::properties::PixelArrayActiveAreas)) {
    if (!v->empty()) {
      const lc::Rectangle& r = (*v)[0];
      info.active_x = uint32_t(std::max(0, r.x));
      info.active_y = uint32_t(std::max(0, r.y));
      info.active_width = r.width;
      info.active_height = r.height;
    }
  }
  if (auto v = p.get(lc::properties::UnitCellSize)) {
    info.unit_cell_width_nm = v->width;
    info.unit_cell_height_nm = v->height;
  }
  return info;
}

const std::vector<std::string>& DefaultFormats() {
  static const std::vector<std::string> k = {"NV12",   "YUYV",   "R8",   "XBGR8888",
                                             "BGR888", "RGB888", "MJPEG"};
  return k;
}

}  // namespace

bool MapLibcameraFormat(const std::string& name, vloc_pixel_format* format, bool* decode) {
  *decode = false;
  if (name == "R8") *format = VLOC_PIXEL_GRAY8;
  else if (name == "NV12") *format = VLOC_PIXEL_NV12;
  else if (name == "YUYV") *format = VLOC_PIXEL_YUYV;
  else if (name == "RGB888") *format = VLOC_PIXEL_BGR8;  // DRM order: B, G, R in memory
  else if (name == "BGR888") *format = VLOC_PIXEL_RGB8;  // R, G, B in memory
  else if (name == "XBGR8888" || name == "ABGR8888") *format = VLOC_PIXEL_RGBA8;  // R, G, B, X
  else if (name == "MJPEG") {
    *format = VLOC_PIXEL_BGR8;
    *decode = true;
  } else {
    return false;
  }
  return true;
}

Status ListLibcameraCameras(std::vector<LibcameraCameraInfo>* cameras) {
  cameras->clear();
  std::shared_ptr<lc::CameraManager> m;
  Status st = AcquireManager(&m);
  if (!st.ok()) return st;
  for (const std::shared_ptr<lc::Camera>& c : m->cameras()) cameras->push_back(InfoOf(*c));
  return Status::Ok();
}

struct LibcameraSource::Impl {
  // Declared first so it is destroyed last: cameras must go before their manager.
  std::shared_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false;
  std::unique_ptr<lc::CameraConfiguration> config;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  lc::Stream* stream = nullptr;
  std::vector<std::unique_ptr<lc::Request>> requests;
  struct Planes {
    std::vector<const uint8_t*> data;
    std::vector<size_t> length;
  };
  std::map<const lc::FrameBuffer*, Planes> planes;
  std::vector<std::pair<void*, size_t>> mappings;
  LibcameraCameraInfo info;
  std::string format_name;
  vloc_pixel_format format = VLOC_PIXEL_GRAY8;
  bool decode = false;
  uint32_t width = 0, height = 0, stride = 0;

  std::mutex mutex;
  std::condition_variable cond;
  std::deque<lc::Request*> completed;
  lc::Request* held = nullptr;
  bool running = false;
  cv::Mat decoded;

  // Runs on libcamera's thread.
  void OnRequestCompleted(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled) return;
    {
      std::lock_guard<std::mutex> lock(mutex);
      completed.push_back(request);
    }
    cond.notify_one();
  }

  Status MapBuffers() {
    for (const std::unique_ptr<lc::FrameBuffer>& fb : allocator->buffers(stream)) {
      // Planes of one buffer usually share a dmabuf: map each fd once, whole.
      std::map<int, size_t> extent;
      for (const lc::FrameBuffer::Plane& p : fb->planes()) {
        if (p.offset == lc::FrameBuffer::Plane::kInvalidOffset) {
          return {VLOC_ERROR_UNSUPPORTED, "a libcamera buffer plane has no offset"};
        }
        size_t& e = extent[p.fd.get()];
        e = std::max(e, size_t(p.offset) + p.length);
      }
      std::map<int, const uint8_t*> base;
      for (const auto& [fd, len] : extent) {
        void* m = mmap(nullptr, len, PROT_READ, MAP_SHARED, fd, 0);
        if (m == MAP_FAILED) {
          return {VLOC_ERROR_IO, std::string("mmap of a libcamera buffer: ") + std::strerror(errno)};
        }
        mappings.emplace_back(m, len);
        base[fd] = static_cast<const uint8_t*>(m);
      }
      Planes& pl = planes[fb.get()];
      for (const lc::FrameBuffer::Plane& p : fb->planes()) {
        pl.data.push_back(base[p.fd.get()] + p.offset);
        pl.length.push_back(p.length);
      }
    }
    return Status::Ok();
  }

  ~Impl() {
    if (running && camera) camera->stop();
    if (camera) camera->requestCompleted.disconnect(this);
    requests.clear();
    for (auto& m : mappings) munmap(m.first, m.second);
    if (allocator && stream) allocator->free(stream);
    allocator.reset();
    config.reset();
    if (acquired) camera->release();
    camera.reset();
  }
};

LibcameraSource::LibcameraSource(LibcameraOptions options) : options_(std::move(options)) {}
LibcameraSource::~LibcameraSource() = default;

const LibcameraCameraInfo& LibcameraSource::info() const {
  static const LibcameraCameraInfo kNone;
  return impl_ ? impl_->info : kNone;
}

std::string LibcameraSource::Describe() const {
  if (!impl_) return "libcamera " + (options_.camera_id.empty() ? "(first camera)" : options_.camera_id);
  return "libcamera " + impl_->info.id + (impl_->info.model.empty() ? "" : " (" + impl_->info.model + ")") +
         " " + impl_->format_name + " " + std::to_string(impl_->width) + "x" +
         std::to_string(impl_->height);
}

Status LibcameraSource::Open() {
  if (impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "the camera is already open"};
  auto impl = std::make_unique<Impl>();
  Status st = AcquireManager(&impl->manager);
  if (!st.ok()) return st;
  const std::vector<std::shared_ptr<lc::Camera>> cams = impl->manager->cameras();
  if (cams.empty()) return {VLOC_ERROR_IO, "libcamera finds no camera"};
  if (options_.camera_id.empty()) {
    impl->camera = cams.front();
  } else {
    impl->camera = impl->manager->get(options_.camera_id);
    if (!impl->camera) {
      std::string ids;
      for (const auto& c : cams) ids += (ids.empty() ? "" : ", ") + c->id();
      return {VLOC_ERROR_IO, "no libcamera camera '" + options_.camera_id + "' (there are: " + ids + ")"};
    }
  }
  impl->info = InfoOf(*impl->camera);
  if (impl->camera->acquire() != 0) {
    return {VLOC_ERROR_IO, "libcamera camera " + impl->camera->id() +
                               " is in use by another program"};
  }
  impl->acquired = true;
  const lc::StreamRole role = options_.role == LibcameraOptions::Role::kStillCapture
                                  ? lc::StreamRole::StillCapture
                                  : lc::StreamRole::Viewfinder;
  impl->config = impl->camera->generateConfiguration({role});
  if (!impl->config || impl->config->empty()) {
    return {VLOC_ERROR_UNSUPPORTED, "camera " + impl->camera->id() + " cannot do the requested role"};
  }
  lc::StreamConfiguration& sc = impl->config->at(0);
  const std::vector<std::string>& pref = options_.formats.empty() ? DefaultFormats() : options_.formats;
  std::vector<std::string> offered;
  for (const lc::PixelFormat& f : sc.formats().pixelformats()) offered.push_back(f.toString());
  std::string chosen;
  for (const std::string& name : pref) {
    vloc_pixel_format vf;
    bool dec;
    if (MapLibcameraFormat(name, &vf, &dec) &&
        std::find(offered.begin(), offered.end(), name) != offered.end()) {
      chosen = name;
      break;
    }
  }
  if (chosen.empty()) {
    std::string o;
    for (const std::string& s : offered) o += (o.empty() ? "" : ", ") + s;
    return {VLOC_ERROR_UNSUPPORTED, "camera " + impl->camera->id() + " offers " +
                                        (o.empty() ? "no format" : o) +
                                        "; none that vloc reads (NV12, YUYV, R8, RGB888, "
                                        "BGR888, XBGR8888, MJPEG)"};
  }
  sc.pixelFormat = lc::PixelFormat::fromString(chosen);
  if (options_.width && options_.height) sc.size = lc::Size(options_.width, options_.height);
  if (options_.buffer_count) sc.bufferCount = options_.buffer_count;
  if (impl->config->validate() == lc::CameraConfiguration::Invalid) {
    return {VLOC_ERROR_UNSUPPORTED, "camera " + impl->camera->id() + " rejects " + sc.toString()};
  }
  impl->format_name = sc.pixelFormat.toString();
  if (!MapLibcameraFormat(impl->format_name, &impl->format, &impl->decode)) {
    return {VLOC_ERROR_UNSUPPORTED, "camera " + impl->camera->id() + " adjusted the format to " +
                                        impl->format_name + ", which vloc does not read"};
  }
  if (impl->camera->configure(impl->config.get()) != 0) {
    return {VLOC_ERROR_IO, "camera " + impl->camera->id() + " cannot be configured as " + sc.toString()};
  }
  impl->width = sc.size.width;
  impl->height = sc.size.height;
  impl->stride = sc.stride;
  impl->stream = sc.stream();
  impl->allocator = std::make_unique<lc::FrameBufferAllocator>(impl->camera);
  if (impl->allocator->allocate(impl->stream) < 0) {
    return {VLOC_ERROR_OUT_OF_MEMORY, "cannot allocate libcamera frame buffers"};
  }
  st = impl->MapBuffers();
  if (!st.ok()) return st;
  for (const std::unique_ptr<lc::FrameBuffer>& fb : impl->allocator->buffers(impl->stream)) {
    std::unique_ptr<lc::Request> r = impl->camera->createRequest();
    if (!r || r->addBuffer(impl->stream, fb.get()) != 0) {
      return {VLOC_ERROR_INTERNAL, "cannot create a libcamera request"};
    }
    impl->requests.push_back(std::move(r));
  }
  impl_ = std::move(impl);
  return Status::Ok();
}

Status LibcameraSource::Start() {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "Start() before a successful Open()"};
  Impl& s = *impl_;
  if (s.running) return Status::Ok();
  lc::ControlList controls(lc::controls::controls);
  const lc::ControlInfoMap& available = s.camera->controls();
  if (options_.auto_exposure >= 0 && available.count(lc::controls::AeEnable.id())) {
    controls.set(lc::controls::AeEnable, options_.auto_exposure != 0);
  }
  if (options_.exposure_time_us > 0 && available.count(lc::controls::ExposureTime.id())) {
    controls.set(lc::controls::ExposureTime, options_.exposure_time_us);
  }
  if (options_.analogue_gain > 0 && available.count(lc::controls::AnalogueGain.id())) {
    controls.set(lc::controls::AnalogueGain, options_.analogue_gain);
  }
  s.camera->requestCompleted.connect(&s, &Impl::OnRequestCompleted);
  if (s.camera->start(&controls) != 0) {
    s.camera->requestCompleted.disconnect(&s);
    return {VLOC_ERROR_IO, "libcamera camera " + s.camera->id() + " does not start"};
  }
  s.running = true;
  for (std::unique_ptr<lc::Request>& r : s.requests) {
    r->reuse(lc::Request::ReuseBuffers);  // after a Stop() they are cancelled
    if (s.camera->queueRequest(r.get()) != 0) {
      return {VLOC_ERROR_IO, "cannot queue a libcamera request"};
    }
  }
  return Status::Ok();
}

Status LibcameraSource::Next(Frame* out, int timeout_ms, NextResult* result) {
  *result = NextResult::kTimeout;
  if (!impl_ || !impl_->running) return {VLOC_ERROR_INVALID_ARGUMENT, "Next() before Start()"};
  Impl& s = *impl_;
  if (s.held) {
    s.held->reuse(lc::Request::ReuseBuffers);
    lc::Request* r = s.held;
    s.held = nullptr;
    if (s.camera->queueRequest(r) != 0) return {VLOC_ERROR_IO, "cannot re-queue a libcamera request"};
  }
  lc::Request* request = nullptr;
  {
    std::unique_lock<std::mutex> lock(s.mutex);
    auto ready = [&] { return !s.completed.empty(); };
    if (timeout_ms < 0) s.cond.wait(lock, ready);
    else if (!s.cond.wait_for(lock, std::chrono::milliseconds(timeout_ms), ready)) return Status::Ok();
    request = s.completed.front();
    s.completed.pop_front();
  }
  s.held = request;
  const lc::FrameBuffer* fb = request->findBuffer(s.stream);
  if (fb == nullptr) return {VLOC_ERROR_INTERNAL, "a completed request has no buffer"};
  const lc::FrameMetadata& md = fb->metadata();
  if (md.status != lc::FrameMetadata::FrameSuccess) return Status::Ok();  // dropped; try again
  const Impl::Planes& pl = s.planes.at(fb);
  Frame f;
  f.timestamp_ns = int64_t(md.timestamp);
  f.sequence = md.sequence;
  f.image.struct_size = sizeof(f.image);
  if (s.decode) {
    const size_t used = md.planes().empty() ? pl.length[0]
                                            : std::min<size_t>(md.planes()[0].bytesused, pl.length[0]);
    const cv::Mat raw(1, int(used), CV_8UC1, const_cast<uint8_t*>(pl.data[0]));
    s.decoded = cv::imdecode(raw, (options_.gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR) | cv::IMREAD_IGNORE_ORIENTATION);
    if (s.decoded.empty()) return {VLOC_ERROR_IO, "cannot decode an MJPEG frame (corrupt JPEG)"};
    f.image.format = s.decoded.channels() == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_BGR8;
    f.image.width = uint32_t(s.decoded.cols);
    f.image.height = uint32_t(s.decoded.rows);
    f.image.stride = uint32_t(s.decoded.step[0]);
    f.image.data = s.decoded.data;
  } else {
    const size_t row = size_t(s.width) * BytesPerPixel(s.format);
    const size_t stride = s.stride ? s.stride : row;
    size_t needed = stride * s.height;
    if (s.format == VLOC_PIXEL_NV12 && pl.data.size() == 1) needed += stride * ((s.height + 1) / 2);
    if (pl.length[0] < needed) {
      return {VLOC_ERROR_IO, "a libcamera buffer is smaller than a " + std::to_string(s.width) + "x" +
                                 std::to_string(s.height) + " " + s.format_name + " frame"};
    }
    f.image.format = s.format;
    f.image.width = s.width;
    f.image.height = s.height;
    f.image.stride = uint32_t(stride);
    f.image.data = pl.data[0];
    if (s.format == VLOC_PIXEL_NV12) {
      f.image.uv_data = pl.data.size() > 1 ? pl.data[1] : pl.data[0] + stride * s.height;
      f.image.uv_stride = uint32_t(stride);
    }
  }
  return DeliverFrame(std::move(f), options_.has_camera, options_.camera, options_.width,
                      options_.height, out, result);
}

void LibcameraSource::Stop() {
  if (!impl_ || !impl_->running) return;
  Impl& s = *impl_;
  s.camera->stop();  // cancels what is queued; cancelled requests are ignored
  s.camera->requestCompleted.disconnect(&s);
  s.running = false;
  s.held = nullptr;
  std::lock_guard<std::mutex> lock(s.mutex);
  s.completed.clear();
  s.decoded.release();
}

namespace {

// "libcamera:" the first camera, "libcamera:N" the N-th (from 0) in
// CameraManager's order, anything else a camera id.
Status CreateLibcamera(const std::string& location, const SourceOptions& o,
                       std::unique_ptr<FrameSource>* out) {
  LibcameraOptions l;
  l.camera_id = location;
  if (!location.empty() && location.find_first_not_of("0123456789") == std::string::npos) {
    std::vector<LibcameraCameraInfo> cameras;
    Status st = ListLibcameraCameras(&cameras);
    if (!st.ok()) return st;
    const size_t index = std::stoul(location);
    if (index >= cameras.size()) {
      return {VLOC_ERROR_IO, "libcamera:" + location + ": there are " +
                                 std::to_string(cameras.size()) + " cameras"};
    }
    l.camera_id = cameras[index].id;
  }
  l.width = o.width;
  l.height = o.height;
  l.formats = o.formats;
  l.buffer_count = o.buffer_count;
  l.gray = o.gray;
  l.has_camera = o.has_camera;
  l.camera = o.camera;
  *out = std::make_unique<LibcameraSource>(l);
  return Status::Ok();
}

const FrameBackendRegistrar kLibcamera({
    "libcamera", "a libcamera camera by index or id (libcamera:0; libcamera: the first)",
    CreateLibcamera, [] {
      std::vector<DeviceInfo> list;
      std::vector<LibcameraCameraInfo> cameras;
      if (!ListLibcameraCameras(&cameras).ok()) return list;
      for (size_t i = 0; i < cameras.size(); ++i) {
        const LibcameraCameraInfo& c = cameras[i];
        list.push_back({"libcamera:" + std::to_string(i),
                        c.id + ", model '" + c.model + "', pixel array " +
                            std::to_string(c.pixel_array_width) + "x" +
                            std::to_string(c.pixel_array_height)});
      }
      return list;
    }});

}  // namespace

}  // namespace platform
}  // namespace vloc
