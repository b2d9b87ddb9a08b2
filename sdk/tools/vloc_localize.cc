// vloc-localize: localises the images of a kapture query folder against a map,
// through the public C API, and writes the benchmark pose format.
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <new>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "util/parallel.h"
#include "util/progress.h"
#include "common/mapped_file.h"
#include "capi/translate.h"
#include "common/timer.h"
#include "localize/localizer.h"
#include "map/map_reader.h"
#include "map/vloc_map_generated.h"
#include "plot/match_overlay.h"
#include "mapping/kapture.h"
#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "tool_main.h"
#include "util/atomic_file.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

using tools::Fail;

// Handles that close themselves on every return path.
struct MapCloser {
  void operator()(vloc_map* m) const { vloc_map_close(m); }
};
struct LocalizerDestroyer {
  void operator()(vloc_localizer* l) const { vloc_localizer_destroy(l); }
};
struct TrackerDestroyer {
  void operator()(vloc_tracker* t) const { vloc_tracker_destroy(t); }
};
using MapHandle = std::unique_ptr<vloc_map, MapCloser>;
using LocalizerHandle = std::unique_ptr<vloc_localizer, LocalizerDestroyer>;
using TrackerHandle = std::unique_ptr<vloc_tracker, TrackerDestroyer>;

// --out and --jsonl, opened (and so checked) before any query runs. A regular
// file (or a new one) is written to a temporary file and renamed over the old
// one only when everything was written, so a failure never truncates an
// existing POSES.txt; a device or FIFO (/dev/stdout, /dev/full) is written in
// place. Every write is checked.
class Outputs {
 public:
  Status Open(const std::string& poses, const std::string& jsonl) {
    poses_path_ = poses;
    jsonl_path_ = jsonl;
    Status st = poses_.Open(poses, SpecialTarget::kWriteDirectly);
    if (!st.ok()) return {st.code, "--out: " + st.message};
    if (!jsonl.empty()) {
      st = jsonl_.Open(jsonl, SpecialTarget::kWriteDirectly);
      if (!st.ok()) return {st.code, "--jsonl: " + st.message};
    }
    return Status::Ok();
  }
  bool has_jsonl() const { return !jsonl_path_.empty(); }
  void Pose(const std::string& name, double qw, double qx, double qy, double qz, double tx,
            double ty, double tz) {
    char line[256];
    std::snprintf(line, sizeof(line), " %.10f %.10f %.10f %.10f %.10f %.10f %.10f\n", qw, qx, qy,
                  qz, tx, ty, tz);
    poses_.Write(name);
    poses_.Write(line, std::strlen(line));
  }
  void Json(const nlohmann::ordered_json& line) {
    if (has_jsonl()) jsonl_.Write(tools::JsonText(line) + "\n");
  }
  // --jsonl first: a failure of either leaves an existing POSES.txt as it was.
  Status Commit() {
    Status st = has_jsonl() ? jsonl_.Commit() : Status::Ok();
    if (!st.ok()) return {st.code, "--jsonl " + jsonl_path_ + ": " + st.message};
    st = poses_.Commit();
    if (!st.ok()) return {st.code, "--out " + poses_path_ + ": " + st.message};
    return st;
  }

 private:
  std::string poses_path_, jsonl_path_;
  AtomicFile poses_, jsonl_;
};

// Whether the map carries a calibrated confidence model (vloc-map calibrate).
bool MapIsCalibrated(const vloc_map* map) {
  vloc_map_info info{};
  info.struct_size = sizeof(info);
  return vloc_map_get_info(map, &info) == VLOC_OK && info.has_calibrated_confidence != 0;
}

