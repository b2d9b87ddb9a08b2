#include "platform/v4l2/v4l2_source.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "platform/source_util.h"

namespace vloc {
namespace platform {
namespace {

int Xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

std::string ErrnoText(int e) { return std::strerror(e); }

std::string Hex(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%08x", v);
  return b;
}

std::string CString(const uint8_t* s, size_t n) {
  size_t len = 0;
  while (len < n && s[len]) ++len;
  return std::string(reinterpret_cast<const char*>(s), len);
}

std::string JoinFourccs(const std::vector<uint32_t>& v) {
  std::string s;
  for (uint32_t f : v) s += (s.empty() ? "" : ", ") + FourccToString(f);
  return s.empty() ? "none" : s;
}

// Opens `path` and checks it is a single-planar streaming capture device.
Status OpenAndQuery(const std::string& path, int* fd_out, V4l2DeviceInfo* info) {
  *fd_out = -1;
  const int fd = open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return {VLOC_ERROR_IO, "cannot open " + path + ": " + ErrnoText(errno)};
  v4l2_capability cap{};
  if (Xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
    const int e = errno;
    close(fd);
    return {VLOC_ERROR_UNSUPPORTED,
            path + " is not a V4L2 device (VIDIOC_QUERYCAP: " + ErrnoText(e) + ")"};
  }
  const uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  info->path = path;
  info->driver = CString(cap.driver, sizeof(cap.driver));
  info->card = CString(cap.card, sizeof(cap.card));
  info->bus_info = CString(cap.bus_info, sizeof(cap.bus_info));
  info->capabilities = caps;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
    close(fd);
    if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) {
      return {VLOC_ERROR_UNSUPPORTED, path + " (" + info->card +
                                          ") is a multi-planar capture device, which this "
                                          "backend does not support; try libcamera"};
    }
    return {VLOC_ERROR_UNSUPPORTED, path + " (" + info->card + ") is not a video capture node "
                                        "(capabilities " + Hex(caps) + ")"};
  }
  if (!(caps & V4L2_CAP_STREAMING)) {
    close(fd);
    return {VLOC_ERROR_UNSUPPORTED, path + " (" + info->card + ") has no streaming I/O"};
  }
  info->formats.clear();
  for (uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
    V4l2FormatInfo f;
    f.fourcc = d.pixelformat;
    f.description = CString(d.description, sizeof(d.description));
    f.compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    info->formats.push_back(f);
  }
  *fd_out = fd;
  return Status::Ok();
}

const char* ControlName(uint32_t id) {
  switch (id) {
    case V4L2_CID_EXPOSURE_AUTO: return "auto exposure";
    case V4L2_CID_EXPOSURE_ABSOLUTE: return "exposure time (absolute)";
    case V4L2_CID_EXPOSURE: return "exposure";
    case V4L2_CID_GAIN: return "gain";
    case V4L2_CID_AUTOGAIN: return "auto gain";
  }
  return "control";
}

}  // namespace

