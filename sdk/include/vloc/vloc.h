/*
 * vloc: on-device visual localisation.
 *
 * One header, valid C99 and C++. An app opens a map (a memory-mapped, read-only
 * `.vloc` file built offline by `vloc-map build`), creates a localizer on it, and
 * passes camera frames, with the gravity direction when it has one. It gets back
 * the camera pose in the map frame, or an explicit VLOC_NOT_LOCALISED.
 *
 * Conventions
 *   - Poses are world-to-camera: x_cam = R * x_world + t, quaternion (w, x, y, z).
 *   - Camera frame: x right, y down, z forward (OpenCV, COLMAP, kapture).
 *   - Units are the map's units (metres for the datasets we ship tests for).
 *
 * Thread safety (libcamera's vocabulary)
 *   - vloc_map: immutable after open; thread-safe. Any number of localizers on any
 *     threads may share one map.
 *   - vloc_localizer: reentrant, not thread-safe. One thread at a time per
 *     localizer; use one localizer per thread.
 *   - vloc_status_str, vloc_refusal_str, vloc_version_number: thread-safe.
 *
 * Errors
 *   Every call that can fail returns a vloc_status. Constructors write NULL to their
 *   out-parameter on failure. Destroy/close accept NULL. No C++ exception crosses
 *   this boundary.
 *
 * Compatibility
 *   Structs begin with struct_size. The library accepts any size from the struct's
 *   first release (0.1) upwards: it reads the fields a caller's size covers (an
 *   older caller's missing fields take their defaults) and ignores a newer caller's
 *   extra tail; it writes output structs only up to struct_size.
 *
 * Changes
 *   0.2: vloc_localizer_create takes an error-message buffer, as vloc_map_open does
 *        (a source-incompatible change, allowed before 1.0). vloc_result gains
 *        `solver`, and `used_gravity` now describes the solver that produced the
 *        pose (it said 1 when AUTO's upright attempt fell back to P3P).
 *        vloc_result gains `extractions` and `contrast_threshold` (adaptive
 *        extraction on frames poor in features).
 *   0.3: vloc_localize_with_prior (a pose prior skips global retrieval) and
 *        vloc_result's `path`; the tracker (vloc_tracker_*) for sequences.
 *   0.5: a localizer on several maps (vloc_localizer_create_multi), the map
 *        hint (vloc_localize_with_hint) and vloc_result's `map_index`.
 *   0.6: maps of schema 5 open in constant time, their large sections checked
 *        block by block on first use (a damaged block is
 *        VLOC_ERROR_MAP_CHECKSUM from the call that meets it);
 *        vloc_map_verify checks a whole map at once.
 */
#ifndef VLOC_VLOC_H_
#define VLOC_VLOC_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The one place the version is defined; CMake reads these three lines. */
#define VLOC_VERSION_MAJOR 0
#define VLOC_VERSION_MINOR 10
#define VLOC_VERSION_PATCH 0
#define VLOC_VERSION_NUMBER \
  (VLOC_VERSION_MAJOR * 10000 + VLOC_VERSION_MINOR * 100 + VLOC_VERSION_PATCH)

#if defined(_WIN32) && defined(VLOC_SHARED_BUILD)
#define VLOC_API __declspec(dllexport)
#elif defined(_WIN32) && defined(VLOC_SHARED)
#define VLOC_API __declspec(dllimport)
#elif defined(__GNUC__) || defined(__clang__)
#define VLOC_API __attribute__((visibility("default")))
#else
#define VLOC_API
#endif

