// vloc.hpp: a header-only C++ wrapper (C++11 or later) over the C API (vloc.h) and nothing
// else: RAII handles, a status with its message, no exceptions.
//
//   vloc::api::Map map;
//   vloc::api::Status st = vloc::api::Map::Open("site.vloc", &map);
//   if (!st.ok()) { std::fprintf(stderr, "%s\n", st.message.c_str()); return 1; }
//   vloc::api::Localizer loc;
//   st = vloc::api::Localizer::Create(map, vloc::api::DefaultOptions(), &loc);
//   vloc_image image = vloc::api::GrayImage(pixels, width, height);
//   vloc_camera camera = vloc::api::Pinhole(fx, fy, cx, cy);
//   vloc::api::Result r;
//   st = loc.Localize(image, camera, /*gravity=*/nullptr, &r);
//   if (st.ok() && r.localised()) use(r.c.qw, r.c.qx, r.c.qy, r.c.qz, r.c.tx, r.c.ty, r.c.tz);
//
// Namespace vloc::api, not vloc: the library's internal C++ core uses vloc::
// (vloc::Localizer, vloc::Status), and an app that links libvloc.a statically
// must not get two definitions of one name.
//
// Thread safety is the C API's: a Map is shared by any number of threads; a
// Localizer belongs to one thread at a time.
#ifndef VLOC_VLOC_HPP_
#define VLOC_VLOC_HPP_

#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "vloc/vloc.h"

namespace vloc {
namespace api {

namespace detail {
// std::exchange(p, nullptr), which is C++14: this header keeps to C++11.
template <typename T>
T* Take(T*& p) {
  T* v = p;
  p = nullptr;
  return v;
}
}  // namespace detail

// A vloc_status and, for errors, what was wrong in words a user can act on.
struct Status {
  vloc_status code = VLOC_OK;
  std::string message;

  Status() = default;
  Status(vloc_status c, std::string m) : code(c), message(std::move(m)) {}
  // VLOC_NOT_LOCALISED is not an error: the call ran, no pose verified.
  bool ok() const { return code == VLOC_OK || code == VLOC_NOT_LOCALISED; }
  const char* name() const { return vloc_status_str(code); }
};

// The result of one localisation: the C struct, sized for this header.
struct Result {
  vloc_result c;
  Result() {
    std::memset(&c, 0, sizeof(c));
    c.struct_size = sizeof(c);
  }
  bool localised() const { return c.status == VLOC_OK; }
};

inline vloc_localizer_options DefaultOptions() {
  vloc_localizer_options o{};  // struct_size 0: this header's struct
  vloc_localizer_options_default(&o);
  return o;
}

// An 8-bit grey image, tightly packed; `pixels` is borrowed by each call.
inline vloc_image GrayImage(const uint8_t* pixels, uint32_t width, uint32_t height,
                            uint32_t stride = 0) {
  vloc_image im;
  std::memset(&im, 0, sizeof(im));
  im.struct_size = sizeof(im);
  im.format = VLOC_PIXEL_GRAY8;
  im.width = width;
  im.height = height;
  im.stride = stride;
  im.data = pixels;
  return im;
}

inline vloc_camera Pinhole(double fx, double fy, double cx, double cy) {
  vloc_camera cam;
  std::memset(&cam, 0, sizeof(cam));
  cam.struct_size = sizeof(cam);
  cam.fx = fx;
  cam.fy = fy;
  cam.cx = cx;
  cam.cy = cy;
  return cam;
}

// An accelerometer reading at rest, camera frame, m/s^2.
inline vloc_gravity Accelerometer(double x, double y, double z) {
  vloc_gravity g;
  std::memset(&g, 0, sizeof(g));
  g.struct_size = sizeof(g);
  g.kind = VLOC_GRAVITY_ACCELEROMETER;
  g.v[0] = x;
  g.v[1] = y;
  g.v[2] = z;
  return g;
}

// An open map file. Movable, not copyable; closes on destruction. It must
// outlive every Localizer created on it.
class Map {
 public:
  Map() = default;
  ~Map() { vloc_map_close(map_); }
  Map(Map&& o) noexcept : map_(detail::Take(o.map_)) {}
  Map& operator=(Map&& o) noexcept {
    if (this != &o) {
      vloc_map_close(map_);
      map_ = detail::Take(o.map_);
    }
    return *this;
  }
  Map(const Map&) = delete;
  Map& operator=(const Map&) = delete;

