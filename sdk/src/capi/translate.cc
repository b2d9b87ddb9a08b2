#include "capi/translate.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <new>
#include <cmath>
#include <type_traits>

#include "common/pose.h"

namespace vloc::capi {
namespace {

// The core's enums mirror the C API's value for value; capi converts by value.
#define VLOC_SAME_VALUE_(c, cpp) static_assert(uint32_t(c) == uint32_t(cpp), #c)
VLOC_SAME_VALUE_(VLOC_OK, StatusCode::kOk);
VLOC_SAME_VALUE_(VLOC_NOT_LOCALISED, StatusCode::kNotLocalised);
VLOC_SAME_VALUE_(VLOC_ERROR_INVALID_ARGUMENT, StatusCode::kInvalidArgument);
VLOC_SAME_VALUE_(VLOC_ERROR_IO, StatusCode::kIo);
VLOC_SAME_VALUE_(VLOC_ERROR_OUT_OF_MEMORY, StatusCode::kOutOfMemory);
VLOC_SAME_VALUE_(VLOC_ERROR_MAP_BAD_IDENTIFIER, StatusCode::kMapBadIdentifier);
VLOC_SAME_VALUE_(VLOC_ERROR_MAP_UNSUPPORTED_VERSION, StatusCode::kMapUnsupportedVersion);
VLOC_SAME_VALUE_(VLOC_ERROR_MAP_TRUNCATED, StatusCode::kMapTruncated);
VLOC_SAME_VALUE_(VLOC_ERROR_MAP_CORRUPT, StatusCode::kMapCorrupt);
VLOC_SAME_VALUE_(VLOC_ERROR_MAP_CHECKSUM, StatusCode::kMapChecksum);
VLOC_SAME_VALUE_(VLOC_ERROR_UNSUPPORTED, StatusCode::kUnsupported);
VLOC_SAME_VALUE_(VLOC_ERROR_INTERNAL, StatusCode::kInternal);
VLOC_SAME_VALUE_(VLOC_PIXEL_GRAY8, PixelFormat::kGray8);
VLOC_SAME_VALUE_(VLOC_PIXEL_RGB8, PixelFormat::kRgb8);
VLOC_SAME_VALUE_(VLOC_PIXEL_BGR8, PixelFormat::kBgr8);
VLOC_SAME_VALUE_(VLOC_PIXEL_RGBA8, PixelFormat::kRgba8);
VLOC_SAME_VALUE_(VLOC_PIXEL_NV12, PixelFormat::kNv12);
VLOC_SAME_VALUE_(VLOC_PIXEL_YUYV, PixelFormat::kYuyv);
VLOC_SAME_VALUE_(VLOC_SOLVER_AUTO, Solver::kAuto);
VLOC_SAME_VALUE_(VLOC_SOLVER_PNP, Solver::kPnp);
VLOC_SAME_VALUE_(VLOC_SOLVER_UPRIGHT, Solver::kUpright);
VLOC_SAME_VALUE_(VLOC_SOLVER_VP_HOMOGRAPHY, Solver::kVpHomography);
VLOC_SAME_VALUE_(VLOC_SOLVER_VP_TRANSLATION, Solver::kVpTranslation);
VLOC_SAME_VALUE_(VLOC_GRAVITY_DIRECTION, GravityKind::kDirection);
VLOC_SAME_VALUE_(VLOC_GRAVITY_ACCELEROMETER, GravityKind::kAccelerometer);
VLOC_SAME_VALUE_(VLOC_PATH_NONE, LocalizePath::kNone);
VLOC_SAME_VALUE_(VLOC_PATH_GLOBAL, LocalizePath::kGlobal);
VLOC_SAME_VALUE_(VLOC_PATH_PRIOR, LocalizePath::kPrior);
VLOC_SAME_VALUE_(VLOC_PATH_PRIOR_THEN_GLOBAL, LocalizePath::kPriorThenGlobal);
VLOC_SAME_VALUE_(VLOC_REFUSAL_NONE, Refusal::kNone);
VLOC_SAME_VALUE_(VLOC_REFUSAL_NO_POSE, Refusal::kNoPose);
VLOC_SAME_VALUE_(VLOC_REFUSAL_FEW_INLIERS, Refusal::kFewInliers);
VLOC_SAME_VALUE_(VLOC_REFUSAL_AMBIGUOUS_PLACE, Refusal::kAmbiguousPlace);
VLOC_SAME_VALUE_(VLOC_REFUSAL_LOW_CONFIDENCE, Refusal::kLowConfidence);
VLOC_SAME_VALUE_(VLOC_TRACK_LOST, TrackState::kLost);
VLOC_SAME_VALUE_(VLOC_TRACK_TRACKING, TrackState::kTracking);
VLOC_SAME_VALUE_(VLOC_TRACK_RELOCALISED, TrackState::kRelocalised);
VLOC_SAME_VALUE_(VLOC_TRACK_PREDICTED, TrackState::kPredicted);
VLOC_SAME_VALUE_(VLOC_FIX_NONE, FixUse::kNone);
VLOC_SAME_VALUE_(VLOC_FIX_FUSED, FixUse::kFused);
VLOC_SAME_VALUE_(VLOC_FIX_REJECTED, FixUse::kRejected);
#undef VLOC_SAME_VALUE_
static_assert(kNumPixelFormats == uint32_t(VLOC_PIXEL_YUYV) + 1, "a pixel format without a case");
static_assert(kNumSolvers == uint32_t(VLOC_SOLVER_VP_TRANSLATION) + 1, "a solver without a case");
static_assert(kNumGravityKinds == uint32_t(VLOC_GRAVITY_ACCELEROMETER) + 1, "a gravity kind without a case");
// Enum fields are read as their 32-bit integer (below); C compilers give these
// enums 4 bytes, as C++ does.
static_assert(sizeof(vloc_pixel_format) == 4 && sizeof(vloc_solver) == 4 &&
              sizeof(vloc_gravity_kind) == 4 && sizeof(vloc_status) == 4);

// The integer in an enum field, without loading it as the enum (an
// out-of-range value loaded as an enum is undefined behaviour).
template <typename T>
uint32_t EnumField(const T& s, size_t offset) {
  uint32_t v;
  std::memcpy(&v, reinterpret_cast<const unsigned char*>(&s) + offset, sizeof(v));
  return v;
}

// Copies the part of the caller's struct that its struct_size covers over
// `*out` (which holds the defaults of the fields an older caller lacks).
template <typename T>
Status ReadStruct(const T& in, size_t first_release_size, const char* name, T* out) {
  static_assert(std::is_trivially_copyable_v<T>);
  const uint32_t size = in.struct_size;
  if (size < first_release_size) {
    return {StatusCode::kInvalidArgument,
            std::string(name) + ".struct_size is " + std::to_string(size) + ", smaller than any " +
                name + " (set it to sizeof(" + name + "))"};
  }
  std::memcpy(static_cast<void*>(out), &in, std::min<size_t>(size, sizeof(T)));
  out->struct_size = uint32_t(sizeof(T));
  return Status::Ok();
}

}  // namespace

StatusCode FromCStatus(vloc_status c) { return static_cast<StatusCode>(c); }

Status ToLocalizerOptions(const vloc_localizer_options& c, LocalizerOptions* out) {
  vloc_localizer_options o{};
  vloc_localizer_options_default(&o);
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_localizer_options, "vloc_localizer_options", &o);
  if (!st.ok()) return st;
  const uint32_t solver = EnumField(o, offsetof(vloc_localizer_options, solver));
  if (solver >= kNumSolvers) {
    return {StatusCode::kInvalidArgument, "options.solver " + std::to_string(solver) +
                                              " is not a vloc_solver value (0 to " +
                                              std::to_string(kNumSolvers - 1) + ")"};
  }
  if (o.oblique_retry > 1) {
    return {StatusCode::kInvalidArgument, "options.oblique_retry is " +
                                              std::to_string(o.oblique_retry) +
                                              "; it is 0 (off) or 1 (on)"};
  }
  if (o.fine_octave > 1) {
    return {StatusCode::kInvalidArgument, "options.fine_octave is " + std::to_string(o.fine_octave) +
                                              "; it is 0 (off) or 1 (on)"};
  }
  LocalizerOptions r;
  r.max_image_size = o.max_image_size;
  r.max_features = o.max_features;
  r.num_candidates = o.num_candidates;
  r.num_pose_candidates = o.num_pose_candidates;
  r.kd_max_checks = o.kd_max_checks;
  r.min_inliers = o.min_inliers;
  r.reprojection_error_px = o.reprojection_error_px;
  r.solver = static_cast<Solver>(solver);
  r.ransac_max_iterations = o.ransac_max_iterations;
  r.random_seed = o.random_seed;
  r.prior_max_image_size = o.prior_max_image_size;
  r.prior_max_features = o.prior_max_features;
  r.rematch_below_inliers = o.rematch_below_inliers;
  r.oblique_retry = o.oblique_retry != 0;
  r.fine_octave = o.fine_octave != 0;
  *out = r;
  return Status::Ok();
}

