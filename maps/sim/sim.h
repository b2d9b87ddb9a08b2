// vloc-sim's dataset generator: the mapping walk (a backpack rig with two
// cameras at -45 / +45 degrees of yaw), phone queries (own intrinsics, pitch and
// roll, other lighting, people in the way, accelerometer with tilt error), and
// the kapture 1.1 writer with ground-truth depth maps.
//
// Output (see WriteReadme for the text that goes with it):
//   OUT/README.txt
//   OUT/mapping/sensors/{sensors,rigs,trajectories,records_camera}.txt
//   OUT/mapping/sensors/records_data/cam_{left,right}/NNNNNN.jpg
//   OUT/mapping/depth/cam_{left,right}/NNNNNN.png     16-bit PNG, millimetres
//   OUT/query/sensors/{sensors,trajectories,records_camera,records_accelerometer}.txt
//   OUT/query/sensors/records_data/phone/NNNNNN.jpg
//   OUT/query/depth/phone/NNNNNN.png
//   OUT/query/query_details.txt                     kind, store, occluders, coverage
//   OUT/query_hard/...                              with --hard-frames N: the same
//                                                   layout, frames hard to localise
//   OUT/query_seq/sensors/{sensors,trajectories,records_camera,records_accelerometer}.txt
//   OUT/query_seq/sensors/odometry.txt              the phone's VIO poses (own frame)
//   OUT/query_seq/sensors/records_data/phone/NNNNNN.jpg
//   OUT/query_seq/sequence_details.txt              kind, people, mapped_fraction
//                                                   (with --sequence-frames N; no depth)
//
// The sequence (PlanSequence) is a phone carried through the mall at 30 fps
// along the mapping walk's route on the level the walk used most: a lateral
// offset of up to 0.4 m that varies slowly, walking at 1.0 to 1.4 m/s (varying
// smoothly), the camera held in hand at 1.4 to 1.5 m with a step bob of about
// 6 mm. The phone looks within +-60 deg of yaw of the walking direction, mostly
// toward the rig cameras' -45 / +45 deg, in slow pans from side to side (at most
// about 70 deg/s of planned pan plus the corrections below), pitch -15..+10 deg,
// roll a few degrees, landscape or portrait for the whole sequence. Hand shake:
// 0.2 to 0.6 deg of rotation per axis from sinusoids of 2 to 8 Hz, and 1 to 3 mm
// of position. People (PlanQueries' occluder quads) walk along or across the
// corridor through the view, each in view for a few seconds, drawn at their
// position in every frame. About 1% of the frames are dark (gain 0.1 to 0.2,
// 3 to 6 grey levels of noise, as HardKind::kDark) and 2% motion-blurred (a
// streak of the angular speed at that frame times a 20 to 33 ms exposure, at
// least 0.7% of the longer side), never in the first 10 frames. With N >= 60
// exactly one kidnap: at a frame between 55% and 70% of the sequence the
// camera jumps at least 10 m along the route (or as far as the route allows,
// at least 5 m) and walks on from there. Every frame is scored as queries are
// (QueryShot::mapped_fraction); where it sees too little mapped surface its
// yaw is turned, smoothly over neighbouring frames, toward the nearer rig
// camera direction. The accelerometer is a fused gravity sensor (no walking
// acceleration), tilted by 0.35 to 0.65 deg about a slowly turning axis.
// odometry.txt is what ARCore / ARKit report: world-to-camera poses in a
// gravity-aligned frame of their own (a yaw and a translation from the map's),
// integrated from the true frame-to-frame motion with drift (about 1% of the
// distance in position, 0.05 to 0.15 deg/s of yaw); across the kidnap it
// reports the small motion of a normal frame. Timestamps are microseconds,
// frame k at start + k * 33333. The sequence is planned from random streams of
// its own (--sequence-seed), after the queries and hard frames, so mapping/,
// query/ and query_hard/ are the same bytes whatever the sequence options.
// Everything is a function of the options (seed included): the same options
// give byte-identical files, whatever the thread count.
#ifndef VLOC_SIM_SIM_H_
#define VLOC_SIM_SIM_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/pose.h"
#include "common/status.h"
#include "sim/mall.h"
#include "sim/render.h"
#include "sim/texture.h"

