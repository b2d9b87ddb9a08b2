// The C API: a thin layer that validates arguments, translates the C structs to
// the core's types (translate.h: struct sizes, enum ranges), owns handles, and
// turns what the core returns into a vloc_status. The core returns Status; only
// std::bad_alloc or a bug throws, and no exception crosses this boundary.
#include "vloc/vloc.h"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "common/mapped_file.h"
#include "capi/translate.h"
#include "common/status.h"
#include "localize/localizer.h"
#include "localize/multi_localizer.h"
#include "localize/tracker.h"
#include "map/map_reader.h"

struct vloc_map {
  vloc::MappedFile file;  // empty for vloc_map_open_buffer
  vloc::MapView view;
};

struct vloc_localizer {
  std::unique_ptr<vloc::Localizer> impl;         // on one map
  std::unique_ptr<vloc::MultiLocalizer> multi;   // or on several
  std::string last_error;
};

struct vloc_tracker {
  std::unique_ptr<vloc::Tracker> impl;
  std::string last_error;
};

namespace {

using vloc::capi::ToCStatus;

void CopyMessage(const std::string& msg, char* out, size_t size) {
  if (out == nullptr || size == 0) return;
  const size_t n = std::min(size - 1, msg.size());
  std::memcpy(out, msg.data(), n);
  out[n] = '\0';
}

std::string ToHex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%x", v);
  return buf;
}

vloc_status Report(vloc_status code, const std::string& msg, char* out, size_t size) {
  CopyMessage(msg, out, size);
  return code;
}

// What vloc_map_open and vloc_map_open_buffer share: the argument checks, the
// new handle, and the exception boundary. `open` fills the handle's view.
template <typename OpenFn>
vloc_status OpenMap(const void* source, const char* source_name, vloc_map** out_map, char* message,
                    size_t message_size, const OpenFn& open) {
  if (out_map == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, "out_map is NULL", message, message_size);
  }
  *out_map = nullptr;
  if (source == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, std::string(source_name) + " is NULL", message,
                  message_size);
  }
  try {
    std::unique_ptr<vloc_map> map(new vloc_map);
    const vloc::Status st = open(map.get());
    if (!st.ok()) return Report(ToCStatus(st.code), st.message, message, message_size);
    *out_map = map.release();
    CopyMessage("", message, message_size);
    return VLOC_OK;
  } catch (const std::bad_alloc&) {
    return Report(VLOC_ERROR_OUT_OF_MEMORY, "out of memory", message, message_size);
  } catch (const std::exception& e) {
    return Report(VLOC_ERROR_INTERNAL, e.what(), message, message_size);
  }
}

// Runs `fn` (which returns a vloc_status) with the exception boundary of a
// per-call function: the message goes to *error and the status to *status.
template <typename Fn>
vloc_status Guarded(std::string* error, vloc_status* status, const Fn& fn) {
  vloc_status code;
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    *error = "out of memory";
    code = VLOC_ERROR_OUT_OF_MEMORY;
  } catch (const std::exception& e) {
    *error = std::string("internal error: ") + e.what();
    code = VLOC_ERROR_INTERNAL;
  } catch (...) {
    *error = "internal error";
    code = VLOC_ERROR_INTERNAL;
  }
  if (status != nullptr) *status = code;
  return code;
}

}  // namespace

