// vloc-localize: localises the images of a kapture query folder against a map,
// through the public C API, and writes the benchmark pose format.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "common/parallel.h"
#include "common/progress.h"
#include "common/mapped_file.h"
#include "capi/translate.h"
#include "common/timer.h"
#include "localize/localizer.h"
#include "map/map_reader.h"
#include "map/vloc_map_generated.h"
#include "tooling/match_overlay.h"
#include "mapping/kapture.h"
#include "tooling/api_glue.h"
#include "tooling/args.h"
#include "tooling/json.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

const char* kUsage =
    "usage: vloc-localize --map FILE --kapture QUERY_DIR --out POSES.txt [options]\n"
    "  --jsonl DETAILS.jsonl   per query: status, confidence, inliers, database image, times\n"
    "  --no-gravity            ignore records_accelerometer.txt\n"
    "  --solver auto|pnp|upright|vp-homography|vp-translation\n"
    "  --max-image-size N      query working resolution, longer side (default 640)\n"
    "  --max-features N        (default 1500)\n"
    "  --threads N             queries in parallel, one localizer each (default 1)\n"
    "  --overlay OUT.png       draw the query with the most inliers beside its database image\n"
    "  --db-images DIR         where the database images are (default: the map's source\n"
    "                          folder's sensors/records_data)\n"
    "  --quiet\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "vloc-localize: %s\n", msg.c_str());
  return 1;
}

struct Outcome {
  vloc_status status = VLOC_ERROR_INTERNAL;
  vloc_result result{};
  std::string error;
  double decode_ms = 0;
};

