// vloc-map: builds, updates, calibrates, inspects and verifies .vloc map files.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "common/mapped_file.h"
#include "common/timer.h"
#include "map/map_format.h"
#include "map/map_reader.h"
#include "mapping/map_writer.h"
#include "mapping/kapture.h"
#include "mapping/map_builder.h"
#include "mapping/panorama.h"
#include "mapping/trajectory_input.h"
#include "mapping/api_glue.h"
#include "mapping/calibrate.h"
#include "plot/map_plot.h"
#include "tool_main.h"
#include "util/atomic_file.h"
#include "util/memory.h"
#include "util/parallel.h"

namespace vloc {
namespace {

using tools::Fail;

int OpenMap(const std::string& path, MappedFile* file, MapView* view);

// Runs a build or an update (`job`, returning Status) with the builder's
// scratch folder beside `out`; the builder's exceptions become statuses.
template <typename F>
Status RunMapJob(const std::string& out, MapBuildOptions* opt, F&& job) {
  const std::string dir = std::filesystem::path(out).parent_path().string();
  opt->scratch_dir = dir.empty() ? "." : dir;
  try {
    return job();
  } catch (const Error& e) {
    return {e.code(), e.what()};
  } catch (const std::exception& e) {
    return {StatusCode::kInternal, e.what()};
  }
}

// Trains the confidence model on the map in `bytes`, a file SerializeMap wrote
// with ConfidenceModelSlot, and writes it into `bytes` in place: the map is
// held once, as its file, while calibration runs on it. Prints the calibration
// report. On failure `bytes` is unchanged; kNotLocalised says the data cannot
// calibrate (calibrate.h). copt.localizer: the options the app localises with.
Status CalibrateInPlace(MapBytes* bytes, const ImageDataset& mapping,
                        CalibrationOptions copt, unsigned threads, bool quiet) {
  // operator new aligns to at least 16 bytes; MapView needs 8.
  static_assert(__STDCPP_DEFAULT_NEW_ALIGNMENT__ >= 8, "map buffers need 8-byte alignment");
  MapView view;
  Status st = MapView::Open(bytes->data.get(), bytes->size, &view);
  if (!st.ok()) return st;
  copt.threads = threads;
  copt.quiet = quiet;
  ConfidenceModel model;
  CalibrationReport rep;
  try {
    // Uncalibrated decisions: Calibrate's localizers ignore the slot's model.
    st = Calibrate(view, mapping, copt, &model, &rep);
  } catch (const Error& e) {
    st = {e.code(), e.what()};
  } catch (const std::exception& e) {
    st = {StatusCode::kInternal, e.what()};
  }
  if (!st.ok()) return st;
  size_t pos_r = 0, pos_p = 0;
  for (const CalibrationSample& c : rep.samples) {
    pos_r += c.retrieval_label;
    pos_p += c.pose_label;
  }
  std::printf("calibration: %zu samples (%zu with a pose); %zu right retrievals, %zu right poses\n",
              rep.retrieval_samples, rep.pose_samples, pos_r, pos_p);
  std::printf("  localised as the app will: %u px working size, fine octave %s\n",
              copt.localizer.max_image_size, copt.localizer.fine_octave ? "on" : "off");
  // Per view of the held-out images, in the order they are made: how many got
  // a pose and how many of those are right (the altered views' never are).
  std::vector<std::string> kinds;
  std::vector<std::array<size_t, 3>> by_kind;  // samples, with a pose, right poses
  for (const CalibrationSample& c : rep.samples) {
    const size_t k = size_t(std::find(kinds.begin(), kinds.end(), c.kind) - kinds.begin());
    if (k == kinds.size()) {
      kinds.push_back(c.kind);
      by_kind.push_back({0, 0, 0});
    }
    by_kind[k][0] += 1;
    by_kind[k][1] += c.have_pose;
    by_kind[k][2] += c.have_pose && c.pose_label;
  }
  std::printf("  by view (samples / with a pose / right):");
  for (size_t k = 0; k < kinds.size(); ++k) {
    std::printf(" %s %zu/%zu/%zu%s", kinds[k].c_str(), by_kind[k][0], by_kind[k][1], by_kind[k][2],
                k + 1 < kinds.size() ? "," : "\n");
  }
  const auto distant = std::find(kinds.begin(), kinds.end(), "distant");
  if (distant != kinds.end() && by_kind[size_t(distant - kinds.begin())][1] == 0) {
    std::printf("  the distant view got no pose: the mapping walk has nothing beyond %.3g camera "
                "spacings of its images; a smaller --distant-spacings gives it some\n",
                copt.distant_separation_spacings);
  }
  std::printf("  2-fold cross-validated: retrieval label accuracy %.1f%%, pose label accuracy %.1f%%\n",
              100 * rep.retrieval_accuracy, 100 * rep.pose_accuracy);
  const char* names[3] = {"mean (Liang)", "product", "pose only"};
  for (int c = 0; c < 3; ++c) {
    std::printf("  overall = %-12s label accuracy %5.1f%%, false 'localised' %5.1f%%, Brier %.4f%s\n",
                names[c], 100 * rep.overall_accuracy[c], 100 * rep.false_localised_rate[c],
                rep.brier[c], int(rep.chosen) == c ? "  <- chosen" : "");
  }
  std::printf("  retrieval weights:");
  for (size_t i = 0; i < kRetrievalFeatures && i < model.retrieval.weights.size(); ++i) {
    std::printf(" %s %.3g%s", RetrievalFeatureName(i), model.retrieval.weights[i],
                i + 1 < kRetrievalFeatures ? "," : "\n");
  }
  std::printf("  pose weights:");
  for (size_t i = 0; i < kPoseFeatures && i < model.pose.weights.size(); ++i) {
    std::printf(" %s %.3g%s", PoseFeatureName(i), model.pose.weights[i], i + 1 < kPoseFeatures ? "," : "\n");
  }
  return PatchConfidenceModel(bytes->data.get(), bytes->size, model);
}

// Serialises `map` into `bytes`, emptying it as it goes (SerializeMapFile),
// with a zero confidence model for CalibrateInPlace to fill when
// `calibration_slot`.
Status SerializeForWrite(MapData* map, bool calibration_slot, MapBytes* bytes, MapWriteStats* stats) {
  if (calibration_slot) map->confidence = ConfidenceModelSlot();
  try {
    *bytes = SerializeMapFile(std::move(*map), stats);
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  return Status::Ok();
}

// The map in `bytes` without its confidence model, for a build whose
// calibration failed. It holds the map twice (decoded and serialised), but
// only maps too small or too sparse to calibrate come here.
Status DropConfidenceModel(MapBytes* bytes, MapWriteStats* stats) {
  MapView view;
  Status st = MapView::Open(bytes->data.get(), bytes->size, &view);
  MapData map;
  if (st.ok()) st = LoadMapData(view, &map);
  if (!st.ok()) return st;
  map.confidence = ConfidenceModel();
  return SerializeForWrite(&map, false, bytes, stats);
}

// Writes `bytes` into `out` (opened before the work began) and commits it.
Status WriteBytesTo(const MapBytes& bytes, AtomicFile* out) {
  const Status st = out->Write(bytes.data.get(), bytes.size);
  return st.ok() ? out->Commit() : st;
}

// The --out help of build and calibrate: what happens to links and devices.
constexpr const char* kOutHelp =
    "written atomically (a temporary NAME.tmp.XXXXXX beside it, renamed over it; "
    "temporaries a killed run left are removed by the next write). A symlink is written "
    "through: the file it points to is replaced and the link stays. A device node, FIFO or "
    "folder is refused";

struct CalibrateArgs {
  std::string map, kapture, out;
  CalibrationOptions calibration;
  uint32_t max_image_size = 0;  // 0: the localizer's default
  bool fine_octave = false;
  unsigned threads = 0;
  bool quiet = false;
};

// --threads of build and calibrate: parsed as a 64-bit number, so 4294967296
// is out of range instead of wrapping to 0.
CLI::Option* AddThreads(CLI::App* c, unsigned* threads) {
  return tools::AddCountOption(c, "--threads", threads, 0, 1024, "Worker threads (0: all cores)");
}

// The look-alike links found (build and update).
void PrintLookAlikes(const MapBuildOptions& opt, const MapBuildReport& rep) {
  if (!opt.look_alikes || rep.look_alikes.not_searched) {
    std::printf("  look-alike places    not looked for: %s\n",
                opt.look_alikes ? rep.look_alikes.not_searched : "--no-look-alikes");
    return;
  }
  std::printf("  look-alike places    %u links from %u images to copies elsewhere (%.1f s)\n",
              rep.look_alikes.links, rep.look_alikes.images_with_links, rep.look_alikes.seconds);
}

// --borrowers and --keypoint-budget of build and update.
constexpr uint32_t kNoKeypointBudget = 65536;
void AddKeepOptions(CLI::App* c, MapBuildOptions* m) {
  c->add_flag("--borrowers", m->keep_borrowers,
              "Also keep the keypoints without a 3D point that lie within the query's "
              "depth-borrowing radius of one with depth: a match on one borrows that depth and "
              "becomes a 2D-3D correspondence. A third to half more map on the shared datasets, "
              "for no accuracy a hold-out of their mapping images measured (README, Map size)");
  m->keypoint_budget = kNoKeypointBudget;
  tools::AddCountOption(c, "--keypoint-budget", &m->keypoint_budget, 0, kNoKeypointBudget,
                        "Keypoints per image the map keeps, at most: every keypoint with a 3D "
                        "point stays, and those without one that --borrowers and "
                        "--keep-untracked keep fill the rest, strongest first (65536, the most "
                        "features an image has: no budget; 0: only those with a point)")
      ->capture_default_str();
  c->add_flag_callback(
      "--no-look-alikes", [m] { m->look_alikes = false; },
      "Do not look for the places where the map repeats itself (chain-store fronts, signs; "
      "only maps built with --gravity have them): "
      "the localiser then compares a copy's place only when retrieval finds it (README, "
      "Look-alike places)");
}

CLI::App* AddCalibrate(CLI::App* app, CalibrateArgs* a) {
  CLI::App* c = app->add_subcommand(
      "calibrate",
      "Train the retrieval and pose confidence models from the map's own mapping images (held "
      "out one at a time) and altered copies as negatives; writes them into the map (in place, "
      "atomically, unless --out)");
  c->add_option("map", a->map, "The .vloc map")->required();
  c->add_option("--kapture", a->kapture, "The kapture folder the map was built from")->required();
  c->add_option("--out", a->out,
                 std::string("Write the calibrated map here instead of in place; ") + kOutHelp);
  tools::AddCountOption(c, "--holdout", &a->calibration.max_holdout, 1, 1000000,
                        "Mapping images held out at most");
  c->add_option("--pose-threshold-m", a->calibration.pose_threshold_m,
                "A right pose is within this position error")
      ->check(tools::PositiveReal());
  c->add_option("--pose-threshold-deg", a->calibration.pose_threshold_deg,
                "... and this rotation error")
      ->check(tools::PositiveReal());
  c->add_option("--distant-spacings", a->calibration.distant_separation_spacings,
                "Each held-out image is also localised with the mapping cameras within this many "
                "camera spacings (and 45 degrees) of it hidden, as a query taken away from the "
                "mapping walk; 0 leaves that view out")
      ->capture_default_str()
      ->check(tools::RealRange(0.0, 1000.0));
  tools::AddCountOption(c, "--max-image-size", &a->max_image_size, 64, 8192,
                        "The working size the app localises at (vloc-localize --max-image-size; "
                        "default: the localizer's): calibrate with the options the app runs");
  c->add_flag("--fine-octave", a->fine_octave,
              "The app localises with the fine octave (vloc-localize --fine-octave)");
  AddThreads(c, &a->threads);
  c->add_flag("--quiet", a->quiet, "No progress");
  return c;
}

int CalibrateCommand(const CalibrateArgs& args) {
  CalibrationOptions copt = args.calibration;
  vloc_localizer_options_default(&copt.localizer);
  if (args.max_image_size) copt.localizer.max_image_size = args.max_image_size;
  copt.localizer.fine_octave = args.fine_octave ? 1 : 0;
  const unsigned threads = args.threads;
  const std::string path = args.map;
  MappedFile file;
  MapView view;
  if (int rc = OpenMap(path, &file, &view)) return rc;
  MapBytes bytes;
  Status st;
  {
    MapData map;
    st = LoadMapData(view, &map);
    if (st.ok()) st = SerializeForWrite(&map, true, &bytes, nullptr);
    if (!st.ok()) return Fail(st.message);
  }  // held once from here: as `bytes`
  const std::string dir = ResolveKaptureSplit(args.kapture, "mapping");
  ImageDataset ds;
  st = ReadKapture(dir, true, &ds);
  if (st.ok()) st = ExpandPanoramas(&ds);  // the map holds the cutouts, as built
  if (!st.ok()) return Fail(st.message);
  const std::string out = args.out.empty() ? path : args.out;
  AtomicFile out_file;  // opened first: an unusable --out fails before the work
  st = out_file.Open(out);
  if (!st.ok()) return Fail(st.message);
  st = CalibrateInPlace(&bytes, ds, copt, threads, args.quiet);
  if (!st.ok()) return Fail(st.message + " (map not changed)");
  st = WriteBytesTo(bytes, &out_file);
  if (!st.ok()) return Fail(st.message);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

struct BuildArgs {
  std::string kapture, colmap, images, out, gravity;
  // Robot trajectories (trajectory_input.h).
  std::string tum, kitti, camera, image_list, camera_to_body, subsample;
  double max_dt = 0.02;
  MapBuildOptions map;
  bool calibrate = false, no_calibrate = false;
};

CLI::App* AddBuild(CLI::App* app, BuildArgs* a) {
  CLI::App* c = app->add_subcommand(
      "build", "Build a map from images with known poses (kapture, or a COLMAP text model)");
  CLI::Option* k = c->add_option("--kapture", a->kapture, "kapture folder (or its mapping/ split)");
  CLI::Option* m = c->add_option("--colmap", a->colmap, "COLMAP model folder: text (cameras.txt, images.txt) or binary (cameras.bin, images.bin)");
  CLI::Option* tum = c->add_option(
      "--tum", a->tum,
      "A robot's trajectory in the TUM format (ORB-SLAM3's CameraTrajectory.txt): "
      "'timestamp tx ty tz qx qy qz qw' lines, seconds, the camera's (or body's) pose in the "
      "world; needs --images and --camera");
  CLI::Option* kitti = c->add_option(
      "--kitti", a->kitti,
      "A trajectory in the KITTI format: one 3x4 row-major [R | t] per line, camera (or body) "
      "to world, in image order; needs --images and --camera");
  c->add_option("--images", a->images,
                "Image folder of --colmap, --tum (files named by their time in seconds, as TUM "
                "RGB-D names them: 1305031102.175304.png) or --kitti (files in name order)");
  CLI::Option* cam = c->add_option(
      "--camera", a->camera,
      "--tum/--kitti: the camera, as kapture's sensors.txt writes it: "
      "\"MODEL, width, height, params...\", e.g. \"PINHOLE, 640, 480, 500, 500, 319.5, 239.5\"");
  CLI::Option* list = c->add_option(
      "--image-list", a->image_list,
      "--tum/--kitti: 'timestamp relative/path' lines (TUM RGB-D's rgb.txt) instead of the "
      "folder's files; paths are relative to --images");
  CLI::Option* dt = c->add_option("--max-dt", a->max_dt,
                                  "--tum: an image takes the pose nearest in time within this "
                                  "many seconds, or is left out")
                        ->check(tools::NonNegativeReal())
                        ->capture_default_str();
  CLI::Option* c2b = c->add_option(
      "--camera-to-body", a->camera_to_body,
      "--tum/--kitti: the camera's pose in the trajectory's body frame (x_body = R x_cam + t): "
      "\"tx ty tz qx qy qz qw\" or a 3x4 row-major [R | t]; default identity");
  c->add_option("--subsample", a->subsample,
                "Keep a frame every M metres or D degrees of motion since the last kept: "
                "\"M\" or \"M,D\" (D defaults to 15); a 30 Hz log has far more frames than a "
                "map needs");
  k->excludes(m)->excludes(tum)->excludes(kitti);
  m->excludes(tum)->excludes(kitti);
  tum->excludes(kitti);
  for (CLI::Option* o : {cam, list, c2b}) o->excludes(k)->excludes(m);
  dt->excludes(k)->excludes(m)->excludes(kitti);
  c->add_option("--out", a->out, std::string("The .vloc file to write, ") + kOutHelp)->required();
  tools::AddCountOption(c, "--max-image-size", &a->map.max_image_size, 64, 16384,
                        "Longer side of the working image");
  tools::AddCountOption(c, "--max-features", &a->map.max_features, 16, 65536,
                        "SIFT features per image");
  c->add_option("--contrast-threshold", a->map.contrast_threshold,
                "SIFT's contrast threshold for the map's images (OpenCV's convention). Lower finds "
                "more keypoints, and so more 3D points, on faint texture: for a site of plain walls, "
                "shutters or floor coverings try 0.005 (README, \"Maps of plain surfaces\"); it "
                "can make a textured site's map larger and less accurate")
      ->check(tools::RealRange(kMinMapContrastThreshold, kMaxMapContrastThreshold))
      ->capture_default_str();
  tools::AddSiftImplOption(c, &a->map.sift_impl, "SIFT of the map's images (queries must use the same)");
  AddThreads(c, &a->map.threads);
  tools::AddCountOption(c, "--descriptor-dim", &a->map.descriptor_dim, 8, 128,
                        "Stored descriptor dimension, PCA of RootSIFT");
  tools::AddCountOption(c, "--trees", &a->map.index.num_trees, 1, 16,
                        "kd-trees in the retrieval forest")
      ->capture_default_str();
  tools::AddCountOption(c, "--keep-untracked", &a->map.keep_untracked, 0, 65536,
                        "Keypoints without a 3D point kept per image, strongest first; the rest "
                        "are left out of the map, which makes it smaller (they would only vote in "
                        "retrieval; 65536 keeps every keypoint)")
      ->capture_default_str();
  AddKeepOptions(c, &a->map);
  a->map.max_memory_mb = DefaultMaxMemoryMb();
  tools::AddCountOption(c, "--max-memory-mb", &a->map.max_memory_mb, 0, 1 << 20,
                        "Keep the build's peak resident memory under this (0: no limit; default "
                        "half this machine's memory): threads are cut to what fits, past a quarter "
                        "of it the raw descriptors go to a scratch file beside --out, the map is "
                        "held once, as its file, while it is calibrated, and a map too big for it "
                        "(about 130 bytes per keypoint, with 64 MB for the program) is refused "
                        "after extraction, with what it needs")
      ->capture_default_str();
  c->add_option("--gravity", a->gravity, "The world's down direction, if known (e.g. 0,1,0)")
      ->check(tools::kVec3);
  c->add_flag("--quiet", a->map.quiet, "No progress");
  CLI::Option* cal = c->add_flag(
      "--calibrate", a->calibrate,
      "Require the confidence calibration: fail (no map written) if it cannot be done. Without "
      "this flag the build calibrates too (as vloc-map calibrate), but a dataset too small or "
      "too hard to calibrate on gives a warning and an uncalibrated map");
  c->add_flag("--no-calibrate", a->no_calibrate,
              "Skip the calibration: an uncalibrated map, whose confidence is a monotone function "
              "of the inliers rather than a probability")
      ->excludes(cal);
  return c;
}

int Build(const BuildArgs& args) {
  const std::string& out = args.out;
  MapBuildOptions opt = args.map;
  double g[3];
  if (!args.gravity.empty() && tools::ParseVec3(args.gravity, g)) {
    const Eigen::Vector3d gv(g[0], g[1], g[2]);
    if (gv.norm() < 1e-9) return Fail("--gravity must be a non-zero vector");
    opt.gravity_known = true;
    opt.gravity_world = gv.normalized();
  }

  ImageDataset ds;
  std::string source;
  Status st;
  if (!args.kapture.empty()) {
    const std::string dir = ResolveKaptureSplit(args.kapture, "mapping");
    if (dir != args.kapture && !opt.quiet) {
      std::fprintf(stderr, "using the mapping split: %s\n", dir.c_str());
    }
    source = dir;
    st = ReadKapture(dir, /*require_poses=*/true, &ds);
  } else if (!args.colmap.empty()) {
    if (args.images.empty()) return Fail("--colmap needs --images DIR");
    source = args.colmap;
    st = ReadColmapModel(args.colmap, args.images, &ds);  // text or binary
  } else if (!args.tum.empty() || !args.kitti.empty()) {
    const bool tum = !args.tum.empty();
    const char* flag = tum ? "--tum" : "--kitti";
    if (args.images.empty()) return Fail(std::string(flag) + " needs --images DIR");
    if (args.camera.empty()) {
      return Fail(std::string(flag) + " needs --camera \"MODEL, width, height, params...\", "
                  "e.g. \"PINHOLE, 640, 480, 500, 500, 319.5, 239.5\"");
    }
    TrajectoryInput in;
    in.format = tum ? TrajectoryFormat::kTum : TrajectoryFormat::kKitti;
    in.poses_path = tum ? args.tum : args.kitti;
    in.images_dir = args.images;
    in.image_list = args.image_list;
    in.max_dt_s = args.max_dt;
    st = ParseCameraSpec(args.camera, &in.camera);
    if (st.ok() && !args.camera_to_body.empty()) st = ParseRigidTransform(args.camera_to_body, &in.camera_to_body);
    TrajectoryReport tr;
    if (st.ok()) st = ReadTrajectoryDataset(in, &ds, &tr);
    if (st.ok() && !opt.quiet) {
      std::fprintf(stderr, "%s: %zu poses, %zu images, %zu with a pose", in.poses_path.c_str(),
                   tr.poses, tr.images, tr.matched);
      if (tum) std::fprintf(stderr, " (within %.1f ms)", 1000 * tr.max_dt_used_s);
      if (tr.unmatched) {
        std::fprintf(stderr, "; %zu left out, no pose within --max-dt %g s (first: %s)",
                     tr.unmatched, args.max_dt, tr.first_unmatched.c_str());
      }
      std::fprintf(stderr, "\n");
    }
    source = in.poses_path;
  } else {
    return Fail("build needs --kapture DIR, --colmap MODEL_DIR --images DIR, or --tum/--kitti "
                "POSES --images DIR --camera SPEC (see vloc-map build --help)");
  }
  if (!st.ok()) return Fail(st.message);
  {
    size_t panoramas = 0;
    st = ExpandPanoramas(&ds, &panoramas);
    if (!st.ok()) return Fail(st.message);
    if (panoramas > 0 && !opt.quiet) {
      std::fprintf(stderr, "%zu EQUIRECTANGULAR panoramas cut into %zu perspective views (%d "
                   "each: 12 yaws x pitches -30, 0, +30, 60 deg field of view)\n",
                   panoramas, panoramas * kCutoutsPerPanorama, kCutoutsPerPanorama);
    }
  }
  if (!args.subsample.empty()) {
    double metres = 0, degrees = 15;
    char extra = 0;
    const int n = std::sscanf(args.subsample.c_str(), "%lf,%lf%c", &metres, &degrees, &extra);
    if (n < 1 || n > 2 || !(metres >= 0) || !(degrees >= 0) || !std::isfinite(metres) ||
        !std::isfinite(degrees)) {
      return Fail("--subsample '" + args.subsample + "': give \"M\" or \"M,D\", metres and "
                  "degrees >= 0 (e.g. 0.5,15)");
    }
    const size_t before = ds.images.size();
    SubsampleByMotion(&ds, metres, degrees);
    if (!opt.quiet) {
      std::fprintf(stderr, "--subsample %g m, %g deg: kept %zu of %zu frames\n", metres, degrees,
                   ds.images.size(), before);
    }
  }
  AtomicFile out_file;  // opened first: an unusable --out fails before the work
  st = out_file.Open(out);
  if (!st.ok()) return Fail(st.message);

  MapData map;
  MapBuildReport rep;
  st = RunMapJob(out, &opt, [&] { return BuildMap(ds, opt, &map, &rep); });
  if (!st.ok()) return Fail(st.message + " (no map written)");
  map.source = source;
  // Serialised once, then the map is held only as its file: calibration runs
  // on the bytes and writes its model into them in place.
  auto end_stage = [&](const char* stage) { EndBuildStage(opt.max_memory_mb > 0, stage, &rep); };
  MapWriteStats ws;
  MapBytes bytes;
  Timer wt;
  st = SerializeForWrite(&map, !args.no_calibrate, &bytes, &ws);
  if (!st.ok()) return Fail(st.message + " (no map written)");
  const double serialise_s = wt.ElapsedMs() / 1000.0;
  end_stage("serialise");
  const char* calibration = "no (--no-calibrate)";
  double calibrate_s = 0;
  if (!args.no_calibrate) {
    Timer ct;
    // The threads that fit --max-memory-mb beside the map's file.
    const unsigned threads = rep.threads ? rep.threads : ResolveThreads(opt.threads);
    const unsigned fit = CalibrationThreadsFor(opt.max_memory_mb, bytes.size, threads);
    if (fit < threads && !opt.quiet) {
      std::fprintf(stderr, "--max-memory-mb %u: %u calibration threads instead of %u\n",
                   opt.max_memory_mb, fit, threads);
    }
    CalibrationOptions copt;
    vloc_localizer_options_default(&copt.localizer);  // build calibrates for the defaults
    st = CalibrateInPlace(&bytes, ds, copt, fit, opt.quiet);
    calibrate_s = ct.ElapsedMs() / 1000.0;
    if (!st.ok() && (args.calibrate || st.code != StatusCode::kNotLocalised)) {
      return Fail(st.message + " (no map written)");
    }
    if (!st.ok()) {
      std::fprintf(stderr, "vloc-map: warning: the map is not calibrated: %s. Its confidence is "
                           "not a probability (vloc-map calibrate can try again)\n",
                   st.message.c_str());
      calibration = "no (too little to calibrate on; see the warning)";
      st = DropConfidenceModel(&bytes, &ws);
      if (!st.ok()) return Fail(st.message + " (no map written)");
    } else {
      calibration = "yes";
    }
    end_stage("calibration");
  }
  wt.LapMs();  // the file write from here
  st = WriteBytesTo(bytes, &out_file);
  if (!st.ok()) return Fail(st.message);
  const double write_s = serialise_s + wt.ElapsedMs() / 1000.0;
  const double n = rep.images;
  std::printf("map %s\n", out.c_str());
  std::printf("  images               %u\n", rep.images);
  std::printf("  sift                 %s, %u px, %u features", tools::SiftImplName(opt.sift_impl),
              opt.max_image_size, opt.max_features);
  if (opt.contrast_threshold != MapBuildOptions().contrast_threshold) {
    std::printf(", contrast threshold %g", opt.contrast_threshold);
  }
  std::printf("\n");
  std::printf("  keypoints            %llu (%.0f per image)", (unsigned long long)rep.keypoints,
              rep.keypoints / n);
  if (opt.keep_untracked != kKeepAllKeypoints) {
    std::printf("; %llu without a 3D point left out (--keep-untracked %u%s", (unsigned long long)rep.keypoints_left_out,
                opt.keep_untracked, opt.keep_borrowers ? ", --borrowers" : "");
    if (opt.keypoint_budget < kNoKeypointBudget) std::printf(", --keypoint-budget %u", opt.keypoint_budget);
    std::printf(")");
  }
  std::printf("\n");
  std::printf("  pairs matched        %u\n", rep.pairs);
  std::printf("  matches              %llu after ratio test, %llu after epipolar filter\n",
              (unsigned long long)rep.matches_ratio, (unsigned long long)rep.matches_epipolar);
  std::printf("  3D points            %llu (from %llu tracks)\n", (unsigned long long)rep.points,
              (unsigned long long)rep.tracks);
  std::printf("  keypoints with depth %llu (%.1f%%)\n", (unsigned long long)rep.keypoints_with_depth,
              100.0 * double(rep.keypoints_with_depth) / std::max<double>(1, double(rep.keypoints)));
  if (opt.gravity_known) {
    std::printf("  building directions  %u dominant horizontal (%s)\n", rep.building_directions,
                rep.building_manhattan ? "Manhattan" : "not Manhattan");
  }
  PrintLookAlikes(opt, rep);
  std::printf("  file                 %.1f KB (%.1f KB per image)\n", ws.file_bytes / 1024.0,
              ws.file_bytes / 1024.0 / n);
  std::printf("  per image            descriptors %.1f KB, keypoints %.1f KB (zstd; %.1f KB raw), "
              "index %.1f KB\n",
              ws.descriptor_bytes / 1024.0 / n, ws.keypoint_compressed_bytes / 1024.0 / n,
              ws.keypoint_raw_bytes / 1024.0 / n, ws.index_bytes / 1024.0 / n);
  // The same content stored plainly: float x, y, size, angle, depth and a
  // uint32 point id (24 B) plus 128 SIFT bytes per keypoint.
  const double plain = double(rep.keypoints) * (24 + 128) / 1024.0 / n;
  const double stored = double(ws.descriptor_bytes + ws.keypoint_compressed_bytes) / 1024.0 / n;
  std::printf("  image data           %.1f KB per image stored, %.1f KB plain (%.1fx smaller); "
              "%.1f KB with the index\n",
              stored, plain, plain / std::max(stored, 1e-9), stored + ws.index_bytes / 1024.0 / n);
  std::printf("  time                 %.1f s (%.2f s per image: features %.1f s, matching %.1f s, "
              "triangulation %.1f s, index %.1f s, write %.2f s)\n",
              rep.total_s, rep.total_s / n, rep.extract_s, rep.match_s, rep.triangulate_s,
              rep.index_s, write_s);
  std::printf("  calibrated           %s", calibration);
  if (calibrate_s > 0) std::printf(" (%.1f s)", calibrate_s);
  std::printf("\n");
  rep.memory.push_back({"write", PeakResidentKb(), ResidentKb()});
  size_t peak_kb = 0;
  for (const MapBuildReport::StageMemory& m : rep.memory) peak_kb = std::max(peak_kb, m.peak_kb);
  std::printf("  memory               peak %.0f MB", peak_kb / 1024.0);
  if (opt.max_memory_mb) std::printf(" (--max-memory-mb %u)", opt.max_memory_mb);
  std::printf("; by stage, peak/resident after:");
  for (const MapBuildReport::StageMemory& m : rep.memory) {
    std::printf(" %s %.0f/%.0f,", m.stage, m.peak_kb / 1024.0, m.resident_kb / 1024.0);
  }
  std::printf(" MB; descriptors %.0f MB%s\n", rep.descriptor_bytes / 1048576.0,
              rep.spilled ? (", in a scratch file (" + std::to_string(rep.scratch_reads) + " block reads)").c_str()
                          : " in memory");
  if (opt.max_memory_mb && peak_kb > size_t(opt.max_memory_mb) * 1024) {
    std::fprintf(stderr, "vloc-map: warning: the build peaked at %.0f MB, over --max-memory-mb %u "
                         "(its estimate was short for this data; please report it)\n",
                 peak_kb / 1024.0, opt.max_memory_mb);
  }
  return 0;
}

struct UpdateArgs {
  std::string map, kapture, out, replace_area;
  MapBuildOptions map_options;
};

CLI::App* AddUpdate(CLI::App* app, UpdateArgs* a) {
  CLI::App* c = app->add_subcommand(
      "update",
      "Add mapping images to a map, or replace those of one area, without rebuilding the rest: "
      "only the new images are extracted and matched (with each other and with their kept "
      "neighbours), every track is triangulated again and the index rebuilt. Written in place, "
      "atomically, unless --out");
  c->add_option("map", a->map, "The .vloc map to update")->required();
  c->add_option("--kapture", a->kapture,
                "kapture folder (or its mapping/ split) with the images to add, posed in the map's "
                "frame; an image named as one of the map's replaces it")
      ->required();
  c->add_option("--out", a->out, std::string("Write the updated map here instead of in place; ") + kOutHelp);
  c->add_option("--replace-area", a->replace_area,
                "\"x0,y0,z0,x1,y1,z1\": the map's images whose camera centres lie in this box (map "
                "frame and units) leave the map, for the kapture's images of the area to replace "
                "them (a re-fitted shop)");
  AddThreads(c, &a->map_options.threads);
  tools::AddCountOption(c, "--keep-untracked", &a->map_options.keep_untracked, 0, 65536,
                        "As build's, for the added images")
      ->capture_default_str();
  AddKeepOptions(c, &a->map_options);
  a->map_options.max_memory_mb = DefaultMaxMemoryMb();
  tools::AddCountOption(c, "--max-memory-mb", &a->map_options.max_memory_mb, 0, 1 << 20,
                        "As build's")
      ->capture_default_str();
  c->add_flag("--quiet", a->map_options.quiet, "No progress");
  return c;
}

int UpdateCommand(const UpdateArgs& args) {
  Timer total;
  double box[6] = {0, 0, 0, 0, 0, 0};
  const bool area = !args.replace_area.empty();
  if (area) {
    char extra = 0;
    const int n = std::sscanf(args.replace_area.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf%c", &box[0], &box[1],
                              &box[2], &box[3], &box[4], &box[5], &extra);
    bool finite = true;
    for (double v : box) finite = finite && std::isfinite(v);
    if (n != 6 || !finite || box[0] > box[3] || box[1] > box[4] || box[2] > box[5]) {
      return Fail("--replace-area '" + args.replace_area + "': give \"x0,y0,z0,x1,y1,z1\", the box's "
                  "lowest and highest corners (e.g. 10,-1,4,14,3,9)");
    }
  }
  MappedFile file;
  MapView view;
  if (int rc = OpenMap(args.map, &file, &view)) return rc;
  MapData base;
  Status st = LoadMapData(view, &base);
  if (!st.ok()) return Fail(args.map + ": " + st.message + " (map not changed)");
  const std::string dir = ResolveKaptureSplit(args.kapture, "mapping");
  ImageDataset ds;
  st = ReadKapture(dir, /*require_poses=*/true, &ds);
  if (st.ok()) st = ExpandPanoramas(&ds);
  if (!st.ok()) return Fail(st.message + " (map not changed)");
  const std::string out = args.out.empty() ? args.map : args.out;
  AtomicFile out_file;  // opened first: an unusable --out fails before the work
  st = out_file.Open(out);
  if (!st.ok()) return Fail(st.message);

  std::vector<std::string> added_names;
  for (const PosedImage& im : ds.images) added_names.push_back(im.name);
  std::sort(added_names.begin(), added_names.end());
  std::vector<uint32_t> keep;
  size_t replaced = 0, in_area = 0;
  for (uint32_t i = 0; i < base.images.size(); ++i) {
    const MapImageData& im = base.images[i];
    if (std::binary_search(added_names.begin(), added_names.end(), im.name)) {
      ++replaced;
      continue;
    }
    const Eigen::Vector3d c = im.pose.Centre();
    if (area && c.x() >= box[0] && c.y() >= box[1] && c.z() >= box[2] && c.x() <= box[3] &&
        c.y() <= box[4] && c.z() <= box[5]) {
      ++in_area;
      continue;
    }
    keep.push_back(i);
  }
  const size_t base_images = base.images.size(), base_points = base.points.size();
  MapData map;
  MapBuildReport rep;
  MapBuildOptions opt = args.map_options;
  st = RunMapJob(out, &opt, [&] { return UpdateMap(base, keep, ds, opt, &map, &rep); });
  if (!st.ok()) return Fail(st.message + " (map not changed)");
  base = MapData();
  const bool calibrated = !map.confidence.empty();
  MapWriteStats ws;
  MapBytes bytes;
  st = SerializeForWrite(&map, false, &bytes, &ws);
  if (st.ok()) st = WriteBytesTo(bytes, &out_file);
  if (!st.ok()) return Fail(st.message + " (map not changed)");
  std::printf("map %s (updated from %s)\n", out.c_str(), args.map.c_str());
  std::printf("  images               %u: %zu kept of %zu, %zu replaced by name, %zu removed in "
              "--replace-area, %zu added\n",
              rep.images, keep.size(), base_images, replaced, in_area, ds.images.size());
  std::printf("  pairs matched        %u (each with an added image)\n", rep.pairs);
  std::printf("  matches              %llu after ratio test, %llu after epipolar filter\n",
              (unsigned long long)rep.matches_ratio, (unsigned long long)rep.matches_epipolar);
  std::printf("  3D points            %llu (%zu before; from %llu tracks)\n",
              (unsigned long long)rep.points, base_points, (unsigned long long)rep.tracks);
  std::printf("  keypoints with depth %llu of %llu\n", (unsigned long long)rep.keypoints_with_depth,
              (unsigned long long)rep.keypoints);
  PrintLookAlikes(opt, rep);
  std::printf("  file                 %.1f KB (%.1f KB per image)\n", ws.file_bytes / 1024.0,
              ws.file_bytes / 1024.0 / std::max<double>(1, rep.images));
  std::printf("  time                 %.1f s (features %.1f s, matching %.1f s, triangulation "
              "%.1f s, index %.1f s)\n",
              total.ElapsedMs() / 1000.0, rep.extract_s, rep.match_s, rep.triangulate_s, rep.index_s);
  std::printf("  calibrated           %s\n",
              calibrated ? "the map's model, kept (vloc-map calibrate retrains it on every image)"
                         : "no, as before");
  return 0;
}

int OpenMap(const std::string& path, MappedFile* file, MapView* view) {
  Status st = file->Open(path);
  if (st.ok()) st = MapView::Open(file->data(), file->size(), view);
  if (!st.ok()) {
    std::fprintf(stderr, "vloc-map: %s: %s (%s)\n", path.c_str(), st.message.c_str(),
                 vloc_status_str(vloc_status(st.code)));
    return tools::kExitFailure;
  }
  return 0;
}

struct InspectArgs {
  std::string map, plot;
  bool json = false;
};

CLI::App* AddInspect(CLI::App* app, InspectArgs* a) {
  CLI::App* c = app->add_subcommand(
      "inspect", "Counts, bytes per section and per image, and a top-down picture of a map");
  c->add_option("map", a->map, "The .vloc map")->required();
  c->add_flag("--json", a->json, "One JSON object instead of text");
  c->add_option("--plot", a->plot, "Also draw cameras and points from above into this PNG");
  return c;
}

int Inspect(const InspectArgs& args) {
  const std::string& path = args.map;
  MappedFile file;
  MapView map;
  if (int rc = OpenMap(path, &file, &map)) return rc;
  // Track statistics need the keypoint blocks: decode them all (inspect only).
  std::vector<uint32_t> track_len(map.num_points(), 0);
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const Status st = map.DecodeKeypoints(i, &kps);
    if (!st.ok()) return Fail(st.message);
    for (const DbKeypoint& k : kps) {
      if (k.point_id != kNoPoint) ++track_len[k.point_id];
    }
  }
  double mean_track = 0;
  for (uint32_t t : track_len) mean_track += t;
  mean_track /= std::max<double>(1, map.num_points());
  const auto sections = map.SectionSizes();
  const double n = std::max<double>(1, map.num_images());
  const double share = double(map.num_keypoints_with_depth()) / std::max<double>(1, map.num_keypoints());
  const Eigen::Vector3d lo = map.bounds_min(), hi = map.bounds_max();
  // The confidence model's feature set: a map calibrated before set 2 sees
  // the reprojection error in pixels, which misjudges queries from cameras
  // that resolve finer than the mapping images (README, Confidence).
  const uint32_t feature_set = map.calibrated() ? map.confidence_model().feature_set : 0;
  std::string confidence = "not calibrated (vloc-map calibrate MAP --kapture MAPPING_DIR)";
  if (feature_set == kConfidenceFeatureSet) {
    confidence = "calibrated, feature set " + std::to_string(feature_set);
  } else if (feature_set != 0) {
    confidence = "calibrated, feature set " + std::to_string(feature_set) + " of an older vloc (" +
                 "reprojection in pixels); vloc-map calibrate moves it to set " +
                 std::to_string(kConfidenceFeatureSet);
  }
  if (args.json) {
    nlohmann::ordered_json j = {
        {"file", path},
        {"schema_version", map.schema_version()},
        {"file_bytes", map.size_bytes()},
        {"images", map.num_images()},
        {"keypoints", map.num_keypoints()},
        {"keypoints_with_depth", map.num_keypoints_with_depth()},
        {"depth_share", share},
        {"points3d", map.num_points()},
        {"mean_track_length", mean_track},
        {"descriptor_dim", map.descriptor_dim()},
        {"sift", tools::SiftImplName(SiftImpl(map.feature_extractor()))},
        {"sift_max_image_size", map.sift_max_image_size()},
        {"sift_max_features", map.sift_max_features()},
        {"sift_contrast_threshold", map.sift_contrast_threshold()},
        {"has_index", map.has_index()},
        {"gravity_known", map.gravity_known()},
        {"calibrated", feature_set != 0},
        {"confidence_feature_set", feature_set},
        {"look_alike_links", map.num_look_alikes()},
        {"bytes_per_image", map.size_bytes() / n},
        {"block_size", map.blocks() ? map.blocks()->block_size() : 0},
        {"blocks", map.blocks() ? map.blocks()->num_blocks() : 0},
        {"bounds_min", {lo.x(), lo.y(), lo.z()}},
        {"bounds_max", {hi.x(), hi.y(), hi.z()}}};
    nlohmann::ordered_json& sj = j["sections"];
    sj = nlohmann::ordered_json::object();
    for (const auto& [name, bytes] : sections) sj[name] = bytes;
    std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  } else {
    std::printf("map %s (schema %u, %.1f KB)\n", path.c_str(), map.schema_version(),
                map.size_bytes() / 1024.0);
    std::printf("  images               %u\n", map.num_images());
    std::printf("  keypoints            %u (%.0f per image)\n", map.num_keypoints(),
                map.num_keypoints() / n);
    std::printf("  keypoints with depth %u (%.1f%%)\n", map.num_keypoints_with_depth(), 100 * share);
    std::printf("  3D points            %u (mean track length %.2f)\n", map.num_points(), mean_track);
    std::printf("  descriptors          %u-D int8 (PCA of RootSIFT)\n", map.descriptor_dim());
    std::printf("  sift                 %s, %u px, %u features, contrast threshold %g\n",
                tools::SiftImplName(SiftImpl(map.feature_extractor())), map.sift_max_image_size(),
                map.sift_max_features(), map.sift_contrast_threshold());
    std::printf("  retrieval index      %s\n", map.has_index() ? "kd-forest" : "none");
    std::printf("  gravity              %s\n", map.gravity_known() ? "known" : "unknown");
    std::printf("  confidence           %s\n", confidence.c_str());
    std::printf("  look-alike links     %u (an image's view repeated elsewhere in the map)\n",
                map.num_look_alikes());
    std::printf("  bounds               [%.2f %.2f %.2f] .. [%.2f %.2f %.2f]\n", lo.x(), lo.y(),
                lo.z(), hi.x(), hi.y(), hi.z());
    std::printf("  bytes per image      %.1f KB\n", map.size_bytes() / 1024.0 / n);
    if (const BlockChecks* b = map.blocks()) {
      std::printf("  checked by blocks    %llu of %u KiB, each when first used\n",
                  static_cast<unsigned long long>(b->num_blocks()), b->block_size() / 1024);
    } else {
      std::printf("  checked by blocks    no (schema 4: every section is checked at open)\n");
    }
    std::printf("  sections (KB):\n");
    for (const auto& [name, bytes] : sections) {
      std::printf("    %-20s %10.1f  (%.2f per image)\n", name.c_str(), bytes / 1024.0, bytes / 1024.0 / n);
    }
  }
  if (!args.plot.empty()) {
    const Status st = PlotMapTopDown(map, {}, args.plot);
    if (!st.ok()) return Fail(st.message);
    if (!args.json) std::printf("  plot                 %s\n", args.plot.c_str());
  }
  return 0;
}

int Verify(const std::string& path) {
  MappedFile file;
  MapView map;
  Timer t;
  if (int rc = OpenMap(path, &file, &map)) return rc;
  // Everything open leaves to first use: the image table, every block, and
  // each section's whole checksum.
  const Status all = map.VerifyAll();
  if (!all.ok()) {
    std::fprintf(stderr, "vloc-map: %s: %s (%s)\n", path.c_str(), all.message.c_str(),
                 vloc_status_str(vloc_status(all.code)));
    return tools::kExitFailure;
  }
  // Deep check: every keypoint block decodes and refers to existing points.
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const Status st = map.DecodeKeypoints(i, &kps);
    if (!st.ok()) {
      std::fprintf(stderr, "vloc-map: %s: image %u: %s\n", path.c_str(), i, st.message.c_str());
      return tools::kExitFailure;
    }
  }
  const BlockChecks* b = map.blocks();
  const std::string blocks =
      b ? std::to_string(b->num_blocks()) + " blocks of " + std::to_string(b->block_size() / 1024) +
              " KiB"
        : "schema 4: no blocks";
  std::printf("%s: OK (%u images, %u keypoints, %u points, %s; checked in %.1f ms)\n",
              path.c_str(), map.num_images(), map.num_keypoints(), map.num_points(),
              blocks.c_str(), t.ElapsedMs());
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  using namespace vloc;
  CLI::App app("Builds, updates, calibrates, inspects and verifies vloc map files.", "vloc-map");
  tools::ConfigureApp(&app);
  app.require_subcommand(1);
  BuildArgs build;
  CalibrateArgs calibrate;
  InspectArgs inspect;
  UpdateArgs update;
  std::string verify_path;
  CLI::App* build_cmd = AddBuild(&app, &build);
  CLI::App* calibrate_cmd = AddCalibrate(&app, &calibrate);
  CLI::App* inspect_cmd = AddInspect(&app, &inspect);
  CLI::App* update_cmd = AddUpdate(&app, &update);
  CLI::App* verify_cmd = app.add_subcommand(
      "verify", "Exit 0 if the map is intact (every section and keypoint block), else 1 with the reason");
  verify_cmd->add_option("map", verify_path, "The .vloc map")->required();
  return tools::RunMain(&app, argc, argv, [&] {
    if (*build_cmd) return Build(build);
    if (*calibrate_cmd) return CalibrateCommand(calibrate);
    if (*inspect_cmd) return Inspect(inspect);
    if (*update_cmd) return UpdateCommand(update);
    return Verify(verify_path);
  });
}