extern "C" {

const char* vloc_status_str(vloc_status status) {
  // Read as the integer: a C caller may pass any int, and loading an
  // out-of-range value as the C++ enum would be undefined behaviour.
  uint32_t code;
  static_assert(sizeof(code) == sizeof(status));
  std::memcpy(&code, &status, sizeof(code));
  switch (code) {
    case VLOC_OK: return "ok";
    case VLOC_NOT_LOCALISED: return "not localised";
    case VLOC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case VLOC_ERROR_IO: return "i/o error";
    case VLOC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case VLOC_ERROR_MAP_BAD_IDENTIFIER: return "not a vloc map";
    case VLOC_ERROR_MAP_UNSUPPORTED_VERSION: return "unsupported map schema version";
    case VLOC_ERROR_MAP_TRUNCATED: return "map truncated";
    case VLOC_ERROR_MAP_CORRUPT: return "map corrupt";
    case VLOC_ERROR_MAP_CHECKSUM: return "map checksum mismatch";
    case VLOC_ERROR_UNSUPPORTED: return "unsupported";
    case VLOC_ERROR_INTERNAL: return "internal error";
    default: return "unknown status";
  }
}

const char* vloc_refusal_str(uint32_t refusal) {
  switch (refusal) {
    case VLOC_REFUSAL_NONE: return "none";
    case VLOC_REFUSAL_NO_POSE: return "no pose";
    case VLOC_REFUSAL_FEW_INLIERS: return "few inliers";
    case VLOC_REFUSAL_AMBIGUOUS_PLACE: return "ambiguous place";
    case VLOC_REFUSAL_LOW_CONFIDENCE: return "low confidence";
    default: return "unknown refusal";
  }
}

int vloc_version_number(void) { return VLOC_VERSION_NUMBER; }

vloc_status vloc_map_open(const char* path, vloc_map** out_map, char* error_message,
                          size_t error_message_size) {
  return vloc_map_open_with_flags(path, 0, out_map, error_message, error_message_size);
}

vloc_status vloc_map_open_with_flags(const char* path, uint32_t flags, vloc_map** out_map,
                                     char* error_message, size_t error_message_size) {
  if ((flags & ~uint32_t(VLOC_MAP_OPEN_COPY)) != 0) {
    if (out_map != nullptr) *out_map = nullptr;
    return Report(VLOC_ERROR_INVALID_ARGUMENT,
                  "unknown vloc_map_open flags 0x" + ToHex(flags & ~uint32_t(VLOC_MAP_OPEN_COPY)) +
                      " (the known flag is VLOC_MAP_OPEN_COPY)",
                  error_message, error_message_size);
  }
  const bool copy = (flags & VLOC_MAP_OPEN_COPY) != 0;
  return OpenMap(path, "path", out_map, error_message, error_message_size, [path, copy](vloc_map* map) {
    vloc::Status st = map->file.Open(path, copy);
    // A schema-5 open reads a few scattered pages (tables, vector lengths,
    // small sections): on a cold file, readahead around each would read far
    // more. Schema 4 reads every byte, for which readahead is right.
    // The advice comes first, so that reading the header is one page too.
    map->file.AdviseScattered(true);
    if (!vloc::MapView::OpenReadsFewPages(map->file.data(), map->file.size())) {
      map->file.AdviseScattered(false);
    }
    if (st.ok()) st = vloc::MapView::Open(map->file.data(), map->file.size(), &map->view);
    map->file.AdviseScattered(false);
    if (!st.ok()) st.message = std::string(path) + ": " + st.message;
    return st;
  });
}

vloc_status vloc_map_open_buffer(const void* data, size_t size, vloc_map** out_map,
                                 char* error_message, size_t error_message_size) {
  return OpenMap(data, "data", out_map, error_message, error_message_size, [data, size](vloc_map* map) {
    return vloc::MapView::Open(static_cast<const uint8_t*>(data), size, &map->view);
  });
}

void vloc_map_close(vloc_map* map) { delete map; }

vloc_status vloc_map_get_info(const vloc_map* map, vloc_map_info* out) {
  if (map == nullptr || out == nullptr) return VLOC_ERROR_INVALID_ARGUMENT;
  const uint32_t size = out->struct_size;
  if (size < vloc::capi::kFirstReleaseSize_vloc_map_info) return VLOC_ERROR_INVALID_ARGUMENT;
  const vloc::MapView& v = map->view;
  vloc_map_info full;
  vloc_map_info* info = &full;
  std::memset(static_cast<void*>(info), 0, sizeof(*info));
  info->struct_size = size;
  info->schema_version = v.schema_version();
  info->file_size_bytes = v.size_bytes();
  info->num_images = v.num_images();
  info->num_keypoints = v.num_keypoints();
  info->num_keypoints_with_depth = v.num_keypoints_with_depth();
  info->num_points3d = v.num_points();
  info->descriptor_dim = v.descriptor_dim();
  info->has_index = v.has_index();
  info->has_gravity = v.gravity_known();
  info->has_calibrated_confidence = v.calibrated() ? 1 : 0;
  const Eigen::Vector3d g = v.gravity_world(), lo = v.bounds_min(), hi = v.bounds_max();
  for (int k = 0; k < 3; ++k) {
    info->gravity_world[k] = v.gravity_known() ? g[k] : 0.0;
    info->bounds_min[k] = lo[k];
    info->bounds_max[k] = hi[k];
  }
  // Up to the caller's size: an older caller's struct is shorter.
  std::memcpy(static_cast<void*>(out), info, std::min<size_t>(size, sizeof(full)));
  return VLOC_OK;
}

const char* vloc_map_image_name(const vloc_map* map, uint32_t index) {
  if (map == nullptr || index >= map->view.num_images()) return nullptr;
  // The map stores names NUL-terminated (checked at open), so this points in place.
  return map->view.image_name(index).data();
}

vloc_status vloc_map_verify(const vloc_map* map, char* error_message, size_t error_message_size) {
  if (map == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, "map is NULL", error_message, error_message_size);
  }
  try {
    const vloc::Status st = map->view.VerifyAll();
    if (!st.ok()) return Report(ToCStatus(st.code), st.message, error_message, error_message_size);
  } catch (const std::bad_alloc&) {
    return Report(VLOC_ERROR_OUT_OF_MEMORY, "out of memory", error_message, error_message_size);
  }
  CopyMessage("", error_message, error_message_size);
  return VLOC_OK;
}

