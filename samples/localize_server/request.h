// localize_server's request parsing and status mapping, apart from the sockets:
// what a POST /localize carries (intrinsics, distortion, gravity, the image
// bytes) read from an httplib::Request that httplib has already parsed, and
// how an SDK status becomes an HTTP code. Tests and the fuzz target
// (tests/fuzz/fuzz_server_request.cc) build a Request by hand and call these.
#pragma once

#include <httplib.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "vloc/vloc.h"

namespace vloc_server {

enum class ImageKind { kUnknown, kJpeg, kPng };

struct Limits {
  size_t max_body = 20u << 20;  // bytes of a request body
  uint32_t max_side = 8192;     // pixels a side of the image sent
  uint32_t num_maps = 1;        // the maps served: a map hint must name one of them
};

// A request that can go to vloc_localize once the image is decoded.
struct LocalizeRequest {
  std::string_view image;  // the bytes: borrowed from the Request's body or form field
  ImageKind kind = ImageKind::kUnknown;
  uint32_t width = 0, height = 0;  // from the image header, not decoded
  vloc_camera camera{};
  // No fx, fy, cx, cy were given: the caller takes them from the image's EXIF
  // (exif_intrinsics.h) once the size is known; `camera` then holds only the
  // distortion, if any was given.
  bool intrinsics_from_exif = false;
  bool has_gravity = false;
  vloc_gravity gravity{};
  // map=N (and map_only=1): search map N first (alone), vloc_localize_with_hint.
  bool has_map_hint = false;
  vloc_map_hint map_hint{};
};

// What is wrong with a request: the HTTP code (400, 413) and a message that
// says what to send instead.
struct RequestError {
  int http_status = 0;
  std::string message;
};

// Reads `req` (the query string, multipart form fields, the body). On success
// fills `out` and returns true; otherwise fills `error` and returns false. Never
// throws for any content of `req`. `out` borrows from `req`.
bool ParseLocalizeRequest(const httplib::Request& req, const Limits& limits, LocalizeRequest* out,
                          RequestError* error);

// The intrinsics and distortion (fx, fy, cx, cy, k1, k2, p1, p2): every source of
// a query's camera is read here, in one place.
bool ParseCamera(const httplib::Request& req, vloc_camera* camera, RequestError* error);
// The optional k1, k2, p1, p2 into `camera` (has_distortion set when any is given).
bool ParseDistortion(const httplib::Request& req, vloc_camera* camera, RequestError* error);

// gravity=x,y,z and gravity_kind; *has_gravity is false when absent.
bool ParseGravity(const httplib::Request& req, vloc_gravity* gravity, bool* has_gravity,
                  RequestError* error);

// map=N, an index below `num_maps`, and map_only=0|1; *has_hint is false
// when map is absent (map_only alone is an error).
bool ParseMapHint(const httplib::Request& req, uint32_t num_maps, vloc_map_hint* hint,
                  bool* has_hint, RequestError* error);

// JPEG or PNG from the first bytes.
ImageKind Sniff(std::string_view bytes);
// Width and height from a PNG or JPEG header, without decoding, so that a huge
// image is refused before it is decompressed.
bool HeaderSize(std::string_view bytes, ImageKind kind, uint32_t* width, uint32_t* height);

// The HTTP code for what vloc_localize returned: 200 for an answer (a pose or
// "not localised"), 422 for an input the SDK refuses (the message says why),
// 503 when out of memory (retry later), 500 for anything else (a bug or an I/O
// fault on the server's side).
int HttpStatusForVlocStatus(vloc_status status);

}  // namespace vloc_server