std::string FourccToString(uint32_t f) {
  std::string s(4, '?');
  for (int i = 0; i < 4; ++i) {
    const char c = char((f >> (8 * i)) & 0xff);
    if (std::isprint(static_cast<unsigned char>(c))) s[size_t(i)] = c;
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

uint32_t FourccFromString(const std::string& t) {
  if (t.empty() || t.size() > 4) return 0;
  std::string s = t;
  s.resize(4, ' ');
  return v4l2_fourcc(s[0], s[1], s[2], s[3]);
}

const std::vector<V4l2FormatMapping>& V4l2FormatTable() {
  static const std::vector<V4l2FormatMapping> kTable = {
      {V4L2_PIX_FMT_GREY, V4l2Conversion::kWrap, VLOC_PIXEL_GRAY8},
      {V4L2_PIX_FMT_NV12, V4l2Conversion::kWrap, VLOC_PIXEL_NV12},
      {V4L2_PIX_FMT_YUYV, V4l2Conversion::kWrap, VLOC_PIXEL_YUYV},
      {V4L2_PIX_FMT_MJPEG, V4l2Conversion::kDecodeJpeg, VLOC_PIXEL_BGR8},
      {V4L2_PIX_FMT_JPEG, V4l2Conversion::kDecodeJpeg, VLOC_PIXEL_BGR8},
  };
  return kTable;
}

V4l2FormatMapping MapV4l2Format(uint32_t fourcc) {
  for (const V4l2FormatMapping& m : V4l2FormatTable()) {
    if (m.fourcc == fourcc) return m;
  }
  return {fourcc, V4l2Conversion::kUnsupported, VLOC_PIXEL_GRAY8};
}

uint32_t ChooseV4l2Format(const std::vector<uint32_t>& offered,
                          const std::vector<uint32_t>& preference) {
  std::vector<uint32_t> pref = preference;
  if (pref.empty()) {
    for (const V4l2FormatMapping& m : V4l2FormatTable()) pref.push_back(m.fourcc);
  }
  for (uint32_t f : pref) {
    if (MapV4l2Format(f).conversion == V4l2Conversion::kUnsupported) continue;
    if (std::find(offered.begin(), offered.end(), f) != offered.end()) return f;
  }
  return 0;
}

Status ConvertV4l2Buffer(uint32_t fourcc, const uint8_t* data, size_t bytes_used, uint32_t width,
                         uint32_t height, uint32_t bytes_per_line, bool gray, cv::Mat* decoded,
                         vloc_image* out) {
  const V4l2FormatMapping m = MapV4l2Format(fourcc);
  if (m.conversion == V4l2Conversion::kUnsupported) {
    return {VLOC_ERROR_UNSUPPORTED, "V4L2 format " + FourccToString(fourcc) + " is not supported"};
  }
  if (data == nullptr || width == 0 || height == 0) {
    return {VLOC_ERROR_INVALID_ARGUMENT, "empty V4L2 buffer"};
  }
  *out = vloc_image{};
  out->struct_size = sizeof(*out);
  if (m.conversion == V4l2Conversion::kWrap) {
    const size_t row = size_t(width) * BytesPerPixel(m.format);
    const size_t stride = bytes_per_line ? bytes_per_line : row;
    if (stride < row) {
      return {VLOC_ERROR_INVALID_ARGUMENT, "bytes per line " + std::to_string(stride) +
                                               " is less than a row of " + std::to_string(row)};
    }
    if ((m.format == VLOC_PIXEL_NV12 || m.format == VLOC_PIXEL_YUYV) && (width % 2)) {
      return {VLOC_ERROR_UNSUPPORTED, FourccToString(fourcc) + " needs an even width"};
    }
    size_t needed = stride * height;
    if (m.format == VLOC_PIXEL_NV12) needed += stride * ((size_t(height) + 1) / 2);
    if (bytes_used < needed) {
      return {VLOC_ERROR_IO, "short frame: the buffer holds " + std::to_string(bytes_used) +
                                 " bytes, a " + std::to_string(width) + "x" +
                                 std::to_string(height) + " " + FourccToString(fourcc) +
                                 " frame needs " + std::to_string(needed)};
    }
    out->format = m.format;
    out->width = width;
    out->height = height;
    out->stride = uint32_t(stride);
    out->data = data;
    if (m.format == VLOC_PIXEL_NV12) {
      out->uv_data = data + stride * height;
      out->uv_stride = uint32_t(stride);
    }
    return Status::Ok();
  }
  // JPEG: a frame starts with SOI (FF D8).
  if (bytes_used < 4 || data[0] != 0xFF || data[1] != 0xD8) {
    return {VLOC_ERROR_IO, "the MJPEG buffer does not start with a JPEG marker"};
  }
  const cv::Mat raw(1, int(bytes_used), CV_8UC1, const_cast<uint8_t*>(data));
  *decoded = cv::imdecode(raw, (gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR) | cv::IMREAD_IGNORE_ORIENTATION);
  if (decoded->empty()) return {VLOC_ERROR_IO, "cannot decode an MJPEG frame (corrupt JPEG)"};
  out->format = decoded->channels() == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_BGR8;
  out->width = uint32_t(decoded->cols);
  out->height = uint32_t(decoded->rows);
  out->stride = uint32_t(decoded->step[0]);
  out->data = decoded->data;
  return Status::Ok();
}

Status QueryV4l2Device(const std::string& path, V4l2DeviceInfo* info) {
  int fd = -1;
  Status st = OpenAndQuery(path, &fd, info);
  if (fd >= 0) close(fd);
  return st;
}

std::vector<V4l2DeviceInfo> EnumerateV4l2Devices(const std::string& dev_dir) {
  namespace fs = std::filesystem;
  std::vector<std::pair<long, std::string>> nodes;
  std::error_code ec;
  for (fs::directory_iterator it(dev_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
    if (!std::all_of(name.begin() + 5, name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
      continue;
    }
    nodes.emplace_back(std::stol(name.substr(5)), it->path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<V4l2DeviceInfo> out;
  for (const auto& n : nodes) {
    V4l2DeviceInfo info;
    if (QueryV4l2Device(n.second, &info).ok()) out.push_back(std::move(info));
  }
  return out;
}

// ---------------------------------------------------------------------------

struct V4l2Source::Impl {
  int fd = -1;
  V4l2DeviceInfo info;
  uint32_t fourcc = 0, width = 0, height = 0, bytes_per_line = 0;
  struct Buffer {
    void* start = MAP_FAILED;
    size_t length = 0;
  };
  std::vector<Buffer> buffers;
  bool streaming = false;
  int held = -1;  // index of the buffer the last Frame points into
  cv::Mat decoded;

  ~Impl() {
    if (fd >= 0 && streaming) {
      v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      Xioctl(fd, VIDIOC_STREAMOFF, &type);
    }
    for (Buffer& b : buffers) {
      if (b.start != MAP_FAILED) munmap(b.start, b.length);
    }
    if (fd >= 0) {
      if (!buffers.empty()) {
        v4l2_requestbuffers req{};
        req.count = 0;
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        Xioctl(fd, VIDIOC_REQBUFS, &req);
      }
      close(fd);
    }
  }

  Status Queue(uint32_t index) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    if (Xioctl(fd, VIDIOC_QBUF, &b) != 0) {
      return {VLOC_ERROR_IO, info.path + ": VIDIOC_QBUF: " + ErrnoText(errno)};
    }
    return Status::Ok();
  }
};

V4l2Source::V4l2Source(V4l2Options options) : options_(std::move(options)) {}
V4l2Source::~V4l2Source() = default;

uint32_t V4l2Source::fourcc() const { return impl_ ? impl_->fourcc : 0; }
uint32_t V4l2Source::width() const { return impl_ ? impl_->width : 0; }
uint32_t V4l2Source::height() const { return impl_ ? impl_->height : 0; }
uint32_t V4l2Source::bytes_per_line() const { return impl_ ? impl_->bytes_per_line : 0; }

std::string V4l2Source::Describe() const {
  std::string d = "v4l2 " + options_.device;
  if (impl_) {
    d += " (" + impl_->info.card + ", " + impl_->info.driver + ") " +
         FourccToString(impl_->fourcc) + " " + std::to_string(impl_->width) + "x" +
         std::to_string(impl_->height);
  }
  return d;
}

Status V4l2Source::Open() {
  if (impl_) return {VLOC_ERROR_INVALID_ARGUMENT, options_.device + " is already open"};
  auto impl = std::make_unique<Impl>();
  Status st = OpenAndQuery(options_.device, &impl->fd, &impl->info);
  if (!st.ok()) return st;
  const std::string& path = options_.device;

  std::vector<uint32_t> offered;
  for (const V4l2FormatInfo& f : impl->info.formats) offered.push_back(f.fourcc);
  const uint32_t chosen = ChooseV4l2Format(offered, options_.formats);
  if (chosen == 0) {
    std::vector<uint32_t> wanted = options_.formats;
    if (wanted.empty()) {
      for (const V4l2FormatMapping& m : V4l2FormatTable()) wanted.push_back(m.fourcc);
    }
    return {VLOC_ERROR_UNSUPPORTED, path + " offers " + JoinFourccs(offered) + "; none of " +
                                        JoinFourccs(wanted)};
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(impl->fd, VIDIOC_G_FMT, &fmt) != 0) {
    return {VLOC_ERROR_IO, path + ": VIDIOC_G_FMT: " + ErrnoText(errno)};
  }
  if (options_.width && options_.height) {
    fmt.fmt.pix.width = options_.width;
    fmt.fmt.pix.height = options_.height;
  }
  fmt.fmt.pix.pixelformat = chosen;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  fmt.fmt.pix.bytesperline = 0;  // let the driver choose
  if (Xioctl(impl->fd, VIDIOC_S_FMT, &fmt) != 0) {
    const int e = errno;
    return {VLOC_ERROR_IO, path + ": VIDIOC_S_FMT " + FourccToString(chosen) + ": " + ErrnoText(e) +
                               (e == EBUSY ? " (another program is using the camera)" : "")};
  }
  // Read back what the driver settled on.
  if (Xioctl(impl->fd, VIDIOC_G_FMT, &fmt) != 0) {
    return {VLOC_ERROR_IO, path + ": VIDIOC_G_FMT: " + ErrnoText(errno)};
  }
  if (MapV4l2Format(fmt.fmt.pix.pixelformat).conversion == V4l2Conversion::kUnsupported) {
    return {VLOC_ERROR_UNSUPPORTED, path + " switched to " +
                                        FourccToString(fmt.fmt.pix.pixelformat) +
                                        ", which is not supported"};
  }
  impl->fourcc = fmt.fmt.pix.pixelformat;
  impl->width = fmt.fmt.pix.width;
  impl->height = fmt.fmt.pix.height;
  impl->bytes_per_line = fmt.fmt.pix.bytesperline;

  if (options_.fps) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (Xioctl(impl->fd, VIDIOC_G_PARM, &parm) == 0 &&
        (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
      parm.parm.capture.timeperframe.numerator = 1;
      parm.parm.capture.timeperframe.denominator = options_.fps;
      Xioctl(impl->fd, VIDIOC_S_PARM, &parm);  // the driver picks the nearest rate
    }
  }

  v4l2_requestbuffers req{};
  req.count = std::max<uint32_t>(2, options_.buffer_count);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(impl->fd, VIDIOC_REQBUFS, &req) != 0) {
    const int e = errno;
    return {e == EINVAL ? VLOC_ERROR_UNSUPPORTED : VLOC_ERROR_IO,
            path + ": VIDIOC_REQBUFS (memory-mapped buffers): " + ErrnoText(e)};
  }
  if (req.count < 2) {
    return {VLOC_ERROR_OUT_OF_MEMORY, path + ": the driver gave only " +
                                          std::to_string(req.count) + " buffer(s)"};
  }
  impl->buffers.resize(req.count);
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (Xioctl(impl->fd, VIDIOC_QUERYBUF, &b) != 0) {
      return {VLOC_ERROR_IO, path + ": VIDIOC_QUERYBUF: " + ErrnoText(errno)};
    }
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, impl->fd, b.m.offset);
    if (p == MAP_FAILED) return {VLOC_ERROR_IO, path + ": mmap: " + ErrnoText(errno)};
    impl->buffers[i].start = p;
    impl->buffers[i].length = b.length;
  }
  impl_ = std::move(impl);
  return Status::Ok();
}

Status V4l2Source::Start() {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "Start() before a successful Open()"};
  if (impl_->streaming) return Status::Ok();
  for (uint32_t i = 0; i < impl_->buffers.size(); ++i) {
    Status st = impl_->Queue(i);
    if (!st.ok()) return st;
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(impl_->fd, VIDIOC_STREAMON, &type) != 0) {
    return {VLOC_ERROR_IO, options_.device + ": VIDIOC_STREAMON: " + ErrnoText(errno)};
  }
  impl_->streaming = true;
  return Status::Ok();
}

Status V4l2Source::Next(Frame* out, int timeout_ms, NextResult* result) {
  *result = NextResult::kTimeout;
  if (!impl_ || !impl_->streaming) return {VLOC_ERROR_INVALID_ARGUMENT, "Next() before Start()"};
  Impl& s = *impl_;
  if (s.held >= 0) {
    const int idx = s.held;
    s.held = -1;
    Status st = s.Queue(uint32_t(idx));
    if (!st.ok()) return st;
  }
  pollfd p{};
  p.fd = s.fd;
  p.events = POLLIN;
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return Status::Ok();
    return {VLOC_ERROR_IO, options_.device + ": poll: " + ErrnoText(errno)};
  }
  if (r == 0) return Status::Ok();
  if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
    if (!(p.revents & POLLIN)) {
      return {VLOC_ERROR_IO, options_.device + ": the device reported an error (unplugged?)"};
    }
  }
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (Xioctl(s.fd, VIDIOC_DQBUF, &b) != 0) {
    if (errno == EAGAIN) return Status::Ok();
    return {VLOC_ERROR_IO, options_.device + ": VIDIOC_DQBUF: " + ErrnoText(errno)};
  }
  if (b.index >= s.buffers.size()) {
    return {VLOC_ERROR_INTERNAL, options_.device + ": the driver returned buffer " +
                                     std::to_string(b.index)};
  }
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    // A corrupted frame: give the buffer back and report nothing this time.
    return s.Queue(b.index);
  }
  s.held = int(b.index);
  const Impl::Buffer& buf = s.buffers[b.index];
  const size_t used = b.bytesused ? std::min<size_t>(b.bytesused, buf.length) : buf.length;
  Frame f;
  Status st = ConvertV4l2Buffer(s.fourcc, static_cast<const uint8_t*>(buf.start), used, s.width,
                                s.height, s.bytes_per_line, options_.gray, &s.decoded, &f.image);
  if (!st.ok()) return st;
  f.timestamp_ns = int64_t(b.timestamp.tv_sec) * 1000000000LL + int64_t(b.timestamp.tv_usec) * 1000;
  f.sequence = b.sequence;
  return DeliverFrame(std::move(f), options_.has_camera, options_.camera, options_.width,
                      options_.height, out, result);
}