void vloc_localizer_options_default(vloc_localizer_options* o) {
  if (o == nullptr) return;
  // An older caller's struct is shorter than this one: write only its bytes.
  // 0, or anything that is not a known size, means this library's struct.
  size_t size = o->struct_size;
  if (size < vloc::capi::kFirstReleaseSize_vloc_localizer_options || size > sizeof(*o)) {
    size = sizeof(*o);
  }
  vloc_localizer_options c;
  std::memset(static_cast<void*>(&c), 0, sizeof(c));
  c.struct_size = uint32_t(size);
  const vloc::LocalizerOptions d;  // the defaults are defined there, once
  c.max_image_size = d.max_image_size;
  c.max_features = d.max_features;
  c.num_candidates = d.num_candidates;
  c.num_pose_candidates = d.num_pose_candidates;
  c.kd_max_checks = d.kd_max_checks;
  c.min_inliers = d.min_inliers;
  c.reprojection_error_px = d.reprojection_error_px;
  c.solver = static_cast<vloc_solver>(d.solver);
  c.ransac_max_iterations = d.ransac_max_iterations;
  c.random_seed = d.random_seed;
  c.prior_max_image_size = d.prior_max_image_size;
  c.prior_max_features = d.prior_max_features;
  c.rematch_below_inliers = d.rematch_below_inliers;
  c.oblique_retry = d.oblique_retry ? 1u : 0u;
  c.fine_octave = d.fine_octave ? 1u : 0u;
  std::memcpy(static_cast<void*>(o), &c, size);
}

}  // extern "C"

namespace {

// vloc_localizer_create's and vloc_localizer_create_multi's shared body:
// the out-parameter, the options, and the exception boundary around `make`,
// which builds the handle's localizer from the validated options.
template <typename MakeFn>
vloc_status CreateLocalizer(const vloc_localizer_options* options, vloc_localizer** out,
                            char* error_message, size_t error_message_size,
                            const std::string& inputs_error, const MakeFn& make) {
  if (out == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, "out_localizer is NULL", error_message,
                  error_message_size);
  }
  *out = nullptr;
  if (!inputs_error.empty()) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, inputs_error, error_message, error_message_size);
  }
  try {
    vloc::LocalizerOptions opt;
    if (options != nullptr) {
      vloc::Status st = vloc::capi::ToLocalizerOptions(*options, &opt);
      if (st.ok()) st = vloc::Localizer::ValidateOptions(opt);
      if (!st.ok()) {
        return Report(ToCStatus(st.code), "options: " + st.message, error_message,
                      error_message_size);
      }
    }
    std::unique_ptr<vloc_localizer> loc(new vloc_localizer);
    const vloc::Status made = make(opt, loc.get());  // warms the query path up too (warm_up.h)
    if (!made.ok()) {
      return Report(ToCStatus(made.code), made.message, error_message, error_message_size);
    }
    *out = loc.release();
    CopyMessage("", error_message, error_message_size);
    return VLOC_OK;
  } catch (const std::bad_alloc&) {
    return Report(VLOC_ERROR_OUT_OF_MEMORY, "out of memory", error_message, error_message_size);
  } catch (const std::exception& e) {
    return Report(VLOC_ERROR_INTERNAL, std::string("internal error: ") + e.what(), error_message,
                  error_message_size);
  } catch (...) {
    return Report(VLOC_ERROR_INTERNAL, "internal error", error_message, error_message_size);
  }
}