// An exception's text on one line (OpenCV's end in a newline).
std::string OneLine(const char* what) {
  std::string s(what);
  for (char& c : s) c = c == '\n' || c == '\r' ? ' ' : c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// The stderr line that says an uncalibrated map's confidence means little.
void WarnIfUncalibrated(bool calibrated, const std::string& which = "the map's") {
  if (calibrated) return;
  std::fprintf(stderr, "vloc-localize: %s confidence is not calibrated (built with "
                       "--no-calibrate, or too small to calibrate): \"ok\" and confidence "
                       "come from the inlier count, not from a probability; run vloc-map "
                       "calibrate\n", which.c_str());
}

struct Outcome {
  vloc_status status = VLOC_ERROR_INTERNAL;
  vloc_result result{};
  std::string error;
  double decode_ms = 0;
  Photo photo;  // how the image was read (its pixels released after the query)
};

// Re-localises one query through the C++ localizer, whose details carry the
// inlier matches, and draws them.
Status WriteOverlay(const std::string& map_path, const PosedImage& query, const PhotoOptions& popt,
                    const vloc_localizer_options& opt, std::string db_dir, const std::string& png) {
  MappedFile file;
  MapView view;
  Status st = file.Open(map_path);
  if (st.ok()) st = MapView::Open(file.data(), file.size(), &view);
  if (!st.ok()) return st;
  if (db_dir.empty()) {
    const auto* info = view.root()->info();
    db_dir = std::string(info && info->source() ? info->source()->str() : ".") + "/sensors/records_data";
  }
  Photo photo;
  st = LoadPhoto(query, popt, &photo);
  if (!st.ok()) return st;
  const cv::Mat& bgr = photo.bgr;
  const vloc_image vi = ToVlocImage(bgr);
  const vloc_camera cam = photo.camera;
  LocalizerOptions lo;
  st = capi::ToLocalizerOptions(opt, &lo);
  if (!st.ok()) return st;
  Localizer loc(&view, lo);
  vloc_result r{};
  r.struct_size = sizeof(r);
  std::string error;
  LocalizeDetails details;
  if (capi::Localize(loc, vi, cam, nullptr, &r, &error, &details) != VLOC_OK) {
    return {StatusCode::kInternal, "the overlay query did not localise again: " + error};
  }
  const std::string db_name(view.image_name(r.db_image_index));
  const std::string db_path = db_dir + "/" + db_name;
  cv::Mat db = ReadImagePixels(db_path);
  if (db.empty()) return {StatusCode::kIo, "cannot read database image " + db_path + " (use --db-images DIR)"};
  const double s = double(view.image_camera(r.db_image_index).width) / db.cols;
  std::vector<OverlayMatch> m;
  for (const InlierMatch& x : details.inliers) {
    if (x.db_image != r.db_image_index) continue;
    m.push_back({cv::Point2f(x.query_px.x(), x.query_px.y()),
                 cv::Point2f(float((x.db_px.x() + 0.5) / s - 0.5), float((x.db_px.y() + 0.5) / s - 0.5))});
  }
  char caption[512];
  std::snprintf(caption, sizeof(caption), "%s  <->  %s   %zu of %u pose inliers shown, confidence %.2f",
                query.name.c_str(), db_name.c_str(), m.size(), r.num_inliers, r.confidence);
  return DrawMatchOverlay(bgr, db, m, caption, png);
}

// The --solver spelling of a result's solver; "none" when there is no pose.
const char* SolverName(uint32_t solver) {
  switch (solver) {
    case VLOC_SOLVER_PNP:
      return "pnp";
    case VLOC_SOLVER_UPRIGHT:
      return "upright";
    case VLOC_SOLVER_VP_HOMOGRAPHY:
      return "vp-homography";
    case VLOC_SOLVER_VP_TRANSLATION:
      return "vp-translation";
    default:
      return "none";
  }
}

// One --jsonl line's fields for a localizer answer.
// The maps of a run, in --map order, and their paths.
struct MapSet {
  std::vector<MapHandle> maps;
  std::vector<std::string> paths;
  std::vector<bool> calibrated;
  const vloc_map* Of(const vloc_result& r) const {
    return r.map_index < maps.size() ? maps[r.map_index].get() : nullptr;
  }
};

nlohmann::ordered_json ResultJson(const std::string& name, vloc_status status, const vloc_result& r,
                                  double decode_ms, const MapSet& set, const Photo& photo) {
  const vloc_map* map = set.Of(r);
  const char* db = map != nullptr && r.db_image_index != UINT32_MAX
                       ? vloc_map_image_name(map, r.db_image_index)
                       : nullptr;
  // Numbers rounded as before (4 decimals, 3 for pixels, 2 for ms) to keep the lines short.
  auto round = [](double v, double scale) { return std::round(v * scale) / scale; };
  nlohmann::ordered_json line = {
      {"image", name},
      {"status", vloc_status_str(status)},
      {"refusal", status == VLOC_NOT_LOCALISED ? nlohmann::ordered_json(vloc_refusal_str(r.refusal))
                                               : nlohmann::ordered_json(nullptr)},
      {"confidence", round(r.confidence, 1e4)},
      {"retrieval_confidence", round(r.retrieval_confidence, 1e4)},
      {"pose_confidence", round(r.pose_confidence, 1e4)},
      {"predicted_error", round(r.predicted_position_error, 1e4)},
      {"calibrated", r.has_calibrated_confidence != 0},
      {"features", r.num_features},
      {"contrast_threshold", round(r.contrast_threshold, 1e6)},
      {"extractions", r.extractions},
      {"retried", r.retried != 0},
      {"verified", r.num_verified},
      {"matches", r.num_matches},
      {"inliers", r.num_inliers},
      {"reprojection_px", round(r.mean_reprojection_error_px, 1e3)},
      {"solver", SolverName(r.solver)},
      {"used_gravity", r.used_gravity != 0},
      {"path", tools::PathName(r.path)},
      {"db_image", db ? nlohmann::ordered_json(db) : nlohmann::ordered_json(nullptr)},
      {"map", map != nullptr ? nlohmann::ordered_json{{"index", r.map_index},
                                                      {"path", set.paths[r.map_index]}}
                             : nlohmann::ordered_json(nullptr)},
      {"intrinsics", photo.intrinsics},
      {"exif_orientation", photo.exif_orientation},
      {"turned", photo.turned},
      {"times_ms",
       {{"decode", round(decode_ms, 1e2)},
        {"convert", round(r.times.convert_ms, 1e2)},
        {"extract", round(r.times.extract_ms, 1e2)},
        {"search", round(r.times.search_ms, 1e2)},
        {"vote", round(r.times.vote_ms, 1e2)},
        {"verify", round(r.times.verify_ms, 1e2)},
        {"pose", round(r.times.pose_ms, 1e2)},
        {"total", round(r.times.total_ms, 1e2)}}}};
  return line;
}

struct LocalizeArgs {
  std::vector<std::string> maps;
  std::string kapture, out, jsonl, overlay, db_images;
  vloc_solver solver = VLOC_SOLVER_AUTO;
  uint32_t max_image_size = 0, max_features = 0, rematch_below = 0;
  unsigned threads = 1;
  bool no_gravity = false, quiet = false;
  bool no_oblique_retry = false;
  bool fine_octave = false;
  bool sequence = false;
  std::string odometry;
  double timestamp_scale = 1e-6;
  PhotoOptions photo;
};

void AddOptions(CLI::App* app, LocalizeArgs* a, const vloc_localizer_options& defaults) {
  a->max_image_size = defaults.max_image_size;
  a->max_features = defaults.max_features;
  a->rematch_below = defaults.rematch_below_inliers;
  app->add_option("--map", a->maps,
                  "The .vloc map. Repeat it for several maps (floors, wings, buildings): each "
                  "query is localised in all of them, the answer is the most confident map's, "
                  "its pose in that map's frame, and --jsonl's \"map\" says which (index in "
                  "--map order, and path)")
      ->required();
  app->add_option("--kapture", a->kapture, "kapture query folder (or its query/ split)")->required();
  app->add_option("--out", a->out, "Poses, one line per localised query: image_path qw qx qy qz tx ty tz "
                                   "(world to camera); not-localised queries are left out. "
                                   "Opened before any query runs; a file is replaced only when "
                                   "the run has written it completely")
      ->required();
  app->add_option("--jsonl", a->jsonl,
                  "Per query: status, confidence, inliers, solver, database image, times");
  const std::map<std::string, vloc_solver> solvers = {
      {"auto", VLOC_SOLVER_AUTO}, {"pnp", VLOC_SOLVER_PNP}, {"upright", VLOC_SOLVER_UPRIGHT},
      {"vp-homography", VLOC_SOLVER_VP_HOMOGRAPHY}, {"vp-translation", VLOC_SOLVER_VP_TRANSLATION}};
  app->add_option("--solver", a->solver, "auto|pnp|upright|vp-homography|vp-translation")
      ->transform(CLI::CheckedTransformer(solvers, CLI::ignore_case))
      ->default_str("auto");
  tools::AddCountOption(app, "--max-image-size", &a->max_image_size, 64, 8192,
                        "Query working resolution, longer side");
  tools::AddCountOption(app, "--max-features", &a->max_features, 16, 65536,
                        "SIFT features per query");
  tools::AddCountOption(app, "--rematch-below", &a->rematch_below, 0, 4294967295LL,
                        "The second look at a pose with fewer inliers than this: the map around "
                        "it matched into the query and the pose refined on it; 0 never, "
                        "4294967295 every pose (lower median error, 1 to 2 ms more per query). "
                        "A map calibrated before 0.7 skips it until vloc-map calibrate");
  app->add_flag("--no-oblique-retry", a->no_oblique_retry,
               "Do not try a refused query again with an oblique view's features (the retry "
               "costs about one more query's time, on refused queries only)");
  app->add_flag("--fine-octave", a->fine_octave,
               "vloc's SIFT adds an octave at the working size below its first; with "
               "--max-image-size 640 faster than the default, and more accurate on three "
               "of the four shared real datasets (README, \"The fine octave\")");
  tools::AddCountOption(app, "--threads", &a->threads, 1, 256,
                        "Queries in parallel, one localizer each");
  app->add_option("--overlay", a->overlay,
                  "Draw the query with the most inliers beside its database image (PNG)");
  app->add_option("--db-images", a->db_images,
                  "Where the database images are (default: the map's source folder's "
                  "sensors/records_data)");
  app->add_flag("--no-gravity", a->no_gravity, "Ignore records_accelerometer.txt");
  app->add_flag("--sequence", a->sequence,
                "Run the frames through the tracker in timestamp order (one thread): a pose per "
                "frame from the prediction when a frame has no fix; --jsonl gains timestamp, "
                "state, path and fix");
  app->add_option("--odometry", a->odometry,
                  "With --sequence: the app's odometry, kapture trajectory lines 'timestamp, "
                  "device, qw, qx, qy, qz, tx, ty, tz' (world to camera in the odometry's own "
                  "frame, e.g. sensors/odometry.txt of vloc-sim's query_seq/); the tracker gets "
                  "the relative motion between consecutive frames");
  app->add_option("--timestamp-scale", a->timestamp_scale,
                  "Seconds per kapture timestamp unit, for --sequence (default 1e-6: microseconds)")
      ->check(tools::PositiveReal());
  app->add_flag("--exif-orientation", a->photo.exif_orientation,
                "Turn each image as its EXIF Orientation says, and its intrinsics with it (they "
                "stay given for the pixels as stored); poses are still written for the stored "
                "image's camera. Without it the pixels are read as stored, as COLMAP does. A "
                "mirroring orientation (2, 4, 5, 7) is refused");
  const std::map<std::string, IntrinsicsFrom> intrinsics = {{"kapture", IntrinsicsFrom::kKapture},
                                                            {"exif", IntrinsicsFrom::kExif}};
  app->add_option("--intrinsics", a->photo.intrinsics,
                  "kapture: the cameras of sensors.txt; exif: from each image's EXIF focal length "
                  "(FocalLengthIn35mmFilm, or FocalLength and FocalPlaneXResolution), principal "
                  "point at the centre, no distortion; an image without them is an error")
      ->transform(CLI::CheckedTransformer(intrinsics, CLI::ignore_case))
      ->default_str("kapture");
  app->add_flag("--quiet", a->quiet, "No progress or summary");
}

// The gravity of `im` from records_accelerometer.txt, in *storage, in the
// frame of the image as localised; nullptr when there is none or --no-gravity.
const vloc_gravity* GravityOf(const ImageDataset& ds, const PosedImage& im,
                              const LocalizeArgs& args, const Photo& photo, vloc_gravity* storage) {
  auto acc = ds.accelerometer.find(im.timestamp);
  if (args.no_gravity || acc == ds.accelerometer.end()) return nullptr;
  *storage = ToVlocGravity(acc->second);
  GravityToShownCamera(photo, storage);
  return storage;
}

// --sequence: the frames in timestamp order through one tracker.
int RunSequence(const LocalizeArgs& args, const vloc_localizer_options& opt,
                const ImageDataset& ds, const MapSet& set, double open_ms) {
  vloc_map* map = set.maps[0].get();
  const bool calibrated = set.calibrated[0];
  std::map<int64_t, Pose> odometry;
  if (!args.odometry.empty()) {
    const Status st = ReadTrajectoryByTimestamp(args.odometry, &odometry);
    if (!st.ok()) return Fail(st.message);
  }
  const size_t n = ds.images.size();
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return ds.images[a].timestamp < ds.images[b].timestamp;
  });
  for (size_t k = 1; k < n; ++k) {
    if (ds.images[order[k]].timestamp == ds.images[order[k - 1]].timestamp) {
      return Fail("--sequence: frames " + ds.images[order[k - 1]].name + " and " +
                  ds.images[order[k]].name + " have the same timestamp");
    }
  }
  // Opened before any frame runs, so that an unwritable path fails first.
  Outputs outputs;
  const Status ost = outputs.Open(args.out, args.jsonl);
  if (!ost.ok()) return Fail(ost.message);
  vloc_tracker* raw_tracker = nullptr;
  char msg[512];
  vloc_status s = vloc_tracker_create(map, &opt, nullptr, &raw_tracker, msg, sizeof(msg));
  const TrackerHandle tracker_handle(raw_tracker);
  vloc_tracker* tracker = raw_tracker;
  if (s != VLOC_OK) return Fail(std::string("cannot create a tracker: ") + msg);
  Progress progress("tracking", n, args.quiet);
  size_t with_pose = 0, errors = 0;
  size_t per_state[4] = {0, 0, 0, 0};
  std::vector<double> totals;
  const Pose* previous_odometry = nullptr;
  for (size_t k = 0; k < n; ++k) {
    const PosedImage& im = ds.images[order[k]];
    Timer dt;
    Photo photo;
    const Status read = LoadPhoto(im, args.photo, &photo);
    const double decode_ms = dt.ElapsedMs();
    vloc_track_result tr{};
    tr.struct_size = sizeof(tr);
    vloc_result fix{};
    fix.struct_size = sizeof(fix);
    std::string error;
    // The odometry's relative motion from the previous frame to this one.
    auto odo = odometry.find(im.timestamp);
    const Pose* this_odometry = odo != odometry.end() ? &odo->second : nullptr;
    vloc_motion motion{};
    const vloc_motion* mp = nullptr;
    if (this_odometry && previous_odometry) {
      const Pose m = (*this_odometry) * previous_odometry->Inverse();
      const Eigen::Quaterniond q = m.Quaternion();
      motion = {sizeof(motion), q.w(), q.x(), q.y(), q.z(), m.t.x(), m.t.y(), m.t.z()};
      mp = &motion;
    }
    previous_odometry = this_odometry;
    if (!read.ok()) {
      s = vloc_status(read.code);
      error = read.message;
    } else {
      const vloc_image vi = ToVlocImage(photo.bgr);
      const vloc_camera cam = photo.camera;
      vloc_gravity g;
      const vloc_gravity* gp = GravityOf(ds, im, args, photo, &g);
      s = vloc_tracker_push(tracker, double(im.timestamp) * args.timestamp_scale, &vi, &cam, gp,
                            mp, &tr, &fix);
      if (s != VLOC_OK) error = vloc_tracker_last_error(tracker);
    }
    if (s != VLOC_OK) {
      ++errors;
      std::fprintf(stderr, "vloc-localize: %s: %s (%s)\n", im.name.c_str(), error.c_str(),
                   vloc_status_str(s));
    } else {
      ++per_state[std::min<uint32_t>(tr.state, 3)];
      totals.push_back(tr.total_ms);
      if (tr.state != VLOC_TRACK_LOST) {
        ++with_pose;
        outputs.Pose(im.name, tr.qw, tr.qx, tr.qy, tr.qz, tr.tx, tr.ty, tr.tz);
      }
    }
    if (outputs.has_jsonl()) {
      const vloc_status fs = s == VLOC_OK ? fix.status : s;
      nlohmann::ordered_json line = ResultJson(im.name, fs, fix, decode_ms, set, photo);
      line["timestamp"] = im.timestamp;
      line["state"] = s == VLOC_OK ? tools::TrackStateName(tr.state) : "lost";
      line["path"] = tools::PathName(fix.path);
      line["fix"] = tools::FixUseName(tr.fix);
      line["track_confidence"] = std::round(tr.confidence * 1e4) / 1e4;
      line["times_ms"]["localize"] = line["times_ms"]["total"];
      line["times_ms"]["total"] = std::round(tr.total_ms * 1e2) / 1e2;
      line["confidence_calibrated"] = calibrated;
      if (!error.empty()) line["error"] = error;
      outputs.Json(line);
    }
    progress.Advance();
  }
  progress.Finish();
  const Status wst = outputs.Commit();
  if (!wst.ok()) return Fail(wst.message);
  std::sort(totals.begin(), totals.end());
  if (!args.quiet) {
    std::printf("tracked %zu frames: %zu with a pose (%zu tracking, %zu relocalised, %zu predicted, "
                "%zu lost), %zu errors; map opened in %.1f ms; median %.1f ms per frame\n",
                n, with_pose, per_state[VLOC_TRACK_TRACKING], per_state[VLOC_TRACK_RELOCALISED],
                per_state[VLOC_TRACK_PREDICTED], per_state[VLOC_TRACK_LOST], errors, open_ms,
                totals.empty() ? 0.0 : totals[totals.size() / 2]);
  }
  WarnIfUncalibrated(calibrated);
  return errors ? 1 : 0;
}

