#include "request.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>

namespace vloc_server {
namespace {

// A parameter from the query string, or else from a multipart form field.
std::optional<std::string> Param(const httplib::Request& req, const char* name) {
  if (req.has_param(name)) return req.get_param_value(name);
  if (req.is_multipart_form_data() && req.has_file(name)) return req.get_file_value(name).content;
  return std::nullopt;
}

// Printable and short, for quoting a bad value back in a message (the JSON
// writer would throw on invalid UTF-8).
std::string Quote(const std::string& text, size_t max_len) {
  std::string q;
  for (size_t i = 0; i < text.size() && q.size() < max_len; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    q += (c >= 0x20 && c < 0x7F) ? char(c) : '?';
  }
  if (text.size() > max_len) q += "...";
  return q;
}

bool Fail(int code, std::string message, RequestError* error) {
  error->http_status = code;
  error->message = std::move(message);
  return false;
}

// A finite number filling the whole text (spaces allowed after it).
bool ParseNumber(const char* name, const std::string& text, double* v, RequestError* error) {
  const char* s = text.c_str();
  const char* text_end = s + text.size();
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s, &end);
  while (end && end < text_end && *end == ' ') ++end;
  if (end == s || end != text_end || !std::isfinite(*v)) {
    return Fail(400, std::string(name) + " must be a number, not '" + Quote(text, 40) + "'", error);
  }
  return true;
}

uint32_t Be16(std::string_view b, size_t i) { return (uint32_t(uint8_t(b[i])) << 8) | uint8_t(b[i + 1]); }
uint32_t Be32(std::string_view b, size_t i) { return (Be16(b, i) << 16) | Be16(b, i + 2); }

}  // namespace

// The camera of the query. Intrinsics come from the parameters; any other source
// (EXIF, say) belongs here too, so that there is one place that decides them.
bool ParseCamera(const httplib::Request& req, vloc_camera* cam, RequestError* error) {
  *cam = vloc_camera{};
  cam->struct_size = sizeof(*cam);
  double* fields[4] = {&cam->fx, &cam->fy, &cam->cx, &cam->cy};
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  for (int k = 0; k < 4; ++k) {
    const std::optional<std::string> v = Param(req, names[k]);
    if (!v) {
      return Fail(400, std::string("missing ") + names[k] +
                           ": give the intrinsics fx, fy, cx, cy (pixels of the image sent) as "
                           "query parameters or form fields",
                  error);
    }
    if (!ParseNumber(names[k], *v, fields[k], error)) return false;
  }
  if (!(cam->fx > 0) || !(cam->fy > 0)) return Fail(400, "fx and fy must be positive", error);
  return ParseDistortion(req, cam, error);
}

bool ParseDistortion(const httplib::Request& req, vloc_camera* cam, RequestError* error) {
  double* dist[4] = {&cam->k1, &cam->k2, &cam->p1, &cam->p2};
  const char* dist_names[4] = {"k1", "k2", "p1", "p2"};
  for (int k = 0; k < 4; ++k) {
    const std::optional<std::string> v = Param(req, dist_names[k]);
    if (!v) continue;
    if (!ParseNumber(dist_names[k], *v, dist[k], error)) return false;
    cam->has_distortion = 1;
  }
  return true;
}

bool ParseGravity(const httplib::Request& req, vloc_gravity* grav, bool* has_gravity,
                  RequestError* error) {
  *grav = vloc_gravity{};
  *has_gravity = false;
  const std::optional<std::string> g = Param(req, "gravity");
  if (!g) return true;
  grav->struct_size = sizeof(*grav);
  grav->kind = VLOC_GRAVITY_ACCELEROMETER;
  const std::string bad =
      "gravity must be x,y,z (three numbers, not all zero), not '" + Quote(*g, 60) + "'";
  const char* s = g->c_str();
  const char* text_end = s + g->size();
  for (int k = 0; k < 3; ++k) {
    char* end = nullptr;
    grav->v[k] = std::strtod(s, &end);
    if (end == s || !std::isfinite(grav->v[k])) return Fail(400, bad, error);
    s = end;
    if (k < 2) {
      if (s >= text_end || *s != ',') return Fail(400, bad, error);
      ++s;
    }
  }
  if (s != text_end || (grav->v[0] == 0 && grav->v[1] == 0 && grav->v[2] == 0)) {
    return Fail(400, bad, error);
  }
  if (const std::optional<std::string> kind = Param(req, "gravity_kind")) {
    if (*kind == "direction") {
      grav->kind = VLOC_GRAVITY_DIRECTION;
    } else if (*kind != "accelerometer") {
      return Fail(400, "gravity_kind must be accelerometer or direction", error);
    }
  }
  *has_gravity = true;
  return true;
}

ImageKind Sniff(std::string_view b) {
  if (b.size() >= 3 && uint8_t(b[0]) == 0xFF && uint8_t(b[1]) == 0xD8 && uint8_t(b[2]) == 0xFF) {
    return ImageKind::kJpeg;
  }
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (b.size() >= 8 && std::equal(kPng, kPng + 8, reinterpret_cast<const unsigned char*>(b.data()))) {
    return ImageKind::kPng;
  }
  return ImageKind::kUnknown;
}