/* Status codes. Pinned: never renumbered, only appended. */
typedef enum vloc_status {
  VLOC_OK = 0,
  VLOC_NOT_LOCALISED = 1,           /* ran correctly; no pose could be verified */
  VLOC_ERROR_INVALID_ARGUMENT = 2,  /* NULL pointer, bad size, NaN, bad enum... */
  VLOC_ERROR_IO = 3,                /* file missing, unreadable, or mmap failed */
  VLOC_ERROR_OUT_OF_MEMORY = 4,
  VLOC_ERROR_MAP_BAD_IDENTIFIER = 5,   /* not a .vloc map file */
  VLOC_ERROR_MAP_UNSUPPORTED_VERSION = 6, /* schema newer (or older) than this library */
  VLOC_ERROR_MAP_TRUNCATED = 7,        /* file shorter than its header says */
  VLOC_ERROR_MAP_CORRUPT = 8,          /* FlatBuffers verifier or a consistency check failed */
  VLOC_ERROR_MAP_CHECKSUM = 9,         /* a section's checksum does not match */
  VLOC_ERROR_UNSUPPORTED = 10,         /* e.g. an image format or option not built in */
  VLOC_ERROR_INTERNAL = 11             /* a bug in vloc; please report */
} vloc_status;

/* Static text naming a status; never NULL. */
VLOC_API const char* vloc_status_str(vloc_status status);

/* VLOC_VERSION_NUMBER of the library actually linked. */
VLOC_API int vloc_version_number(void);

/* ------------------------------------------------------------------ maps */

typedef struct vloc_map vloc_map;

/* Open a map file, memory-mapped read-only and used in place (see
 * vloc_map_open_with_flags for what that asks of the file). Checks, in order:
 * identifier, schema version, size, FlatBuffers verifier, then the checksums of
 * the tables and small sections. This reads the same dozen or so pages, in a
 * fraction of a millisecond, whatever the map's size (schema 5, what vloc-map
 * writes since 0.6; a schema-4 map is checked in full here). The large sections (image
 * table, descriptors, keypoints, points, index) are checked in blocks of 16 KiB,
 * each the first time a call reads it: such a call (vloc_localizer_create,
 * vloc_localize*) returns VLOC_ERROR_MAP_CHECKSUM naming the block when one is
 * damaged, uses none of its data, and the localizer stays usable. To check
 * everything at once, e.g. after a download, call vloc_map_verify.
 * `path` is borrowed for the call. On failure *out_map is NULL; if `error_message`
 * is not NULL it receives up to `error_message_size` bytes of a NUL-terminated
 * message saying what is wrong. */
VLOC_API vloc_status vloc_map_open(const char* path, vloc_map** out_map, char* error_message,
                                   size_t error_message_size);

/* How vloc_map_open_with_flags opens a file. */
typedef enum vloc_map_open_flag {
  /* Read the whole file into memory, then close it. Costs the file's size in
   * RAM and a read at open; in exchange the file may then be truncated,
   * overwritten or deleted in place without harm. Without it the file is
   * memory-mapped (vloc_map_open). */
  VLOC_MAP_OPEN_COPY = 1
} vloc_map_open_flag;

/* Appended in 0.4: vloc_map_open with `flags`, a bitwise OR of
 * vloc_map_open_flag values (0: the same as vloc_map_open). An unknown bit is
 * VLOC_ERROR_INVALID_ARGUMENT.
 *
 * What a mapped map (flags 0) needs of its file: replace a map file that is in
 * use by renaming a new file over it (rename(2), `mv`), which is what
 * `vloc-map build` does. Open maps and their localizers keep reading the old
 * file until closed; the next open gets the new one. Never truncate or
 * overwrite an open map file in place (`cp new.vloc map.vloc`, `>`, a
 * downloader writing into it): the system then answers a read of a vanished
 * page with SIGBUS, which kills the app. Where that cannot be ruled out, open
 * with VLOC_MAP_OPEN_COPY or hand the bytes to vloc_map_open_buffer. */
VLOC_API vloc_status vloc_map_open_with_flags(const char* path, uint32_t flags, vloc_map** out_map,
                                              char* error_message, size_t error_message_size);

/* Open a map held in memory. `data` is borrowed: it must stay valid and unchanged
 * until vloc_map_close, and be 8-byte aligned. Nothing is copied. */
VLOC_API vloc_status vloc_map_open_buffer(const void* data, size_t size, vloc_map** out_map,
                                          char* error_message, size_t error_message_size);

