// localize_server: the off-board mode (the SPRING D2.1 report's server). A
// device sends a JPEG or PNG frame with its intrinsics (and, if it has one,
// its accelerometer reading); the server localises it against its maps (one
// --map, or several: floors, wings, buildings) and answers with the pose as
// JSON, over HTTPS with --cert and --key, or plain HTTP on loopback.
//
//   POST /localize   body: the image itself (any Content-Type), or
//                    multipart/form-data with the image in the field "image".
//                    Parameters, as query parameters or form fields:
//                      fx, fy, cx, cy        pixels of the image sent (when none is
//                                            given: from the JPEG's EXIF focal length)
//                      k1, k2, p1, p2        OPENCV distortion (optional)
//                      gravity=x,y,z         accelerometer at rest, camera frame,
//                                            m/s^2 (optional)
//                      gravity_kind=accelerometer|direction (default accelerometer)
//                      map=N                 the map to search first (index in
//                                            --map order; default: all of them)
//                      map_only=1            search map N alone
//   GET /health      the maps and the limits.
//
// Answers: 200 with {"status": "ok" | "not localised", "refusal" (why not:
// vloc_refusal_str, null when ok), "retried" (the first try was refused and
// the oblique retry ran), pose (qw..qz, tx..tz
// world to camera, "position" the camera centre), confidence,
// "confidence_calibrated", "map" {index, path} of the answering map,
// "intrinsics" (request or exif), "times_ms", ...}; 400 bad or missing parameters, an image that is
// neither JPEG nor PNG or does not decode; 408 a request whose headers or body
// did not arrive within --header-timeout / --body-timeout; 413 a body over
// --max-body-mb (as soon as its Content-Length says so) or an image over
// --max-side pixels a side; 415 a raw image sent as
// application/x-www-form-urlencoded (curl's default for --data-binary); 422 an
// image the SDK refuses (the message says why); 503 every localizer busy for
// --busy-timeout (with Retry-After), or the server stopping; 500 a fault on the
// server's side; 404 unknown path; 405 wrong method. Every error body is
// {"error": "...", "code": N}. Request parsing is request.{h,cc}.
//
// It binds 127.0.0.1 by default. Any other address needs HTTPS (--cert, --key;
// TLS 1.2 or newer, through OpenSSL, tls.h), or --allow-remote for plain HTTP
// behind a proxy that terminates TLS; there is no client authentication. A
// plain-HTTP request to an HTTPS port is answered 400 in plain HTTP, saying
// so. The TLS handshake is due within --header-timeout. Each open connection holds one of --connections
// threads; deadlines on headers and bodies bound how long a slow client holds
// one, and at most half of them wait for a localizer, so GET /health answers
// while every localizer is busy. Each of the --threads localizers has a thread
// of its own, where a request's image is decoded and localised (a localizer
// belongs to one thread at a time; the map is shared). SIGINT or SIGTERM stops
// it within seconds, even with requests in flight.
//
// Public headers only (vloc/vloc.h), with CLI11 for the arguments and
// nlohmann-json for every body it writes: this folder builds on its own
// against an installed vloc (README.md).
#include <arpa/inet.h>
#include <httplib.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <malloc.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "exif_intrinsics.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <functional>
#include <memory>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "request.h"
#include "tls.h"
#include "vloc/vloc.h"

namespace {

using Json = nlohmann::ordered_json;

int Fail(const std::string& msg) {
  std::fprintf(stderr, "localize_server: %s\n", msg.c_str());
  return 1;
}

// Milliseconds since `start`, to 0.01 ms.
double MsSince(std::chrono::steady_clock::time_point start) {
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return std::round(ms * 100) / 100;
}

void SendJson(httplib::Response& res, int code, const Json& body) {
  res.status = code;
  // Invalid UTF-8 (from an image name, say) is replaced, never thrown on.
  res.set_content(body.dump(-1, ' ', false, Json::error_handler_t::replace) + "\n",
                  "application/json");
}

void SendError(httplib::Response& res, int code, const std::string& message) {
  SendJson(res, code, Json{{"error", message}, {"code", code}});
}

// The one place localizers are made, on one map or several: the message says
// which option is wrong.
vloc_status CreateLocalizer(const std::vector<const vloc_map*>& maps,
                            const vloc_localizer_options& options, vloc_localizer** out,
                            std::string* error) {
  char message[256] = "";
  const vloc_status st =
      maps.size() == 1
          ? vloc_localizer_create(maps[0], &options, out, message, sizeof(message))
          : vloc_localizer_create_multi(maps.data(), uint32_t(maps.size()), &options, out,
                                        message, sizeof(message));
  if (st != VLOC_OK) {
    *error = std::string("cannot create a localizer: ") + message + " (" + vloc_status_str(st) + ")";
  }
  return st;
}

bool IsLoopback(const std::string& host) {
  if (host == "localhost") return true;
  in_addr a4{};
  if (inet_pton(AF_INET, host.c_str(), &a4) == 1) return (ntohl(a4.s_addr) >> 24) == 127;
  in6_addr a6{};
  if (inet_pton(AF_INET6, host.c_str(), &a6) == 1) return IN6_IS_ADDR_LOOPBACK(&a6);
  return false;
}

// The localizers, each on a thread of its own: a request's decode and
// localisation are handed to a free one, and the connection thread waits for
// the answer. A request waits to start at most `wait`, and only while fewer
// than `max_waiting` others wait, so that a queue of localisations never takes
// every connection thread (GET /health must still answer) and never waits
// without bound. Keeping the heavy work on these few threads also keeps its
// memory in their few malloc arenas, whichever connection thread asked.
class LocalizerWorkers {
 public:
  using Work = std::function<void(vloc_localizer*)>;
  enum class Outcome { kDone, kBusy, kStopping };

