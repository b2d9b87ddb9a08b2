// vloc-map: builds, inspects and verifies .vloc map files.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "common/mapped_file.h"
#include "common/timer.h"
#include "map/map_format.h"
#include "map/map_reader.h"
#include "map/map_writer.h"
#include "mapping/kapture.h"
#include "mapping/map_builder.h"
#include "tooling/api_glue.h"
#include "tooling/args.h"
#include "tooling/calibrate.h"
#include "tooling/map_plot.h"

namespace vloc {
namespace {

const char* kUsage =
    "usage:\n"
    "  vloc-map build --kapture DIR --out FILE [options]\n"
    "  vloc-map build --colmap MODEL_DIR --images DIR --out FILE [options]\n"
    "      --max-image-size N   longer side of the working image (default 1600)\n"
    "      --max-features N     SIFT features per image (default 2000)\n"
    "      --threads N          worker threads (default: all cores)\n"
    "      --descriptor-dim N   stored descriptor dimension, PCA of RootSIFT (default 32)\n"
    "      --trees N            kd-trees in the retrieval forest (default 4)\n"
    "      --gravity X,Y,Z      the world's down direction, if known (e.g. 0,1,0)\n"
    "      --quiet              no progress\n"
    "      --calibrate          then train the confidence model (as vloc-map calibrate)\n"
    "  vloc-map calibrate FILE --kapture MAPPING_DIR [--out FILE2] [--holdout N]\n"
    "                     [--pose-threshold-m M] [--pose-threshold-deg D] [--threads N] [--quiet]\n"
    "      trains the retrieval and pose confidence models from the map's own mapping\n"
    "      images (held out one at a time) and altered copies as negatives; writes them\n"
    "      into the map (in place, atomically, unless --out)\n"
    "  vloc-map inspect FILE [--json] [--plot OUT.png]\n"
    "  vloc-map verify FILE\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "vloc-map: %s\n", msg.c_str());
  return 1;
}


int OpenMap(const std::string& path, MappedFile* file, MapView* view);

// Trains the confidence model on `map` (through an in-memory copy of its file)
// and stores it in `map`. Prints the calibration report.
int CalibrateInto(MapData* map, const ImageDataset& mapping, CalibrationOptions copt,
                  unsigned threads, bool quiet) {
  std::vector<uint8_t> bytes;
  try {
    map->confidence_retrieval.clear();
    map->confidence_pose.clear();
    bytes = SerializeMap(*map);
  } catch (const Error& e) {
    return Fail(e.what());
  }
  std::vector<uint64_t> aligned(bytes.size() / 8 + 1);
  std::memcpy(aligned.data(), bytes.data(), bytes.size());
  MapView view;
  Status st = MapView::Open(reinterpret_cast<const uint8_t*>(aligned.data()), bytes.size(), &view);
  if (!st.ok()) return Fail(st.message);
  vloc_localizer_options_default(&copt.localizer);
  copt.threads = threads;
  copt.quiet = quiet;
  ConfidenceModel model;
  CalibrationReport rep;
  try {
    st = Calibrate(view, mapping, copt, &model, &rep);
  } catch (const Error& e) {
    st = {e.code(), e.what()};
  }
  if (!st.ok()) return Fail(st.message + " (map not changed)");
  size_t pos_r = 0, pos_p = 0;
  for (const CalibrationSample& c : rep.samples) {
    pos_r += c.retrieval_label;
    pos_p += c.pose_label;
  }
  std::printf("calibration: %zu samples (%zu with a pose); %zu right retrievals, %zu right poses\n",
              rep.retrieval_samples, rep.pose_samples, pos_r, pos_p);
  std::printf("  2-fold cross-validated: retrieval label accuracy %.1f%%, pose label accuracy %.1f%%\n",
              100 * rep.retrieval_accuracy, 100 * rep.pose_accuracy);
  const char* names[3] = {"mean (seed)", "product", "pose only"};
  for (int c = 0; c < 3; ++c) {
    std::printf("  overall = %-12s label accuracy %5.1f%%, false 'localised' %5.1f%%, Brier %.4f%s\n",
                names[c], 100 * rep.overall_accuracy[c], 100 * rep.false_localised_rate[c],
                rep.brier[c], int(rep.chosen) == c ? "  <- chosen" : "");
  }
  std::printf("  retrieval weights:");
  for (size_t i = 0; i < kRetrievalFeatures; ++i) {
    std::printf(" %s %.3g%s", RetrievalFeatureName(i), model.retrieval.weights[i],
                i + 1 < kRetrievalFeatures ? "," : "\n");
  }
  std::printf("  pose weights:");
  for (size_t i = 0; i < kPoseFeatures; ++i) {
    std::printf(" %s %.3g%s", PoseFeatureName(i), model.pose.weights[i], i + 1 < kPoseFeatures ? "," : "\n");
  }
  map->confidence_retrieval = model.RetrievalBlob();
  map->confidence_pose = model.PoseBlob();
  return 0;
}

int CalibrateCommand(int argc, char** argv) {
  Args args(argc, argv, 2,
            {"--kapture", "--out", "--holdout", "--pose-threshold-m", "--pose-threshold-deg", "--threads"},
            {"--quiet"});
  if (!args.ok() || args.positional().size() != 1 || !args.Has("--kapture")) {
    return Fail((args.ok() ? std::string("calibrate takes FILE --kapture MAPPING_DIR") : args.error()) +
                "\n" + kUsage);
  }
  CalibrationOptions copt;
  copt.max_holdout = uint32_t(args.GetUint("--holdout", copt.max_holdout));
  copt.pose_threshold_m = args.GetDouble("--pose-threshold-m", copt.pose_threshold_m);
  copt.pose_threshold_deg = args.GetDouble("--pose-threshold-deg", copt.pose_threshold_deg);
  const unsigned threads = unsigned(args.GetUint("--threads", 0));
  if (!args.ok()) return Fail(args.error());
  const std::string path = args.positional()[0];
  MappedFile file;
  MapView view;
  if (int rc = OpenMap(path, &file, &view)) return rc;
  MapData map;
  Status st = LoadMapData(view, &map);
  if (!st.ok()) return Fail(st.message);
  const std::string dir = ResolveKaptureSplit(args.Get("--kapture"), "mapping");
  ImageDataset ds;
  st = ReadKapture(dir, true, &ds);
  if (!st.ok()) return Fail(st.message);
  if (int rc = CalibrateInto(&map, ds, copt, threads, args.Has("--quiet"))) return rc;
  const std::string out = args.Get("--out", path);
  st = WriteMap(map, out);
  if (!st.ok()) return Fail(st.message);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

int Build(int argc, char** argv) {
  Args args(argc, argv, 2,
            {"--kapture", "--colmap", "--images", "--out", "--max-image-size", "--max-features",
             "--threads", "--descriptor-dim", "--trees", "--gravity"},
            {"--quiet", "--calibrate"});
  if (!args.ok()) return Fail(args.error() + "\n" + kUsage);
  const std::string out = args.Get("--out");
  if (out.empty()) return Fail(std::string("build needs --out FILE\n") + kUsage);
  MapBuildOptions opt;
  opt.max_image_size = uint32_t(args.GetUint("--max-image-size", opt.max_image_size));
  opt.max_features = uint32_t(args.GetUint("--max-features", opt.max_features));
  opt.threads = uint32_t(args.GetUint("--threads", 0));
  opt.descriptor_dim = uint32_t(args.GetUint("--descriptor-dim", opt.descriptor_dim));
  opt.index.num_trees = uint32_t(args.GetUint("--trees", opt.index.num_trees));
  opt.quiet = args.Has("--quiet");
  double g[3];
  if (args.GetVec3("--gravity", g)) {
    const Eigen::Vector3d gv(g[0], g[1], g[2]);
    if (gv.norm() < 1e-9) return Fail("--gravity must be a non-zero vector");
    opt.gravity_known = true;
    opt.gravity_world = gv.normalized();
  }
  if (!args.ok()) return Fail(args.error());
  if (opt.descriptor_dim < 8 || opt.descriptor_dim > 128) {
    return Fail("--descriptor-dim must be between 8 and 128");
  }
  if (opt.index.num_trees < 1 || opt.index.num_trees > 16) return Fail("--trees must be 1 to 16");

  ImageDataset ds;
  std::string source;
  Status st;
  if (args.Has("--kapture")) {
    const std::string dir = ResolveKaptureSplit(args.Get("--kapture"), "mapping");
    if (dir != args.Get("--kapture") && !opt.quiet) {
      std::fprintf(stderr, "using the mapping split: %s\n", dir.c_str());
    }
    source = dir;
    st = ReadKapture(dir, /*require_poses=*/true, &ds);
  } else if (args.Has("--colmap")) {
    if (!args.Has("--images")) return Fail("--colmap needs --images DIR");
    source = args.Get("--colmap");
    st = ReadColmapText(args.Get("--colmap"), args.Get("--images"), &ds);
  } else {
    return Fail(std::string("build needs --kapture DIR or --colmap MODEL_DIR --images DIR\n") +
                kUsage);
  }
  if (!st.ok()) return Fail(st.message);

  MapData map;
  MapBuildReport rep;
  try {
    st = BuildMap(ds, opt, &map, &rep);
  } catch (const Error& e) {
    st = {e.code(), e.what()};
  } catch (const std::exception& e) {
    st = {VLOC_ERROR_INTERNAL, e.what()};
  }
  if (!st.ok()) return Fail(st.message + " (no map written)");
  map.source = source;
  if (args.Has("--calibrate")) {
    const int rc = CalibrateInto(&map, ds, CalibrationOptions{}, opt.threads, opt.quiet);
    if (rc) return rc;
  }
  MapWriteStats ws;
  Timer wt;
  st = WriteMap(map, out, &ws);
  if (!st.ok()) return Fail(st.message);
  const double n = rep.images;
  std::printf("map %s\n", out.c_str());
  std::printf("  images               %u\n", rep.images);
  std::printf("  keypoints            %llu (%.0f per image)\n", (unsigned long long)rep.keypoints,
              rep.keypoints / n);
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
              rep.index_s, wt.ElapsedMs() / 1000.0);
  return 0;
}

int OpenMap(const std::string& path, MappedFile* file, MapView* view) {
  Status st = file->Open(path);
  if (st.ok()) st = MapView::Open(file->data(), file->size(), view);
  if (!st.ok()) {
    std::fprintf(stderr, "vloc-map: %s: %s (%s)\n", path.c_str(), st.message.c_str(),
                 vloc_status_str(vloc_status(st.code)));
    return int(st.code) + 1;
  }
  return 0;
}

int Inspect(int argc, char** argv) {
  Args args(argc, argv, 2, {"--plot"}, {"--json"});
  if (!args.ok() || args.positional().size() != 1) {
    return Fail((args.ok() ? std::string("inspect takes one FILE") : args.error()) + "\n" + kUsage);
  }
  const std::string path = args.positional()[0];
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
  if (args.Has("--json")) {
    std::printf("{\"file\": \"%s\", \"schema_version\": %u, \"file_bytes\": %zu, \"images\": %u, "
                "\"keypoints\": %u, \"keypoints_with_depth\": %u, \"depth_share\": %.4f, "
                "\"points3d\": %u, \"mean_track_length\": %.3f, \"descriptor_dim\": %u, "
                "\"has_index\": %s, \"gravity_known\": %s, \"bytes_per_image\": %.1f, "
                "\"bounds_min\": [%.4f, %.4f, %.4f], \"bounds_max\": [%.4f, %.4f, %.4f], "
                "\"sections\": {",
                path.c_str(), map.schema_version(), map.size_bytes(), map.num_images(),
                map.num_keypoints(), map.num_keypoints_with_depth(), share, map.num_points(),
                mean_track, map.descriptor_dim(), map.has_index() ? "true" : "false",
                map.gravity_known() ? "true" : "false", map.size_bytes() / n, lo.x(), lo.y(),
                lo.z(), hi.x(), hi.y(), hi.z());
    for (size_t i = 0; i < sections.size(); ++i) {
      std::printf("%s\"%s\": %llu", i ? ", " : "", sections[i].first.c_str(),
                  (unsigned long long)sections[i].second);
    }
    std::printf("}}\n");
  } else {
    std::printf("map %s (schema %u, %.1f KB)\n", path.c_str(), map.schema_version(),
                map.size_bytes() / 1024.0);
    std::printf("  images               %u\n", map.num_images());
    std::printf("  keypoints            %u (%.0f per image)\n", map.num_keypoints(),
                map.num_keypoints() / n);
    std::printf("  keypoints with depth %u (%.1f%%)\n", map.num_keypoints_with_depth(), 100 * share);
    std::printf("  3D points            %u (mean track length %.2f)\n", map.num_points(), mean_track);
    std::printf("  descriptors          %u-D int8 (PCA of RootSIFT)\n", map.descriptor_dim());
    std::printf("  retrieval index      %s\n", map.has_index() ? "kd-forest" : "none");
    std::printf("  gravity              %s\n", map.gravity_known() ? "known" : "unknown");
    std::printf("  bounds               [%.2f %.2f %.2f] .. [%.2f %.2f %.2f]\n", lo.x(), lo.y(),
                lo.z(), hi.x(), hi.y(), hi.z());
    std::printf("  bytes per image      %.1f KB\n", map.size_bytes() / 1024.0 / n);
    std::printf("  sections (KB):\n");
    for (const auto& [name, bytes] : sections) {
      std::printf("    %-20s %10.1f  (%.2f per image)\n", name.c_str(), bytes / 1024.0, bytes / 1024.0 / n);
    }
  }
  if (args.Has("--plot")) {
    const Status st = PlotMapTopDown(map, {}, args.Get("--plot"));
    if (!st.ok()) return Fail(st.message);
    if (!args.Has("--json")) std::printf("  plot                 %s\n", args.Get("--plot").c_str());
  }
  return 0;
}

int Verify(int argc, char** argv) {
  Args args(argc, argv, 2, {}, {});
  if (!args.ok() || args.positional().size() != 1) return Fail(std::string("verify takes one FILE\n") + kUsage);
  const std::string path = args.positional()[0];
  MappedFile file;
  MapView map;
  Timer t;
  if (int rc = OpenMap(path, &file, &map)) return rc;
  // Deep check: every keypoint block decodes and refers to existing points.
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const Status st = map.DecodeKeypoints(i, &kps);
    if (!st.ok()) {
      std::fprintf(stderr, "vloc-map: %s: image %u: %s\n", path.c_str(), i, st.message.c_str());
      return int(st.code) + 1;
    }
  }
  std::printf("%s: OK (%u images, %u keypoints, %u points; checked in %.1f ms)\n", path.c_str(),
              map.num_images(), map.num_keypoints(), map.num_points(), t.ElapsedMs());
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(vloc::kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "build") return vloc::Build(argc, argv);
    if (cmd == "inspect") return vloc::Inspect(argc, argv);
    if (cmd == "verify") return vloc::Verify(argc, argv);
    if (cmd == "calibrate") return vloc::CalibrateCommand(argc, argv);
  } catch (const std::exception& e) {
    return vloc::Fail(std::string("internal error: ") + e.what());
  }
  return vloc::Fail("unknown command '" + cmd + "'\n" + vloc::kUsage);
}