/* Accepts NULL. The map must outlive every localizer created from it. */
VLOC_API void vloc_map_close(vloc_map* map);

typedef struct vloc_map_info {
  uint32_t struct_size; /* set to sizeof(vloc_map_info) before the call */
  uint32_t schema_version;
  uint64_t file_size_bytes;
  uint32_t num_images;
  uint32_t num_keypoints;
  uint32_t num_keypoints_with_depth;
  uint32_t num_points3d;
  uint32_t descriptor_dim; /* stored (compressed) descriptor length */
  uint32_t has_index;      /* a retrieval kd-forest is stored */
  uint32_t has_gravity;    /* the map frame's gravity direction is known */
  double gravity_world[3]; /* unit vector pointing down, world frame, if has_gravity */
  double bounds_min[3];    /* axis-aligned bounds of camera centres and points */
  double bounds_max[3];
  /* Appended in 0.4: the map carries a calibrated confidence model (vloc-map
   * build calibrates by default). When 0, a result's confidence is a monotone
   * function of its inliers, not a probability: say so to the user. */
  uint32_t has_calibrated_confidence;
} vloc_map_info;

/* Fills `info` (borrowed). info->struct_size must be set by the caller. */
VLOC_API vloc_status vloc_map_get_info(const vloc_map* map, vloc_map_info* info);

/* Name of database image `index` (as in the source records_camera.txt), or NULL if
 * out of range or the map's image table is damaged. Owned by the map; valid until
 * vloc_map_close. */
VLOC_API const char* vloc_map_image_name(const vloc_map* map, uint32_t index);

/* Appended in 0.6: checks every byte of an open map that vloc_map_open left to
 * first use (every block and each section's whole checksum, as `vloc-map
 * verify` does): VLOC_OK, or VLOC_ERROR_MAP_CHECKSUM / VLOC_ERROR_MAP_CORRUPT
 * with a message naming the section and block. Reads the whole file once; safe
 * to call from any thread, also while localizers on the map run. */
VLOC_API vloc_status vloc_map_verify(const vloc_map* map, char* error_message,
                                     size_t error_message_size);

/* ------------------------------------------------------------ localizing */

typedef enum vloc_pixel_format {
  VLOC_PIXEL_GRAY8 = 0,
  VLOC_PIXEL_RGB8 = 1,
  VLOC_PIXEL_BGR8 = 2,
  VLOC_PIXEL_RGBA8 = 3,
  VLOC_PIXEL_NV12 = 4, /* Y plane (stride bytes/row) then interleaved UV plane */
  VLOC_PIXEL_YUYV = 5
} vloc_pixel_format;

/* An image borrowed for the duration of one call. */
typedef struct vloc_image {
  uint32_t struct_size;
  vloc_pixel_format format;
  uint32_t width;  /* 16 to 16384 pixels a side; otherwise VLOC_ERROR_INVALID_ARGUMENT */
  uint32_t height;
  uint32_t stride; /* bytes per row of the first plane; 0 means tightly packed */
  const uint8_t* data;
  /* NV12 only: the UV plane; NULL means it follows the Y plane at height*stride. */
  const uint8_t* uv_data;
  uint32_t uv_stride; /* 0 means same as stride */
} vloc_image;

/* Pinhole intrinsics in pixels of the image passed, with optional OPENCV
 * distortion (k1, k2, p1, p2). */
typedef struct vloc_camera {
  uint32_t struct_size;
  double fx, fy, cx, cy;
  uint32_t has_distortion;
  double k1, k2, p1, p2;
} vloc_camera;

typedef enum vloc_gravity_kind {
  /* A unit (or any non-zero length) vector pointing down, camera frame. */
  VLOC_GRAVITY_DIRECTION = 0,
  /* Raw accelerometer reading at rest, camera frame, m/s^2: the specific force,
   * pointing away from the ground (about (0, -9.8, 0) for an upright camera). */
  VLOC_GRAVITY_ACCELEROMETER = 1
} vloc_gravity_kind;