  // On failure *out is left empty. `flags`: vloc_map_open_flag bits, 0 to map
  // the file (see vloc_map_open_with_flags).
  static Status Open(const std::string& path, Map* out, uint32_t flags = 0) {
    char msg[512] = {0};
    vloc_map* m = nullptr;
    const vloc_status s = vloc_map_open_with_flags(path.c_str(), flags, &m, msg, sizeof(msg));
    if (s != VLOC_OK) return {s, msg};
    *out = Map(m);
    return {};
  }

  bool valid() const { return map_ != nullptr; }
  const vloc_map* get() const { return map_; }

  Status Info(vloc_map_info* info) const {
    std::memset(info, 0, sizeof(*info));
    info->struct_size = sizeof(*info);
    const vloc_status s = vloc_map_get_info(map_, info);
    return s == VLOC_OK ? Status() : Status(s, "vloc_map_get_info failed");
  }
  // "" when out of range.
  std::string ImageName(uint32_t index) const {
    const char* n = vloc_map_image_name(map_, index);
    return n ? n : "";
  }
  // Every byte that open left to first use (vloc_map_verify).
  Status Verify() const {
    char msg[512] = {0};
    const vloc_status s = vloc_map_verify(map_, msg, sizeof(msg));
    return s == VLOC_OK ? Status() : Status(s, msg);
  }

 private:
  explicit Map(vloc_map* m) : map_(m) {}
  vloc_map* map_ = nullptr;
};

// A localizer on a Map. Movable, not copyable; one thread at a time.
class Localizer {
 public:
  Localizer() = default;
  ~Localizer() { vloc_localizer_destroy(loc_); }
  Localizer(Localizer&& o) noexcept : loc_(detail::Take(o.loc_)) {}
  Localizer& operator=(Localizer&& o) noexcept {
    if (this != &o) {
      vloc_localizer_destroy(loc_);
      loc_ = detail::Take(o.loc_);
    }
    return *this;
  }
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  // The message says which option is wrong. On failure *out is left empty.
  static Status Create(const Map& map, const vloc_localizer_options& options, Localizer* out) {
    char msg[512] = {0};
    vloc_localizer* l = nullptr;
    const vloc_status s = vloc_localizer_create(map.get(), &options, &l, msg, sizeof(msg));
    if (s != VLOC_OK) return {s, msg};
    *out = Localizer(l);
    return {};
  }

  // On several maps (vloc_localizer_create_multi): `maps` are borrowed for
  // the call and must outlive the localizer.
  static Status Create(const std::vector<const Map*>& maps, const vloc_localizer_options& options,
                       Localizer* out) {
    char msg[512] = {0};
    std::vector<const vloc_map*> handles;
    for (const Map* m : maps) handles.push_back(m != nullptr ? m->get() : nullptr);
    vloc_localizer* l = nullptr;
    const vloc_status s = vloc_localizer_create_multi(
        handles.data(), static_cast<uint32_t>(handles.size()), &options, &l, msg, sizeof(msg));
    if (s != VLOC_OK) return {s, msg};
    *out = Localizer(l);
    return {};
  }

  bool valid() const { return loc_ != nullptr; }