void V4l2Source::Stop() {
  if (!impl_ || !impl_->streaming) return;
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  Xioctl(impl_->fd, VIDIOC_STREAMOFF, &type);  // also takes every buffer back
  impl_->streaming = false;
  impl_->held = -1;
  impl_->decoded.release();
}

Status V4l2Source::QueryControl(uint32_t id, V4l2ControlInfo* info) const {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "controls need an open device"};
  v4l2_queryctrl q{};
  q.id = id;
  if (Xioctl(impl_->fd, VIDIOC_QUERYCTRL, &q) != 0) {
    return {VLOC_ERROR_UNSUPPORTED, options_.device + " has no " + ControlName(id) + " control (" +
                                        Hex(id) + ")"};
  }
  info->id = q.id;
  info->name = CString(q.name, sizeof(q.name));
  info->type = q.type;
  info->minimum = q.minimum;
  info->maximum = q.maximum;
  info->step = q.step;
  info->default_value = q.default_value;
  info->disabled = (q.flags & V4L2_CTRL_FLAG_DISABLED) != 0;
  info->read_only = (q.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0;
  return Status::Ok();
}

Status V4l2Source::GetControl(uint32_t id, int32_t* value) const {
  if (!impl_) return {VLOC_ERROR_INVALID_ARGUMENT, "controls need an open device"};
  v4l2_control c{};
  c.id = id;
  if (Xioctl(impl_->fd, VIDIOC_G_CTRL, &c) != 0) {
    return {VLOC_ERROR_IO, options_.device + ": VIDIOC_G_CTRL " + ControlName(id) + ": " +
                               ErrnoText(errno)};
  }
  *value = c.value;
  return Status::Ok();
}

