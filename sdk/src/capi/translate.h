// The C API's structs to and from the core's types (localize/types.h). The only
// place, with vloc.cc, that knows both; every struct-size rule lives here:
//   - a caller's struct is accepted from its first-release size (the 0.1
//     layout) upwards; the fields its struct_size covers are read, newer
//     fields keep their defaults, a newer caller's longer tail is ignored;
//   - output structs are written only up to min(struct_size, sizeof);
//   - enum fields are read as integers and range-checked before any cast.
// The programs that run the C++ localizer on C structs (calibration, the
// overlay of vloc-localize, benches) use Localize() below.
#ifndef VLOC_CAPI_TRANSLATE_H_
#define VLOC_CAPI_TRANSLATE_H_

#include <cstddef>
#include <functional>
#include <string>

#include "common/status.h"
#include "localize/localizer.h"
#include "localize/tracker.h"
#include "localize/types.h"
#include "vloc/vloc.h"

namespace vloc::capi {

// The end of each struct's 0.1 fields: the smallest struct_size accepted. Pinned
// to the 0.1 field names, so they stay right on every ABI; never change them
// when a field is appended.
#define VLOC_END_OF_(type, field) (offsetof(type, field) + sizeof(type::field))
constexpr size_t kFirstReleaseSize_vloc_map_info = VLOC_END_OF_(vloc_map_info, bounds_max);
constexpr size_t kFirstReleaseSize_vloc_image = VLOC_END_OF_(vloc_image, uv_stride);
constexpr size_t kFirstReleaseSize_vloc_camera = VLOC_END_OF_(vloc_camera, p2);
constexpr size_t kFirstReleaseSize_vloc_gravity = VLOC_END_OF_(vloc_gravity, v);
constexpr size_t kFirstReleaseSize_vloc_localizer_options =
    VLOC_END_OF_(vloc_localizer_options, random_seed);
// vloc_result's first layout ended with `times`; retrieval_confidence and the
// rest were appended during 0.1, `solver` in 0.2.
constexpr size_t kFirstReleaseSize_vloc_result = offsetof(vloc_result, retrieval_confidence);
// First released in 0.3.
constexpr size_t kFirstReleaseSize_vloc_pose_prior =
    VLOC_END_OF_(vloc_pose_prior, rotation_sigma_deg);
constexpr size_t kFirstReleaseSize_vloc_motion = VLOC_END_OF_(vloc_motion, tz);
constexpr size_t kFirstReleaseSize_vloc_tracker_options =
    VLOC_END_OF_(vloc_tracker_options, gate_sigmas);
constexpr size_t kFirstReleaseSize_vloc_track_result = VLOC_END_OF_(vloc_track_result, total_ms);
#undef VLOC_END_OF_

inline vloc_status ToCStatus(StatusCode c) { return static_cast<vloc_status>(c); }
StatusCode FromCStatus(vloc_status c);

// Each fails with kInvalidArgument and a message naming the field.
Status ToLocalizerOptions(const vloc_localizer_options& c, LocalizerOptions* out);
Status ToImageView(const vloc_image& c, ImageView* out);
Status ToCamera(const vloc_camera& c, Camera* out);
Status ToGravityReading(const vloc_gravity& c, GravityReading* out);
// A unit quaternion (within 1e-3), finite values, sigmas >= 0.
Status ToPosePrior(const vloc_pose_prior& c, PosePrior* out);
Status ToMotion(const vloc_motion& c, Pose* out);
// The defaults (TrackerOptions') into the fields of `o` (struct_size untouched).
void TrackerOptionsDefault(vloc_tracker_options* o);
Status ToTrackerOptions(const vloc_tracker_options& c, TrackerOptions* out);
// Writes up to out->struct_size (at least kFirstReleaseSize_vloc_track_result).
void WriteTrackResult(const TrackResult& r, vloc_track_result* out);
// Writes `r` into `out` up to out->struct_size (which must be at least
// kFirstReleaseSize_vloc_result); struct_size itself is kept.
void WriteResult(const LocalizeResult& r, vloc_result* out);

// vloc_localize's body around `run`: translates the image, camera and
// gravity, runs, and writes the result (also on error: the status, and the
// message to *error).
vloc_status LocalizeWith(const vloc_image& image, const vloc_camera& camera,
                         const vloc_gravity* gravity, vloc_result* result, std::string* error,
                         const std::function<Status(const ImageView&, const Camera&,
                                                    const GravityReading*, LocalizeResult*)>& run);

// vloc_localize's body on a C++ localizer: translates, localises, writes the
// result (also on error: status and the best image hint). The message of an
// error goes to *error.
vloc_status Localize(Localizer& localizer, const vloc_image& image, const vloc_camera& camera,
                     const vloc_gravity* gravity, vloc_result* result, std::string* error,
                     LocalizeDetails* details = nullptr, const vloc_pose_prior* prior = nullptr);

}  // namespace vloc::capi

#endif  // VLOC_CAPI_TRANSLATE_H_