constexpr uint32_t kMaxMapsPerLocalizer = 256;

// What is wrong with vloc_localizer_create_multi's map array ("" if nothing).
std::string MultiMapsError(const vloc_map* const* maps, uint32_t n) {
  if (maps == nullptr) return "maps is NULL";
  if (n < 1 || n > kMaxMapsPerLocalizer) {
    return "num_maps must be 1 to " + std::to_string(kMaxMapsPerLocalizer) + " (got " +
           std::to_string(n) + ")";
  }
  for (uint32_t i = 0; i < n; ++i) {
    if (maps[i] == nullptr) return "maps[" + std::to_string(i) + "] is NULL";
    for (uint32_t j = 0; j < i; ++j) {
      if (maps[j] == maps[i]) {
        return "maps[" + std::to_string(j) + "] and maps[" + std::to_string(i) +
               "] are the same map: pass each map once";
      }
    }
  }
  return "";
}

}  // namespace

extern "C" {

vloc_status vloc_localizer_create(const vloc_map* map, const vloc_localizer_options* options,
                                  vloc_localizer** out, char* error_message,
                                  size_t error_message_size) {
  return CreateLocalizer(options, out, error_message, error_message_size,
                         map == nullptr ? "map is NULL" : "",
                         [map](const vloc::LocalizerOptions& opt, vloc_localizer* loc) {
                           // The image table, which open left to first use.
                           const vloc::Status st = map->view.CheckImages();
                           if (!st.ok()) return st;
                           loc->impl.reset(new vloc::Localizer(&map->view, opt));
                           loc->impl->WarmUp();
                           return vloc::Status::Ok();
                         });
}

vloc_status vloc_localizer_create_multi(const vloc_map* const* maps, uint32_t num_maps,
                                        const vloc_localizer_options* options,
                                        vloc_localizer** out, char* error_message,
                                        size_t error_message_size) {
  return CreateLocalizer(options, out, error_message, error_message_size,
                         MultiMapsError(maps, num_maps),
                         [maps, num_maps](const vloc::LocalizerOptions& opt, vloc_localizer* loc) {
                           std::vector<const vloc::MapView*> views;
                           for (uint32_t i = 0; i < num_maps; ++i) views.push_back(&maps[i]->view);
                           // Each map's image table is checked when that map is
                           // first searched: memory grows with the maps touched.
                           loc->multi.reset(new vloc::MultiLocalizer(std::move(views), opt));
                           loc->multi->WarmUp();
                           return vloc::Status::Ok();
                         });
}

void vloc_localizer_destroy(vloc_localizer* localizer) { delete localizer; }

vloc_status vloc_localize(vloc_localizer* loc, const vloc_image* image, const vloc_camera* camera,
                          const vloc_gravity* gravity, vloc_result* result) {
  return vloc_localize_with_prior(loc, image, camera, gravity, nullptr, result);
}

}  // extern "C"

