// bench_adr: the sparse depth against the generator's true depth, with Liang
// et al. (IPIN 2013)'s absolute depth ratio (section V): ADR = max(d_sparse, d_true) /
// min(d_sparse, d_true), over every database keypoint with depth and over the
// pose inliers of the queries. Prints the mean, the median and a histogram
// like Liang et al., IPIN 2013, Fig. 12(a).
//
//   bench_adr --map MAP.vloc --sim DIR      (DIR: a vloc-sim output folder)
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "common/mapped_file.h"
#include "capi/translate.h"
#include "localize/localizer.h"
#include "map/map_reader.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "mapping/api_glue.h"
#include "tool_main.h"

namespace vloc {
namespace {

std::string DepthPath(const std::string& split_dir, const std::string& name) {
  const size_t dot = name.find_last_of('.');
  return split_dir + "/depth/" + (dot == std::string::npos ? name : name.substr(0, dot)) + ".png";
}

// True depth (metres) at working pixel (x, y) of a database image whose depth
// map is `d` (uint16 mm), `scale` = working / original; 0 if none.
double TrueDepth(const cv::Mat& d, double x, double y, double scale) {
  const int u = int(std::lround((x + 0.5) / scale - 0.5)), v = int(std::lround((y + 0.5) / scale - 0.5));
  if (u < 0 || v < 0 || u >= d.cols || v >= d.rows) return 0;
  const uint16_t mm = d.at<uint16_t>(v, u);
  return mm == 0 || mm == 65535 ? 0 : mm / 1000.0;
}

void Report(const char* what, std::vector<double> adr) {
  if (adr.empty()) {
    std::printf("%s: no samples\n", what);
    return;
  }
  std::sort(adr.begin(), adr.end());
  double mean = 0;
  for (double a : adr) mean += a;
  mean /= double(adr.size());
  std::printf("%s: %zu samples, mean ADR %.4f, median %.4f, p90 %.4f\n", what, adr.size(), mean,
              adr[adr.size() / 2], adr[std::min(adr.size() - 1, size_t(0.9 * double(adr.size())))]);
  const double edges[] = {1.0, 1.01, 1.02, 1.05, 1.1, 1.25, 1.5, 2.0, 1e300};
  for (int b = 0; b < 8; ++b) {
    const size_t n = size_t(std::count_if(adr.begin(), adr.end(), [&](double a) {
      return a >= edges[b] && a < edges[b + 1];
    }));
    const double share = double(n) / double(adr.size());
    char label[32];
    if (b < 7) std::snprintf(label, sizeof(label), "[%.2f, %.2f)", edges[b], edges[b + 1]);
    else std::snprintf(label, sizeof(label), "[%.2f, inf)", edges[b]);
    std::printf("  %-14s %6.1f%%  %s\n", label, 100 * share, std::string(size_t(60 * share + 0.5), '#').c_str());
  }
}

int Run(const std::string& map_path, const std::string& sim) {
  MappedFile file;
  MapView map;
  Status st = file.Open(map_path);
  if (st.ok()) st = MapView::Open(file.data(), file.size(), &map);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message.c_str());
    return 1;
  }
  std::vector<cv::Mat> depth(map.num_images());
  auto depth_of = [&](uint32_t i) -> const cv::Mat& {
    if (depth[i].empty()) {
      depth[i] = cv::imread(DepthPath(sim + "/mapping", std::string(map.image_name(i))), cv::IMREAD_UNCHANGED);
    }
    return depth[i];
  };
  // 1. Every database keypoint with depth.
  std::vector<double> all;
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const cv::Mat& d = depth_of(i);
    if (d.empty() || d.type() != CV_16U) {
      std::fprintf(stderr, "no 16-bit depth map for %s\n", std::string(map.image_name(i)).c_str());
      return 1;
    }
    if (!map.DecodeKeypoints(i, &kps).ok()) return 1;
    const double scale = double(map.image_camera(i).width) / d.cols;
    for (const DbKeypoint& k : kps) {
      if (!k.has_depth()) continue;
      const double t = TrueDepth(d, k.x, k.y, scale);
      if (t > 0) all.push_back(std::max(double(k.depth), t) / std::min(double(k.depth), t));
    }
  }
  Report("all keypoints with depth", all);
  // 2. The pose inliers of the queries (own or lent depth, as the pose used it).
  ImageDataset q;
  st = ReadKapture(sim + "/query", true, &q);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message.c_str());
    return 1;
  }
  vloc_localizer_options o{};
  vloc_localizer_options_default(&o);
  LocalizerOptions lo;
  if (!capi::ToLocalizerOptions(o, &lo).ok()) return 1;
  Localizer loc(&map, lo);
  std::vector<double> inl;
  for (const PosedImage& im : q.images) {
    cv::Mat bgr = vloc::ReadImagePixels(im.path);
    vloc_result r{};
    r.struct_size = sizeof(r);
    std::string error;
    LocalizeDetails det;
    const vloc_image vi = ToVlocImage(bgr);
    const vloc_camera cam = ToVlocCamera(im.camera);
    if (capi::Localize(loc, vi, cam, nullptr, &r, &error, &det) != VLOC_OK) continue;
    for (const InlierMatch& m : det.inliers) {
      const cv::Mat& d = depth_of(m.db_image);
      const double scale = double(map.image_camera(m.db_image).width) / d.cols;
      const double s = map.image_pose(m.db_image).Transform(m.point.cast<double>()).z();
      const double t = TrueDepth(d, m.db_px.x(), m.db_px.y(), scale);
      if (s > 0 && t > 0) inl.push_back(std::max(s, t) / std::min(s, t));
    }
  }
  Report("pose inliers", inl);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("The absolute depth ratio of a map's sparse depth against vloc-sim's true depth "
               "(Liang et al., IPIN 2013, Fig. 12(a)).",
               "bench_adr");
  vloc::tools::ConfigureApp(&app);
  std::string map, sim;
  app.add_option("--map", map, "A map built from the vloc-sim mapping split")->required();
  app.add_option("--sim", sim, "The vloc-sim output folder (with depth maps)")->required();
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(map, sim); });
}