typedef struct vloc_gravity {
  uint32_t struct_size;
  vloc_gravity_kind kind;
  double v[3];
} vloc_gravity;

typedef enum vloc_solver {
  VLOC_SOLVER_AUTO = 0,    /* per query, from the evidence (see the README's ablation) */
  VLOC_SOLVER_PNP = 1,     /* P3P in LO-RANSAC; gravity ignored for hypotheses */
  VLOC_SOLVER_UPRIGHT = 2, /* gravity-aligned 2-point solver; needs gravity */
  /* Liang et al., IPIN 2013: pitch/roll from gravity, yaw from vanishing points
   * aligned to the map's building directions, then translation by the
   * constrained homography with scale from the sparse depth. Needs gravity and
   * a map built with it. */
  VLOC_SOLVER_VP_HOMOGRAPHY = 3,
  /* The same rotation, translation directly from 2D-3D matches (2-point). */
  VLOC_SOLVER_VP_TRANSLATION = 4
} vloc_solver;

typedef struct vloc_localizer_options {
  uint32_t struct_size;
  uint32_t max_image_size;     /* query is downscaled so its longer side is at most this */
  uint32_t max_features;       /* SIFT features kept per query */
  uint32_t num_candidates;     /* database images verified after voting (top-K) */
  uint32_t num_pose_candidates;/* verified candidates tried for a pose */
  uint32_t kd_max_checks;      /* leaves visited per query descriptor in the kd-forest */
  uint32_t min_inliers;        /* fewer pose inliers than this gives NOT_LOCALISED */
  double reprojection_error_px;/* RANSAC inlier threshold, pixels of the working image */
  vloc_solver solver;
  uint32_t ransac_max_iterations;
  uint64_t random_seed;        /* RANSAC is deterministic for a given seed */
  /* Appended in 0.3: the working size and features of a query with a prior
   * (vloc_localize_with_prior, the tracker); a fallback to global retrieval
   * extracts again at max_image_size and max_features. */
  uint32_t prior_max_image_size;
  uint32_t prior_max_features;
  /* Appended in 0.7: a pose with fewer inliers than this gets a second look
   * (the map around the pose matched into the query, the pose refined on it).
   * Default 100; 0 never; 0xFFFFFFFF every pose (a lower median error for 1 to
   * 2 ms more per query). A map calibrated before 0.7 (confidence feature set
   * 1 or 2) skips it until `vloc-map calibrate` is run on it. */
  uint32_t rematch_below_inliers;
  /* Appended in 0.9: a query that is not localised is tried once more, with
   * the features of an oblique view of it added (the image squashed by
   * 1/sqrt(2) along the world's vertical, ASIFT's first tilt): walls and shop
   * fronts seen at a grazing angle match the mapping images that faced them.
   * Only refused queries pay for it (about one more query's time); 1 (the
   * default) on, 0 off. A localizer on several maps retries when every map
   * searched refused: the oblique view is extracted once and tried in each. */
  uint32_t oblique_retry;
  /* Appended in 0.10: vloc's SIFT adds one octave at the working image's own
   * size below its first (blur 0.8 to 1.6 px), where OpenCV doubles the image
   * for it. Global retrieval only: a query with a prior keeps its cheaper
   * extraction at prior_max_image_size. With max_image_size 640 it took less
   * time than the default on the shared real datasets, and was more accurate
   * on three of the four (README, "The fine octave"). 0 (the default) off, 1
   * on; off because on the generated look-alike malls it let wrong places
   * through with confidence. No effect on a map built with OpenCV's SIFT. */
  uint32_t fine_octave;
} vloc_localizer_options;

/* Fills `options` with the defaults and sets struct_size to the number of bytes
 * written. Set options->struct_size before the call: 0 for this header's struct
 * (`vloc_localizer_options o = {0};`), or the sizeof of the caller's struct when
 * it is an older, shorter one; then no byte past it is written. A struct_size
 * below the first release's size or above this library's sizeof is taken as 0:
 * the whole struct this library knows is written. */
