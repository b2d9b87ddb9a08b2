// libFuzzer target: localize_server's request parsing
// (samples/localize_server/request.cc), two ways, chosen by the first byte:
//   even: the rest is raw HTTP, given to httplib's own server-side parser
//         (Server::process_request over an in-memory Stream: no socket), with
//         the server's routes; POST /localize runs ParseLocalizeRequest on
//         whatever httplib parsed (query string, headers, multipart or raw body).
//         Requests follow one another as on a keep-alive connection.
//   odd:  the rest is "query\ncontent-type\nbody", put into an
//         httplib::Request by hand, then ParseLocalizeRequest: the parameters,
//         the multipart field lookup and the image header checks, without
//         httplib's parser in the way.
// libcpp-httplib is Debian's (uninstrumented) build: a fault inside it shows
// as a crash, not as an ASan report or coverage; our code is instrumented.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "request.h"

namespace {

class BufferStream : public httplib::Stream {
 public:
  BufferStream(const char* data, size_t size) : data_(data), size_(size) {}
  bool is_readable() const override { return pos_ < size_; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const size_t n = std::min(size, size_ - pos_);
    std::memcpy(ptr, data_ + pos_, n);
    pos_ += n;
    return ssize_t(n);
  }
  ssize_t write(const char*, size_t size) override { return ssize_t(size); }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 1;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 2;
  }
  socket_t socket() const override { return INVALID_SOCKET; }
  size_t remaining() const { return size_ - pos_; }

 private:
  const char* data_;
  size_t size_, pos_ = 0;
};

void Localize(const httplib::Request& req, httplib::Response& res) {
  vloc_server::Limits limits;
  limits.max_body = 1u << 20;
  vloc_server::LocalizeRequest q;
  vloc_server::RequestError error;
  if (!vloc_server::ParseLocalizeRequest(req, limits, &q, &error)) {
    if (error.http_status < 400 || error.http_status > 499 || error.message.empty()) __builtin_trap();
    res.status = error.http_status;
    res.set_content(error.message, "text/plain");
    return;
  }
  // A request that passes has what vloc_localize needs.
  // The intrinsics are given (fx, fy > 0), or none is and the server takes
  // them from EXIF (the camera then holds only the distortion).
  const bool camera_ok = q.intrinsics_from_exif
                             ? q.camera.fx == 0 && q.camera.fy == 0 && q.camera.struct_size != 0
                             : q.camera.fx > 0 && q.camera.fy > 0;
  if (q.image.empty() || q.width == 0 || q.height == 0 || q.width > limits.max_side ||
      q.height > limits.max_side || !camera_ok) {
    __builtin_trap();
  }
  res.set_content("ok", "text/plain");
}

class FuzzServer : public httplib::Server {
 public:
  FuzzServer() {
    set_payload_max_length(1u << 20);
    Post("/localize", Localize);
    Get("/health", [](const httplib::Request&, httplib::Response& res) { res.set_content("ok", "text/plain"); });
  }
  void Serve(const char* data, size_t size) {
    BufferStream strm(data, size);
    for (int i = 0; i < 8 && strm.remaining() > 0; ++i) {
      bool closed = false;
      if (!process_request(strm, false, closed, nullptr) || closed) break;
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const char* p = reinterpret_cast<const char*>(data) + 1;
  const size_t n = size - 1;
  if ((data[0] & 1) == 0) {
    static FuzzServer* server = new FuzzServer;
    server->Serve(p, n);
    return 0;
  }
  const std::string in(p, n);
  const size_t a = in.find('\n');
  const size_t b = a == std::string::npos ? std::string::npos : in.find('\n', a + 1);
  httplib::Request req;
  req.method = "POST";
  req.path = "/localize";
  httplib::detail::parse_query_text(in.substr(0, a), req.params);
  if (a != std::string::npos) req.set_header("Content-Type", in.substr(a + 1, b == std::string::npos ? b : b - a - 1));
  if (b != std::string::npos) req.body = in.substr(b + 1);
  // A multipart Content-Type with form fields taken from the parameters, the
  // body as the image field.
  if (req.is_multipart_form_data()) {
    for (const auto& [k, v] : req.params) req.files.emplace(k, httplib::MultipartFormData{k, v, "", ""});
    if (req.body.size() % 2) req.files.emplace("image", httplib::MultipartFormData{"image", req.body, "i", ""});
    req.params.clear();
  }
  httplib::Response res;
  Localize(req, res);
  return 0;
}