int Run(const LocalizeArgs& args) {
  vloc_localizer_options opt{};
  vloc_localizer_options_default(&opt);
  opt.max_image_size = args.max_image_size;
  opt.max_features = args.max_features;
  opt.rematch_below_inliers = args.rematch_below;
  opt.oblique_retry = args.no_oblique_retry ? 0 : 1;
  opt.fine_octave = args.fine_octave ? 1 : 0;
  opt.solver = args.solver;
  const unsigned threads = args.threads;
  const bool quiet = args.quiet;

  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  Status st = ReadKapture(qdir, /*require_poses=*/false, &ds);
  if (!st.ok()) return Fail(st.message);
  for (const PosedImage& im : ds.images) {
    if (im.camera.IsPanorama()) {
      return Fail(im.name + " is an EQUIRECTANGULAR panorama: vloc localises perspective camera "
                  "frames (map panoramas with vloc-map build; query with a phone's frames)");
    }
  }

  char msg[512];
  vloc_status s = VLOC_OK;
  Timer open_timer;
  MapSet set;
  for (const std::string& path : args.maps) {
    vloc_map* raw_map = nullptr;
    s = vloc_map_open(path.c_str(), &raw_map, msg, sizeof(msg));
    set.maps.emplace_back(raw_map);
    if (s != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(s) + ")");
    set.paths.push_back(path);
    set.calibrated.push_back(MapIsCalibrated(raw_map));
  }
  const double open_ms = open_timer.ElapsedMs();
  const size_t num_maps = set.maps.size();
  if (args.sequence) {
    if (num_maps > 1) {
      return Fail("--sequence tracks in one map: give one --map (the tracker's prior is in that "
                  "map's frame)");
    }
    if (args.photo.exif_orientation) {
      // The tracker's odometry and gravity are of the stored camera: one frame
      // for the whole sequence, not one turned frame per image.
      return Fail("--sequence does not take --exif-orientation: leave the option out (the frames "
                  "are read as stored)");
    }
    if (threads > 1) return Fail("--sequence runs one tracker on one thread: leave --threads out");
    return RunSequence(args, opt, ds, set, open_ms);
  }

  Outputs outputs;  // before any query runs, so that an unwritable path fails first
  st = outputs.Open(args.out, args.jsonl);
  if (!st.ok()) return Fail(st.message);
  const size_t n = ds.images.size();
  std::vector<Outcome> out(n);
  std::vector<LocalizerHandle> locs(threads);
  for (unsigned t = 0; t < threads; ++t) {
    vloc_localizer* l = nullptr;
    if (num_maps == 1) {
      s = vloc_localizer_create(set.maps[0].get(), &opt, &l, msg, sizeof(msg));
    } else {
      std::vector<const vloc_map*> maps;
      for (const MapHandle& m : set.maps) maps.push_back(m.get());
      s = vloc_localizer_create_multi(maps.data(), uint32_t(num_maps), &opt, &l, msg, sizeof(msg));
    }
    locs[t].reset(l);
    if (s != VLOC_OK) return Fail(std::string("cannot create a localizer: ") + msg);
  }
  Progress progress("localising", n, quiet);
  auto localize_one = [&](size_t i, unsigned worker) {
    vloc_localizer* loc = locs[worker].get();  // a localizer belongs to one thread
    const PosedImage& im = ds.images[i];
    Outcome& o = out[i];
    Timer dt;
    // Raw pixels, of the camera's size (never stretched to it), turned only
    // with --exif-orientation.
    const Status read = LoadPhoto(im, args.photo, &o.photo);
    o.decode_ms = dt.ElapsedMs();
    if (!read.ok()) {
      o.status = vloc_status(read.code);
      o.error = read.message;
      progress.Advance();
      return;
    }
    const vloc_image vi = ToVlocImage(o.photo.bgr);
    const vloc_camera cam = o.photo.camera;
    vloc_gravity g;
    const vloc_gravity* gp = GravityOf(ds, im, args, o.photo, &g);
    o.result.struct_size = sizeof(o.result);
    o.status = vloc_localize(loc, &vi, &cam, gp, &o.result);
    if (o.status != VLOC_OK && o.status != VLOC_NOT_LOCALISED) o.error = vloc_localizer_last_error(loc);
    if (o.status == VLOC_OK) PoseToStoredCamera(o.photo, &o.result);
    o.photo.bgr.release();
    progress.Advance();
  };
  // One image that cannot be decoded (OpenCV throws on a header claiming
  // 60000x60000) or does not fit in memory is that query's failure, not the run's.
  ParallelForWithWorker(n, threads, [&](size_t i, unsigned worker) {
    try {
      localize_one(i, worker);
    } catch (const std::bad_alloc&) {
      out[i].status = VLOC_ERROR_OUT_OF_MEMORY;
      out[i].error = "out of memory reading or localising " + ds.images[i].path;
      progress.Advance();
    } catch (const std::exception& e) {
      out[i].status = VLOC_ERROR_IO;
      out[i].error = "cannot read " + ds.images[i].path + ": " + OneLine(e.what());
      progress.Advance();
    }
  });
  progress.Finish();

  size_t ok = 0, errors = 0;
  std::vector<size_t> answered_by(num_maps, 0);
  std::map<std::string, size_t> refusals;  // not localised, by reason
  size_t retried = 0, retried_ok = 0;       // the oblique retry ran / then localised
  std::vector<double> totals;
  for (size_t i = 0; i < n; ++i) {
    const Outcome& o = out[i];
    const vloc_result& r = o.result;
    if (o.status == VLOC_OK) {
      ++ok;
      if (r.map_index < num_maps) ++answered_by[r.map_index];
      outputs.Pose(ds.images[i].name, r.qw, r.qx, r.qy, r.qz, r.tx, r.ty, r.tz);
    } else if (o.status == VLOC_NOT_LOCALISED) {
      ++refusals[vloc_refusal_str(r.refusal)];
    } else {
      ++errors;
      std::fprintf(stderr, "vloc-localize: %s: %s (%s)\n", ds.images[i].name.c_str(),
                   o.error.c_str(), vloc_status_str(o.status));
    }
    if (o.status == VLOC_OK || o.status == VLOC_NOT_LOCALISED) totals.push_back(r.times.total_ms);
    if ((o.status == VLOC_OK || o.status == VLOC_NOT_LOCALISED) && r.retried) {
      ++retried;
      if (o.status == VLOC_OK) ++retried_ok;
    }
    if (outputs.has_jsonl()) {
      nlohmann::ordered_json line =
          ResultJson(ds.images[i].name, o.status, r, o.decode_ms, set, o.photo);
      line["confidence_calibrated"] = r.map_index < num_maps && set.calibrated[r.map_index];
      if (!o.error.empty()) line["error"] = o.error;
      outputs.Json(line);
    }
  }
  st = outputs.Commit();
  if (!st.ok()) return Fail(st.message);
  std::sort(totals.begin(), totals.end());
  const double median = totals.empty() ? 0 : totals[totals.size() / 2];
  if (!quiet) {
    std::printf("localised %zu of %zu queries (%zu not localised, %zu errors); map opened in "
                "%.1f ms; median %.1f ms per query\n",
                ok, n, n - ok - errors, errors, open_ms, median);
    if (!refusals.empty()) {
      std::string why;
      for (const auto& [reason, count] : refusals) {
        why += (why.empty() ? "" : ", ") + reason + " " + std::to_string(count);
      }
      std::printf("  not localised: %s\n", why.c_str());
    }
    if (retried > 0) {
      std::printf("  oblique retry: %zu refused at the first try, %zu of them localised by it\n",
                  retried, retried_ok);
    }
    for (size_t m = 0; num_maps > 1 && m < num_maps; ++m) {
      std::printf("  map %zu (%s): %zu localised\n", m, set.paths[m].c_str(), answered_by[m]);
    }
  }
  // Even with --quiet: it qualifies every answer.
  for (size_t m = 0; m < num_maps; ++m) {
    WarnIfUncalibrated(set.calibrated[m], num_maps == 1 ? "the map's" : set.paths[m] + "'s");
  }
  locs.clear();  // before the map, which must outlive them
  if (!args.overlay.empty()) {
    size_t best = n;
    for (size_t i = 0; i < n; ++i) {
      if (out[i].status == VLOC_OK && (best == n || out[i].result.num_inliers > out[best].result.num_inliers)) best = i;
    }
    if (best == n) {
      std::fprintf(stderr, "vloc-localize: no query was localised; no overlay written\n");
    } else {
      const Status ost = WriteOverlay(args.maps[out[best].result.map_index], ds.images[best], args.photo, opt, args.db_images, args.overlay);
      if (!ost.ok()) return Fail(ost.message);
      if (!quiet) std::printf("overlay %s (%s)\n", args.overlay.c_str(), ds.images[best].name.c_str());
    }
  }
  return errors ? 1 : 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Localises the images of a kapture query folder against a map, through the public "
               "C API, and writes the visual-localisation benchmark's pose format.",
               "vloc-localize");
  vloc::tools::ConfigureApp(&app);
  vloc_localizer_options defaults{};
  vloc_localizer_options_default(&defaults);
  vloc::LocalizeArgs args;
  vloc::AddOptions(&app, &args, defaults);
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(args); });
}