Status ToImageView(const vloc_image& c, ImageView* out) {
  vloc_image im{};
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_image, "vloc_image", &im);
  if (!st.ok()) return st;
  const uint32_t format = EnumField(im, offsetof(vloc_image, format));
  if (format >= kNumPixelFormats) {
    return {StatusCode::kInvalidArgument, "unknown pixel format " + std::to_string(format)};
  }
  ImageView v;
  v.format = static_cast<PixelFormat>(format);
  v.width = im.width;
  v.height = im.height;
  v.stride = im.stride;
  v.data = im.data;
  v.uv_data = im.uv_data;
  v.uv_stride = im.uv_stride;
  *out = v;
  return Status::Ok();
}

Status ToCamera(const vloc_camera& c, Camera* out) {
  vloc_camera cam{};
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_camera, "vloc_camera", &cam);
  if (!st.ok()) return st;
  Camera k;
  k.fx = cam.fx;
  k.fy = cam.fy;
  k.cx = cam.cx;
  k.cy = cam.cy;
  k.has_distortion = cam.has_distortion != 0;
  k.k1 = cam.k1;
  k.k2 = cam.k2;
  k.p1 = cam.p1;
  k.p2 = cam.p2;
  *out = k;
  return Status::Ok();
}

Status ToGravityReading(const vloc_gravity& c, GravityReading* out) {
  vloc_gravity g{};
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_gravity, "vloc_gravity", &g);
  if (!st.ok()) return st;
  const uint32_t kind = EnumField(g, offsetof(vloc_gravity, kind));
  if (kind >= kNumGravityKinds) {
    return {StatusCode::kInvalidArgument, "unknown gravity kind " + std::to_string(kind)};
  }
  GravityReading r;
  r.kind = static_cast<GravityKind>(kind);
  for (int k = 0; k < 3; ++k) r.v[k] = g.v[k];
  *out = r;
  return Status::Ok();
}