Status V4l2Source::SetControl(uint32_t id, int32_t value) {
  V4l2ControlInfo info;
  Status st = QueryControl(id, &info);
  if (!st.ok()) return st;
  if (info.disabled || info.read_only) {
    return {VLOC_ERROR_UNSUPPORTED, options_.device + ": " + info.name + " cannot be set"};
  }
  if (value < info.minimum || value > info.maximum) {
    return {VLOC_ERROR_INVALID_ARGUMENT, options_.device + ": " + info.name + " takes " +
                                             std::to_string(info.minimum) + " to " +
                                             std::to_string(info.maximum) + ", not " +
                                             std::to_string(value)};
  }
  v4l2_control c{};
  c.id = id;
  c.value = value;
  if (Xioctl(impl_->fd, VIDIOC_S_CTRL, &c) != 0) {
    const int e = errno;
    return {VLOC_ERROR_IO, options_.device + ": VIDIOC_S_CTRL " + info.name + " = " +
                               std::to_string(value) + ": " + ErrnoText(e) +
                               (e == EACCES || e == EBUSY
                                    ? " (inactive: e.g. exposure while auto exposure is on)"
                                    : "")};
  }
  return Status::Ok();
}

Status V4l2Source::SetAutoExposure(bool on) {
  if (!on) return SetControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL);
  Status st = SetControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_AUTO);
  if (st.ok() || st.code == VLOC_ERROR_UNSUPPORTED) return st;
  // UVC cameras offer only MANUAL and APERTURE_PRIORITY.
  return SetControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY);
}