VLOC_API void vloc_localizer_options_default(vloc_localizer_options* options);

typedef struct vloc_localizer vloc_localizer;

/* `map` must outlive the localizer. `options` is borrowed; NULL means defaults.
 * On failure *out_localizer is NULL; if `error_message` is not NULL it receives up
 * to `error_message_size` bytes of a NUL-terminated message saying which option
 * is wrong.
 * Creation warms the query path up (a synthetic query at the working size), so
 * the first vloc_localize costs about what later ones do: creation costs about
 * one query, most of it allocating the memory queries reuse, which is then held
 * from creation on rather than from the first query on. Results do not depend
 * on it. */
VLOC_API vloc_status vloc_localizer_create(const vloc_map* map,
                                           const vloc_localizer_options* options,
                                           vloc_localizer** out_localizer, char* error_message,
                                           size_t error_message_size);

/* A localizer on several maps: floors, wings, buildings. Each query is
 * extracted once and searched in every map's own index (or as a hint says,
 * vloc_localize_with_hint); the answer is the map's with the highest
 * confidence, and result->map_index says which map that is. A query seen in
 * none of them is VLOC_NOT_LOCALISED. A map's own state (its search buffers,
 * the pages of its file) is made and touched only when the map is first
 * searched. `maps` holds `num_maps` (1 to 256) distinct maps, borrowed for the
 * call; each must outlive the localizer. Creation warms up on the first map.
 * vloc_localize_with_prior is not available on such a localizer (a prior is
 * in one map's frame): use one localizer per map for that, and for tracking. */
VLOC_API vloc_status vloc_localizer_create_multi(const vloc_map* const* maps, uint32_t num_maps,
                                                 const vloc_localizer_options* options,
                                                 vloc_localizer** out_localizer,
                                                 char* error_message, size_t error_message_size);

/* Accepts NULL. */
VLOC_API void vloc_localizer_destroy(vloc_localizer* localizer);

/* Time spent per stage of one vloc_localize call, milliseconds. */
typedef struct vloc_stage_times {
  double convert_ms; /* pixel format conversion and resize */
  double extract_ms; /* SIFT */
  double search_ms;  /* kd-forest nearest neighbours */
  double vote_ms;    /* votes per database image, top-K */
  double verify_ms;  /* fundamental-matrix RANSAC, orientation check */
  double pose_ms;    /* 2D-3D, P3P / P2P LO-RANSAC, refinement */
  double total_ms;
} vloc_stage_times;