namespace {

// A unit quaternion (w, x, y, z) within 1e-3 and a translation, all finite.
Status ToRigid(const char* name, double qw, double qx, double qy, double qz, double tx, double ty,
               double tz, Pose* out) {
  const double v[7] = {qw, qx, qy, qz, tx, ty, tz};
  for (double x : v) {
    if (!std::isfinite(x)) {
      return {StatusCode::kInvalidArgument, std::string(name) + ": every value must be finite"};
    }
  }
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (std::fabs(norm - 1.0) > 1e-3) {
    return {StatusCode::kInvalidArgument,
            std::string(name) + ": the quaternion must be unit length (its norm is " +
                std::to_string(norm) + ")"};
  }
  *out = Pose::FromQuaternion(qw, qx, qy, qz, Eigen::Vector3d(tx, ty, tz));
  return Status::Ok();
}

// Writes `c` (built whole) over `out` up to out->struct_size.
template <typename T>
void WriteUpTo(const T& c, T* out) {
  std::memcpy(static_cast<void*>(out), &c, std::min<size_t>(out->struct_size, sizeof(T)));
}

}  // namespace

Status ToPosePrior(const vloc_pose_prior& c, PosePrior* out) {
  vloc_pose_prior p{};
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_pose_prior, "vloc_pose_prior", &p);
  if (!st.ok()) return st;
  PosePrior r;
  st = ToRigid("prior", p.qw, p.qx, p.qy, p.qz, p.tx, p.ty, p.tz, &r.pose);
  if (!st.ok()) return st;
  if (!std::isfinite(p.position_sigma) || !std::isfinite(p.rotation_sigma_deg) ||
      p.position_sigma < 0 || p.rotation_sigma_deg < 0) {
    return {StatusCode::kInvalidArgument,
            "prior: position_sigma and rotation_sigma_deg must be finite and >= 0"};
  }
  r.position_sigma = p.position_sigma;
  r.rotation_sigma_deg = p.rotation_sigma_deg;
  *out = r;
  return Status::Ok();
}