bool HeaderSize(std::string_view b, ImageKind kind, uint32_t* w, uint32_t* h) {
  if (kind == ImageKind::kPng) {
    // Signature, then the IHDR chunk: length (4), "IHDR", width (4), height (4).
    if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return false;
    *w = Be32(b, 16);
    *h = Be32(b, 20);
    return true;
  }
  if (kind != ImageKind::kJpeg) return false;
  // JPEG: walk the marker segments to the first start-of-frame (SOF0..SOF15,
  // but not DHT C4, JPG C8, DAC CC): length, precision, height, width.
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (uint8_t(b[i]) != 0xFF) return false;
    const uint8_t m = uint8_t(b[i + 1]);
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

bool ParseMapHint(const httplib::Request& req, uint32_t num_maps, vloc_map_hint* hint,
                  bool* has_hint, RequestError* error) {
  *hint = vloc_map_hint{};
  hint->struct_size = sizeof(*hint);
  *has_hint = false;
  const std::optional<std::string> map = Param(req, "map");
  const std::optional<std::string> only = Param(req, "map_only");
  if (!map) {
    if (only) return Fail(400, "map_only needs map=N, the index of the map to search", error);
    return true;
  }
  const std::string range = "0 to " + std::to_string(num_maps - 1) + " (the maps in GET /health)";
  double v = 0;
  if (!ParseNumber("map", *map, &v, error)) return false;
  if (v < 0 || v >= double(num_maps) || v != std::floor(v)) {
    return Fail(400, "map must be a map index, " + range + ", not '" + Quote(*map, 20) + "'",
                error);
  }
  hint->map_index = uint32_t(v);
  if (only) {
    if (*only != "0" && *only != "1") {
      return Fail(400, "map_only must be 0 or 1, not '" + Quote(*only, 20) + "'", error);
    }
    hint->only = *only == "1" ? 1 : 0;
  }
  *has_hint = true;
  return true;
}

bool ParseLocalizeRequest(const httplib::Request& req, const Limits& limits, LocalizeRequest* out,
                          RequestError* error) {
  *out = LocalizeRequest{};
  if (req.is_multipart_form_data()) {
    if (!req.has_file("image")) {
      return Fail(400, "a multipart body needs the image in the field 'image'", error);
    }
    // Borrowed: the form field lives as long as `req`.
    out->image = req.files.find("image")->second.content;
  } else {
    out->image = req.body;
  }
  if (out->image.empty()) {
    return Fail(400, "no image: send a JPEG or PNG as the body, or as the multipart field 'image'",
                error);
  }
  out->intrinsics_from_exif =
      !Param(req, "fx") && !Param(req, "fy") && !Param(req, "cx") && !Param(req, "cy");
  if (out->intrinsics_from_exif) {
    out->camera = vloc_camera{};
    out->camera.struct_size = sizeof(out->camera);
    if (!ParseDistortion(req, &out->camera, error)) return false;
  } else if (!ParseCamera(req, &out->camera, error)) {
    return false;
  }
  if (!ParseGravity(req, &out->gravity, &out->has_gravity, error)) return false;
  if (!ParseMapHint(req, limits.num_maps, &out->map_hint, &out->has_map_hint, error)) return false;

  out->kind = Sniff(out->image);
  if (out->kind == ImageKind::kUnknown) {
    return Fail(400, "the image is neither JPEG nor PNG: send a JPEG or PNG file's bytes", error);
  }
  const char* kind_name = out->kind == ImageKind::kJpeg ? "JPEG" : "PNG";
  if (!HeaderSize(out->image, out->kind, &out->width, &out->height) || out->width == 0 ||
      out->height == 0) {
    return Fail(400, std::string("cannot read the image size from its ") + kind_name +
                         " header (corrupt or truncated)",
                error);
  }
  if (out->width > limits.max_side || out->height > limits.max_side) {
    return Fail(413, "the image is " + std::to_string(out->width) + "x" + std::to_string(out->height) +
                         " pixels; the limit is " + std::to_string(limits.max_side) +
                         " a side: send it scaled down, with the intrinsics scaled alike",
                error);
  }
  return true;
}

int HttpStatusForVlocStatus(vloc_status status) {
  // Read as the integer: a value outside the enum (999 in the test) loaded as
  // vloc_status is undefined behaviour (UBSan found it).
  uint32_t code;
  static_assert(sizeof(code) == sizeof(status), "vloc_status is 4 bytes");
  std::memcpy(&code, &status, sizeof(code));
  switch (code) {
    case VLOC_OK:
    case VLOC_NOT_LOCALISED:
      return 200;
    case VLOC_ERROR_INVALID_ARGUMENT:
    case VLOC_ERROR_UNSUPPORTED:
      return 422;
    case VLOC_ERROR_OUT_OF_MEMORY:
      return 503;
    default:
      return 500;
  }
}

}  // namespace vloc_server