namespace {

// The checks every vloc_localize* call makes before it runs: "" when the
// arguments can be localised, else what is wrong.
std::string LocalizeArgumentsError(const vloc_image* image, const vloc_camera* camera,
                                   const vloc_result* result) {
  if (image == nullptr || camera == nullptr || result == nullptr) {
    return std::string(image == nullptr ? "image" : camera == nullptr ? "camera" : "result") +
           " is NULL";
  }
  // Fields appended after 0.1's first layout are optional for older callers.
  if (result->struct_size < vloc::capi::kFirstReleaseSize_vloc_result) {
    return "result->struct_size must be set to sizeof(vloc_result)";
  }
  return "";
}

// A call refused before it runs: the message for vloc_localizer_last_error
// and the status in the result, as a refusal from the core leaves them.
vloc_status Refuse(vloc_localizer* loc, vloc_result* result, std::string message) {
  loc->last_error = std::move(message);
  result->status = VLOC_ERROR_INVALID_ARGUMENT;
  return VLOC_ERROR_INVALID_ARGUMENT;
}

}  // namespace

extern "C" {

vloc_status vloc_localize_with_prior(vloc_localizer* loc, const vloc_image* image,
                                     const vloc_camera* camera, const vloc_gravity* gravity,
                                     const vloc_pose_prior* prior, vloc_result* result) {
  if (loc == nullptr) return VLOC_ERROR_INVALID_ARGUMENT;
  loc->last_error = LocalizeArgumentsError(image, camera, result);
  if (!loc->last_error.empty()) return VLOC_ERROR_INVALID_ARGUMENT;
  if (loc->multi != nullptr) {
    if (prior != nullptr) {
      return Refuse(loc, result,
                    "a localizer on several maps takes no prior (a prior is in one map's frame): "
                    "localise with a map hint (vloc_localize_with_hint), or use a localizer on "
                    "that map");
    }
    return vloc_localize_with_hint(loc, image, camera, gravity, nullptr, result);
  }
  return Guarded(&loc->last_error, &result->status, [&] {
    return vloc::capi::Localize(*loc->impl, *image, *camera, gravity, result, &loc->last_error,
                                nullptr, prior);
  });
}

vloc_status vloc_localize_with_hint(vloc_localizer* loc, const vloc_image* image,
                                    const vloc_camera* camera, const vloc_gravity* gravity,
                                    const vloc_map_hint* hint, vloc_result* result) {
  if (loc == nullptr) return VLOC_ERROR_INVALID_ARGUMENT;
  loc->last_error = LocalizeArgumentsError(image, camera, result);
  if (!loc->last_error.empty()) return VLOC_ERROR_INVALID_ARGUMENT;
  vloc::MapHint h;
  if (hint != nullptr) {
    if (hint->struct_size < sizeof(vloc_map_hint)) {
      return Refuse(loc, result, "hint->struct_size must be set to sizeof(vloc_map_hint)");
    }
    h.map = hint->map_index;
    h.only = hint->only != 0;
  }
  if (loc->multi == nullptr) {
    if (hint != nullptr && hint->map_index != 0) {
      return Refuse(loc, result, "the map hint names map " + std::to_string(hint->map_index) +
                                     " of a localizer on one map (its index is 0)");
    }
    return vloc_localize_with_prior(loc, image, camera, gravity, nullptr, result);
  }
  return Guarded(&loc->last_error, &result->status, [&] {
    return vloc::capi::LocalizeWith(
        *image, *camera, gravity, result, &loc->last_error,
        [&](const vloc::ImageView& iv, const vloc::Camera& k, const vloc::GravityReading* g,
            vloc::LocalizeResult* r) {
          return loc->multi->Localize(iv, k, g, hint != nullptr ? &h : nullptr, r);
        });
  });
}

const char* vloc_localizer_last_error(const vloc_localizer* loc) {
  return loc == nullptr ? "localizer is NULL" : loc->last_error.c_str();
}

void vloc_tracker_options_default(vloc_tracker_options* o) {
  if (o == nullptr) return;
  size_t size = o->struct_size;
  if (size < vloc::capi::kFirstReleaseSize_vloc_tracker_options || size > sizeof(*o)) {
    size = sizeof(*o);
  }
  vloc_tracker_options c;
  std::memset(static_cast<void*>(&c), 0, sizeof(c));
  c.struct_size = uint32_t(size);
  vloc::capi::TrackerOptionsDefault(&c);
  std::memcpy(static_cast<void*>(o), &c, size);
}

vloc_status vloc_tracker_create(const vloc_map* map, const vloc_localizer_options* lopt,
                                const vloc_tracker_options* topt, vloc_tracker** out,
                                char* error_message, size_t error_message_size) {
  if (out == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, "out_tracker is NULL", error_message,
                  error_message_size);
  }
  *out = nullptr;
  if (map == nullptr) {
    return Report(VLOC_ERROR_INVALID_ARGUMENT, "map is NULL", error_message, error_message_size);
  }
  std::string error;
  const vloc_status code = Guarded(&error, nullptr, [&]() -> vloc_status {
    vloc::LocalizerOptions lo;
    vloc::TrackerOptions to;
    vloc::Status st;
    if (lopt != nullptr) {
      st = vloc::capi::ToLocalizerOptions(*lopt, &lo);
      if (st.ok()) st = vloc::Localizer::ValidateOptions(lo);
      if (!st.ok()) return Report(ToCStatus(st.code), "localizer options: " + st.message,
                                  error_message, error_message_size);
    }
    if (topt != nullptr) {
      st = vloc::capi::ToTrackerOptions(*topt, &to);
      if (st.ok()) st = vloc::Tracker::ValidateOptions(to);
      if (!st.ok()) return Report(ToCStatus(st.code), "tracker options: " + st.message,
                                  error_message, error_message_size);
    }
    std::unique_ptr<vloc_tracker> t(new vloc_tracker);
    t->impl.reset(new vloc::Tracker(&map->view, lo, to));
    t->impl->localizer().WarmUp();
    *out = t.release();
    CopyMessage("", error_message, error_message_size);
    return VLOC_OK;
  });
  if (code != VLOC_OK && *out == nullptr && !error.empty()) {
    return Report(code, error, error_message, error_message_size);
  }
  return code;
}

