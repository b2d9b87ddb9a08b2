// localize_server: the off-board mode. A device sends a JPEG or PNG frame with
// its intrinsics (and, if it has one, its accelerometer reading); the server
// localises it against its map and answers with the pose as JSON.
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
//   GET /health      the map and the limits.
//
// Answers: 200 with {"status": "ok" | "not localised", pose, confidence, ...};
// 400 bad or missing parameters, an image that is neither JPEG nor PNG or does
// not decode; 413 a body over --max-body-mb or an image over --max-side pixels
// a side; 415 a raw image sent as application/x-www-form-urlencoded (curl's
// default for --data-binary); 404 unknown path; 405 wrong method. Every error body is
// {"error": "...", "code": N}.
//
// It binds 127.0.0.1 by default: there is no authentication or TLS, so any other
// address needs --allow-remote. Requests run on httplib's connection threads;
// each localisation takes one of --threads localizers from a mutex-protected
// pool (a localizer belongs to one thread at a time; the map is shared).
//
// Public headers only (vloc/vloc.h), with CLI11 for the arguments and
// nlohmann-json for every body it writes: this folder builds on its own
// against an installed vloc (README.md).
#include <arpa/inet.h>
#include <httplib.h>
#include <signal.h>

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
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "vloc/vloc.h"

namespace {

using Json = nlohmann::ordered_json;

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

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
  res.set_content(body.dump() + "\n", "application/json");
}

void SendError(httplib::Response& res, int code, const std::string& message) {
  SendJson(res, code, Json{{"error", message}, {"code", code}});
}

// The one call to vloc_localizer_create: its message says which option is wrong.
vloc_status CreateLocalizer(const vloc_map* map, const vloc_localizer_options& options,
                            vloc_localizer** out, std::string* error) {
  char message[256] = "";
  const vloc_status st = vloc_localizer_create(map, &options, out, message, sizeof(message));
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

// Width and height from a PNG or JPEG header, without decoding, so that a huge
// image is refused before it is decompressed.
enum class ImageKind { kUnknown, kJpeg, kPng };
ImageKind Sniff(const std::string& b) {
  if (b.size() >= 3 && uint8_t(b[0]) == 0xFF && uint8_t(b[1]) == 0xD8 && uint8_t(b[2]) == 0xFF) {
    return ImageKind::kJpeg;
  }
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() >= 8 && std::equal(kPng, kPng + 8, reinterpret_cast<const unsigned char*>(b.data()))) {
    return ImageKind::kPng;
  }
  return ImageKind::kUnknown;
}

uint32_t Be16(const std::string& b, size_t i) { return (uint32_t(uint8_t(b[i])) << 8) | uint8_t(b[i + 1]); }
uint32_t Be32(const std::string& b, size_t i) { return (Be16(b, i) << 16) | Be16(b, i + 2); }

bool HeaderSize(const std::string& b, ImageKind kind, uint32_t* w, uint32_t* h) {
  if (kind == ImageKind::kPng) {
    // Signature, then the IHDR chunk: length (4), "IHDR", width (4), height (4).
    if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return false;
    *w = Be32(b, 16);
    *h = Be32(b, 20);
    return true;
  }
  // JPEG: walk the marker segments to the first start-of-frame (SOF0..SOF15,
  // but not DHT C4, JPG C8, DAC CC): length, precision, height, width.
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (uint8_t(b[i]) != 0xFF) return false;
    uint8_t m = uint8_t(b[i + 1]);
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
      i += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) return false;  // end of image, or scan data before any SOF
    const uint32_t len = Be16(b, i + 2);
    if (len < 2) return false;
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) {
      if (i + 9 > b.size()) return false;
      *h = Be16(b, i + 5);
      *w = Be16(b, i + 7);
      return true;
    }
    i += 2 + len;
  }
  return false;
}