Status ToMotion(const vloc_motion& c, Pose* out) {
  vloc_motion m{};
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_motion, "vloc_motion", &m);
  if (!st.ok()) return st;
  return ToRigid("motion", m.qw, m.qx, m.qy, m.qz, m.tx, m.ty, m.tz, out);
}

void TrackerOptionsDefault(vloc_tracker_options* o) {
  const TrackerOptions d;  // the defaults are defined there, once
  o->relocalise_interval_s = d.relocalise_interval_s;
  o->max_prediction_s = d.max_prediction_s;
  o->max_prediction_with_motion_s = d.max_prediction_with_motion_s;
  o->acceleration_sigma = d.acceleration_sigma;
  o->angular_acceleration_sigma_deg = d.angular_acceleration_sigma_deg;
  o->fix_position_sigma = d.fix_position_sigma;
  o->fix_rotation_sigma_deg = d.fix_rotation_sigma_deg;
  o->motion_position_sigma = d.motion_position_sigma;
  o->motion_rotation_sigma_deg = d.motion_rotation_sigma_deg;
  o->gate_sigmas = d.gate_sigmas;
}

Status ToTrackerOptions(const vloc_tracker_options& c, TrackerOptions* out) {
  vloc_tracker_options o{};
  TrackerOptionsDefault(&o);
  Status st = ReadStruct(c, kFirstReleaseSize_vloc_tracker_options, "vloc_tracker_options", &o);
  if (!st.ok()) return st;
  TrackerOptions r;
  r.relocalise_interval_s = o.relocalise_interval_s;
  r.max_prediction_s = o.max_prediction_s;
  r.max_prediction_with_motion_s = o.max_prediction_with_motion_s;
  r.acceleration_sigma = o.acceleration_sigma;
  r.angular_acceleration_sigma_deg = o.angular_acceleration_sigma_deg;
  r.fix_position_sigma = o.fix_position_sigma;
  r.fix_rotation_sigma_deg = o.fix_rotation_sigma_deg;
  r.motion_position_sigma = o.motion_position_sigma;
  r.motion_rotation_sigma_deg = o.motion_rotation_sigma_deg;
  r.gate_sigmas = o.gate_sigmas;
  *out = r;
  return Status::Ok();
}

void WriteTrackResult(const TrackResult& r, vloc_track_result* out) {
  vloc_track_result c;
  std::memset(static_cast<void*>(&c), 0, sizeof(c));
  c.struct_size = out->struct_size;
  c.state = uint32_t(r.state);
  if (r.state != TrackState::kLost) {
    const Eigen::Quaterniond q = r.pose.Quaternion();
    c.qw = q.w(); c.qx = q.x(); c.qy = q.y(); c.qz = q.z();
    c.tx = r.pose.t.x(); c.ty = r.pose.t.y(); c.tz = r.pose.t.z();
    const Eigen::Vector3d centre = r.pose.Centre();
    c.position[0] = centre.x(); c.position[1] = centre.y(); c.position[2] = centre.z();
    c.confidence = r.confidence;
    c.position_sigma = r.position_sigma;
    c.rotation_sigma_deg = r.rotation_sigma_deg;
  }
  c.path = uint32_t(r.path);
  c.fix = uint32_t(r.fix);
  c.total_ms = r.total_ms;
  WriteUpTo(c, out);
}