// Re-localises one query through the C++ localizer, whose details carry the
// inlier matches, and draws them.
Status WriteOverlay(const std::string& map_path, const PosedImage& query,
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
  cv::Mat bgr = cv::imread(query.path, cv::IMREAD_COLOR);
  if (bgr.empty()) return {VLOC_ERROR_IO, "cannot read " + query.path};
  const vloc_image vi = ToVlocImage(bgr);
  const vloc_camera cam = ToVlocCamera(query.camera, bgr.cols, bgr.rows);
  LocalizerOptions lo;
  st = capi::ToLocalizerOptions(opt, &lo);
  if (!st.ok()) return st;
  Localizer loc(&view, lo);
  vloc_result r{};
  r.struct_size = sizeof(r);
  std::string error;
  LocalizeDetails details;
  if (capi::Localize(loc, vi, cam, nullptr, &r, &error, &details) != VLOC_OK) {
    return {VLOC_ERROR_INTERNAL, "the overlay query did not localise again: " + error};
  }
  const std::string db_name(view.image_name(r.db_image_index));
  const std::string db_path = db_dir + "/" + db_name;
  cv::Mat db = cv::imread(db_path, cv::IMREAD_COLOR);
  if (db.empty()) return {VLOC_ERROR_IO, "cannot read database image " + db_path + " (use --db-images DIR)"};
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

// JsonString without its quotes, for printf templates that carry them.
std::string JsonEscapeBody(const std::string& s) {
  const std::string q = JsonString(s);
  return q.substr(1, q.size() - 2);
}

int Run(int argc, char** argv) {
  Args args(argc, argv, 1,
            {"--map", "--kapture", "--out", "--jsonl", "--solver", "--max-image-size",
             "--max-features", "--threads", "--overlay", "--db-images"},
            {"--no-gravity", "--quiet", "--help"});
  if (!args.ok()) return Fail(args.error() + "\n" + kUsage);
  if (args.Has("--help")) { std::fputs(kUsage, stdout); return 0; }
  if (!args.Has("--map") || !args.Has("--kapture") || !args.Has("--out")) {
    return Fail(std::string("--map, --kapture and --out are required\n") + kUsage);
  }
  vloc_localizer_options opt;
  vloc_localizer_options_default(&opt);
  opt.max_image_size = uint32_t(args.GetUint("--max-image-size", opt.max_image_size));
  opt.max_features = uint32_t(args.GetUint("--max-features", opt.max_features));
  const unsigned threads = unsigned(std::max(1ul, args.GetUint("--threads", 1)));
  const std::string solver = args.Get("--solver", "auto");
  if (solver == "auto") opt.solver = VLOC_SOLVER_AUTO;
  else if (solver == "pnp") opt.solver = VLOC_SOLVER_PNP;
  else if (solver == "upright") opt.solver = VLOC_SOLVER_UPRIGHT;
  else if (solver == "vp-homography") opt.solver = VLOC_SOLVER_VP_HOMOGRAPHY;
  else if (solver == "vp-translation") opt.solver = VLOC_SOLVER_VP_TRANSLATION;
  else return Fail("--solver must be auto, pnp, upright, vp-homography or vp-translation");
  if (!args.ok()) return Fail(args.error());
  const bool quiet = args.Has("--quiet");

  const std::string qdir = ResolveKaptureSplit(args.Get("--kapture"), "query");
  ImageDataset ds;
  Status st = ReadKapture(qdir, /*require_poses=*/false, &ds);
  if (!st.ok()) return Fail(st.message);

  vloc_map* map = nullptr;
  char msg[512];
  Timer open_timer;
  vloc_status s = vloc_map_open(args.Get("--map").c_str(), &map, msg, sizeof(msg));
  if (s != VLOC_OK) return Fail(std::string(msg) + " (" + vloc_status_str(s) + ")");
  const double open_ms = open_timer.ElapsedMs();
  vloc_map_info info;
  info.struct_size = sizeof(info);
  vloc_map_get_info(map, &info);

  const size_t n = ds.images.size();
  std::vector<Outcome> out(n);
  std::vector<vloc_localizer*> locs(threads, nullptr);
  for (unsigned t = 0; t < threads; ++t) {
    s = vloc_localizer_create(map, &opt, &locs[t], msg, sizeof(msg));
    if (s != VLOC_OK) return Fail(std::string("cannot create a localizer: ") + msg);
  }
  Progress progress("localising", n, quiet);
  ParallelForWithWorker(n, threads, [&](size_t i, unsigned worker) {
    vloc_localizer* loc = locs[worker];  // a localizer belongs to one thread
    const PosedImage& im = ds.images[i];
    Outcome& o = out[i];
    Timer dt;
    cv::Mat bgr = cv::imread(im.path, cv::IMREAD_COLOR);
    o.decode_ms = dt.ElapsedMs();
    if (bgr.empty()) {
      o.status = VLOC_ERROR_IO;
      o.error = "cannot read " + im.path;
      progress.Advance();
      return;
    }
    const vloc_image vi = ToVlocImage(bgr);
    // Intrinsics are given for the sensor's size; scaled if the file differs.
    const vloc_camera cam = ToVlocCamera(im.camera, bgr.cols, bgr.rows);
    vloc_gravity g{};
    const vloc_gravity* gp = nullptr;
    auto acc = ds.accelerometer.find(im.timestamp);
    if (!args.Has("--no-gravity") && acc != ds.accelerometer.end()) {
      g = ToVlocGravity(acc->second);
      gp = &g;
    }
    o.result.struct_size = sizeof(o.result);
    o.status = vloc_localize(loc, &vi, &cam, gp, &o.result);
    if (o.status != VLOC_OK && o.status != VLOC_NOT_LOCALISED) o.error = vloc_localizer_last_error(loc);
    progress.Advance();
  });
  progress.Finish();

  FILE* f = std::fopen(args.Get("--out").c_str(), "w");
  if (!f) return Fail("cannot write " + args.Get("--out"));
  FILE* j = nullptr;
  if (args.Has("--jsonl")) {
    j = std::fopen(args.Get("--jsonl").c_str(), "w");
    if (!j) return Fail("cannot write " + args.Get("--jsonl"));
  }
  size_t ok = 0, errors = 0;
  std::vector<double> totals;
  for (size_t i = 0; i < n; ++i) {
    const Outcome& o = out[i];
    const vloc_result& r = o.result;
    if (o.status == VLOC_OK) {
      ++ok;
      std::fprintf(f, "%s %.10f %.10f %.10f %.10f %.10f %.10f %.10f\n", ds.images[i].name.c_str(),
                   r.qw, r.qx, r.qy, r.qz, r.tx, r.ty, r.tz);
    } else if (o.status != VLOC_NOT_LOCALISED) {
      ++errors;
      std::fprintf(stderr, "vloc-localize: %s: %s (%s)\n", ds.images[i].name.c_str(),
                   o.error.c_str(), vloc_status_str(o.status));
    }
    if (o.status == VLOC_OK || o.status == VLOC_NOT_LOCALISED) totals.push_back(r.times.total_ms);
    if (j) {
      const char* db = r.db_image_index != UINT32_MAX ? vloc_map_image_name(map, r.db_image_index) : nullptr;
      std::fprintf(j,
                   "{\"image\": \"%s\", \"status\": \"%s\", \"confidence\": %.4f, "
                   "\"retrieval_confidence\": %.4f, \"pose_confidence\": %.4f, "
                   "\"predicted_error\": %.4f, \"calibrated\": %s, "
                   "\"features\": %u, \"verified\": %u, \"matches\": %u, \"inliers\": %u, "
                   "\"reprojection_px\": %.3f, \"used_gravity\": %s, \"db_image\": %s%s%s, "
                   "\"times_ms\": {\"decode\": %.2f, \"convert\": %.2f, \"extract\": %.2f, "
                   "\"search\": %.2f, \"vote\": %.2f, \"verify\": %.2f, \"pose\": %.2f, "
                   "\"total\": %.2f}%s%s%s}\n",
                   JsonEscapeBody(ds.images[i].name).c_str(), vloc_status_str(o.status), r.confidence,
                   r.retrieval_confidence, r.pose_confidence, r.predicted_position_error,
                   r.has_calibrated_confidence ? "true" : "false",
                   r.num_features, r.num_verified, r.num_matches, r.num_inliers,
                   r.mean_reprojection_error_px, r.used_gravity ? "true" : "false",
                   db ? "\"" : "", db ? JsonEscapeBody(db).c_str() : "null", db ? "\"" : "",
                   o.decode_ms, r.times.convert_ms, r.times.extract_ms, r.times.search_ms,
                   r.times.vote_ms, r.times.verify_ms, r.times.pose_ms, r.times.total_ms,
                   o.error.empty() ? "" : ", \"error\": \"", JsonEscapeBody(o.error).c_str(),
                   o.error.empty() ? "" : "\"");
    }
  }
  std::fclose(f);
  if (j) std::fclose(j);
  std::sort(totals.begin(), totals.end());
  const double median = totals.empty() ? 0 : totals[totals.size() / 2];
  if (!quiet) {
    std::printf("localised %zu of %zu queries (%zu not localised, %zu errors); map opened in "
                "%.1f ms; median %.1f ms per query\n",
                ok, n, n - ok - errors, errors, open_ms, median);
  }
  for (vloc_localizer* l : locs) vloc_localizer_destroy(l);
  vloc_map_close(map);
  if (args.Has("--overlay")) {
    size_t best = n;
    for (size_t i = 0; i < n; ++i) {
      if (out[i].status == VLOC_OK && (best == n || out[i].result.num_inliers > out[best].result.num_inliers)) best = i;
    }
    if (best == n) {
      std::fprintf(stderr, "vloc-localize: no query was localised; no overlay written\n");
    } else {
      const Status ost = WriteOverlay(args.Get("--map"), ds.images[best], opt, args.Get("--db-images"),
                                      args.Get("--overlay"));
      if (!ost.ok()) return Fail(ost.message);
      if (!quiet) std::printf("overlay %s (%s)\n", args.Get("--overlay").c_str(), ds.images[best].name.c_str());
    }
  }
  return errors ? 1 : 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  try {
    return vloc::Run(argc, argv);
  } catch (const std::exception& e) {
    return vloc::Fail(std::string("internal error: ") + e.what());
  }
}