typedef struct vloc_result {
  uint32_t struct_size; /* set by the caller to sizeof(vloc_result) */
  vloc_status status;   /* VLOC_OK or VLOC_NOT_LOCALISED (same as returned) */
  /* Pose, world to camera. Valid only when status == VLOC_OK. */
  double qw, qx, qy, qz;
  double tx, ty, tz;
  double position[3]; /* camera centre in the world frame: -R^T t */
  /* Best database image (a hint even when NOT_LOCALISED; UINT32_MAX if none). */
  uint32_t db_image_index;
  uint32_t num_features;      /* query features extracted */
  uint32_t num_matches;       /* 2D-3D correspondences given to the pose solver */
  uint32_t num_verified;      /* matches surviving the fundamental-matrix check */
  uint32_t num_inliers;       /* pose inliers */
  uint32_t ransac_iterations;
  double mean_reprojection_error_px;
  /* Overall confidence in [0, 1]: the probability that the pose is within the
   * map's calibration threshold (default 1 m, 10 deg), when the map carries a
   * model from `vloc-map calibrate`; otherwise a monotone function of the
   * inlier count. 0 when not localised. */
  double confidence;
  /* The solver that produced the pose used gravity (VLOC_SOLVER_UPRIGHT or a
   * VP_* solver); 0 when AUTO fell back to P3P, and when there is no pose. */
  uint32_t used_gravity;
  vloc_stage_times times;
  /* Appended in 0.1: the two halves of the calibrated confidence (Liang et al.,
   * IPIN 2013, section IV) and the predicted position error (map units); all
   * three are 0 when the map has no calibrated model (has_calibrated_confidence
   * == 0). */
  double retrieval_confidence;
  double pose_confidence;
  double predicted_position_error;
  uint32_t has_calibrated_confidence;
  /* Appended in 0.2: the vloc_solver value of the solver that produced the pose
   * (never VLOC_SOLVER_AUTO then); VLOC_SOLVER_AUTO when no pose was estimated. */
  uint32_t solver;
  /* Appended in 0.2, after solver: how the features were extracted. A frame
   * poor in features (blurred, dark, mostly a blank wall) is extracted again
   * at lower SIFT contrast thresholds, down to a floor; `extractions` is the
   * number of SIFT runs (1 when the first was enough) and
   * `contrast_threshold` the threshold of the run used (0.04, OpenCV's
   * convention, unless it was lowered). Both 0 when the inputs were refused. */
  uint32_t extractions;
  double contrast_threshold;
  /* Appended in 0.3: the vloc_path that produced the answer. */
  uint32_t path;
  /* Appended in 0.5: the map the pose and db_image_index are in, by its index
   * in the array given to vloc_localizer_create_multi (0 for a localizer on
   * one map); UINT32_MAX when no map gave even a hint (db_image_index is
   * UINT32_MAX too). */
  uint32_t map_index;
  /* Appended in 0.8: why there is no pose, a vloc_refusal (VLOC_REFUSAL_NONE
   * when status is VLOC_OK). On several maps, the reason of the map that gave
   * the best answer. */
  uint32_t refusal;
  /* Appended in 0.9: 1 when the answer comes from the oblique retry
   * (vloc_localizer_options.oblique_retry): the first try was refused. The
   * counts are the retry's, the times both tries'. */
  uint32_t retried;
} vloc_result;

/* Why a query was not localised (vloc_result.refusal), so that an app can act:
 * ask the user to point the camera elsewhere, or to turn a little. */
typedef enum vloc_refusal {
  VLOC_REFUSAL_NONE = 0,       /* localised */
  /* No database image verified against the frame, or its matches gave no
   * pose: a view the map does not hold, or too little texture. */
  VLOC_REFUSAL_NO_POSE = 1,
  /* A pose, held up by fewer inliers than min_inliers. */
  VLOC_REFUSAL_FEW_INLIERS = 2,
  /* Places that look alike (a chain store's front, a repeated door) explain
   * the frame about equally well: a view that takes in what differs
   * around them answers. */
  VLOC_REFUSAL_AMBIGUOUS_PLACE = 3,
  /* A pose whose calibrated confidence is below the map's threshold. */
  VLOC_REFUSAL_LOW_CONFIDENCE = 4
} vloc_refusal;

/* Appended in 0.8: static text naming a vloc_refusal ("ambiguous place");
 * never NULL. */
VLOC_API const char* vloc_refusal_str(uint32_t refusal);

/* Which localisation path ran (vloc_result.path). */
typedef enum vloc_path {
  VLOC_PATH_NONE = 0,   /* the inputs were refused */
  VLOC_PATH_GLOBAL = 1, /* global retrieval: no prior was given */
  VLOC_PATH_PRIOR = 2,  /* guided by the prior: no global retrieval */
  /* The prior path found no pose within the prior's uncertainty (a wrong
   * prior, or too few matches there): global retrieval ran. */
  VLOC_PATH_PRIOR_THEN_GLOBAL = 3
} vloc_path;

/* Localise one frame.
 *   image:   borrowed for the call.
 *   camera:  borrowed; intrinsics of `image` as passed (not of the working size).
 *   gravity: borrowed; NULL when there is no accelerometer.
 *   result:  filled; result->struct_size must be set.
 * Returns VLOC_OK with a pose, VLOC_NOT_LOCALISED with no pose (and the best
 * database image as a hint), or an error status with a message available from
 * vloc_localizer_last_error. */
