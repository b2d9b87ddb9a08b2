// map_coverage: whether a map holds what a query needs, at the query's
// ground-truth pose. It answers "was this frame refused because of the
// localizer, or because the map has nothing there?".
//
//   map_coverage --map FILE --kapture QUERY_DIR [--images a.jpg,b.jpg]
//                [--radius 6] [--min 20] [--json]
//
// Each query is extracted as the localizer's global path extracts it (default
// LocalizerOptions, with the adaptive contrast). Every map keypoint with depth
// is lifted to its world point and projected into the query at the ground
// truth. Per query it prints:
//   - features: the query's;
//   - near a point: features within --radius px of some projected map point
//     (geometry only, no occlusion test, so an upper bound);
//   - NN on its point: features whose nearest neighbour among ALL the map's
//     descriptors (brute force, the map's own codes) is a map keypoint that
//     projects within --radius px of the feature. These are the correct
//     matches a perfect retrieval and matcher could find without a ratio test;
//   - with ratio 0.8: those of them that also pass Lowe's ratio test against
//     the second nearest neighbour over the whole map.
// A query whose "NN on its point" is below --min (the 20 inliers a pose needs
// by default) is marked "thin": the map, not the localizer, is what it lacks.
// The search is brute force, features x map keypoints x descriptor
// dimension; a few seconds a query on a map of 60,000 keypoints.
#include <opencv2/imgproc.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/mapped_file.h"
#include "localize/correspondences.h"
#include "localize/query_features.h"
#include "localize/types.h"
#include "map/map_reader.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "tool_main.h"

namespace vloc {
namespace {

struct Args {
  std::string map, kapture;
  std::vector<std::string> images;
  double radius = 6;
  uint32_t min = 20;
  bool json = false;
};

struct Coverage {
  std::string name;
  size_t features = 0, near = 0, nn = 0, nn_ratio = 0;
};

int Run(const Args& a) {
  MappedFile file;
  Status st = file.Open(a.map);
  if (!st.ok()) return tools::Fail(st.message);
  MapView view;
  st = MapView::Open(file.data(), file.size(), &view);
  if (!st.ok()) return tools::Fail(st.message);
  st = view.VerifyAll();
  if (!st.ok()) return tools::Fail(st.message);
  ImageDataset ds;
  st = ReadKapture(a.kapture, true, &ds);
  if (!st.ok()) return tools::Fail(st.message);
  const std::set<std::string> want(a.images.begin(), a.images.end());

  // World points of the map keypoints with depth (NaN: none).
  const uint32_t K = view.num_keypoints(), D = view.descriptor_dim();
  std::vector<Eigen::Vector3d> world(K, Eigen::Vector3d::Constant(std::nan("")));
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < view.num_images(); ++i) {
    st = view.DecodeKeypoints(i, &kps);
    if (!st.ok()) return tools::Fail(st.message);
    const Pose P = view.image_pose(i);
    const Camera C = view.image_camera(i);
    const uint32_t b = view.image_keypoint_begin(i);
    for (size_t k = 0; k < kps.size(); ++k) {
      if (!kps[k].has_depth()) continue;
      world[b + k] = DbPointFromDepth(P, C, kps[k].x, kps[k].y, kps[k].depth);
    }
  }
  const int8_t* codes = view.descriptors();
  const LocalizerOptions lo;
  const SiftOptions sift = QuerySiftOptions(lo, false, SiftImpl(view.feature_extractor()), nullptr);
  const AdaptiveContrast adapt;
  const double r2 = a.radius * a.radius;