  ~LocalizerWorkers() {
    Close();
    for (std::thread& t : threads_) t.join();
    for (vloc_localizer* l : localizers_) vloc_localizer_destroy(l);
  }
  vloc_status Create(const std::vector<const vloc_map*>& maps, const vloc_localizer_options& opt,
                     unsigned n, std::chrono::milliseconds wait, size_t max_waiting,
                     std::string* error) {
    wait_ = wait;
    max_waiting_ = max_waiting;
    for (unsigned i = 0; i < n; ++i) {
      vloc_localizer* l = nullptr;
      const vloc_status s = CreateLocalizer(maps, opt, &l, error);
      if (s != VLOC_OK) return s;
      localizers_.push_back(l);
    }
    for (vloc_localizer* l : localizers_) threads_.emplace_back([this, l] { Serve(l); });
    return VLOC_OK;
  }
  // Runs `work` on a localizer's thread and returns once it has run, or
  // without running it when every localizer stays busy or the server stops.
  Outcome Run(const Work& work) {
    auto job = std::make_shared<Job>();
    job->work = &work;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) return Outcome::kStopping;
      if (queue_.size() >= max_waiting_) return Outcome::kBusy;
      queue_.push_back(job);
    }
    cond_.notify_one();
    std::unique_lock<std::mutex> lock(job->mutex);
    if (!job->cond.wait_for(lock, wait_, [&] { return job->started || job->cancelled; })) {
      job->cancelled = true;  // the worker skips it
    }
    if (job->cancelled) return closed() ? Outcome::kStopping : Outcome::kBusy;
    job->cond.wait(lock, [&] { return job->done; });
    return Outcome::kDone;
  }
  // Refuses new work and cancels what waits; what runs finishes.
  void Close() {
    std::deque<std::shared_ptr<Job>> waiting;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      waiting.swap(queue_);
    }
    cond_.notify_all();
    for (const auto& job : waiting) {
      std::lock_guard<std::mutex> lock(job->mutex);
      job->cancelled = true;
      job->cond.notify_all();
    }
  }
  bool closed() {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }

 private:
  struct Job {
    const Work* work = nullptr;
    std::mutex mutex;
    std::condition_variable cond;
    bool started = false, cancelled = false, done = false;
  };
  void Serve(vloc_localizer* loc) {
    for (;;) {
      std::shared_ptr<Job> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cond_.wait(lock, [&] { return closed_ || !queue_.empty(); });
        if (queue_.empty()) return;  // closed
        job = queue_.front();
        queue_.pop_front();
      }
      {
        std::lock_guard<std::mutex> lock(job->mutex);
        if (job->cancelled) continue;
        job->started = true;
      }
      job->cond.notify_all();
      try {
        (*job->work)(loc);
      } catch (...) {
        // The work writes its own outcome; an exception leaves it unset (500).
      }
      {
        std::lock_guard<std::mutex> lock(job->mutex);
        job->done = true;
      }
      job->cond.notify_all();
#ifdef __GLIBC__
      // A localisation allocates and frees tens of megabytes in pieces below
      // the mmap threshold; glibc keeps the freed pages resident (an arena
      // shrinks only from its top) unless asked. Done after the answer is
      // handed over, so the client does not wait for it.
      malloc_trim(0);
#endif
    }
  }

  std::mutex mutex_;
  std::condition_variable cond_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::vector<vloc_localizer*> localizers_;
  std::vector<std::thread> threads_;
  std::chrono::milliseconds wait_{10000};
  size_t max_waiting_ = 8;
  bool closed_ = false;
};

// How long a client may take. httplib's own read timeout is per recv(), so a
// client sending a byte just inside it holds a connection thread for as long
// as it likes; here a request's headers must all arrive within `headers` of its
// first byte (of the accept, for a connection's first request), its body within
// `body` of the end of the headers.
struct Timeouts {
  std::chrono::milliseconds read{5000};        // silence between bytes
  std::chrono::milliseconds headers{10000};    // request line and headers, whole
  std::chrono::milliseconds body{60000};       // the body, whole
  std::chrono::milliseconds keep_alive{5000};  // idle between requests
  std::chrono::milliseconds write{10000};      // a response's silence on a full socket
  std::chrono::milliseconds drain{5000};       // reading the rest of a refused body
};

using Clock = std::chrono::steady_clock;

// One accepted socket as an httplib::Stream, with the deadlines above. Every
// wait is sliced to 50 ms so that a stopping server is noticed at once.
class ConnectionStream : public httplib::Stream {
 public:
  ConnectionStream(int sock, const Timeouts& t, const std::atomic<bool>& stopping)
      : sock_(sock), t_(t), stopping_(stopping) {}

  // A request starts: its headers are due by `deadline`.
  void BeginRequest(Clock::time_point deadline) {
    deadline_ = deadline;
    headers_done_ = false;
    timed_out_ = false;
    close_after_ = false;
    drain_bytes_ = 0;
  }
  // Called from the pre-routing handler: the headers are in, the body is due.
  void HeadersDone() {
    headers_done_ = true;
    deadline_ = Clock::now() + t_.body;
  }
  // The response goes out before the body was read: close the connection after
  // it, reading up to `drain` bytes of the body first so that a client still
  // sending sees the response rather than a reset.
  void CloseAfterResponse(uint64_t drain) {
    close_after_ = true;
    drain_bytes_ = drain;
  }
  bool timed_out() const { return timed_out_; }
  bool headers_done() const { return headers_done_; }
  // HTTPS: the connection's TLS session (TlsContext::Accept made the socket
  // non-blocking); every read and write goes through it from then on.
  void SetTls(SSL* ssl) { ssl_ = ssl; }
  bool close_after() const { return close_after_; }
  uint64_t drain_bytes() const { return drain_bytes_; }
  uint64_t bytes_written() const { return bytes_written_; }

  // Waits until a byte is buffered or readable, up to `until`; false on
  // timeout, stop or error.
  bool WaitReadable(Clock::time_point until) const {
    if (begin_ < end_) return true;
    if (ssl_ != nullptr && SSL_pending(ssl_) > 0) return true;  // decrypted, not yet read
    return vloc_server::WaitForSocket(sock_, POLLIN, until, &stopping_);
  }