VLOC_API vloc_status vloc_localize(vloc_localizer* localizer, const vloc_image* image,
                                   const vloc_camera* camera, const vloc_gravity* gravity,
                                   vloc_result* result);

/* Which map of a multi-map localizer to search first: the app's last map, or
 * the map a coarse WiFi or GNSS fix falls in. */
typedef struct vloc_map_hint {
  uint32_t struct_size;
  uint32_t map_index; /* index in the array given to vloc_localizer_create_multi */
  /* 1: search that map alone. 0: that map first; the others only when it
   * does not localise the query. */
  uint32_t only;
} vloc_map_hint;

/* vloc_localize with a map hint (NULL: the same as vloc_localize). On a
 * localizer on one map, the hint's map_index must be 0. A map_index past the
 * maps is VLOC_ERROR_INVALID_ARGUMENT. */
VLOC_API vloc_status vloc_localize_with_hint(vloc_localizer* localizer, const vloc_image* image,
                                             const vloc_camera* camera,
                                             const vloc_gravity* gravity,
                                             const vloc_map_hint* hint, vloc_result* result);

/* The message of the last error on this localizer ("" if none). Owned by the
 * localizer; valid until the next call on it. */
VLOC_API const char* vloc_localizer_last_error(const vloc_localizer* localizer);

/* Where the camera is believed to be: the previous fix, the app's own
 * visual-inertial odometry (ARCore, ARKit) or wheel odometry carried into the
 * map frame, or the tracker's prediction. */
typedef struct vloc_pose_prior {
  uint32_t struct_size;
  double qw, qx, qy, qz; /* world to camera; a unit quaternion (within 1e-3) */
  double tx, ty, tz;
  double position_sigma;     /* one standard deviation of the position, map units, >= 0 */
  double rotation_sigma_deg; /* one standard deviation of the rotation, degrees, >= 0 */
} vloc_pose_prior;

/* vloc_localize with a prior (NULL: the same as vloc_localize). With a prior,
 * global retrieval is skipped: the database images whose view overlaps the
 * predicted view are matched by projecting their 3D points into the
 * predicted image and searching a window the uncertainty sizes. When that
 * finds no pose within about 4 sigmas of the prior, the localizer falls back to
 * global retrieval by itself; result->path says which path answered. On the
 * prior path the confidence is the uncalibrated one (monotone in the inliers)
 * and has_calibrated_confidence is 0; num_verified counts the guided matches.
 * A prior with NaN or infinite values, a quaternion that is not unit length,
 * or a negative sigma is VLOC_ERROR_INVALID_ARGUMENT. */
VLOC_API vloc_status vloc_localize_with_prior(vloc_localizer* localizer, const vloc_image* image,
                                              const vloc_camera* camera,
                                              const vloc_gravity* gravity,
                                              const vloc_pose_prior* prior, vloc_result* result);

/* -------------------------------------------------------------- tracking */

/* A pose for every frame of a sequence. Per frame the tracker predicts the
 * pose (from the app's relative motion when it passes one, else with constant
 * velocity), localises with the prediction as the prior, relocalises globally
 * when lost and now and then to catch a drift, and fuses the fixes in a light
 * filter that smooths jitter and rejects a fix that contradicts the motion.
 * Thread safety: reentrant, not thread-safe (one thread at a time per
 * tracker); any number of trackers may share one map. */
typedef struct vloc_tracker vloc_tracker;

typedef struct vloc_tracker_options {
  uint32_t struct_size;
  double relocalise_interval_s; /* a global localisation this often while tracking; 0: never */
  double max_prediction_s;      /* frames without a fix are predicted at most this long, */
  double max_prediction_with_motion_s; /* or this long while the app passes its motion */
  double acceleration_sigma;    /* the filter's process noise, map units / s^2 */
  double angular_acceleration_sigma_deg; /* degrees / s^2 */
  double fix_position_sigma;    /* a fix's position noise at 100 inliers, map units */
  double fix_rotation_sigma_deg;
  double motion_position_sigma; /* noise of the app's relative motion, per frame */
  double motion_rotation_sigma_deg;
  double gate_sigmas; /* a fix farther from the prediction contradicts the motion */
} vloc_tracker_options;