// A localizer per worker: taken for a request, given back after.
class LocalizerPool {
 public:
  ~LocalizerPool() {
    for (vloc_localizer* l : all_) vloc_localizer_destroy(l);
  }
  vloc_status Create(const vloc_map* map, const vloc_localizer_options& opt, unsigned n,
                     std::string* error) {
    for (unsigned i = 0; i < n; ++i) {
      vloc_localizer* l = nullptr;
      const vloc_status s = CreateLocalizer(map, opt, &l, error);
      if (s != VLOC_OK) return s;
      all_.push_back(l);
      free_.push_back(l);
    }
    return VLOC_OK;
  }
  vloc_localizer* Take() {
    std::unique_lock<std::mutex> lock(mutex_);
    cond_.wait(lock, [&] { return !free_.empty(); });
    vloc_localizer* l = free_.back();
    free_.pop_back();
    return l;
  }
  void Give(vloc_localizer* l) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      free_.push_back(l);
    }
    cond_.notify_one();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cond_;
  std::vector<vloc_localizer*> all_, free_;
};

struct Config {
  size_t max_body = 20u << 20;
  uint32_t max_side = 8192;
};

// A parameter from the query string, or else from a multipart form field.
std::optional<std::string> Param(const httplib::Request& req, const std::string& name) {
  if (req.has_param(name.c_str())) return req.get_param_value(name.c_str());
  if (req.is_multipart_form_data() && req.has_file(name.c_str())) {
    return req.get_file_value(name.c_str()).content;
  }
  return std::nullopt;
}

// Parses a finite number; on failure fills `error`.
bool ParseNumber(const std::string& name, const std::string& text, double* v, std::string* error) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s, &end);
  while (end && *end == ' ') ++end;
  if (end == s || *end != '\0' || !std::isfinite(*v)) {
    *error = name + " must be a number, not '" + text.substr(0, 40) + "'";
    return false;
  }
  return true;
}