  bool is_readable() const override { return WaitReadable(ReadUntil()); }
  bool is_writable() const override { return WaitWritable(Clock::now() + t_.write); }

  ssize_t read(char* ptr, size_t size) override {
    if (begin_ == end_) {
      const Clock::time_point until = ReadUntil();
      if (!WaitReadable(until)) {
        // Late (the deadline) or silent (the read timeout): a 408 either way.
        if (!stopping_ && Clock::now() >= until) timed_out_ = true;
        return -1;
      }
      // Large reads go straight to the caller. Over TLS, poll's readable may
      // be part of a record: Recv waits for the rest until the same deadline.
      const bool direct = size >= sizeof(buf_);
      const ssize_t n = direct ? Recv(ptr, size, until) : Recv(buf_, sizeof(buf_), until);
      if (n < 0 && !stopping_ && Clock::now() >= until) timed_out_ = true;
      if (direct || n <= 0) return n;
      begin_ = 0;
      end_ = size_t(n);
    }
    const size_t n = std::min(size, end_ - begin_);
    std::memcpy(ptr, buf_ + begin_, n);
    begin_ += n;
    return ssize_t(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    size_t done = 0;
    while (done < size) {
      if (!WaitWritable(Clock::now() + t_.write)) return done ? ssize_t(done) : -1;
      const ssize_t n = Send(ptr + done, size - done);
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        return done ? ssize_t(done) : -1;
      }
      done += size_t(n);
    }
    bytes_written_ += done;
    return ssize_t(done);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    Name(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    Name(::getsockname, ip, port);
  }
  socket_t socket() const override { return sock_; }

  // Reads and discards up to `bytes` (what is buffered first), for at most `for_`.
  void Drain(uint64_t bytes, std::chrono::milliseconds for_) {
    bytes -= std::min<uint64_t>(bytes, end_ - begin_);
    begin_ = end_ = 0;
    const auto until = Clock::now() + for_;
    char sink[16384];
    while (bytes > 0 && WaitReadable(until)) {
      const ssize_t n = Recv(sink, size_t(std::min<uint64_t>(bytes, sizeof(sink))), until);
      if (n <= 0) break;
      bytes -= uint64_t(n);
    }
  }

 private:
  Clock::time_point ReadUntil() const { return std::min(deadline_, Clock::now() + t_.read); }
  // What recv(2) returns; over TLS, SSL_read, waiting for a whole record up
  // to `until` (-1 after it, as for a silent client).
  ssize_t Recv(char* ptr, size_t size, Clock::time_point until) {
    if (ssl_ == nullptr) {
      for (;;) {
        const ssize_t n = ::recv(sock_, ptr, size, 0);
        if (n < 0 && errno == EINTR) continue;
        return n;
      }
    }
    const int want = int(std::min<size_t>(size, 1 << 30));
    for (;;) {
      ERR_clear_error();
      const int n = SSL_read(ssl_, ptr, want);
      if (n > 0) return n;
      const int e = SSL_get_error(ssl_, n);
      if (e == SSL_ERROR_ZERO_RETURN) return 0;
      const short events = e == SSL_ERROR_WANT_READ ? POLLIN : e == SSL_ERROR_WANT_WRITE ? POLLOUT : 0;
      if (events == 0 || !vloc_server::WaitForSocket(sock_, events, until, &stopping_)) {
        return -1;
      }
    }
  }
  // What send(2) returns; over TLS, SSL_write (partial writes allowed), with
  // the write timeout for what the session must read or write first.
  ssize_t Send(const char* ptr, size_t size) {
    if (ssl_ == nullptr) return ::send(sock_, ptr, size, MSG_NOSIGNAL);
    const int want = int(std::min<size_t>(size, 1 << 30));
    const Clock::time_point until = Clock::now() + t_.write;
    for (;;) {
      ERR_clear_error();
      const int n = SSL_write(ssl_, ptr, want);
      if (n > 0) return n;
      const int e = SSL_get_error(ssl_, n);
      const short events = e == SSL_ERROR_WANT_READ ? POLLIN : e == SSL_ERROR_WANT_WRITE ? POLLOUT : 0;
      if (events == 0 || !vloc_server::WaitForSocket(sock_, events, until, nullptr)) {
        errno = EPIPE;
        return -1;
      }
    }
  }
  // A client that reads nothing is given the write timeout even while stopping.
  bool WaitWritable(Clock::time_point until) const {
    return vloc_server::WaitForSocket(sock_, POLLOUT, until, nullptr);
  }
  template <class F>
  void Name(F f, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof(a);
    ip.clear();
    port = 0;
    if (f(sock_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return;
    char host[INET6_ADDRSTRLEN] = "";
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      inet_ntop(AF_INET, &v4->sin_addr, host, sizeof(host));
      port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof(host));
      port = ntohs(v6->sin6_port);
    }
    ip = host;
  }

  int sock_;
  const Timeouts& t_;
  const std::atomic<bool>& stopping_;
  Clock::time_point deadline_ = Clock::now();
  bool headers_done_ = false, timed_out_ = false, close_after_ = false;
  uint64_t drain_bytes_ = 0, bytes_written_ = 0;
  SSL* ssl_ = nullptr;
  char buf_[4096];
  size_t begin_ = 0, end_ = 0;
};

// The connection being served on this thread: handlers run on it, so the
// pre-routing and error handlers reach its stream through this.
thread_local ConnectionStream* t_connection = nullptr;

// httplib::Server with its connection loop replaced by one over
// ConnectionStream (httplib keeps process_request for exactly this; the
// private virtual process_and_close_socket may still be overridden).
class Server : public httplib::Server {
 public:
  // `tls`: HTTPS with that context (outlives the server); nullptr: plain HTTP.
  Server(const Timeouts& t, const vloc_server::TlsContext* tls, bool log)
      : timeouts_(t), tls_(tls), log_(log) {}
  // Async-signal-unsafe; called from the signal thread. Wakes every wait.
  void Stop() {
    stopping_ = true;
    stop();
  }
  bool stopping() const { return stopping_; }
  // httplib listens with a backlog of 5: a burst of connections overflows it
  // and each one dropped waits a second for its SYN to be resent. listen()
  // again on the bound socket sets the backlog (Linux, POSIX).
  void WidenBacklog() {
    const socket_t sock = svr_sock_;
    if (sock != INVALID_SOCKET) ::listen(sock, SOMAXCONN);
  }
  const Timeouts& timeouts() const { return timeouts_; }