namespace vloc {
namespace sim {

struct SimOptions {
  std::string out_dir;
  uint64_t seed = 1;
  int mapping_images = 60;  // exact; two per rig frame (the last frame may have one)
  int queries = 12;
  int floors = 1;  // 1 or 2
  int map_width = 640, map_height = 480;
  double map_focal = 0;                        // 0: 500 * map_width / 640
  int query_width = 1152, query_height = 864;  // landscape; portrait shots swap them
  double query_focal = 0;                      // 0: 0.8 * the longer side
  double spacing = 0.4;                        // metres between rig frames (0.3 to 0.5)
  bool depth = true;                           // write depth maps
  bool quiet = false;
  unsigned threads = 1;  // images rendered in parallel (output is the same)
  int jpeg_quality = 95;
  // Frames with little to hold on to, in their own split query_hard/ (see
  // HardKind). Planned from their own random streams after the queries, so
  // mapping/ and query/ are the same bytes whatever this is.
  int hard_frames = 0;
  // A 30 fps phone sequence in query_seq/ (see PlanSequence); 0: none. Its own
  // random streams: mapping/, query/ and query_hard/ do not depend on these.
  int sequence_frames = 0;
  int sequence_width = 1280, sequence_height = 720;  // landscape (focal 0.8 x the longer side)
  bool sequence_portrait = false;                    // the whole sequence held upright
  uint64_t sequence_seed = 0;                        // 0: the dataset's seed
  // mapping/ as equirectangular panoramas (kapture camera EQUIRECTANGULAR,
  // width x width/2) from a levelled tripod at 1.6 m every 2 to 3 m along the
  // mapping walk, facing the walking direction, instead of the backpack's
  // images (PanoramaStations); no depth maps. The walk, and so query/,
  // query_hard/ and query_seq/, are the same bytes as without it.
  bool panoramas = false;
  // Look-alike branches (MallLayout::look_alike): this many copies of one
  // chain-store front (3 or more to be meaningful); every other query then
  // faces one of them (query_details.txt's store is the chain's name).
  int look_alike = 0;
  int panorama_width = 3840;  // a multiple of 6 (the map builder's cutouts), 96 to 8192
};

struct SimReport {
  std::string world;  // World::Describe()
  MallLayout layout;
  int mapping_images = 0, rig_frames = 0, queries = 0;
  int panoramas = 0;  // with SimOptions::panoramas: mapping_images is this
  int head_on = 0, oblique = 0, free_view = 0, occluded = 0;
  int hard_frames = 0;
  int hard_per_kind[5] = {0, 0, 0, 0, 0};  // by HardKind
  double walk_m = 0;
  double world_s = 0, plan_s = 0, mapping_s = 0, query_s = 0, total_s = 0;
  // The sequence (query_seq/), when asked for.
  int sequence_frames = 0, sequence_dark = 0, sequence_blur = 0, sequence_adjusted = 0;
  int sequence_kidnap = -1;  // frame index, or -1
  double sequence_duration_s = 0, sequence_path_m = 0, sequence_jump_m = 0;
  double sequence_min_mapped = 0, sequence_median_mapped = 0;
  double sequence_plan_s = 0, sequence_s = 0, render_ms_sequence = 0;
  // Mean CPU time per image of rendering alone (texture generation included).
  double render_ms_mapping = 0, render_ms_query = 0;
  size_t quads = 0, stores = 0, textures = 0;
};

// The layout whose walk gives `mapping_images` images at `spacing` (straight
// corridor up to about 100 m of walk, then the smallest grid that is long enough).
MallLayout ChooseLayout(int mapping_images, int floors, double spacing);

struct RigFrame {
  int64_t timestamp = 0;
  int floor = 0;
  Pose world_to_rig;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // (x, z) on the route
  Eigen::Vector2d heading = Eigen::Vector2d::UnitX();  // walking direction, unit
  double route_s = 0;  // arc length along walk_paths[floor]
};

// A tripod station of the panorama mapping: world to panorama camera
// (kapture's axes, z along the walking direction, level).
struct PanoramaStation {
  int64_t timestamp = 0;
  int floor = 0;
  Pose world_to_panorama;
};
// A station every 2 to 3 m (uniform, from `seed`) along each level's rig
// frames, the first at the level's first frame.
std::vector<PanoramaStation> PanoramaStations(const World& world,
                                              const std::vector<RigFrame>& frames, uint64_t seed);
// The world seen from `pose` as a `width` x width/2 equirectangular
// panorama (CV_32FC3, mapping/panorama.h's conventions), resampled
// bilinearly from six cube faces of 0.3 x width pixels a side.
cv::Mat RenderPanorama(const Renderer& renderer, int width, const Pose& pose);

// `frames` rig frames along World::walk_paths, spread over the levels in
// proportion to their route lengths, evenly over each route but at most 0.5 m
// apart (a route too long for its frames is cut short, not sampled more
// sparsely). ChooseLayout sizes the routes for the requested spacing.
std::vector<RigFrame> MappingWalk(const World& world, int frames, uint64_t seed);

// Rig to camera (kapture rigs.txt) of camera 0 (left, yaw -45 deg) and 1 (right).
Pose RigToCamera(int camera);
const char* RigCameraId(int camera);
PinholeCamera MappingCamera(const SimOptions& options);
// A phone camera: focal `focal` (0: 0.8 x the longer side), square pixels, the
// principal point a little off centre; `width` x `height` is taken as
// landscape and swapped when `portrait`.
PinholeCamera PhoneCamera(int width, int height, double focal, bool portrait);
PinholeCamera QueryCamera(const SimOptions& options, bool portrait);
PinholeCamera SequenceCamera(const SimOptions& options);

// A synthetic camera's response: exposure, gamma, tint, a light gradient,
// vignetting, blur and sensor noise.
struct ImageResponse {
  double gain = 1, gamma = 1;
  cv::Vec3d tint = cv::Vec3d(1, 1, 1);
  double gradient = 0, gradient_angle = 0;  // brightness slope across the image
  double vignette = 0;
  double blur_sigma = 0.6;
  double noise_sigma = 1.0;  // grey levels
  uint64_t seed = 0;
  // Camera shake during the exposure: a straight streak `motion_blur_px`
  // long (0: none) at `motion_blur_angle` radians from the image x axis,
  // applied to the scene's radiance before the optics' blur.
  double motion_blur_px = 0, motion_blur_angle = 0;
};
// CV_32FC3 (0..255) -> CV_8UC3.
cv::Mat Develop(const cv::Mat& colour, const ImageResponse& response);

enum class QueryKind { kHeadOn, kOblique, kFree };
const char* QueryKindName(QueryKind kind);

struct QueryShot {
  int64_t timestamp = 0;
  bool portrait = false;
  PinholeCamera camera;
  Pose pose;  // world to camera
  int floor = 0;
  QueryKind kind = QueryKind::kFree;
  int store = -1;            // the shop aimed at, or -1
  std::vector<Quad> people;  // occluders, rendered with this query only
  Eigen::Vector3d accelerometer = Eigen::Vector3d(0, -9.81, 0);  // camera frame, m/s^2
  ImageResponse response;
  double mapped_fraction = 0;       // share of the image seen by >= 2 mapping images
  double facade_fraction = 0;       // share of the image on shop fronts, signs, posters
  double distinctive_fraction = 0;  // the part of that whose texture is unique
  double occluded_fraction = 0;
  // Shop windows, signs, posters, murals (unique, printed) that >= 2 mapping
  // images saw alike: from within 40 degrees, at half to twice the distance.
  double mapped_printed_fraction = 0;
};

// Plans `options.queries` queries near the mapping walk, each checked (on a
// low-resolution render) to look mostly at surfaces that the mapping images see.
std::vector<QueryShot> PlanQueries(const World& world, const std::vector<RigFrame>& frames,
                                   const SimOptions& options, TextureCache* cache);

// What makes a hard frame hard. Frames cycle through the kinds in this order.
enum class HardKind {
  kBlur,     // motion blur, 0.7 to 1.7% of the longer side, along a random direction
  kDark,     // under-exposed (gain 0.1 to 0.2) with 3 to 6 grey levels of sensor noise
  kWall,     // 70-80% of the image one plain painted hoarding over a shop front
  kFloor,    // 70-80% one plain floor covering, the camera pitched down
  kShutter,  // 70-80% one closed roller shutter
};
constexpr int kNumHardKinds = 5;
const char* HardKindName(HardKind kind);

struct HardShot {
  QueryShot shot;  // the blank surface, if any, is shot.people[0]
  HardKind kind = HardKind::kBlur;
  double blank_fraction = 0;  // share of the image on the one textureless surface
};

// `options.hard_frames` hard frames near the mapping walk. Blur and dark
// frames look at mapped surfaces as queries do; the blank kinds keep their
// textureless surface between 70% and 80% of the image (on the low-resolution
// render the planner checks), 2 to 5 m away for a wall or shutter, and at
// least half of the rest on shop windows, signs or posters that the mapping
// run saw alike (QueryShot::mapped_printed_fraction).
std::vector<HardShot> PlanHardFrames(const World& world, const std::vector<RigFrame>& frames,
                                     const SimOptions& options, TextureCache* cache);

enum class SequenceKind { kNormal, kDark, kBlur, kKidnap };
const char* SequenceKindName(SequenceKind kind);

constexpr int64_t kSequenceFrameUs = 33333;  // 30 fps

struct SequenceFrame {
  QueryShot shot;  // timestamp in microseconds; people where they are at this frame
  SequenceKind kind = SequenceKind::kNormal;
  Pose vio;  // world-to-camera in the VIO's own frame (odometry.txt)
  double yaw_deg = 0;            // from the walking direction, after any correction
  double angular_speed_dps = 0;  // true, from the neighbouring frames of its segment
};

struct Sequence {
  std::vector<SequenceFrame> frames;
  int floor = 0;
  int kidnap = -1;      // the first frame after the jump, or -1
  double jump_m = 0;    // camera centre distance across the kidnap
  double path_m = 0;    // walked, the jump excluded
  int dark = 0, blur = 0;
  int adjusted = 0;     // frames whose yaw was turned toward a rig camera direction
  double min_mapped = 0, median_mapped = 0;
};

// `options.sequence_frames` frames of a phone carried along the mapping walk
// (see the header comment). Errors: VLOC_ERROR_INVALID_ARGUMENT when the mapped
// route is too short for the sequence (or for a kidnap of at least 5 m).
Status PlanSequence(const World& world, const std::vector<RigFrame>& frames,
                    const SimOptions& options, TextureCache* cache, Sequence* out);

// Writes `text` and parses it back as ReadKapture would, so that what is
// rendered is exactly what the files say.
Pose RoundTripPose(const Pose& pose, std::string* text);

// The whole dataset. Errors: VLOC_ERROR_INVALID_ARGUMENT for bad options,
// VLOC_ERROR_IO for files.
Status Generate(const SimOptions& options, SimReport* report);

}  // namespace sim
}  // namespace vloc

#endif  // VLOC_SIM_SIM_H_