void HandleLocalize(const httplib::Request& req, httplib::Response& res, const vloc_map* map,
                    LocalizerPool* pool, const Config& cfg) {
  const auto request_start = std::chrono::steady_clock::now();
  // The image.
  const std::string* bytes = nullptr;
  std::string form_image;
  if (req.is_multipart_form_data()) {
    if (!req.has_file("image")) {
      return SendError(res, 400, "a multipart body needs the image in the field 'image'");
    }
    form_image = req.get_file_value("image").content;
    bytes = &form_image;
  } else {
    bytes = &req.body;
  }
  if (bytes->empty()) {
    return SendError(res, 400,
                     "no image: send a JPEG or PNG as the body, or as the multipart field 'image'");
  }

  // Intrinsics, distortion, gravity.
  vloc_camera cam{};
  cam.struct_size = sizeof(cam);
  double* fields[4] = {&cam.fx, &cam.fy, &cam.cx, &cam.cy};
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  std::string error;
  // No intrinsics at all: they come from the image's EXIF after decoding.
  const bool exif_intrinsics = !Param(req, "fx") && !Param(req, "fy") && !Param(req, "cx") &&
                               !Param(req, "cy");
  for (int k = 0; k < 4 && !exif_intrinsics; ++k) {
    const std::optional<std::string> v = Param(req, names[k]);
    if (!v) {
      return SendError(res, 400, std::string("missing ") + names[k] +
                                     ": give the intrinsics fx, fy, cx, cy (pixels of the image "
                                     "sent) as query parameters or form fields");
    }
    if (!ParseNumber(names[k], *v, fields[k], &error)) return SendError(res, 400, error);
  }
  if (!exif_intrinsics && (!(cam.fx > 0) || !(cam.fy > 0))) {
    return SendError(res, 400, "fx and fy must be positive");
  }
  double* dist[4] = {&cam.k1, &cam.k2, &cam.p1, &cam.p2};
  const char* dist_names[4] = {"k1", "k2", "p1", "p2"};
  for (int k = 0; k < 4; ++k) {
    const std::optional<std::string> v = Param(req, dist_names[k]);
    if (!v) continue;
    if (!ParseNumber(dist_names[k], *v, dist[k], &error)) return SendError(res, 400, error);
    cam.has_distortion = 1;
  }
  vloc_gravity grav{};
  bool has_gravity = false;
  if (const std::optional<std::string> g = Param(req, "gravity")) {
    grav.struct_size = sizeof(grav);
    grav.kind = VLOC_GRAVITY_ACCELEROMETER;
    const std::string bad = "gravity must be x,y,z (three numbers, not all zero), not '" +
                            g->substr(0, 60) + "'";
    const char* s = g->c_str();
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      grav.v[k] = std::strtod(s, &end);
      if (end == s || !std::isfinite(grav.v[k])) return SendError(res, 400, bad);
      s = end;
      if (k < 2) {
        if (*s != ',') return SendError(res, 400, bad);
        ++s;
      }
    }
    if (*s != '\0' || (grav.v[0] == 0 && grav.v[1] == 0 && grav.v[2] == 0)) {
      return SendError(res, 400, bad);
    }
    has_gravity = true;
    if (const std::optional<std::string> kind = Param(req, "gravity_kind")) {
      if (*kind == "direction") grav.kind = VLOC_GRAVITY_DIRECTION;
      else if (*kind != "accelerometer") {
        return SendError(res, 400, "gravity_kind must be accelerometer or direction");
      }
    }
  }

  // Decode, after checking the size in the header.
  const ImageKind kind = Sniff(*bytes);
  if (kind == ImageKind::kUnknown) return SendError(res, 400, "the image is neither JPEG nor PNG");
  uint32_t w = 0, h = 0;
  if (!HeaderSize(*bytes, kind, &w, &h) || w == 0 || h == 0) {
    return SendError(res, 400, std::string("cannot read the image size from its ") +
                                   (kind == ImageKind::kJpeg ? "JPEG" : "PNG") +
                                   " header (corrupt or truncated)");
  }
  if (w > cfg.max_side || h > cfg.max_side) {
    return SendError(res, 413, "the image is " + std::to_string(w) + "x" + std::to_string(h) +
                                   " pixels; the limit is " + std::to_string(cfg.max_side) +
                                   " a side");
  }
  const auto decode_start = std::chrono::steady_clock::now();
  const cv::Mat raw(1, int(bytes->size()), CV_8UC1, const_cast<char*>(bytes->data()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(raw, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);  // pixels as stored
  } catch (const cv::Exception&) {
    bgr.release();
  }
  if (bgr.empty()) {
    return SendError(res, 400, std::string("cannot decode the ") +
                                   (kind == ImageKind::kJpeg ? "JPEG" : "PNG") +
                                   " image (corrupt or truncated)");
  }
  const double decode_ms = MsSince(decode_start);
  if (exif_intrinsics) {
    vloc_camera from_exif{};
    if (!exif_intrinsics::FromJpeg(*bytes, bgr.cols, bgr.rows, &from_exif, &error)) {
      return SendError(res, 400, error);
    }
    from_exif.has_distortion = cam.has_distortion;
    from_exif.k1 = cam.k1, from_exif.k2 = cam.k2, from_exif.p1 = cam.p1, from_exif.p2 = cam.p2;
    cam = from_exif;
  }

  vloc_image im{};
  im.struct_size = sizeof(im);
  im.format = VLOC_PIXEL_BGR8;
  im.width = uint32_t(bgr.cols);
  im.height = uint32_t(bgr.rows);
  im.stride = uint32_t(bgr.step[0]);
  im.data = bgr.data;
  vloc_result r{};
  r.struct_size = sizeof(r);
  vloc_localizer* loc = pool->Take();
  const vloc_status st = vloc_localize(loc, &im, &cam, has_gravity ? &grav : nullptr, &r);
  const std::string loc_error = (st == VLOC_OK || st == VLOC_NOT_LOCALISED) ? "" : vloc_localizer_last_error(loc);
  pool->Give(loc);
  if (st == VLOC_ERROR_INVALID_ARGUMENT) return SendError(res, 400, loc_error);
  if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) {
    return SendError(res, 500, std::string(vloc_status_str(st)) + ": " + loc_error);
  }
  const bool ok = st == VLOC_OK;
  Json j;
  j["status"] = vloc_status_str(st);
  for (const auto& [key, value] : {std::pair<const char*, double>{"qw", r.qw}, {"qx", r.qx},
                                   {"qy", r.qy}, {"qz", r.qz}, {"tx", r.tx}, {"ty", r.ty},
                                   {"tz", r.tz}}) {
    j[key] = ok ? Json(value) : Json(nullptr);
  }
  j["position"] = ok ? Json::array({r.position[0], r.position[1], r.position[2]}) : Json(nullptr);
  const char* db = r.db_image_index != UINT32_MAX ? vloc_map_image_name(map, r.db_image_index) : nullptr;
  j["confidence"] = std::round(r.confidence * 1e4) / 1e4;
  j["inliers"] = r.num_inliers;
  j["matches"] = r.num_matches;
  j["features"] = r.num_features;
  j["db_image"] = db ? Json(db) : Json(nullptr);
  j["used_gravity"] = bool(r.used_gravity);
  j["intrinsics"] = exif_intrinsics ? "exif" : "request";
  j["width"] = im.width;
  j["height"] = im.height;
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
  std::string map, host = "127.0.0.1", port_file, solver = "auto";
  unsigned port = 8080, threads = 2, max_body_mb = 20, max_side = 8192;
  unsigned long max_seconds = 0;
  uint32_t max_image_size = 0, max_features = 0;
  bool allow_remote = false, quiet = false;
};