 private:
  bool process_and_close_socket(socket_t sock) override {
    // Headers and body go out in separate writes: without this, Nagle and the
    // client's delayed ACK add 40 ms to every response.
    const int one = 1;
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    ConnectionStream strm(sock, timeouts_, stopping_);
    SSL* ssl = nullptr;
    if (tls_ != nullptr && !Handshake(sock, strm, &ssl)) {
      ::shutdown(sock, SHUT_RDWR);
      ::close(sock);
      return false;
    }
    t_connection = &strm;
    bool ret = false;
    const size_t max_requests = 100;
    for (size_t n = 0; n < max_requests && !stopping_; ++n) {
      const auto start = Clock::now();
      // The first request's headers are due from when a thread takes the
      // connection; later ones wait for their first byte up to the keep-alive
      // timeout, then have the same time for their headers.
      if (n > 0 && !strm.WaitReadable(start + timeouts_.keep_alive)) break;
      strm.BeginRequest(Clock::now() + timeouts_.headers);
      bool connection_closed = false;
      const uint64_t written_before = strm.bytes_written();
      ret = process_request(strm, /*close_connection=*/n + 1 == max_requests || stopping_,
                            connection_closed, nullptr);
      if (strm.bytes_written() == written_before && strm.timed_out()) {
        // The request line itself did not arrive in time: httplib writes nothing then.
        const std::string body = Json{{"error", TimeoutMessage(strm)}, {"code", 408}}.dump() + "\n";
        const std::string head = "HTTP/1.1 408 Request Timeout\r\nContent-Type: application/json\r\n"
                                 "Connection: close\r\nContent-Length: " +
                                 std::to_string(body.size()) + "\r\n\r\n";
        strm.write(head.data(), head.size());
        strm.write(body.data(), body.size());
        break;
      }
      if (!ret || connection_closed || strm.close_after() || strm.timed_out()) break;
    }
    if (strm.close_after()) {
      if (ssl != nullptr) (void)SSL_shutdown(ssl);  // close_notify before the FIN
      ::shutdown(sock, SHUT_WR);
      strm.Drain(strm.drain_bytes(), timeouts_.drain);
    }
    t_connection = nullptr;
    vloc_server::TlsContext::Close(ssl);
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ret;
  }