void vloc_tracker_destroy(vloc_tracker* tracker) { delete tracker; }

void vloc_tracker_reset(vloc_tracker* tracker) {
  if (tracker != nullptr) tracker->impl->Reset();
}

vloc_status vloc_tracker_push(vloc_tracker* tracker, double timestamp_s, const vloc_image* image,
                              const vloc_camera* camera, const vloc_gravity* gravity,
                              const vloc_motion* motion, vloc_track_result* result,
                              vloc_result* fix) {
  if (tracker == nullptr) return VLOC_ERROR_INVALID_ARGUMENT;
  std::string& error = tracker->last_error;
  error.clear();
  if (image == nullptr || camera == nullptr || result == nullptr) {
    error = std::string(image == nullptr ? "image" : camera == nullptr ? "camera" : "result") +
            " is NULL";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  if (result->struct_size < vloc::capi::kFirstReleaseSize_vloc_track_result) {
    error = "result->struct_size must be set to sizeof(vloc_track_result)";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  if (fix != nullptr && fix->struct_size < vloc::capi::kFirstReleaseSize_vloc_result) {
    error = "fix->struct_size must be set to sizeof(vloc_result)";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  vloc_status ignored;
  return Guarded(&error, &ignored, [&]() -> vloc_status {
    vloc::ImageView iv;
    vloc::Camera k;
    vloc::GravityReading g;
    vloc::Pose m;
    vloc::Status st = vloc::capi::ToCamera(*camera, &k);
    if (st.ok()) st = vloc::capi::ToImageView(*image, &iv);
    if (st.ok() && gravity != nullptr) st = vloc::capi::ToGravityReading(*gravity, &g);
    if (st.ok() && motion != nullptr) st = vloc::capi::ToMotion(*motion, &m);
    vloc::TrackResult tr;
    vloc::LocalizeResult lr;
    if (st.ok()) {
      st = tracker->impl->Push(timestamp_s, iv, k, gravity != nullptr ? &g : nullptr,
                               motion != nullptr ? &m : nullptr, &tr, &lr);
    }
    if (!st.ok()) {
      error = st.message;
      lr.status = st.code;
    }
    vloc::capi::WriteTrackResult(tr, result);
    if (fix != nullptr) vloc::capi::WriteResult(lr, fix);
    return st.ok() ? VLOC_OK : ToCStatus(st.code);
  });
}

const char* vloc_tracker_last_error(const vloc_tracker* tracker) {
  return tracker == nullptr ? "tracker is NULL" : tracker->last_error.c_str();
}

}  // extern "C"