Status V4l2Source::SetExposure100us(int32_t value) {
  return SetControl(V4L2_CID_EXPOSURE_ABSOLUTE, value);
}

Status V4l2Source::SetGain(int32_t value) { return SetControl(V4L2_CID_GAIN, value); }

namespace {

const FrameBackendRegistrar kV4l2({
    "v4l2", "a Video4Linux2 capture device (v4l2:/dev/video0)",
    [](const std::string& location, const SourceOptions& o, std::unique_ptr<FrameSource>* out) {
      V4l2Options v;
      if (!location.empty()) v.device = location;
      v.width = o.width;
      v.height = o.height;
      for (const std::string& name : o.formats) {
        const uint32_t fourcc = FourccFromString(name);
        if (fourcc == 0) {
          return Status{VLOC_ERROR_INVALID_ARGUMENT,
                        "v4l2: a pixel format is a four-character code such as YUYV, not '" + name + "'"};
        }
        v.formats.push_back(fourcc);
      }
      if (o.buffer_count) v.buffer_count = o.buffer_count;
      v.gray = o.gray;
      v.has_camera = o.has_camera;
      v.camera = o.camera;
      *out = std::make_unique<V4l2Source>(v);
      return Status::Ok();
    },
    [] {
      std::vector<DeviceInfo> list;
      for (const V4l2DeviceInfo& d : EnumerateV4l2Devices()) {
        std::string formats;
        for (const V4l2FormatInfo& f : d.formats) {
          formats += (formats.empty() ? "" : " ") + FourccToString(f.fourcc);
        }
        list.push_back({"v4l2:" + d.path, d.card + " (" + d.driver + ", " + d.bus_info +
                                              ") formats: " + formats});
      }
      return list;
    }});

}  // namespace

}  // namespace platform
}  // namespace vloc