  // The TLS handshake, due within the header timeout of the accept. A client
  // that spoke plain HTTP to this port is told so in plain HTTP.
  bool Handshake(int sock, ConnectionStream& strm, SSL** ssl) {
    std::string why;
    const auto outcome =
        tls_->Accept(sock, Clock::now() + timeouts_.headers, stopping_, ssl, &why);
    if (outcome == vloc_server::TlsContext::Handshake::kDone) {
      strm.SetTls(*ssl);
      return true;
    }
    if (outcome == vloc_server::TlsContext::Handshake::kPlainHttp) {
      const std::string body =
          Json{{"error", "this port serves HTTPS: send the request to https://, not http://"},
               {"code", 400}}
              .dump() +
          "\n";
      const std::string text = "HTTP/1.1 400 Bad Request\r\nContent-Type: application/json\r\n"
                               "Connection: close\r\nContent-Length: " +
                               std::to_string(body.size()) + "\r\n\r\n" + body;
      size_t sent = 0;
      while (sent < text.size() &&
             vloc_server::WaitForSocket(sock, POLLOUT, Clock::now() + timeouts_.write, nullptr)) {
        const ssize_t n = ::send(sock, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
        if (n <= 0) break;
        sent += size_t(n);
      }
    }
    if (log_) {
      std::string ip;
      int port = 0;
      strm.get_remote_ip_and_port(ip, port);
      std::fprintf(stderr, "localize_server: TLS handshake with %s:%d failed: %s\n", ip.c_str(),
                   port, why.c_str());
    }
    return false;
  }

 public:
  static std::string TimeoutMessage(const ConnectionStream& strm) {
    return strm.headers_done()
               ? "the request body did not arrive in time (see body_timeout_s in GET /health); send it at once"
               : "the request headers did not arrive in time (see header_timeout_s in GET /health); send them at once";
  }

 private:
  Timeouts timeouts_;
  const vloc_server::TlsContext* tls_ = nullptr;
  bool log_ = false;
  std::atomic<bool> stopping_{false};
};

// The maps served, in --map order.
struct ServedMaps {
  std::vector<const vloc_map*> maps;
  std::vector<std::string> paths;
};

void HandleLocalize(const httplib::Request& req, httplib::Response& res, const ServedMaps& served,
                    LocalizerWorkers* workers, const vloc_server::Limits& limits) {
  const auto request_start = std::chrono::steady_clock::now();
  vloc_server::LocalizeRequest q;
  vloc_server::RequestError error;
  if (!vloc_server::ParseLocalizeRequest(req, limits, &q, &error)) {
    return SendError(res, error.http_status, error.message);
  }
  if (q.intrinsics_from_exif) {
    // The header's size is the decoded size (orientation is ignored).
    vloc_camera from_exif{};
    std::string why_not;
    if (!exif_intrinsics::FromJpeg(std::string(q.image), int(q.width), int(q.height), &from_exif,
                                   &why_not)) {
      return SendError(res, 400, why_not);
    }
    from_exif.has_distortion = q.camera.has_distortion;
    from_exif.k1 = q.camera.k1, from_exif.k2 = q.camera.k2;
    from_exif.p1 = q.camera.p1, from_exif.p2 = q.camera.p2;
    q.camera = from_exif;
  }
  // The decode runs on the localizer's thread too: the localizers bound how
  // many decoded images (up to max_side squared, 3 bytes a pixel) exist at once.
  const char* kind_name = q.kind == vloc_server::ImageKind::kJpeg ? "JPEG" : "PNG";
  bool decoded = false;
  double decode_ms = 0;
  uint32_t width = 0, height = 0;
  vloc_result r{};
  r.struct_size = sizeof(r);
  vloc_status st = VLOC_ERROR_INTERNAL;
  std::string why = "the localisation did not run";
  const LocalizerWorkers::Outcome outcome = workers->Run([&](vloc_localizer* loc) {
    const auto decode_start = std::chrono::steady_clock::now();
    const cv::Mat raw(1, int(q.image.size()), CV_8UC1, const_cast<char*>(q.image.data()));
    cv::Mat bgr;
    try {
      bgr = cv::imdecode(raw, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    } catch (const cv::Exception&) {
      bgr.release();
    }
    if (bgr.empty()) return;
    decoded = true;
    decode_ms = MsSince(decode_start);
    vloc_image im{};
    im.struct_size = sizeof(im);
    im.format = VLOC_PIXEL_BGR8;
    im.width = width = uint32_t(bgr.cols);
    im.height = height = uint32_t(bgr.rows);
    im.stride = uint32_t(bgr.step[0]);
    im.data = bgr.data;
    st = vloc_localize_with_hint(loc, &im, &q.camera, q.has_gravity ? &q.gravity : nullptr,
                                 q.has_map_hint ? &q.map_hint : nullptr, &r);
    if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) {
      const char* m = vloc_localizer_last_error(loc);
      why = m && *m ? m : "no message";
    }
  });
  if (outcome == LocalizerWorkers::Outcome::kStopping) {
    return SendError(res, 503, "the server is stopping; retry on another");
  }
  if (outcome == LocalizerWorkers::Outcome::kBusy) {
    res.set_header("Retry-After", "1");
    return SendError(res, 503, "busy: every localizer is in use; retry in a second");
  }
  if (!decoded) {
    return SendError(res, 400, std::string("cannot decode the ") + kind_name +
                                   " image (corrupt or truncated)");
  }
  const int http = vloc_server::HttpStatusForVlocStatus(st);
  if (http != 200) return SendError(res, http, why + " (" + vloc_status_str(st) + ")");
  const bool ok = st == VLOC_OK;
  Json j;
  j["status"] = vloc_status_str(st);
  // Why there is no pose: "ambiguous place" asks for a view of what differs.
  j["refusal"] = ok ? Json(nullptr) : Json(vloc_refusal_str(r.refusal));
  j["retried"] = r.retried != 0;  // the oblique retry gave the answer (or ran and refused too)
  for (const auto& [key, value] : {std::pair<const char*, double>{"qw", r.qw}, {"qx", r.qx},
                                   {"qy", r.qy}, {"qz", r.qz}, {"tx", r.tx}, {"ty", r.ty},
                                   {"tz", r.tz}}) {
    j[key] = ok ? Json(value) : Json(nullptr);
  }
  j["position"] = ok ? Json::array({r.position[0], r.position[1], r.position[2]}) : Json(nullptr);
  const bool have_map = r.map_index < served.maps.size();
  const char* db = have_map && r.db_image_index != UINT32_MAX
                       ? vloc_map_image_name(served.maps[r.map_index], r.db_image_index)
                       : nullptr;
  j["confidence"] = std::round(r.confidence * 1e4) / 1e4;
  // Without a calibrated model the confidence is only monotone in the inliers,
  // not a probability: "ok" at 0.65 then says little, and the client is told so.
  j["confidence_calibrated"] = bool(r.has_calibrated_confidence);
  j["inliers"] = r.num_inliers;
  j["matches"] = r.num_matches;
  j["features"] = r.num_features;
  j["db_image"] = db ? Json(db) : Json(nullptr);
  // The map the pose is in (or the hint is from): its index in --map order.
  j["map"] = have_map ? Json{{"index", r.map_index}, {"path", served.paths[r.map_index]}}
                      : Json(nullptr);
  j["used_gravity"] = bool(r.used_gravity);
  j["intrinsics"] = q.intrinsics_from_exif ? "exif" : "request";
  j["width"] = width;
  j["height"] = height;
  j["times_ms"] = {{"decode", decode_ms},
                   {"convert", r.times.convert_ms},
                   {"extract", r.times.extract_ms},
                   {"search", r.times.search_ms},
                   {"vote", r.times.vote_ms},
                   {"verify", r.times.verify_ms},
                   {"pose", r.times.pose_ms},
                   {"localize", r.times.total_ms},
                   {"request", MsSince(request_start)}};
  SendJson(res, 200, j);
}

struct Args {
  std::vector<std::string> maps;
  std::string host = "127.0.0.1", port_file, solver = "auto", cert, key;
  unsigned port = 8080, threads = 2, connections = 64, max_body_mb = 20, max_side = 8192;
  double busy_timeout = 10, read_timeout = 5, header_timeout = 10, body_timeout = 60;
  unsigned long max_seconds = 0;
  uint32_t max_image_size = 0, max_features = 0;
  bool allow_remote = false, quiet = false;
};

std::chrono::milliseconds Ms(double seconds) {
  return std::chrono::milliseconds(int64_t(std::llround(seconds * 1000)));
}

// How long in-flight requests may take to finish once a stop is asked for;
// after that the process exits anyway.
constexpr int kStopGraceSeconds = 8;

int Run(const Args& a, const sigset_t& stop_signals) {
  const std::string& host = a.host;
  const unsigned long port = a.port;
  const unsigned threads = a.threads;
  vloc_server::Limits limits;
  limits.max_body = size_t(a.max_body_mb) << 20;
  limits.max_side = a.max_side;
  const unsigned long max_seconds = a.max_seconds;
  vloc_localizer_options opt{};
  vloc_localizer_options_default(&opt);
  if (a.max_image_size) opt.max_image_size = a.max_image_size;
  if (a.max_features) opt.max_features = a.max_features;
  opt.solver = a.solver == "pnp"       ? VLOC_SOLVER_PNP
               : a.solver == "upright" ? VLOC_SOLVER_UPRIGHT
                                       : VLOC_SOLVER_AUTO;
  if (a.cert.empty() != a.key.empty()) {
    return Fail(a.cert.empty() ? "--key needs --cert, the certificate it belongs to"
                               : "--cert needs --key, the certificate's private key");
  }
  const bool https = !a.cert.empty();
  if (!IsLoopback(host) && !https && !a.allow_remote) {
    return Fail(host + " is not a loopback address: serve it over HTTPS (--cert FILE --key FILE), "
                "or pass --allow-remote for plain HTTP behind a proxy that terminates TLS");
  }
  vloc_server::TlsContext tls;
  if (https) {
    std::string why;
    if (!tls.Load(a.cert, a.key, &why)) return Fail(why);
  }
  if (a.connections < threads + 2) {
    return Fail("--connections " + std::to_string(a.connections) + " must be at least --threads + 2 (" +
                std::to_string(threads + 2) + "), so that GET /health answers while every localizer is busy");
  }
  const bool quiet = a.quiet;

  // The maps, closed after everything that uses them.
  struct MapsCloser {
    std::vector<vloc_map*> maps;
    ~MapsCloser() {
      for (vloc_map* m : maps) vloc_map_close(m);
    }
  } opened;
  ServedMaps served;
  Json maps_json = Json::array();
  uint32_t total_images = 0;
  char msg[512];
  vloc_status s = VLOC_OK;
  for (const std::string& path : a.maps) {
    vloc_map* map = nullptr;
    s = vloc_map_open(path.c_str(), &map, msg, sizeof(msg));
    if (s != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(s) + ")");
    opened.maps.push_back(map);
    served.maps.push_back(map);
    served.paths.push_back(path);
    vloc_map_info info{};
    info.struct_size = sizeof(info);
    vloc_map_get_info(map, &info);
    total_images += info.num_images;
    maps_json.push_back({{"index", maps_json.size()},
                         {"path", path},
                         {"images", info.num_images},
                         {"points3d", info.num_points3d},
                         {"has_gravity", bool(info.has_gravity)},
                         {"confidence_calibrated", bool(info.has_calibrated_confidence)}});
  }
  limits.num_maps = uint32_t(served.maps.size());
  int rc = 0;
  {
    // Half the connection threads may wait for a localizer; the rest stay free
    // for /health, for refusing bad requests, and for reading bodies.
    const size_t max_waiting = std::max<size_t>(1, (a.connections - threads) / 2);
    auto workers_owner = std::make_unique<LocalizerWorkers>();
    LocalizerWorkers& workers = *workers_owner;
    std::string error;
    s = workers.Create(served.maps, opt, threads, Ms(a.busy_timeout), max_waiting, &error);
    if (s != VLOC_OK) {
      workers_owner.reset();  // the localizers go before their maps
      return Fail(error);
    }

    Timeouts timeouts;
    timeouts.read = Ms(a.read_timeout);
    timeouts.headers = Ms(a.header_timeout);
    timeouts.body = Ms(a.body_timeout);
    timeouts.keep_alive = std::min(timeouts.keep_alive, timeouts.headers);
    Server svr(timeouts, https ? &tls : nullptr, !quiet);
    // httplib holds a thread per open connection (keep-alive included), and a
    // request waiting for a localizer holds its thread too; the deadlines
    // above bound how long a slow client holds one.
    const size_t connection_threads = a.connections;
    svr.new_task_queue = [connection_threads] { return new httplib::ThreadPool(connection_threads); };
    svr.set_payload_max_length(limits.max_body);
    svr.set_read_timeout(std::chrono::milliseconds(timeouts.read));
    svr.set_write_timeout(std::chrono::milliseconds(timeouts.write));
    svr.set_keep_alive_timeout(std::max<time_t>(1, time_t(timeouts.keep_alive.count() / 1000)));
    // After the headers, before the body is read: a declared body over the
    // limit is refused at once (httplib would read and discard it first), and
    // so is an image sent form-urlencoded (httplib parses at most 8 KB of that).
    svr.set_pre_routing_handler([&limits](const httplib::Request& req, httplib::Response& res) {
      if (t_connection) t_connection->HeadersDone();
      const std::string length_text = req.get_header_value("Content-Length");
      if (length_text.empty()) return httplib::Server::HandlerResponse::Unhandled;
      errno = 0;
      char* end = nullptr;
      const unsigned long long length = std::strtoull(length_text.c_str(), &end, 10);
      const bool bad_number = end == length_text.c_str() || *end != '\0' || errno == ERANGE ||
                              length_text[0] == '-';
      std::string why;
      int code = 0;
      if (bad_number) {
        code = 400;
        why = "Content-Length '" + length_text.substr(0, 40) + "' is not a number of bytes";
      } else if (length > limits.max_body) {
        code = 413;
        why = "the request body is larger than " + std::to_string(limits.max_body >> 20) +
              " MB: send a smaller image (the limit is in GET /health)";
      } else if (length > CPPHTTPLIB_FORM_URL_ENCODED_PAYLOAD_MAX_LENGTH &&
                 req.get_header_value("Content-Type").rfind("application/x-www-form-urlencoded", 0) == 0) {
        // What `curl --data-binary @image.jpg` sends without -H 'Content-Type: ...'.
        code = 415;
        why = "an image body needs a Content-Type such as image/jpeg, image/png or "
              "application/octet-stream, not application/x-www-form-urlencoded";
      } else {
        return httplib::Server::HandlerResponse::Unhandled;
      }
      // The body is not read: the connection closes after the answer.
      if (t_connection) t_connection->CloseAfterResponse(bad_number ? 0 : length);
      res.set_header("Connection", "close");
      SendError(res, code, why);
      return httplib::Server::HandlerResponse::Handled;
    });
    // A client that asks before sending (Expect: 100-continue, as curl does
    // for large bodies) is told 413 instead of "continue" when the body is too
    // large; httplib would otherwise answer 100 before the pre-routing handler.
    svr.set_expect_100_continue_handler([&limits](const httplib::Request& req, httplib::Response& res) {
      const std::string length_text = req.get_header_value("Content-Length");
      if (std::strtoull(length_text.c_str(), nullptr, 10) <= limits.max_body) return 100;
      if (t_connection) t_connection->CloseAfterResponse(0);
      res.set_header("Connection", "close");
      SendError(res, 413, "the request body is larger than " + std::to_string(limits.max_body >> 20) +
                              " MB: send a smaller image (the limit is in GET /health)");
      return 413;
    });
    svr.Post("/localize", [&](const httplib::Request& req, httplib::Response& res) {
      HandleLocalize(req, res, served, &workers, limits);
    });
    const std::string version = std::to_string(VLOC_VERSION_MAJOR) + "." +
                                std::to_string(VLOC_VERSION_MINOR) + "." +
                                std::to_string(VLOC_VERSION_PATCH);
    const Json health = {{"status", "ok"},
                         {"version", version},
                         {"https", https},
                         {"maps", maps_json},
                         {"threads", threads},
                         {"connections", connection_threads},
                         {"limits",
                          {{"max_body_bytes", limits.max_body},
                           {"max_side", limits.max_side},
                           {"busy_timeout_s", a.busy_timeout},
                           {"header_timeout_s", a.header_timeout},
                           {"body_timeout_s", a.body_timeout}}}};
    svr.Get("/health", [&](const httplib::Request&, httplib::Response& res) {
      SendJson(res, 200, health);
    });
    // Known paths, wrong method: 405 with Allow.
    auto method_not_allowed = [](const char* allow) {
      return [allow](const httplib::Request& req, httplib::Response& res) {
        res.set_header("Allow", allow);
        SendError(res, 405, req.method + " " + req.path + " is not allowed; use " + allow);
      };
    };
    svr.Get("/localize", method_not_allowed("POST"));
    svr.Put("/localize", method_not_allowed("POST"));
    svr.Delete("/localize", method_not_allowed("POST"));
    svr.Patch("/localize", method_not_allowed("POST"));
    svr.Post("/health", method_not_allowed("GET"));
    svr.Put("/health", method_not_allowed("GET"));
    svr.Delete("/health", method_not_allowed("GET"));
    svr.Patch("/health", method_not_allowed("GET"));
    // Every other error (404 from routing, 413 from the body limit, 400 from a
    // malformed request, a deadline missed) gets a JSON body too, unless a
    // handler wrote one.
    svr.set_error_handler([&limits](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      if (t_connection && t_connection->timed_out()) {
        res.set_header("Connection", "close");
        SendError(res, 408, Server::TimeoutMessage(*t_connection));
      } else if (res.status == 404) {
        SendError(res, 404, "no such endpoint " + req.path + "; there are POST /localize and GET /health");
      } else if (res.status == 413) {
        // A chunked body (no Content-Length) that grew over the limit.
        SendError(res, 413, "the request body is larger than " + std::to_string(limits.max_body >> 20) + " MB");
      } else {
        // A request httplib could not parse (bad request line or headers, a URI
        // over 8 KB): what follows it on the connection cannot be trusted to
        // start a request, so the connection closes after the answer.
        if ((res.status == 400 || res.status == 414) && t_connection) t_connection->CloseAfterResponse(0);
        if (res.status == 400 || res.status == 414) res.set_header("Connection", "close");
        SendError(res, res.status, res.status == 400   ? "malformed HTTP request"
                                   : res.status == 414 ? "the request line is longer than 8 KB"
                                                       : "HTTP error " + std::to_string(res.status));
      }
    });
    svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
      std::string what = "unknown exception";
      try {
        if (ep) std::rethrow_exception(ep);
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      SendError(res, 500, "internal error: " + what);
    });
    if (!quiet) {
      svr.set_logger([](const httplib::Request& req, const httplib::Response& res) {
        const std::string in = req.get_header_value("Content-Length");
        std::fprintf(stderr, "localize_server: %s %s -> %d (%s bytes in, %zu out)\n", req.method.c_str(),
                     req.path.c_str(), res.status, in.empty() ? "0" : in.c_str(), res.body.size());
      });
    }

    int bound = int(port);
    if (port == 0) {
      bound = svr.bind_to_any_port(host.c_str());
      if (bound <= 0) rc = Fail("cannot bind " + host + " to any port");
    } else if (!svr.bind_to_port(host.c_str(), int(port))) {
      rc = Fail("cannot bind " + host + ":" + std::to_string(port) + " (in use?)");
    }
    if (rc == 0) svr.WidenBacklog();
    if (rc == 0) {
      if (!a.port_file.empty()) {
        // Written whole then renamed, so that a reader never sees half a number.
        const std::string path = a.port_file, tmp = path + ".tmp";
        std::ofstream(tmp) << bound << "\n";
        if (std::rename(tmp.c_str(), path.c_str()) != 0) rc = Fail("cannot write " + path);
      }
    }
    if (rc == 0) {
      std::printf("localize_server: listening on %s://%s:%d (%s, %u images, %u threads, "
                  "%zu connections)\n",
                  https ? "https" : "http", host.c_str(), bound,
                  served.maps.size() == 1 ? ("map " + served.paths[0]).c_str()
                                          : (std::to_string(served.maps.size()) + " maps").c_str(),
                  total_images, threads, connection_threads);
      std::fflush(stdout);
      // SIGINT and SIGTERM are blocked in every thread (main blocks them
      // first) and taken here by sigtimedwait, so no handler runs and stop()
      // is called from an ordinary thread. stop() does nothing before
      // listening has begun, so it is repeated until listening ends; requests
      // waiting for a localizer are answered 503 at once, those localising
      // finish, and after kStopGraceSeconds (or a second signal) the process
      // exits regardless.
      std::atomic<bool> listening_done{false};
      std::thread watcher([&] {
        const auto start = Clock::now();
        const timespec slice{0, 50 * 1000 * 1000};
        while (!listening_done) {
          const int sig = sigtimedwait(&stop_signals, nullptr, &slice);
          if (sig > 0) {
            if (!quiet) std::fprintf(stderr, "localize_server: %s, stopping\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
            break;
          }
          if (max_seconds && Clock::now() - start > std::chrono::seconds(max_seconds)) {
            std::fprintf(stderr, "localize_server: --max-seconds %lu reached\n", max_seconds);
            break;
          }
        }
        workers.Close();
        const auto stop_start = Clock::now();
        while (!listening_done) {
          svr.Stop();
          const int sig = sigtimedwait(&stop_signals, nullptr, &slice);
          if (sig > 0 || Clock::now() - stop_start > std::chrono::seconds(kStopGraceSeconds)) {
            std::fprintf(stderr, "localize_server: requests still running %s; exiting now\n",
                         sig > 0 ? "at a second signal" : ("after " + std::to_string(kStopGraceSeconds) + " s").c_str());
            std::fflush(stderr);
            std::_Exit(1);
          }
        }
      });
      svr.listen_after_bind();
      listening_done = true;
      watcher.join();
      if (!quiet) std::fprintf(stderr, "localize_server: stopped\n");
    }
  }
  return rc;
}

// CLI::Range for seconds, without NaN: CLI11 compares with < and >, which
// "nan" passes, and a NaN timeout would reach the std::chrono conversions.
// (The samples build on the public headers only, so not tools::RealRange.)
CLI::Validator Seconds(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& v) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !(x >= lo && x <= hi)) {
          std::ostringstream m;
          m << "value " << v << " not in range [" << lo << ", " << hi << "] (seconds)";
          return m.str();
        }
        return std::string();
      },
      "SECONDS");
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists, so that every thread inherits the mask and the
  // signals wait for sigtimedwait in Run.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);