  // Localize with a map hint (vloc_localize_with_hint); `hint` may be nullptr.
  Status LocalizeWithHint(const vloc_image& image, const vloc_camera& camera, const vloc_gravity* gravity,
                  const vloc_map_hint* hint, Result* result) {
    const vloc_status s = vloc_localize_with_hint(loc_, &image, &camera, gravity, hint, &result->c);
    if (s == VLOC_OK || s == VLOC_NOT_LOCALISED) return {s, ""};
    return {s, vloc_localizer_last_error(loc_)};
  }

  // ok() with result->localised() false means VLOC_NOT_LOCALISED. `gravity`
  // may be nullptr. Everything is borrowed for the call.
  Status Localize(const vloc_image& image, const vloc_camera& camera, const vloc_gravity* gravity,
                  Result* result) {
    const vloc_status s = vloc_localize(loc_, &image, &camera, gravity, &result->c);
    if (s == VLOC_OK || s == VLOC_NOT_LOCALISED) return {s, ""};
    return {s, vloc_localizer_last_error(loc_)};
  }

  // The same with a pose prior (vloc_localize_with_prior); `prior` may be nullptr.
  Status Localize(const vloc_image& image, const vloc_camera& camera, const vloc_gravity* gravity,
                  const vloc_pose_prior* prior, Result* result) {
    const vloc_status s =
        vloc_localize_with_prior(loc_, &image, &camera, gravity, prior, &result->c);
    if (s == VLOC_OK || s == VLOC_NOT_LOCALISED) return {s, ""};
    return {s, vloc_localizer_last_error(loc_)};
  }

 private:
  explicit Localizer(vloc_localizer* l) : loc_(l) {}
  vloc_localizer* loc_ = nullptr;
};

// A tracker's answer for one frame, struct_size set.
struct TrackResult {
  vloc_track_result c;
  TrackResult() {
    std::memset(&c, 0, sizeof(c));
    c.struct_size = sizeof(c);
  }
  vloc_track_state state() const { return static_cast<vloc_track_state>(c.state); }
  bool has_pose() const { return c.state != VLOC_TRACK_LOST; }
};

// A tracker on a Map (vloc_tracker_*). Movable, not copyable; one thread at a
// time; any number of trackers may share a map.
class Tracker {
 public:
  Tracker() = default;
  ~Tracker() { vloc_tracker_destroy(t_); }
  Tracker(Tracker&& o) noexcept : t_(detail::Take(o.t_)) {}
  Tracker& operator=(Tracker&& o) noexcept {
    if (this != &o) {
      vloc_tracker_destroy(t_);
      t_ = detail::Take(o.t_);
    }
    return *this;
  }
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Either options may be nullptr (the defaults).
  static Status Create(const Map& map, const vloc_localizer_options* localizer,
                       const vloc_tracker_options* tracker, Tracker* out) {
    char msg[512] = {0};
    vloc_tracker* t = nullptr;
    const vloc_status s = vloc_tracker_create(map.get(), localizer, tracker, &t, msg, sizeof(msg));
    if (s != VLOC_OK) return {s, msg};
    *out = Tracker(t);
    return {};
  }

  bool valid() const { return t_ != nullptr; }

  // `gravity`, `motion` and `fix` may be nullptr.
  Status Push(double timestamp_s, const vloc_image& image, const vloc_camera& camera,
              const vloc_gravity* gravity, const vloc_motion* motion, TrackResult* result,
              Result* fix = nullptr) {
    const vloc_status s = vloc_tracker_push(t_, timestamp_s, &image, &camera, gravity, motion,
                                            &result->c, fix ? &fix->c : nullptr);
    if (s == VLOC_OK) return {s, ""};
    return {s, vloc_tracker_last_error(t_)};
  }

  void Reset() { vloc_tracker_reset(t_); }

 private:
  explicit Tracker(vloc_tracker* t) : t_(t) {}
  vloc_tracker* t_ = nullptr;
};

}  // namespace api
}  // namespace vloc

#endif  // VLOC_VLOC_HPP_