/* Fills `options` with the defaults; struct_size as vloc_localizer_options_default. */
VLOC_API void vloc_tracker_options_default(vloc_tracker_options* options);

/* `localizer_options` and `tracker_options` are borrowed; NULL means defaults.
 * `map` must outlive the tracker. On failure *out_tracker is NULL and
 * `error_message` (if not NULL) says which option is wrong. */
VLOC_API vloc_status vloc_tracker_create(const vloc_map* map,
                                         const vloc_localizer_options* localizer_options,
                                         const vloc_tracker_options* tracker_options,
                                         vloc_tracker** out_tracker, char* error_message,
                                         size_t error_message_size);

/* Accepts NULL. */
VLOC_API void vloc_tracker_destroy(vloc_tracker* tracker);

/* Forgets the track: the next frame is localised globally. Accepts NULL. */
VLOC_API void vloc_tracker_reset(vloc_tracker* tracker);

/* The camera's motion since the previous pushed frame, as the app's odometry
 * measured it: the previous camera frame to this one, x_now = R x_prev + t
 * (with ARKit or ARCore world-to-camera poses T_prev and T_now in their own
 * frame: T_now * T_prev^-1). */
typedef struct vloc_motion {
  uint32_t struct_size;
  double qw, qx, qy, qz; /* a unit quaternion (within 1e-3) */
  double tx, ty, tz;
} vloc_motion;

typedef enum vloc_track_state {
  VLOC_TRACK_LOST = 0,        /* no pose; also while a jump awaits a second fix */
  VLOC_TRACK_TRACKING = 1,    /* this frame's fix agreed with the motion and was fused */
  VLOC_TRACK_RELOCALISED = 2, /* a global fix, not yet confirmed by the motion */
  VLOC_TRACK_PREDICTED = 3    /* no usable fix this frame: the motion prediction */
} vloc_track_state;

typedef enum vloc_fix_use {
  VLOC_FIX_NONE = 0,     /* the frame gave no pose */
  VLOC_FIX_FUSED = 1,
  VLOC_FIX_REJECTED = 2  /* the fix contradicted the motion */
} vloc_fix_use;

typedef struct vloc_track_result {
  uint32_t struct_size; /* set by the caller to sizeof(vloc_track_result) */
  uint32_t state;       /* vloc_track_state */
  /* Pose, world to camera; valid unless state is VLOC_TRACK_LOST. */
  double qw, qx, qy, qz;
  double tx, ty, tz;
  double position[3];
  double confidence;         /* the fix's; decays while predicted; 0 when lost */
  double position_sigma;     /* the filter's uncertainty after this frame */
  double rotation_sigma_deg;
  uint32_t path; /* vloc_path of this frame's localisation */
  uint32_t fix;  /* vloc_fix_use */
  double total_ms;
} vloc_track_result;

/* One frame. `timestamp_s` (seconds, any origin) must increase from frame to
 * frame. `gravity` and `motion` are optional (NULL). `fix` (optional, its
 * struct_size set) receives the localizer's own answer for the frame.
 * Returns VLOC_OK (the state says whether there is a pose) or an error, with a
 * message from vloc_tracker_last_error; an error leaves the track as it was. */
VLOC_API vloc_status vloc_tracker_push(vloc_tracker* tracker, double timestamp_s,
                                       const vloc_image* image, const vloc_camera* camera,
                                       const vloc_gravity* gravity, const vloc_motion* motion,
                                       vloc_track_result* result, vloc_result* fix);

/* The message of the last error on this tracker ("" if none). */
VLOC_API const char* vloc_tracker_last_error(const vloc_tracker* tracker);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* VLOC_VLOC_H_ */