#ifdef __GLIBC__
  // Request bodies and decoded images (megabytes each, gone after the request)
  // always get their own mappings, returned to the system when freed. By
  // default glibc raises the mmap threshold after the first such free, and
  // from then on keeps them in its arenas, one per connection thread: the
  // resident size then grows with the number of threads that ever served a
  // large request rather than with the work in flight.
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
#endif

  CLI::App app{"Localise images sent over HTTPS or HTTP (POST /localize) against vloc maps."};
  app.set_version_flag("--version", std::to_string(VLOC_VERSION_MAJOR) + "." +
                                        std::to_string(VLOC_VERSION_MINOR) + "." +
                                        std::to_string(VLOC_VERSION_PATCH));
  Args a;
  app.add_option("--map", a.maps,
                 "the .vloc map; repeat it to serve several (floors, wings, buildings): each "
                 "request is localised in all of them, or as its map=N and map_only=1 say, and "
                 "the answer names the map")
      ->required();
  app.add_option("--cert", a.cert, "HTTPS: the server's PEM certificate (chain)");
  app.add_option("--key", a.key, "HTTPS: the certificate's PEM private key");
  app.add_option("--host", a.host, "address to bind")->capture_default_str();
  app.add_option("--port", a.port, "port (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  app.add_option("--port-file", a.port_file, "write the bound port there once listening");
  // Ranges checked on the text, before it is converted: 4294967296 must not
  // wrap to 0 in an unsigned.
  app.add_option("--threads", a.threads, "localisations at once, one localizer each")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app.add_option("--connections", a.connections,
                 "connection threads: open connections served at once (idle keep-alive ones, "
                 "slow senders and requests waiting for a localizer included)")
      ->capture_default_str()
      ->check(CLI::Range(4, 4096));
  app.add_option("--busy-timeout", a.busy_timeout,
                 "seconds a request waits for a free localizer before a 503 'busy, retry'")
      ->capture_default_str()
      ->check(Seconds(0.0, 600.0));
  app.add_option("--read-timeout", a.read_timeout, "seconds of silence from a client before it is dropped")
      ->capture_default_str()
      ->check(Seconds(0.05, 600.0));
  app.add_option("--header-timeout", a.header_timeout,
                 "seconds for a request's line and headers to arrive, whole (408 after)")
      ->capture_default_str()
      ->check(Seconds(0.05, 600.0));
  app.add_option("--body-timeout", a.body_timeout, "seconds for a request's body to arrive, whole (408 after)")
      ->capture_default_str()
      ->check(Seconds(0.05, 3600.0));
  app.add_option("--max-body-mb", a.max_body_mb, "largest request body")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  app.add_option("--max-side", a.max_side, "largest image side in pixels")
      ->capture_default_str()
      ->check(CLI::Range(1, 65535));
  app.add_option("--max-seconds", a.max_seconds, "exit after this long (0: run until SIGINT/SIGTERM)")
      ->capture_default_str()
      ->check(Seconds(0.0, 1e9));
  app.add_flag("--allow-remote", a.allow_remote,
               "allow plain HTTP on an address other than loopback (behind a proxy that "
               "terminates TLS); HTTPS needs no flag");
  app.add_option("--solver", a.solver, "pose solver")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "pnp", "upright"}));
  app.add_option("--max-image-size", a.max_image_size, "longest image side the localizer uses")
      ->check(CLI::Range(0, 65535));
  app.add_option("--max-features", a.max_features, "features the localizer extracts")
      ->check(CLI::Range(0, 1000000));
  app.add_flag("--quiet", a.quiet, "no request log on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, the version or the error
    return code == 0 ? 0 : 2;
  }
  try {
    return Run(a, stop_signals);
  } catch (const std::exception& e) {
    return Fail(std::string("internal error: ") + e.what());
  }
}