int Run(const Args& a) {
  const std::string& host = a.host;
  const unsigned long port = a.port;
  const unsigned threads = std::max(1u, a.threads);
  Config cfg;
  cfg.max_body = size_t(a.max_body_mb) << 20;
  cfg.max_side = a.max_side;
  const unsigned long max_seconds = a.max_seconds;
  vloc_localizer_options opt{};
  vloc_localizer_options_default(&opt);
  if (a.max_image_size) opt.max_image_size = a.max_image_size;
  if (a.max_features) opt.max_features = a.max_features;
  opt.solver = a.solver == "pnp"       ? VLOC_SOLVER_PNP
               : a.solver == "upright" ? VLOC_SOLVER_UPRIGHT
                                       : VLOC_SOLVER_AUTO;
  if (!IsLoopback(host) && !a.allow_remote) {
    return Fail(host + " is not a loopback address; the server has no authentication or TLS, so "
                "binding another address needs --allow-remote");
  }
  const bool quiet = a.quiet;

  vloc_map* map = nullptr;
  char msg[512];
  const std::string& map_path = a.map;
  vloc_status s = vloc_map_open(map_path.c_str(), &map, msg, sizeof(msg));
  if (s != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(s) + ")");
  vloc_map_info info{};
  info.struct_size = sizeof(info);
  vloc_map_get_info(map, &info);
  int rc = 0;
  {
    LocalizerPool pool;
    std::string error;
    s = pool.Create(map, opt, threads, &error);
    if (s != VLOC_OK) {
      vloc_map_close(map);
      return Fail(error);
    }

    httplib::Server svr;
    // httplib holds a thread per open connection (keep-alive included), so the
    // connection threads outnumber the localizers: an idle client must not
    // stall the others. Localisations wait for a free localizer instead.
    const size_t connection_threads = 2 * size_t(threads) + 2;
    svr.new_task_queue = [connection_threads] { return new httplib::ThreadPool(connection_threads); };
    svr.set_payload_max_length(cfg.max_body);
    svr.set_read_timeout(30, 0);
    svr.set_write_timeout(30, 0);
    svr.Post("/localize", [&](const httplib::Request& req, httplib::Response& res) {
      HandleLocalize(req, res, map, &pool, cfg);
    });
    const std::string version = std::to_string(VLOC_VERSION_MAJOR) + "." +
                                std::to_string(VLOC_VERSION_MINOR) + "." +
                                std::to_string(VLOC_VERSION_PATCH);
    const Json health = {{"status", "ok"},
                         {"version", version},
                         {"map",
                          {{"path", map_path},
                           {"images", info.num_images},
                           {"points3d", info.num_points3d},
                           {"has_gravity", bool(info.has_gravity)}}},
                         {"threads", threads},
                         {"limits", {{"max_body_bytes", cfg.max_body}, {"max_side", cfg.max_side}}}};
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
    // malformed request) gets a JSON body too, unless a handler wrote one.
    svr.set_error_handler([&cfg](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      if (res.status == 404) {
        SendError(res, 404, "no such endpoint " + req.path + "; there are POST /localize and GET /health");
      } else if (res.status == 413 &&
                 req.get_header_value("Content-Type").rfind("application/x-www-form-urlencoded", 0) == 0 &&
                 std::strtoull(req.get_header_value("Content-Length").c_str(), nullptr, 10) <= cfg.max_body) {
        // httplib parses form-urlencoded bodies as parameters, up to 8 KB: what
        // `curl --data-binary @image.jpg` sends without -H 'Content-Type: ...'.
        SendError(res, 415, "an image body needs a Content-Type such as image/jpeg, image/png or "
                            "application/octet-stream, not application/x-www-form-urlencoded");
      } else if (res.status == 413) {
        SendError(res, 413, "the request body is larger than " + std::to_string(cfg.max_body >> 20) + " MB");
      } else {
        SendError(res, res.status, res.status == 400 ? "malformed HTTP request"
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

    // Before the port is announced, so that a stop request is never lost.
    signal(SIGINT, OnSignal);
    signal(SIGTERM, OnSignal);
    int bound = int(port);
    if (port == 0) {
      bound = svr.bind_to_any_port(host.c_str());
      if (bound <= 0) rc = Fail("cannot bind " + host + " to any port");
    } else if (!svr.bind_to_port(host.c_str(), int(port))) {
      rc = Fail("cannot bind " + host + ":" + std::to_string(port) + " (in use?)");
    }
    if (rc == 0) {
      if (!a.port_file.empty()) {
        // Written whole then renamed, so that a reader never sees half a number.
        const std::string path = a.port_file, tmp = path + ".tmp";
        std::ofstream(tmp) << bound << "\n";
        if (std::rename(tmp.c_str(), path.c_str()) != 0) rc = Fail("cannot write " + path);
      }
    }
    if (rc == 0) {
      std::printf("localize_server: listening on http://%s:%d (map %s, %u images, %u threads)\n",
                  host.c_str(), bound, map_path.c_str(), info.num_images, threads);
      std::fflush(stdout);
      // Stops the server on SIGINT/SIGTERM or after --max-seconds. stop() does
      // nothing before listening has begun, so it is repeated until listening ends.
      std::atomic<bool> listening_done{false};
      std::thread watcher([&] {
        const auto start = std::chrono::steady_clock::now();
        while (!g_stop && !listening_done) {
          if (max_seconds && std::chrono::steady_clock::now() - start > std::chrono::seconds(max_seconds)) {
            std::fprintf(stderr, "localize_server: --max-seconds %lu reached\n", max_seconds);
            break;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        while (!listening_done) {
          svr.stop();
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
      });
      svr.listen_after_bind();
      listening_done = true;
      watcher.join();
      if (!quiet) std::fprintf(stderr, "localize_server: stopped\n");
    }
  }
  vloc_map_close(map);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Localise images sent over HTTP (POST /localize) against a vloc map."};
  app.set_version_flag("--version", std::to_string(VLOC_VERSION_MAJOR) + "." +
                                        std::to_string(VLOC_VERSION_MINOR) + "." +
                                        std::to_string(VLOC_VERSION_PATCH));
  Args a;
  app.add_option("--map", a.map, "the .vloc map")->required();
  app.add_option("--host", a.host, "address to bind")->capture_default_str();
  app.add_option("--port", a.port, "port (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  app.add_option("--port-file", a.port_file, "write the bound port there once listening");
  app.add_option("--threads", a.threads, "localisations at once, one localizer each")
      ->capture_default_str();
  app.add_option("--max-body-mb", a.max_body_mb, "largest request body")->capture_default_str();
  app.add_option("--max-side", a.max_side, "largest image side in pixels")->capture_default_str();
  app.add_option("--max-seconds", a.max_seconds, "exit after this long (0: run until SIGINT/SIGTERM)")
      ->capture_default_str();
  app.add_flag("--allow-remote", a.allow_remote, "allow binding an address other than loopback");
  app.add_option("--solver", a.solver, "pose solver")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "pnp", "upright"}));
  app.add_option("--max-image-size", a.max_image_size, "longest image side the localizer uses");
  app.add_option("--max-features", a.max_features, "features the localizer extracts");
  app.add_flag("--quiet", a.quiet, "no request log on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, the version or the error
    return code == 0 ? 0 : 2;
  }
  try {
    return Run(a);
  } catch (const std::exception& e) {
    return Fail(std::string("internal error: ") + e.what());
  }
}