void WriteResult(const LocalizeResult& r, vloc_result* out) {
  vloc_result c;
  std::memset(static_cast<void*>(&c), 0, sizeof(c));
  const uint32_t size = out->struct_size;
  c.struct_size = size;
  c.status = ToCStatus(r.status);
  if (r.status == StatusCode::kOk) {
    const Eigen::Quaterniond q = r.pose.Quaternion();
    c.qw = q.w(); c.qx = q.x(); c.qy = q.y(); c.qz = q.z();
    c.tx = r.pose.t.x(); c.ty = r.pose.t.y(); c.tz = r.pose.t.z();
    const Eigen::Vector3d centre = r.pose.Centre();
    c.position[0] = centre.x(); c.position[1] = centre.y(); c.position[2] = centre.z();
  }
  c.db_image_index = r.db_image_index;
  c.num_features = r.num_features;
  c.num_matches = r.num_matches;
  c.num_verified = r.num_verified;
  c.num_inliers = r.num_inliers;
  c.ransac_iterations = r.ransac_iterations;
  c.mean_reprojection_error_px = r.mean_reprojection_error_px;
  c.confidence = r.confidence;
  c.used_gravity = r.used_gravity ? 1 : 0;
  c.times.convert_ms = r.times.convert_ms;
  c.times.extract_ms = r.times.extract_ms;
  c.times.search_ms = r.times.search_ms;
  c.times.vote_ms = r.times.vote_ms;
  c.times.verify_ms = r.times.verify_ms;
  c.times.pose_ms = r.times.pose_ms;
  c.times.total_ms = r.times.total_ms;
  if (r.has_calibrated_confidence) {
    c.retrieval_confidence = r.retrieval_confidence;
    c.pose_confidence = r.pose_confidence;
    c.predicted_position_error = r.predicted_position_error;
    c.has_calibrated_confidence = 1;
  }
  c.solver = uint32_t(r.solver);
  c.extractions = r.extractions;
  c.contrast_threshold = r.contrast_threshold;
  c.path = uint32_t(r.path);
  c.map_index = r.status != StatusCode::kOk && r.db_image_index == UINT32_MAX ? UINT32_MAX
                                                                             : r.map_index;
  c.refusal = c.status == VLOC_NOT_LOCALISED ? uint32_t(r.refusal) : uint32_t(VLOC_REFUSAL_NONE);
  c.retried = r.retried ? 1u : 0u;
  std::memcpy(static_cast<void*>(out), &c, std::min<size_t>(size, sizeof(c)));
}

vloc_status LocalizeWith(const vloc_image& image, const vloc_camera& camera,
                         const vloc_gravity* gravity, vloc_result* result, std::string* error,
                         const std::function<Status(const ImageView&, const Camera&,
                                                    const GravityReading*, LocalizeResult*)>& run) {
  LocalizeResult r;
  ImageView iv;
  Camera k;
  GravityReading g;
  Status st = ToCamera(camera, &k);
  if (st.ok()) st = ToImageView(image, &iv);
  if (st.ok() && gravity != nullptr) st = ToGravityReading(*gravity, &g);
  if (st.ok()) st = run(iv, k, gravity != nullptr ? &g : nullptr, &r);
  if (!st.ok()) {
    *error = st.message;
    r.status = st.code;
  }
  WriteResult(r, result);
  return ToCStatus(r.status);
}

vloc_status Localize(Localizer& localizer, const vloc_image& image, const vloc_camera& camera,
                     const vloc_gravity* gravity, vloc_result* result, std::string* error,
                     LocalizeDetails* details, const vloc_pose_prior* prior) {
  PosePrior p;
  if (prior != nullptr) {
    const Status st = ToPosePrior(*prior, &p);
    if (!st.ok()) {
      return LocalizeWith(image, camera, gravity, result, error,
                          [&](const ImageView&, const Camera&, const GravityReading*,
                              LocalizeResult*) { return st; });
    }
  }
  return LocalizeWith(image, camera, gravity, result, error,
                      [&](const ImageView& iv, const Camera& k, const GravityReading* g,
                          LocalizeResult* r) {
                        return localizer.Localize(iv, k, g, prior != nullptr ? &p : nullptr, r,
                                                  details);
                      });
}

}  // namespace vloc::capi