  std::vector<Coverage> out;
  for (const PosedImage& im : ds.images) {
    if (!want.empty() && !want.count(im.name)) continue;
    if (!im.has_pose) return tools::Fail("query '" + im.name + "' has no ground-truth pose");
    cv::Mat bgr = ReadImagePixels(im.path), gray;
    if (bgr.empty()) return tools::Fail("cannot read image '" + im.path + "'");
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    const Camera cam = MakeCamera(im.camera.width, im.camera.height, im.camera.fx(), im.camera.fy(),
                                  im.camera.cx(), im.camera.cy());
    QueryFeatures q;
    ExtractQueryFeatures(&gray, cam, view, sift, &adapt, &q);
    const double w = im.camera.width * q.scale, h = im.camera.height * q.scale;
    // Map keypoints projected into the query at the truth (inside the frame).
    std::vector<Eigen::Vector2d> proj(K);
    std::vector<char> in(K, 0);
    for (uint32_t g = 0; g < K; ++g) {
      if (std::isnan(world[g].x())) continue;
      const Eigen::Vector3d xc = im.pose.Transform(world[g]);
      if (xc.z() <= 1e-3) continue;
      proj[g] = q.K.Project(xc);
      in[g] = proj[g].x() >= 0 && proj[g].y() >= 0 && proj[g].x() < w && proj[g].y() < h;
    }
    Coverage c;
    c.name = im.name;
    c.features = q.size();
    for (size_t f = 0; f < q.size(); ++f) {
      const int8_t* qa = &q.codes[f * D];
      int64_t best = std::numeric_limits<int64_t>::max(), second = best;
      uint32_t bi = 0;
      bool near = false;
      for (uint32_t g = 0; g < K; ++g) {
        if (std::isnan(world[g].x())) continue;
        if (in[g] && (proj[g] - q.work_px[f]).squaredNorm() < r2) near = true;
        const int8_t* mb = codes + size_t(g) * D;
        int64_t d = 0;
        for (uint32_t k = 0; k < D; ++k) {
          const int e = int(qa[k]) - int(mb[k]);
          d += e * e;
        }
        if (d < best) {
          second = best;
          best = d;
          bi = g;
        } else if (d < second) {
          second = d;
        }
      }
      c.near += near;
      if (best == std::numeric_limits<int64_t>::max()) continue;
      if (in[bi] && (proj[bi] - q.work_px[f]).squaredNorm() < r2) {
        ++c.nn;
        if (double(best) < 0.64 * double(second)) ++c.nn_ratio;
      }
    }
    out.push_back(c);
    if (a.json) {
      const nlohmann::json j{{"image", c.name},          {"features", c.features},
                             {"near_point", c.near},       {"nn_on_point", c.nn},
                             {"nn_on_point_ratio", c.nn_ratio}, {"thin", c.nn < a.min}};
      std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      std::fflush(stdout);
    }
  }
  if (out.empty()) return tools::Fail("no query image matched --images");
  if (a.json) return 0;
  std::printf("%-28s %9s %13s %14s %15s\n", "query", "features", "near a point", "NN on its point",
              "with ratio 0.8");
  size_t thin = 0;
  std::vector<size_t> nn;
  for (const Coverage& c : out) {
    std::printf("%-28s %9zu %13zu %14zu %15zu%s\n", c.name.c_str(), c.features, c.near, c.nn, c.nn_ratio,
                c.nn < a.min ? "  thin" : "");
    thin += c.nn < a.min;
    nn.push_back(c.nn);
  }
  std::sort(nn.begin(), nn.end());
  std::printf("%zu queries; %zu thin (fewer than %u features whose nearest map descriptor is a map point "
              "there, within %.1f px); median %zu\n",
              out.size(), thin, a.min, a.radius, nn[nn.size() / 2]);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Whether the map holds what each query needs at its ground-truth pose: the query's "
               "features whose nearest map descriptor is a map point projecting onto them.",
               "map_coverage");
  vloc::tools::ConfigureApp(&app);
  vloc::Args a;
  app.add_option("--map", a.map, "The .vloc map")->required();
  app.add_option("--kapture", a.kapture, "kapture query split with ground-truth poses")->required();
  app.add_option("--images", a.images, "Only these query images, comma-separated (kapture names)")
      ->delimiter(',');
  app.add_option("--radius", a.radius, "Pixels (working) within which a projected point counts")
      ->check(vloc::tools::RealRange(0.5, 100.0))
      ->capture_default_str();
  app.add_option("--min", a.min, "Below this many, the query is marked thin")->capture_default_str();
  app.add_flag("--json", a.json, "One JSON object per query instead of the table");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
