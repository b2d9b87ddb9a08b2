// Real data: maps of the shared datasets (built by the build_test_maps fixture)
// checked against their ground truth, and queries localised through the C API.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <malloc.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <csignal>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "capi/translate.h"
#include "common/mapped_file.h"
#include "common/pose.h"
#include "localize/localizer.h"
#include "localize/multi_localizer.h"
#include "map/map_format.h"
#include "map/map_reader.h"
#include "map/vloc_map_generated.h"
#include "mapping/calibrate.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "mapping/api_glue.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

const char* kDatasets[] = {"virtual-gallery", "strecha-entry-P10", "strecha-castle-P19", "fox"};

bool Exists(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}
std::string DatasetDir(const std::string& d) { return std::string(VLOC_DATASETS_DIR) + "/" + d; }
std::string MapPath(const std::string& d) { return std::string(VLOC_TEST_MAPS_DIR) + "/" + d + ".vloc"; }

// Dataset d's test map, memory-mapped and opened in place (C++ tests; the C
// API's are MapHandle). Fatal failures inside: call it through
// ASSERT_NO_FATAL_FAILURE.
struct TestMapView {
  MappedFile file;
  MapView view;
};
void OpenTestMapView(const std::string& d, TestMapView* m) {
  ASSERT_TRUE(m->file.Open(MapPath(d)).ok()) << MapPath(d);
  const Status st = MapView::Open(m->file.data(), m->file.size(), &m->view);
  ASSERT_TRUE(st.ok()) << MapPath(d) << ": " << st.message;
}

#define REQUIRE_DATASET(d)                                                               \
  do {                                                                                   \
    if (!Exists(DatasetDir(d))) GTEST_SKIP() << DatasetDir(d) << " is absent";           \
    ASSERT_TRUE(Exists(MapPath(d))) << "the build_test_maps fixture did not build " << d; \
  } while (0)

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// ---------------------------------------------------------------- the maps

class MapOfDataset : public ::testing::TestWithParam<const char*> {};

TEST_P(MapOfDataset, EveryPointReprojectsIntoItsImagesWithinTwoPixels) {
  const std::string d = GetParam();
  REQUIRE_DATASET(d);
  TestMapView opened;
  ASSERT_NO_FATAL_FAILURE(OpenTestMapView(d, &opened));
  const MapView& map = opened.view;
  // Ground truth is the dataset's own poses and intrinsics, read independently.
  ImageDataset ds;
  ASSERT_TRUE(ReadKapture(DatasetDir(d) + "/mapping", true, &ds).ok());
  ASSERT_EQ(ds.images.size(), map.num_images());
  std::vector<double> errors;
  std::vector<DbKeypoint> kps;
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const PosedImage& gt = ds.images[i];
    ASSERT_EQ(std::string(map.image_name(i)), gt.name);
    ASSERT_TRUE(map.DecodeKeypoints(i, &kps).ok());
    const Camera c = map.image_camera(i);
    const double s = double(c.width) / gt.camera.width;  // working / original
    for (const DbKeypoint& k : kps) {
      if (k.point_id == kNoPoint) continue;
      const Eigen::Vector3d xc = gt.pose.Transform(map.point(k.point_id).cast<double>());
      ASSERT_GT(xc.z(), 0) << "point behind camera " << i;
      EXPECT_NEAR(xc.z(), k.depth, 2e-3 * xc.z() + 1e-6);
      // Project with the original intrinsics into original pixels (undistorted),
      // then into the map's working pixels, where the keypoint is stored.
      const Eigen::Vector2d orig(gt.camera.fx() * xc.x() / xc.z() + gt.camera.cx(),
                                 gt.camera.fy() * xc.y() / xc.z() + gt.camera.cy());
      const Eigen::Vector2d work = (orig.array() + 0.5) * s - 0.5;
      errors.push_back((work - Eigen::Vector2d(k.x, k.y)).norm());
    }
  }
  ASSERT_GT(errors.size(), 200u);
  const double worst = *std::max_element(errors.begin(), errors.end());
  const double share = double(map.num_keypoints_with_depth()) / map.num_keypoints();
  std::printf("%s: %u points, %zu observations, reprojection median %.3f px, max %.3f px, "
              "keypoints with depth %.1f%%\n",
              d.c_str(), map.num_points(), errors.size(), Median(errors), worst, 100 * share);
  EXPECT_LE(worst, 2.0);
  EXPECT_LT(Median(errors), 1.0);
  EXPECT_GT(share, 0.05);
  EXPECT_GT(map.num_points(), 300u);
}

INSTANTIATE_TEST_SUITE_P(Datasets, MapOfDataset, ::testing::ValuesIn(kDatasets),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

// The COLMAP text input gives the same map as the kapture input it was
// converted from (rig poses composed), through the vloc-map CLI.
TEST(MapBuildInputs, ColmapTextModelGivesTheSameMapAsKapture) {
  const std::string d = "virtual-gallery";
  REQUIRE_DATASET(d);
  ImageDataset ds;
  ASSERT_TRUE(ReadKapture(DatasetDir(d) + "/mapping", true, &ds).ok());
  const std::string dir = std::string(VLOC_TEST_MAPS_DIR) + "/colmap_model_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p '" + dir + "'").c_str()), 0);
  {
    FILE* cams = std::fopen((dir + "/cameras.txt").c_str(), "w");
    FILE* imgs = std::fopen((dir + "/images.txt").c_str(), "w");
    ASSERT_TRUE(cams && imgs);
    std::fprintf(cams, "# CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n");
    std::fprintf(imgs, "# IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n");
    for (size_t i = 0; i < ds.images.size(); ++i) {
      const PosedImage& im = ds.images[i];
      std::fprintf(cams, "%zu PINHOLE %u %u %.17g %.17g %.17g %.17g\n", i + 1, im.camera.width,
                   im.camera.height, im.camera.fx(), im.camera.fy(), im.camera.cx(), im.camera.cy());
      const Eigen::Quaterniond q = im.pose.Quaternion();
      std::fprintf(imgs, "%zu %.17g %.17g %.17g %.17g %.17g %.17g %.17g %zu %s\n\n", i + 1, q.w(),
                   q.x(), q.y(), q.z(), im.pose.t.x(), im.pose.t.y(), im.pose.t.z(), i + 1,
                   im.name.c_str());
    }
    std::fclose(cams);
    std::fclose(imgs);
  }
  const std::string bin = VLOC_BIN_DIR;
  const std::string common = " --max-image-size 640 --max-features 800 --threads 1 --quiet > /dev/null";
  const std::string a = dir + "/from_kapture.vloc", b = dir + "/from_colmap.vloc";
  ASSERT_EQ(std::system((bin + "/vloc-map build --kapture '" + DatasetDir(d) + "/mapping' --out '" + a +
                         "'" + common).c_str()), 0);
  ASSERT_EQ(std::system((bin + "/vloc-map build --colmap '" + dir + "' --images '" + DatasetDir(d) +
                         "/mapping/sensors/records_data' --out '" + b + "'" + common).c_str()), 0);
  MappedFile fa, fb;
  MapView va, vb;
  ASSERT_TRUE(fa.Open(a).ok() && fb.Open(b).ok());
  ASSERT_TRUE(MapView::Open(fa.data(), fa.size(), &va).ok());
  ASSERT_TRUE(MapView::Open(fb.data(), fb.size(), &vb).ok());
  EXPECT_EQ(va.num_images(), vb.num_images());
  EXPECT_EQ(va.num_keypoints(), vb.num_keypoints());
  EXPECT_EQ(va.num_points(), vb.num_points());
  EXPECT_GT(va.num_points(), 300u);
  for (uint32_t i = 0; i < std::min(va.num_points(), vb.num_points()); ++i) {
    ASSERT_LT((va.point(i) - vb.point(i)).norm(), 1e-4f) << "point " << i;
  }
  std::system(("rm -rf '" + dir + "'").c_str());
}

// ------------------------------------------------------------ localising

struct Outcome {
  vloc_status status;
  vloc_result result;
};

struct Queries {
  ImageDataset ds;
  std::vector<cv::Mat> images;  // BGR
};

Queries LoadQueries(const std::string& d) {
  Queries q;
  const Status st = ReadKapture(DatasetDir(d) + "/query", true, &q.ds);
  EXPECT_TRUE(st.ok()) << st.message;
  for (const PosedImage& im : q.ds.images) q.images.push_back(vloc::ReadImagePixels(im.path));
  return q;
}

vloc_camera CameraOf(const PosedImage& im) { return ToVlocCamera(im.camera); }
vloc_image ImageOf(const cv::Mat& bgr) { return ToVlocImage(bgr); }
// Query i's accelerometer reading in *g, or nullptr when it has none.
const vloc_gravity* GravityOf(const Queries& q, size_t i, vloc_gravity* g) {
  const auto it = q.ds.accelerometer.find(q.ds.images[i].timestamp);
  if (it == q.ds.accelerometer.end()) return nullptr;
  *g = ToVlocGravity(it->second);
  return g;
}

// Query i as the C API takes it: its pixels, its intrinsics and, when asked
// for and recorded, its accelerometer reading (gravity(): nullptr otherwise).
struct QueryInput {
  vloc_image img;
  vloc_camera cam;
  vloc_gravity g{};
  bool has_gravity = false;
  QueryInput(const Queries& q, size_t i, bool with_gravity = true)
      : img(ImageOf(q.images[i])), cam(CameraOf(q.ds.images[i])) {
    has_gravity = with_gravity && GravityOf(q, i, &g) != nullptr;
  }
  const vloc_gravity* gravity() const { return has_gravity ? &g : nullptr; }
};

// An empty result of this header's size, as the C API wants it.
vloc_result NewResult() {
  vloc_result r{};
  r.struct_size = sizeof(r);
  return r;
}

Outcome LocalizeOne(vloc_localizer* loc, const Queries& q, size_t i, bool gravity) {
  Outcome o{};
  o.result = NewResult();
  const QueryInput in(q, i, gravity);
  o.status = vloc_localize(loc, &in.img, &in.cam, in.gravity(), &o.result);
  return o;
}

Pose PoseOf(const vloc_result& r) {
  return Pose::FromQuaternion(r.qw, r.qx, r.qy, r.qz, Eigen::Vector3d(r.tx, r.ty, r.tz));
}

struct MapHandle {
  vloc_map* map = nullptr;
  explicit MapHandle(const std::string& path) {
    char msg[512];
    EXPECT_EQ(vloc_map_open(path.c_str(), &map, msg, sizeof(msg)), VLOC_OK) << msg;
  }
  ~MapHandle() { vloc_map_close(map); }
};

// Share of queries within (max_m, max_deg); prints every query's errors.
double Recall(const std::string& d, double max_m, double max_deg, bool gravity) {
  MapHandle map(MapPath(d));
  if (!map.map) return 0;
  vloc_localizer* loc = nullptr;
  EXPECT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  const Queries q = LoadQueries(d);
  size_t good = 0;
  for (size_t i = 0; i < q.images.size(); ++i) {
    const Outcome o = LocalizeOne(loc, q, i, gravity);
    EXPECT_TRUE(o.status == VLOC_OK || o.status == VLOC_NOT_LOCALISED) << vloc_localizer_last_error(loc);
    if (o.status != VLOC_OK) {
      std::printf("  %s: not localised\n", q.ds.images[i].name.c_str());
      continue;
    }
    const Pose est = PoseOf(o.result);
    const double em = PositionError(est, q.ds.images[i].pose);
    const double ed = RotationErrorDeg(est, q.ds.images[i].pose);
    std::printf("  %s: %.4f m %.3f deg, %u inliers, confidence %.2f\n",
                q.ds.images[i].name.c_str(), em, ed, o.result.num_inliers, o.result.confidence);
    good += em <= max_m && ed <= max_deg;
  }
  vloc_localizer_destroy(loc);
  return double(good) / double(q.images.size());
}

TEST(Localize, VirtualGalleryAllWithinQuarterMetreTwoDegrees) {
  REQUIRE_DATASET("virtual-gallery");
  EXPECT_EQ(Recall("virtual-gallery", 0.25, 2.0, true), 1.0);
  EXPECT_EQ(Recall("virtual-gallery", 0.25, 2.0, false), 1.0);
}

TEST(Localize, StrechaEntryAtLeast80Percent) {
  REQUIRE_DATASET("strecha-entry-P10");
  EXPECT_GE(Recall("strecha-entry-P10", 0.25, 2.0, true), 0.8);
}

TEST(Localize, StrechaCastleAtLeast80Percent) {
  REQUIRE_DATASET("strecha-castle-P19");
  EXPECT_GE(Recall("strecha-castle-P19", 0.25, 2.0, true), 0.8);
}

TEST(Localize, FoxWithinTwoDegreesAndOneFiftiethOfTheSpread) {
  REQUIRE_DATASET("fox");
  // Fox's scale is arbitrary: the position bar is 1/50 of the mapping cameras' spread.
  ImageDataset mapping;
  ASSERT_TRUE(ReadKapture(DatasetDir("fox") + "/mapping", true, &mapping).ok());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const PosedImage& im : mapping.images) {
    lo = lo.cwiseMin(im.pose.Centre());
    hi = hi.cwiseMax(im.pose.Centre());
  }
  const double spread = (hi - lo).norm();
  std::printf("fox camera-position spread %.3f units, bar %.4f\n", spread, spread / 50);
  EXPECT_GE(Recall("fox", spread / 50, 2.0, false), 0.8);
}

// The two Strecha scenes are one castle (entry-P10 is its entrance) scanned in
// one world frame: their queries localise in each other's maps at the right
// pose (measured: entry queries in the castle map, 5/5 within 0.25 m). For that
// pair, every answer must be correct in the shared frame; for every other pair,
// every answer must be NOT_LOCALISED.
bool SameScene(const std::string& a, const std::string& b) {
  return a.rfind("strecha-", 0) == 0 && b.rfind("strecha-", 0) == 0;
}

TEST(Localize, QueriesOfAnotherDatasetAreNotLocalised) {
  for (const char* m : kDatasets) REQUIRE_DATASET(m);
  size_t total = 0, wrong = 0, same_scene = 0, same_scene_localised = 0;
  for (const char* m : kDatasets) {
    MapHandle map(MapPath(m));
    vloc_localizer* loc = nullptr;
    ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
    for (const char* d : kDatasets) {
      if (std::strcmp(m, d) == 0) continue;
      const Queries q = LoadQueries(d);
      for (size_t i = 0; i < q.images.size(); ++i) {
        const Outcome o = LocalizeOne(loc, q, i, false);
        ASSERT_TRUE(o.status == VLOC_OK || o.status == VLOC_NOT_LOCALISED);
        if (SameScene(m, d)) {
          ++same_scene;
          if (o.status != VLOC_OK) continue;
          ++same_scene_localised;
          const Pose est = PoseOf(o.result);
          EXPECT_LT(PositionError(est, q.ds.images[i].pose), 0.5) << d << " in " << m;
          EXPECT_LT(RotationErrorDeg(est, q.ds.images[i].pose), 5.0) << d << " in " << m;
          continue;
        }
        ++total;
        if (o.status != VLOC_NOT_LOCALISED) {
          ++wrong;
          ADD_FAILURE() << d << " query " << q.ds.images[i].name << " localised in the map of " << m
                        << " with " << o.result.num_inliers << " inliers";
        }
        EXPECT_EQ(o.result.confidence, 0.0);  // a hint is allowed, a pose is not
        if (o.status == VLOC_NOT_LOCALISED) EXPECT_NE(o.result.refusal, VLOC_REFUSAL_NONE) << d;
      }
    }
    vloc_localizer_destroy(loc);
  }
  std::printf("cross-dataset queries: %zu, wrongly localised: %zu; same-scene Strecha pairs: "
              "%zu queries, %zu localised (all checked against the shared frame)\n",
              total, wrong, same_scene, same_scene_localised);
  EXPECT_GT(total, 50u);
}

// A calibrated map keeps every right answer (with a confidence that says so)
// and still refuses every other dataset's queries.
TEST(Confidence, CalibratedMapKeepsRightAnswersAndRefusesForeignQueries) {
  for (const char* m : kDatasets) REQUIRE_DATASET(m);
  const std::string cal = std::string(VLOC_TEST_MAPS_DIR) + "/fox_calibrated_" + std::to_string(::getpid()) + ".vloc";
  ASSERT_EQ(std::system((std::string(VLOC_BIN_DIR) + "/vloc-map calibrate '" + MapPath("fox") +
                         "' --kapture '" + DatasetDir("fox") + "/mapping' --out '" + cal +
                         "' --quiet --threads 2").c_str()), 0);
  MapHandle map(cal);
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  const Queries own = LoadQueries("fox");
  for (size_t i = 0; i < own.images.size(); ++i) {
    const Outcome o = LocalizeOne(loc, own, i, false);
    ASSERT_EQ(o.status, VLOC_OK) << own.ds.images[i].name;
    EXPECT_EQ(o.result.has_calibrated_confidence, 1u);
    EXPECT_GT(o.result.confidence, 0.5);
    EXPECT_LE(o.result.confidence, 1.0);
    const double r = o.result.retrieval_confidence, p = o.result.pose_confidence;
    EXPECT_TRUE(std::fabs(o.result.confidence - r * p) < 1e-9 ||
                std::fabs(o.result.confidence - 0.5 * (r + p)) < 1e-9 ||
                std::fabs(o.result.confidence - p) < 1e-9);
  }
  for (const char* d : {"virtual-gallery", "strecha-entry-P10", "strecha-castle-P19"}) {
    const Queries q = LoadQueries(d);
    for (size_t i = 0; i < q.images.size(); ++i) {
      EXPECT_EQ(LocalizeOne(loc, q, i, false).status, VLOC_NOT_LOCALISED) << d << " " << i;
    }
  }
  vloc_localizer_destroy(loc);
  std::remove(cal.c_str());
}

// Calibration's distant view (mapping/calibrate.h): each held-out image once
// more with the mapping cameras near it hidden, so its right poses rest on
// less of the map than the held-out view's, and its label follows its error.
TEST(Confidence, CalibrationsDistantViewHidesTheNearbyCameras) {
  REQUIRE_DATASET("fox");
  TestMapView opened;
  ASSERT_NO_FATAL_FAILURE(OpenTestMapView("fox", &opened));
  const MapView& map = opened.view;
  ImageDataset mapping;
  ASSERT_TRUE(ReadKapture(DatasetDir("fox") + "/mapping", true, &mapping).ok());
  CalibrationOptions opt;
  opt.max_holdout = 16;
  opt.threads = 2;
  opt.quiet = true;
  vloc_localizer_options_default(&opt.localizer);
  ConfidenceModel model;
  CalibrationReport rep;
  opt.distant_separation_spacings = 0;
  Status st = Calibrate(map, mapping, opt, &model, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  for (const CalibrationSample& c : rep.samples) EXPECT_NE(c.kind, "distant");
  opt.distant_separation_spacings = 3;
  st = Calibrate(map, mapping, opt, &model, &rep);
  ASSERT_TRUE(st.ok()) << st.message;
  std::vector<double> held, distant;
  size_t n_distant = 0;
  for (const CalibrationSample& c : rep.samples) {
    if (c.kind != "distant" && c.kind != "held-out") continue;
    n_distant += c.kind == "distant";
    if (!c.have_pose) continue;
    if (c.pose_label) EXPECT_LE(c.error_m, opt.pose_threshold_m) << c.image;
    if (c.pose_label) (c.kind == "distant" ? distant : held).push_back(c.pose.log_inliers);
  }
  EXPECT_EQ(n_distant, size_t(opt.max_holdout));
  ASSERT_FALSE(distant.empty());
  ASSERT_FALSE(held.empty());
  EXPECT_LT(Median(distant), Median(held));
  std::printf("fox, 16 held out: right held-out poses %zu (median log(1+inliers) %.2f), right "
              "distant poses %zu (%.2f)\n",
              held.size(), Median(held), distant.size(), Median(distant));
  // Options it cannot use are refused, not run.
  opt.distant_separation_spacings = std::nan("");
  EXPECT_EQ(Calibrate(map, mapping, opt, &model, &rep).code, StatusCode::kInvalidArgument);
  opt.distant_separation_spacings = 3;
  opt.distant_separation_deg = 0;
  EXPECT_EQ(Calibrate(map, mapping, opt, &model, &rep).code, StatusCode::kInvalidArgument);
}

TEST(Localize, FourThreadsGiveTheSameResultsAsOne) {
  REQUIRE_DATASET("virtual-gallery");
  REQUIRE_DATASET("strecha-entry-P10");
  MapHandle vg(MapPath("virtual-gallery"));
  const Queries q = LoadQueries("virtual-gallery");
  const size_t n = q.images.size();
  std::vector<Outcome> single(n);
  {
    vloc_localizer* loc = nullptr;
    ASSERT_EQ(vloc_localizer_create(vg.map, nullptr, &loc, nullptr, 0), VLOC_OK);
    for (size_t i = 0; i < n; ++i) single[i] = LocalizeOne(loc, q, i, true);
    vloc_localizer_destroy(loc);
  }
  // 4 threads, each with its own localizer on the one shared map, each
  // localising every query twice in a different order.
  std::vector<std::vector<Outcome>> multi(4, std::vector<Outcome>(2 * n));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t]() {
      vloc_localizer* loc = nullptr;
      if (vloc_localizer_create(vg.map, nullptr, &loc, nullptr, 0) != VLOC_OK) return;
      for (size_t k = 0; k < 2 * n; ++k) {
        const size_t i = (k + size_t(t)) % n;
        multi[t][k] = LocalizeOne(loc, q, i, true);
      }
      vloc_localizer_destroy(loc);
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < 4; ++t) {
    for (size_t k = 0; k < 2 * n; ++k) {
      const size_t i = (k + size_t(t)) % n;
      const vloc_result& a = single[i].result;
      const vloc_result& b = multi[t][k].result;
      ASSERT_EQ(single[i].status, multi[t][k].status);
      EXPECT_EQ(a.qw, b.qw); EXPECT_EQ(a.qx, b.qx); EXPECT_EQ(a.qy, b.qy); EXPECT_EQ(a.qz, b.qz);
      EXPECT_EQ(a.tx, b.tx); EXPECT_EQ(a.ty, b.ty); EXPECT_EQ(a.tz, b.tz);
      EXPECT_EQ(a.num_inliers, b.num_inliers);
      EXPECT_EQ(a.db_image_index, b.db_image_index);
    }
  }
}

// vloc_localizer_create warms the query path up (Localizer::WarmUp: a
// synthetic query, USAC, a keypoint block); the results must not depend on it.
TEST(Localize, WarmUpChangesNoResult) {
  for (const char* d : {"virtual-gallery", "strecha-entry-P10"}) {
    if (!Exists(DatasetDir(d))) GTEST_SKIP() << DatasetDir(d) << " is absent";
    TestMapView opened;
    ASSERT_NO_FATAL_FAILURE(OpenTestMapView(d, &opened));
    const MapView& view = opened.view;
    const Queries q = LoadQueries(d);
    Localizer cold(&view, LocalizerOptions());
    Localizer warm(&view, LocalizerOptions());
    warm.WarmUp();
    for (size_t i = 0; i < q.images.size(); ++i) {
      const QueryInput in(q, i);
      vloc_result a = NewResult(), b = NewResult();
      std::string error;
      ASSERT_EQ(capi::Localize(cold, in.img, in.cam, in.gravity(), &a, &error),
                capi::Localize(warm, in.img, in.cam, in.gravity(), &b, &error));
      ASSERT_EQ(a.status, b.status) << d << " query " << i;
      EXPECT_EQ(a.qw, b.qw); EXPECT_EQ(a.qx, b.qx); EXPECT_EQ(a.qy, b.qy); EXPECT_EQ(a.qz, b.qz);
      EXPECT_EQ(a.tx, b.tx); EXPECT_EQ(a.ty, b.ty); EXPECT_EQ(a.tz, b.tz);
      EXPECT_EQ(a.num_features, b.num_features);
      EXPECT_EQ(a.num_inliers, b.num_inliers);
      EXPECT_EQ(a.ransac_iterations, b.ransac_iterations);
      EXPECT_EQ(a.db_image_index, b.db_image_index);
      EXPECT_EQ(a.confidence, b.confidence);
    }
  }
}

// The second look at a weakly supported pose (localize/rematch.h) on the
// castle, whose hardest queries verify with fewer than 100 inliers: it runs on
// those, never loses inliers, keeps every right pose right, and is skipped
// under a confidence model calibrated without it (feature set 2), which then
// answers exactly as a localizer with it turned off.
TEST(Localize, SecondLookRunsOnWeakPosesOnlyUnderAModelCalibratedWithIt) {
  const char* d = "strecha-castle-P19";
  REQUIRE_DATASET(d);
  TestMapView opened;
  ASSERT_NO_FATAL_FAILURE(OpenTestMapView(d, &opened));
  const MapView& view = opened.view;
  ASSERT_EQ(view.confidence_model().feature_set, kConfidenceFeatureSet);
  const Queries q = LoadQueries(d);
  LocalizerOptions off_options;
  off_options.rematch_below_inliers = 0;
  Localizer on(&view, LocalizerOptions()), off(&view, off_options), old(&view, LocalizerOptions());
  ConfidenceModel before = view.confidence_model();
  before.feature_set = 2;
  old.SetConfidenceModel(before);
  size_t ran = 0;
  for (size_t i = 0; i < q.images.size(); ++i) {
    const QueryInput in(q, i);
    vloc_result a = NewResult(), b = NewResult(), c = NewResult();
    LocalizeDetails da, db, dc;
    std::string error;
    for (auto [loc, r, det] : {std::tuple{&on, &a, &da}, {&off, &b, &db}, {&old, &c, &dc}}) {
      const vloc_status st = capi::Localize(*loc, in.img, in.cam, in.gravity(), r, &error, det);
      ASSERT_TRUE(st == VLOC_OK || st == VLOC_NOT_LOCALISED) << i << ": " << error;
    }
    const Pose& truth = q.ds.images[i].pose;
    EXPECT_FALSE(db.rematch.ran);
    EXPECT_FALSE(dc.rematch.ran);
    EXPECT_EQ(b.status, c.status) << i;
    EXPECT_EQ(db.pose.t, dc.pose.t) << i;
    EXPECT_EQ(db.pose.R, dc.pose.R) << i;
    if (!db.have_pose) continue;
    ASSERT_TRUE(da.have_pose) << i;
    if (!da.rematch.ran) continue;
    ++ran;
    EXPECT_LT(da.rematch.inliers_before, LocalizerOptions().rematch_below_inliers) << i;
    EXPECT_GE(da.rematch.inliers_after, da.rematch.inliers_before) << i;
    EXPECT_GT(da.rematch.guided_matches, 0u) << i;
    if (PositionError(db.pose, truth) <= 0.25 && RotationErrorDeg(db.pose, truth) <= 2.0) {
      EXPECT_LE(PositionError(da.pose, truth), 0.25) << i;
      EXPECT_LE(RotationErrorDeg(da.pose, truth), 2.0) << i;
    }
  }
  EXPECT_GE(ran, 1u);
}

// A query without a pose says why (vloc_result.refusal): each reason made to
// happen on a calibrated map, through the C API's result.
TEST(Localize, ARefusalSaysWhy) {
  const char* d = "strecha-castle-P19";
  REQUIRE_DATASET(d);
  TestMapView opened;
  ASSERT_NO_FATAL_FAILURE(OpenTestMapView(d, &opened));
  const MapView& view = opened.view;
  ASSERT_FALSE(view.confidence_model().empty());
  const Queries q = LoadQueries(d);
  LocalizerOptions strict;
  strict.min_inliers = 100000;  // no pose has that many
  Localizer normal(&view, LocalizerOptions()), few(&view, strict), doubtful(&view, LocalizerOptions());
  ConfidenceModel unreachable = view.confidence_model();
  unreachable.threshold = 1.5;  // no confidence reaches it
  doubtful.SetConfidenceModel(unreachable);
  size_t localised = 0, few_inliers = 0;
  for (size_t i = 0; i < q.images.size(); ++i) {
    const QueryInput in(q, i);
    const vloc_image& img = in.img;
    const vloc_camera& cam = in.cam;
    const vloc_gravity* gp = in.gravity();
    vloc_result a = NewResult(), b = NewResult(), c = NewResult();
    std::string error;
    ASSERT_NE(capi::Localize(normal, img, cam, gp, &a, &error, nullptr), VLOC_ERROR_INTERNAL);
    if (a.status == VLOC_OK) {
      ++localised;
      EXPECT_EQ(a.refusal, VLOC_REFUSAL_NONE) << i;
      EXPECT_EQ(capi::Localize(doubtful, img, cam, gp, &c, &error, nullptr), VLOC_NOT_LOCALISED);
      EXPECT_EQ(c.refusal, VLOC_REFUSAL_LOW_CONFIDENCE) << i;
      EXPECT_STREQ(vloc_refusal_str(c.refusal), "low confidence");
    } else {
      EXPECT_NE(a.refusal, VLOC_REFUSAL_NONE) << i;
    }
    EXPECT_EQ(capi::Localize(few, img, cam, gp, &b, &error, nullptr), VLOC_NOT_LOCALISED);
    // A pose was found but fell short, or (on a weak query) none was.
    EXPECT_TRUE(b.refusal == VLOC_REFUSAL_FEW_INLIERS || b.refusal == VLOC_REFUSAL_NO_POSE) << i;
    few_inliers += b.refusal == VLOC_REFUSAL_FEW_INLIERS;
  }
  EXPECT_GE(localised, q.images.size() - 1);
  EXPECT_GE(few_inliers, localised);
  // A blank frame: nothing to match.
  const cv::Mat blank(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  const vloc_image img = ImageOf(blank);
  const vloc_camera cam = CameraOf(q.ds.images[0]);
  vloc_result r = NewResult();
  std::string error;
  EXPECT_EQ(capi::Localize(normal, img, cam, nullptr, &r, &error, nullptr), VLOC_NOT_LOCALISED);
  EXPECT_EQ(r.refusal, VLOC_REFUSAL_NO_POSE);
  EXPECT_STREQ(vloc_refusal_str(VLOC_REFUSAL_AMBIGUOUS_PLACE), "ambiguous place");
  EXPECT_STREQ(vloc_refusal_str(99), "unknown refusal");
}

TEST(Localize, EveryPixelFormatAndStrideGivesThePose) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  const Queries q = LoadQueries("virtual-gallery");
  const cv::Mat& bgr = q.images[0];
  const Pose truth = q.ds.images[0].pose;
  const vloc_camera cam = CameraOf(q.ds.images[0]);
  const int W = bgr.cols, H = bgr.rows, pad = 24;
  cv::Mat gray, rgb, rgba, yuv_i420;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
  cv::cvtColor(bgr, yuv_i420, cv::COLOR_BGR2YUV_I420);
  // NV12 from I420: Y plane, then interleaved U,V; YUYV from Y and subsampled U,V.
  const uint8_t* Y = yuv_i420.data;
  const uint8_t* U = Y + W * H;
  const uint8_t* V = U + (W / 2) * (H / 2);
  struct Case {
    vloc_pixel_format fmt;
    std::vector<uint8_t> bytes;
    uint32_t stride;
  };
  std::vector<Case> cases;
  auto padded = [&](const cv::Mat& m, vloc_pixel_format f) {
    const size_t row = size_t(m.cols) * m.elemSize();
    Case c{f, std::vector<uint8_t>((row + pad) * size_t(m.rows), 0xAB), uint32_t(row + pad)};
    for (int r = 0; r < m.rows; ++r) std::memcpy(&c.bytes[size_t(r) * c.stride], m.ptr(r), row);
    return c;
  };
  cases.push_back(padded(gray, VLOC_PIXEL_GRAY8));
  cases.push_back(padded(rgb, VLOC_PIXEL_RGB8));
  cases.push_back(padded(bgr, VLOC_PIXEL_BGR8));
  cases.push_back(padded(rgba, VLOC_PIXEL_RGBA8));
  {
    Case c{VLOC_PIXEL_NV12, std::vector<uint8_t>(size_t(W + pad) * H * 3 / 2, 0), uint32_t(W + pad)};
    for (int r = 0; r < H; ++r) std::memcpy(&c.bytes[size_t(r) * c.stride], Y + size_t(r) * W, W);
    for (int r = 0; r < H / 2; ++r) {
      uint8_t* uv = &c.bytes[size_t(H) * c.stride + size_t(r) * c.stride];
      for (int x = 0; x < W / 2; ++x) {
        uv[2 * x] = U[r * (W / 2) + x];
        uv[2 * x + 1] = V[r * (W / 2) + x];
      }
    }
    cases.push_back(std::move(c));
  }
  {
    Case c{VLOC_PIXEL_YUYV, std::vector<uint8_t>(size_t(2 * W + pad) * H, 0), uint32_t(2 * W + pad)};
    for (int r = 0; r < H; ++r) {
      uint8_t* row = &c.bytes[size_t(r) * c.stride];
      for (int x = 0; x < W; x += 2) {
        row[2 * x] = Y[r * W + x];
        row[2 * x + 1] = U[(r / 2) * (W / 2) + x / 2];
        row[2 * x + 2] = Y[r * W + x + 1];
        row[2 * x + 3] = V[(r / 2) * (W / 2) + x / 2];
      }
    }
    cases.push_back(std::move(c));
  }
  for (const Case& c : cases) {
    vloc_image img{};
    img.struct_size = sizeof(img);
    img.format = c.fmt;
    img.width = uint32_t(W);
    img.height = uint32_t(H);
    img.stride = c.stride;
    img.data = c.bytes.data();
    vloc_result r = NewResult();
    ASSERT_EQ(vloc_localize(loc, &img, &cam, nullptr, &r), VLOC_OK)
        << "format " << c.fmt << ": " << vloc_localizer_last_error(loc);
    const Pose est = PoseOf(r);
    EXPECT_LT(PositionError(est, truth), 0.25) << "format " << c.fmt;
    EXPECT_LT(RotationErrorDeg(est, truth), 2.0) << "format " << c.fmt;
  }
  vloc_localizer_destroy(loc);
}

// ------------------------------------------------------- the prior path

vloc_pose_prior PriorAt(const Pose& p, double position_sigma, double rotation_sigma_deg) {
  const Eigen::Quaterniond q = p.Quaternion();
  vloc_pose_prior prior{};
  prior.struct_size = sizeof(prior);
  prior.qw = q.w();
  prior.qx = q.x();
  prior.qy = q.y();
  prior.qz = q.z();
  prior.tx = p.t.x();
  prior.ty = p.t.y();
  prior.tz = p.t.z();
  prior.position_sigma = position_sigma;
  prior.rotation_sigma_deg = rotation_sigma_deg;
  return prior;
}

// `truth` moved by `offset` (world, map units) and turned by `deg` about the
// camera's y axis.
Pose Perturbed(const Pose& truth, const Eigen::Vector3d& offset, double deg) {
  Pose p;
  p.R = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() * truth.R;
  p.t = -p.R * (truth.Centre() + offset);
  return p;
}

// The spread of the mapping cameras (bounding-box diagonal), the unit of the
// perturbations: fox's scale is arbitrary.
double CameraSpread(const std::string& d) {
  ImageDataset mapping;
  EXPECT_TRUE(ReadKapture(DatasetDir(d) + "/mapping", true, &mapping).ok());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const PosedImage& im : mapping.images) {
    lo = lo.cwiseMin(im.pose.Centre());
    hi = hi.cwiseMax(im.pose.Centre());
  }
  return (hi - lo).norm();
}

class PriorPath : public ::testing::TestWithParam<const char*> {};

// A prior near the truth (2% of the camera spread and 2 degrees off, sigmas a
// little larger) is used: no global retrieval, and the pose as good as the
// cold query's. A prior far off (the spread itself away) is not: the
// localizer falls back to global retrieval by itself and still finds the pose.
TEST_P(PriorPath, NearPriorIsUsedAndFarPriorFallsBackToGlobal) {
  const std::string d = GetParam();
  REQUIRE_DATASET(d);
  MapHandle map(MapPath(d));
  ASSERT_NE(map.map, nullptr);
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  const Queries q = LoadQueries(d);
  const double spread = CameraSpread(d);
  const double bar_m = d == "fox" ? spread / 50 : 0.25;  // as the cold tests' bars
  std::vector<double> cold_ms, prior_ms;
  size_t cold_good = 0, prior_good = 0, on_prior = 0, fell_back = 0, far_good = 0;
  for (size_t i = 0; i < q.images.size(); ++i) {
    const PosedImage& im = q.ds.images[i];
    const QueryInput in(q, i);
    const vloc_image& img = in.img;
    const vloc_camera& cam = in.cam;
    const vloc_gravity* gp = in.gravity();
    vloc_result cold = NewResult();
    ASSERT_LE(vloc_localize(loc, &img, &cam, gp, &cold), VLOC_NOT_LOCALISED);
    EXPECT_EQ(cold.path, uint32_t(VLOC_PATH_GLOBAL));
    const auto good = [&](const vloc_result& r) {
      return r.status == VLOC_OK && PositionError(PoseOf(r), im.pose) <= bar_m &&
             RotationErrorDeg(PoseOf(r), im.pose) <= 2.0;
    };
    cold_good += good(cold);
    cold_ms.push_back(cold.times.total_ms);

    const Pose near = Perturbed(im.pose, spread * 0.02 * Eigen::Vector3d(0.6, 0.0, 0.8), 2.0);
    const vloc_pose_prior prior = PriorAt(near, spread * 0.03, 3.0);
    vloc_result r = NewResult();
    ASSERT_LE(vloc_localize_with_prior(loc, &img, &cam, gp, &prior, &r), VLOC_NOT_LOCALISED)
        << vloc_localizer_last_error(loc);
    on_prior += r.path == VLOC_PATH_PRIOR;
    prior_good += good(r);
    prior_ms.push_back(r.times.total_ms);
    std::printf("  %s: cold %s %.4f m %.2f deg %u inliers %.1f ms | prior path %u %s %.4f m %.2f "
                "deg %u inliers %.1f ms\n",
                im.name.c_str(), vloc_status_str(cold.status), PositionError(PoseOf(cold), im.pose),
                RotationErrorDeg(PoseOf(cold), im.pose), cold.num_inliers, cold.times.total_ms,
                r.path, vloc_status_str(r.status), PositionError(PoseOf(r), im.pose),
                RotationErrorDeg(PoseOf(r), im.pose), r.num_inliers, r.times.total_ms);

    const Pose far = Perturbed(im.pose, spread * Eigen::Vector3d(0.0, 0.0, 1.0), 90.0);
    const vloc_pose_prior wrong = PriorAt(far, spread * 0.03, 3.0);
    vloc_result f = NewResult();
    ASSERT_LE(vloc_localize_with_prior(loc, &img, &cam, gp, &wrong, &f), VLOC_NOT_LOCALISED);
    EXPECT_EQ(f.path, uint32_t(VLOC_PATH_PRIOR_THEN_GLOBAL)) << im.name;
    fell_back += f.path == VLOC_PATH_PRIOR_THEN_GLOBAL;
    far_good += good(f);
  }
  const size_t n = q.images.size();
  std::printf("%s: cold %zu/%zu good, median %.1f ms; near prior: %zu/%zu on the prior path, %zu "
              "good, median %.1f ms (%.2fx the cold query); far prior: %zu fell back, %zu good\n",
              d.c_str(), cold_good, n, Median(cold_ms), on_prior, n, prior_good, Median(prior_ms),
              Median(prior_ms) / Median(cold_ms), fell_back, far_good);
  EXPECT_GE(on_prior, n - n / 5);        // at least 80% answered on the prior path
  EXPECT_GE(prior_good, cold_good - n / 5);
  EXPECT_EQ(fell_back, n);
  EXPECT_EQ(far_good, cold_good);
  vloc_localizer_destroy(loc);
}

INSTANTIATE_TEST_SUITE_P(Datasets, PriorPath, ::testing::ValuesIn(kDatasets),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

// A prior that is not one gets an error status and a message, and the
// localizer stays usable.
TEST(PriorPath, BadPriorGetsInvalidArgument) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  const Queries q = LoadQueries("virtual-gallery");
  const vloc_image img = ImageOf(q.images[0]);
  const vloc_camera cam = CameraOf(q.ds.images[0]);
  const vloc_pose_prior good = PriorAt(q.ds.images[0].pose, 0.1, 2.0);
  struct Case {
    const char* what;
    vloc_pose_prior prior;
    const char* message;
  };
  std::vector<Case> cases;
  cases.push_back({"NaN translation", good, "finite"});
  cases.back().prior.tx = std::nan("");
  cases.push_back({"infinite quaternion", good, "finite"});
  cases.back().prior.qy = INFINITY;
  cases.push_back({"quaternion of norm 2", good, "unit length"});
  cases.back().prior.qw *= 2;
  cases.back().prior.qx *= 2;
  cases.back().prior.qy *= 2;
  cases.back().prior.qz *= 2;
  cases.push_back({"zero quaternion", good, "unit length"});
  cases.back().prior.qw = cases.back().prior.qx = cases.back().prior.qy = cases.back().prior.qz = 0;
  cases.push_back({"negative position sigma", good, ">= 0"});
  cases.back().prior.position_sigma = -0.1;
  cases.push_back({"NaN rotation sigma", good, ">= 0"});
  cases.back().prior.rotation_sigma_deg = std::nan("");
  cases.push_back({"struct_size 0", good, "struct_size"});
  cases.back().prior.struct_size = 0;
  for (const Case& c : cases) {
    vloc_result r = NewResult();
    EXPECT_EQ(vloc_localize_with_prior(loc, &img, &cam, nullptr, &c.prior, &r),
              VLOC_ERROR_INVALID_ARGUMENT)
        << c.what;
    EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find(c.message), std::string::npos)
        << c.what << ": " << vloc_localizer_last_error(loc);
    EXPECT_EQ(r.path, uint32_t(VLOC_PATH_NONE)) << c.what;
  }
  vloc_result r = NewResult();
  EXPECT_EQ(vloc_localize_with_prior(loc, &img, &cam, nullptr, &good, &r), VLOC_OK);
  EXPECT_EQ(r.path, uint32_t(VLOC_PATH_PRIOR));
  vloc_localizer_destroy(loc);
}

// ------------------------------------------------------------ the tracker

struct TrackerHandle {
  vloc_tracker* tracker = nullptr;
  TrackerHandle(const vloc_map* map, const vloc_tracker_options* options = nullptr) {
    char msg[512];
    EXPECT_EQ(vloc_tracker_create(map, nullptr, options, &tracker, msg, sizeof(msg)), VLOC_OK)
        << msg;
  }
  ~TrackerHandle() { vloc_tracker_destroy(tracker); }
};

Pose PoseOf(const vloc_track_result& r) {
  return Pose::FromQuaternion(r.qw, r.qx, r.qy, r.qz, Eigen::Vector3d(r.tx, r.ty, r.tz));
}

// A camera held still: the first frame is relocalised (global), the next ones
// tracked on the prior path, each within (0.25 m, 2 deg). Then the camera
// "jumps" to another query's view: that frame is not reported as tracking,
// and the track recovers at the new place within 3 frames.
TEST(Tracker, StillCameraIsTrackedAndAJumpIsRecovered) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  TrackerHandle t(map.map);
  ASSERT_NE(t.tracker, nullptr);
  const Queries q = LoadQueries("virtual-gallery");
  ASSERT_GE(q.images.size(), 2u);
  // The two queries farthest apart.
  size_t a = 0, b = 1;
  for (size_t i = 0; i < q.images.size(); ++i)
    for (size_t j = 0; j < q.images.size(); ++j)
      if (PositionError(q.ds.images[i].pose, q.ds.images[j].pose) >
          PositionError(q.ds.images[a].pose, q.ds.images[b].pose)) {
        a = i;
        b = j;
      }
  ASSERT_GT(PositionError(q.ds.images[a].pose, q.ds.images[b].pose), 0.5);
  double ts = 100.0;
  const auto push = [&](size_t i, vloc_track_result* r) {
    const vloc_image img = ImageOf(q.images[i]);
    const vloc_camera cam = CameraOf(q.ds.images[i]);
    *r = vloc_track_result{};
    r->struct_size = sizeof(*r);
    ts += 1.0 / 30;
    return vloc_tracker_push(t.tracker, ts, &img, &cam, nullptr, nullptr, r, nullptr);
  };
  vloc_track_result r;
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(push(a, &r), VLOC_OK) << vloc_tracker_last_error(t.tracker);
    EXPECT_EQ(r.state, uint32_t(k == 0 ? VLOC_TRACK_RELOCALISED : VLOC_TRACK_TRACKING)) << k;
    EXPECT_EQ(r.path, uint32_t(k == 0 ? VLOC_PATH_GLOBAL : VLOC_PATH_PRIOR)) << k;
    EXPECT_LE(PositionError(PoseOf(r), q.ds.images[a].pose), 0.25) << k;
    EXPECT_LE(RotationErrorDeg(PoseOf(r), q.ds.images[a].pose), 2.0) << k;
    EXPECT_GT(r.confidence, 0.5);
  }
  int recovered_after = -1;
  for (int k = 0; k < 4 && recovered_after < 0; ++k) {
    ASSERT_EQ(push(b, &r), VLOC_OK);
    if (r.state != VLOC_TRACK_LOST) {
      // Never "tracking" on the old place's pose.
      EXPECT_LE(PositionError(PoseOf(r), q.ds.images[b].pose), 0.25) << k << " state " << r.state;
    }
    if (r.state == VLOC_TRACK_TRACKING || r.state == VLOC_TRACK_RELOCALISED) {
      if (PositionError(PoseOf(r), q.ds.images[b].pose) <= 0.25) recovered_after = k;
    }
  }
  EXPECT_GE(recovered_after, 0);
  EXPECT_LE(recovered_after, 3);
  std::printf("jump of %.2f m recovered after %d frame(s)\n",
              PositionError(q.ds.images[a].pose, q.ds.images[b].pose), recovered_after);
}

// Trackers on one map, one per thread, give what each gives alone.
TEST(Tracker, TrackersOnOneMapInThreadsAgreeWithSerial) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  const Queries q = LoadQueries("virtual-gallery");
  const size_t n = std::min<size_t>(q.images.size(), 4);
  const auto run = [&](size_t i, std::vector<vloc_track_result>* out) {
    TrackerHandle t(map.map);
    const vloc_image img = ImageOf(q.images[i]);
    const vloc_camera cam = CameraOf(q.ds.images[i]);
    for (int k = 0; k < 4; ++k) {
      vloc_track_result r{};
      r.struct_size = sizeof(r);
      ASSERT_EQ(vloc_tracker_push(t.tracker, k / 30.0, &img, &cam, nullptr, nullptr, &r, nullptr),
                VLOC_OK);
      out->push_back(r);
    }
  };
  std::vector<std::vector<vloc_track_result>> serial(n), threaded(n);
  for (size_t i = 0; i < n; ++i) run(i, &serial[i]);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < n; ++i) threads.emplace_back(run, i, &threaded[i]);
  for (std::thread& th : threads) th.join();
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(serial[i].size(), threaded[i].size());
    for (size_t k = 0; k < serial[i].size(); ++k) {
      EXPECT_EQ(serial[i][k].state, threaded[i][k].state) << i << " " << k;
      EXPECT_EQ(serial[i][k].tx, threaded[i][k].tx) << i << " " << k;
      EXPECT_EQ(serial[i][k].qw, threaded[i][k].qw) << i << " " << k;
    }
    EXPECT_EQ(serial[i].back().state, uint32_t(VLOC_TRACK_TRACKING));
  }
}

// Bad input gets a status and a message, and leaves the track as it was.
TEST(Tracker, BadInputGetsAStatusAndAMessage) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  vloc_tracker_options o{};
  vloc_tracker_options_default(&o);
  EXPECT_EQ(o.struct_size, sizeof(o));
  EXPECT_GT(o.relocalise_interval_s, 0);
  {
    vloc_tracker_options bad = o;
    bad.gate_sigmas = -1;
    vloc_tracker* tr = nullptr;
    char msg[256];
    EXPECT_EQ(vloc_tracker_create(map.map, nullptr, &bad, &tr, msg, sizeof(msg)),
              VLOC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(tr, nullptr);
    EXPECT_NE(std::string(msg).find("gate_sigmas"), std::string::npos) << msg;
    bad = o;
    bad.acceleration_sigma = std::nan("");
    EXPECT_EQ(vloc_tracker_create(map.map, nullptr, &bad, &tr, msg, sizeof(msg)),
              VLOC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(vloc_tracker_create(nullptr, nullptr, nullptr, &tr, msg, sizeof(msg)),
              VLOC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(vloc_tracker_create(map.map, nullptr, nullptr, nullptr, msg, sizeof(msg)),
              VLOC_ERROR_INVALID_ARGUMENT);
  }
  TrackerHandle t(map.map, &o);
  const Queries q = LoadQueries("virtual-gallery");
  const vloc_image img = ImageOf(q.images[0]);
  const vloc_camera cam = CameraOf(q.ds.images[0]);
  vloc_track_result r{};
  r.struct_size = sizeof(r);
  ASSERT_EQ(vloc_tracker_push(t.tracker, 1.0, &img, &cam, nullptr, nullptr, &r, nullptr), VLOC_OK);
  ASSERT_EQ(r.state, uint32_t(VLOC_TRACK_RELOCALISED));
  const auto expect_error = [&](double ts, const vloc_image* im, const vloc_camera* c,
                                const vloc_motion* m, vloc_track_result* res, const char* what,
                                const char* message) {
    EXPECT_EQ(vloc_tracker_push(t.tracker, ts, im, c, nullptr, m, res, nullptr),
              VLOC_ERROR_INVALID_ARGUMENT)
        << what;
    EXPECT_NE(std::string(vloc_tracker_last_error(t.tracker)).find(message), std::string::npos)
        << what << ": " << vloc_tracker_last_error(t.tracker);
  };
  expect_error(1.0, &img, &cam, nullptr, &r, "the same timestamp", "increase");
  expect_error(0.5, &img, &cam, nullptr, &r, "an earlier timestamp", "increase");
  expect_error(std::nan(""), &img, &cam, nullptr, &r, "a NaN timestamp", "finite");
  expect_error(2.0, nullptr, &cam, nullptr, &r, "no image", "image is NULL");
  expect_error(2.0, &img, nullptr, nullptr, &r, "no camera", "camera is NULL");
  expect_error(2.0, &img, &cam, nullptr, nullptr, "no result", "result is NULL");
  vloc_motion m{sizeof(vloc_motion), 2.0, 0, 0, 0, 0, 0, 0};
  expect_error(2.0, &img, &cam, &m, &r, "a quaternion of norm 2", "unit length");
  m = {sizeof(vloc_motion), 1.0, 0, 0, 0, std::nan(""), 0, 0};
  expect_error(2.0, &img, &cam, &m, &r, "a NaN translation", "finite");
  vloc_track_result small{};
  small.struct_size = 4;
  expect_error(2.0, &img, &cam, nullptr, &small, "a result struct_size of 4", "struct_size");
  EXPECT_EQ(vloc_tracker_push(nullptr, 2.0, &img, &cam, nullptr, nullptr, &r, nullptr),
            VLOC_ERROR_INVALID_ARGUMENT);
  // The track is as it was: the next good frame is tracked on the prior path.
  m = {sizeof(vloc_motion), 1.0, 0, 0, 0, 0, 0, 0};
  ASSERT_EQ(vloc_tracker_push(t.tracker, 1.0 + 1.0 / 30, &img, &cam, nullptr, &m, &r, nullptr),
            VLOC_OK);
  EXPECT_EQ(r.state, uint32_t(VLOC_TRACK_TRACKING));
  EXPECT_EQ(r.path, uint32_t(VLOC_PATH_PRIOR));
  EXPECT_STREQ(vloc_tracker_last_error(t.tracker), "");
  vloc_tracker_reset(t.tracker);
  vloc_tracker_reset(nullptr);
  vloc_tracker_destroy(nullptr);
  ASSERT_EQ(vloc_tracker_push(t.tracker, 0.1, &img, &cam, nullptr, nullptr, &r, nullptr), VLOC_OK);
  EXPECT_EQ(r.state, uint32_t(VLOC_TRACK_RELOCALISED)) << "reset forgets the track and the time";
}

// What vloc_map_open_with_flags promises about the file under an open map.
// Replacing it by rename (what vloc-map build does) leaves running localizers
// on the old file, and a copied map survives the file being truncated and
// overwritten in place. The forked child shows what the promise is about: a
// mapped map whose file is truncated in place dies of SIGBUS.
TEST(MapFile, ADamagedBlockFailsOnlyTheQueriesThatReadIt) {
  // Open leaves the large sections to first use: a flipped bit in one image's
  // keypoint block is VLOC_ERROR_MAP_CHECKSUM, naming the block, for exactly
  // the queries whose search reaches that image, and every other query gives
  // the intact map's answer to the bit, on the same localizer.
  REQUIRE_DATASET("fox");
  MappedFile file;
  ASSERT_TRUE(file.Open(MapPath("fox"), /*copy=*/true).ok());
  std::vector<uint64_t> intact((file.size() + 7) / 8), damaged((file.size() + 7) / 8);
  std::memcpy(intact.data(), file.data(), file.size());
  const Queries q = LoadQueries("fox");
  const auto run = [&](const std::vector<uint64_t>& bytes, std::vector<Outcome>* out,
                       std::vector<std::string>* errors) {
    vloc_map* map = nullptr;
    char msg[512];
    ASSERT_EQ(vloc_map_open_buffer(bytes.data(), file.size(), &map, msg, sizeof(msg)), VLOC_OK) << msg;
    vloc_localizer* loc = nullptr;
    ASSERT_EQ(vloc_localizer_create(map, nullptr, &loc, msg, sizeof(msg)), VLOC_OK) << msg;
    for (size_t i = 0; i < q.images.size(); ++i) {
      out->push_back(LocalizeOne(loc, q, i, true));
      errors->push_back(vloc_localizer_last_error(loc));
    }
    // The localizer stays usable: the first query again gives the same status.
    EXPECT_EQ(LocalizeOne(loc, q, 0, true).status, (*out)[0].status);
    vloc_localizer_destroy(loc);
    vloc_map_close(map);
  };
  std::vector<Outcome> before, after;
  std::vector<std::string> errors_before, errors_after;
  run(intact, &before, &errors_before);
  ASSERT_EQ(before[0].status, VLOC_OK);
  // The middle byte of the keypoint block of query 0's best database image.
  MapView view;
  ASSERT_TRUE(MapView::Open(reinterpret_cast<const uint8_t*>(intact.data()), file.size(), &view).ok());
  const uint32_t image = before[0].result.db_image_index;
  const fb::ImageRecord* rec = view.root()->images()->Get(image);
  const size_t at = size_t(view.root()->keypoint_blocks()->Data() - reinterpret_cast<const uint8_t*>(intact.data())) +
                    rec->block_begin() + rec->block_size() / 2;
  damaged = intact;
  reinterpret_cast<uint8_t*>(damaged.data())[at] ^= 0x04;
  run(damaged, &after, &errors_after);
  size_t failed = 0, same = 0;
  for (size_t i = 0; i < q.images.size(); ++i) {
    if (after[i].status == VLOC_ERROR_MAP_CHECKSUM) {
      ++failed;
      EXPECT_NE(errors_after[i].find("'keypoint_blocks' block"), std::string::npos) << errors_after[i];
      continue;
    }
    EXPECT_EQ(after[i].status, before[i].status) << q.ds.images[i].name;
    const vloc_result &a = after[i].result, &b = before[i].result;
    EXPECT_TRUE(a.qw == b.qw && a.qx == b.qx && a.qy == b.qy && a.qz == b.qz && a.tx == b.tx &&
                a.ty == b.ty && a.tz == b.tz && a.num_inliers == b.num_inliers &&
                a.db_image_index == b.db_image_index && a.confidence == b.confidence)
        << q.ds.images[i].name << ": a query that did not meet the damaged block changed";
    ++same;
  }
  std::printf("image %u's keypoint block damaged: %zu of %zu queries got VLOC_ERROR_MAP_CHECKSUM "
              "(\"%s\"), %zu gave the intact map's result\n",
              image, failed, q.images.size(), errors_after[0].c_str(), same);
  EXPECT_EQ(after[0].status, VLOC_ERROR_MAP_CHECKSUM);
  EXPECT_GT(same, 0u);
}

TEST(MapFile, ReplacedByRenameOrCopiedTheLocalizerIsUnharmed) {
  REQUIRE_DATASET("virtual-gallery");
  REQUIRE_DATASET("fox");
  const std::string dir = std::string(VLOC_TEST_MAPS_DIR) + "/replace_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p '" + dir + "' && cp '" + MapPath("virtual-gallery") + "' '" +
                         dir + "/live.vloc' && cp '" + MapPath("virtual-gallery") + "' '" + dir +
                         "/copied.vloc'").c_str()),
            0);
  const std::string live = dir + "/live.vloc", copied = dir + "/copied.vloc";
  const Queries q = LoadQueries("virtual-gallery");
  ASSERT_FALSE(q.images.empty());
  const auto first = [&](vloc_map* map) {
    vloc_localizer* loc = nullptr;
    EXPECT_EQ(vloc_localizer_create(map, nullptr, &loc, nullptr, 0), VLOC_OK);
    const Outcome o = LocalizeOne(loc, q, 0, true);
    vloc_localizer_destroy(loc);
    return o;
  };
  vloc_map* mapped = nullptr;
  vloc_map* copy = nullptr;
  char msg[512];
  ASSERT_EQ(vloc_map_open_with_flags(live.c_str(), 0, &mapped, msg, sizeof(msg)), VLOC_OK) << msg;
  ASSERT_EQ(vloc_map_open_with_flags(copied.c_str(), VLOC_MAP_OPEN_COPY, &copy, msg, sizeof(msg)),
            VLOC_OK)
      << msg;
  const Outcome before = first(mapped);
  ASSERT_EQ(before.status, VLOC_OK);
  EXPECT_EQ(first(copy).result.tx, before.result.tx);

  // A different map (fox) renamed over the live file, as vloc-map build does.
  ASSERT_EQ(std::system(("cp '" + MapPath("fox") + "' '" + dir + "/next.vloc' && mv '" + dir +
                         "/next.vloc' '" + live + "'").c_str()),
            0);
  // The copied map's file truncated and filled with garbage in place.
  ASSERT_EQ(std::system(("truncate -s 0 '" + copied + "' && head -c 100000 /dev/urandom > '" +
                         copied + "'").c_str()),
            0);
  const Outcome after_rename = first(mapped), after_truncate = first(copy);
  EXPECT_EQ(after_rename.status, VLOC_OK);
  EXPECT_EQ(after_rename.result.tx, before.result.tx) << "the open map still reads the old file";
  EXPECT_EQ(after_rename.result.ty, before.result.ty);
  EXPECT_EQ(after_truncate.status, VLOC_OK);
  EXPECT_EQ(after_truncate.result.tz, before.result.tz) << "the copy is independent of its file";
  // The next open sees the new file.
  vloc_map* again = nullptr;
  ASSERT_EQ(vloc_map_open(live.c_str(), &again, msg, sizeof(msg)), VLOC_OK) << msg;
  vloc_map_info a{}, b{};
  a.struct_size = b.struct_size = sizeof(a);
  ASSERT_EQ(vloc_map_get_info(again, &a), VLOC_OK);
  ASSERT_EQ(vloc_map_get_info(mapped, &b), VLOC_OK);
  EXPECT_NE(a.num_images, b.num_images) << "the reopened map is fox, the open one the gallery";
  vloc_map_close(again);
  EXPECT_EQ(vloc_map_open_with_flags(live.c_str(), 0x6, &again, msg, sizeof(msg)),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(msg).find("flags"), std::string::npos) << msg;
  EXPECT_EQ(again, nullptr);
  vloc_map_close(copy);

  // What the documentation warns of, in a child: truncating the mapped file in
  // place and then reading the map ends in SIGBUS (not a wrong answer).
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGBUS, SIG_DFL);  // a sanitizer's handler would turn it into an exit code
    const std::string doomed = dir + "/doomed.vloc";
    vloc_map* m = nullptr;
    if (std::system(("cp '" + MapPath("virtual-gallery") + "' '" + doomed + "'").c_str()) != 0 ||
        vloc_map_open(doomed.c_str(), &m, nullptr, 0) != VLOC_OK) {
      _exit(3);
    }
    if (truncate(doomed.c_str(), 0) != 0) _exit(3);
    vloc_localizer* loc = nullptr;
    vloc_localizer_create(m, nullptr, &loc, nullptr, 0);
    _exit(4);
  }
  int wstatus = 0;
  ASSERT_EQ(waitpid(child, &wstatus, 0), child);
  EXPECT_TRUE(WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGBUS)
      << "status " << wstatus << ": if this no longer dies, update vloc.h's warning";
  vloc_map_close(mapped);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(Localize, BadInputGetsAStatusAndAMessage) {
  REQUIRE_DATASET("virtual-gallery");
  MapHandle map(MapPath("virtual-gallery"));
  vloc_localizer* loc = nullptr;
  ASSERT_EQ(vloc_localizer_create(map.map, nullptr, &loc, nullptr, 0), VLOC_OK);
  std::vector<uint8_t> pixels(640 * 480, 128);
  vloc_image img{};
  img.struct_size = sizeof(img);
  img.format = VLOC_PIXEL_GRAY8;
  img.width = 640;
  img.height = 480;
  img.data = pixels.data();
  vloc_camera cam{};
  cam.struct_size = sizeof(cam);
  cam.fx = cam.fy = 500;
  cam.cx = 320;
  cam.cy = 240;
  vloc_result r = NewResult();
  auto expect_invalid = [&](const vloc_image* i, const vloc_camera* c, const vloc_gravity* g,
                            vloc_result* res, const char* needle) {
    EXPECT_EQ(vloc_localize(loc, i, c, g, res), VLOC_ERROR_INVALID_ARGUMENT) << needle;
    EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find(needle), std::string::npos)
        << vloc_localizer_last_error(loc);
  };
  expect_invalid(nullptr, &cam, nullptr, &r, "image");
  expect_invalid(&img, nullptr, nullptr, &r, "camera");
  expect_invalid(&img, &cam, nullptr, nullptr, "result");
  vloc_image bad = img;
  bad.width = 0;
  expect_invalid(&bad, &cam, nullptr, &r, "size");
  bad = img;
  bad.data = nullptr;
  expect_invalid(&bad, &cam, nullptr, &r, "NULL");
  bad = img;
  bad.stride = 100;
  expect_invalid(&bad, &cam, nullptr, &r, "stride");
  bad = img;
  bad.format = vloc_pixel_format(42);
  expect_invalid(&bad, &cam, nullptr, &r, "format");
  vloc_camera badcam = cam;
  badcam.fx = 0;
  expect_invalid(&img, &badcam, nullptr, &r, "intrinsics");
  badcam = cam;
  badcam.cx = NAN;
  expect_invalid(&img, &badcam, nullptr, &r, "intrinsics");
  vloc_gravity g{};
  g.struct_size = sizeof(g);
  g.v[0] = NAN;
  expect_invalid(&img, &cam, &g, &r, "gravity");
  g.v[0] = g.v[1] = g.v[2] = 0;
  expect_invalid(&img, &cam, &g, &r, "gravity");
  vloc_result small{};
  small.struct_size = 8;
  expect_invalid(&img, &cam, nullptr, &small, "struct_size");
  // A blank image is valid input with nothing to find: not localised, no crash.
  EXPECT_EQ(vloc_localize(loc, &img, &cam, nullptr, &r), VLOC_NOT_LOCALISED);
  EXPECT_EQ(r.status, VLOC_NOT_LOCALISED);
  vloc_localizer_destroy(loc);
  // Options and constructor arguments.
  vloc_localizer_options o{};
  vloc_localizer_options_default(&o);
  o.max_image_size = 10;
  EXPECT_EQ(vloc_localizer_create(map.map, &o, &loc, nullptr, 0), VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(loc, nullptr);
  EXPECT_EQ(vloc_localizer_create(nullptr, nullptr, &loc, nullptr, 0), VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(vloc_localizer_create(map.map, nullptr, nullptr, nullptr, 0), VLOC_ERROR_INVALID_ARGUMENT);
  vloc_localizer_destroy(nullptr);
  EXPECT_EQ(vloc_localize(nullptr, &img, &cam, nullptr, &r), VLOC_ERROR_INVALID_ARGUMENT);
}


// ------------------------------------------------------------ several maps

// Issue 13's set: three unrelated scenes, each query's own map among them.
const char* kSetDatasets[] = {"virtual-gallery", "strecha-entry-P10", "fox"};

double PositionErrorOf(const vloc_result& r, const PosedImage& truth) {
  return PositionError(PoseOf(r), truth.pose);
}

// Every query of every dataset of the set, through one localizer on the three
// maps and through a localizer on its own map alone: the same answer (status,
// pose, inliers) from the same map, and never an answer from another map.
TEST(MapSet, EveryQueryLocalisesInItsOwnMapAsWithThatMapAlone) {
  for (const char* d : kSetDatasets) REQUIRE_DATASET(d);
  std::vector<std::unique_ptr<MapHandle>> maps;
  std::vector<const vloc_map*> handles;
  for (const char* d : kSetDatasets) {
    maps.emplace_back(new MapHandle(MapPath(d)));
    ASSERT_NE(maps.back()->map, nullptr);
    handles.push_back(maps.back()->map);
  }
  vloc_localizer* set = nullptr;
  char msg[256];
  ASSERT_EQ(vloc_localizer_create_multi(handles.data(), uint32_t(handles.size()), nullptr, &set,
                                        msg, sizeof(msg)),
            VLOC_OK)
      << msg;
  size_t queries = 0, wrong_map = 0;
  for (uint32_t k = 0; k < handles.size(); ++k) {
    vloc_localizer* alone = nullptr;
    ASSERT_EQ(vloc_localizer_create(handles[k], nullptr, &alone, nullptr, 0), VLOC_OK);
    const Queries q = LoadQueries(kSetDatasets[k]);
    size_t ok_alone = 0, ok_set = 0;
    std::vector<double> err_alone, err_set;
    double set_ms = 0, alone_ms = 0;
    for (size_t i = 0; i < q.images.size(); ++i) {
      const Outcome a = LocalizeOne(alone, q, i, true);
      const Outcome b = LocalizeOne(set, q, i, true);
      ++queries;
      alone_ms += a.result.times.total_ms;
      set_ms += b.result.times.total_ms;
      ASSERT_TRUE(b.status == VLOC_OK || b.status == VLOC_NOT_LOCALISED)
          << vloc_localizer_last_error(set);
      EXPECT_EQ(b.status, a.status) << kSetDatasets[k] << " " << q.ds.images[i].name;
      if (b.status == VLOC_OK && b.result.map_index != k) {
        ++wrong_map;
        ADD_FAILURE() << kSetDatasets[k] << " " << q.ds.images[i].name << " answered by map "
                      << b.result.map_index;
        continue;
      }
      if (a.status == VLOC_OK) {
        ++ok_alone;
        err_alone.push_back(PositionErrorOf(a.result, q.ds.images[i]));
        EXPECT_EQ(a.result.map_index, 0u);
      }
      if (b.status != VLOC_OK) continue;
      ++ok_set;
      err_set.push_back(PositionErrorOf(b.result, q.ds.images[i]));
      // Extracted once for the set, encoded per map: the same features, so the same pose.
      EXPECT_EQ(b.result.num_inliers, a.result.num_inliers);
      EXPECT_NEAR(b.result.qw, a.result.qw, 1e-9);
      EXPECT_NEAR(b.result.tx, a.result.tx, 1e-9);
      EXPECT_NEAR(b.result.ty, a.result.ty, 1e-9);
      EXPECT_NEAR(b.result.tz, a.result.tz, 1e-9);
      EXPECT_EQ(b.result.db_image_index, a.result.db_image_index);
    }
    std::printf("%s: %zu queries; alone %zu localised, median error %.4f; in the set of 3 %zu "
                "localised, all in their own map, median error %.4f; mean time alone %.1f ms, "
                "in the set %.1f ms\n",
                kSetDatasets[k], q.images.size(), ok_alone, Median(err_alone), ok_set,
                Median(err_set), alone_ms / double(q.images.size()),
                set_ms / double(q.images.size()));
    EXPECT_EQ(ok_set, ok_alone);
    EXPECT_GE(ok_set, q.images.size() * 8 / 10);
    vloc_localizer_destroy(alone);
  }
  vloc_localizer_destroy(set);
  std::printf("the set: %zu queries, %zu answered by a wrong map\n", queries, wrong_map);
  EXPECT_EQ(wrong_map, 0u);
}

// The map hint: `only` keeps the search (and the memory it allocates) to one
// map; a wrong hint without `only` is overcome by the other maps; a wrong
// hint with `only` gives NOT_LOCALISED.
TEST(MapSet, AHintKeepsTheSearchToOneMapAndAWrongHintIsOvercome) {
  for (const char* d : kSetDatasets) REQUIRE_DATASET(d);
  MappedFile files[3];
  MapView views[3];
  std::vector<const MapView*> set;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(files[k].Open(MapPath(kSetDatasets[k])).ok());
    ASSERT_TRUE(MapView::Open(files[k].data(), files[k].size(), &views[k]).ok());
    set.push_back(&views[k]);
  }
  MultiLocalizer loc(set, LocalizerOptions());
  const Queries q = LoadQueries("virtual-gallery");
  ASSERT_FALSE(q.images.empty());
  const vloc_image vi = ImageOf(q.images[0]);
  const vloc_camera vc = CameraOf(q.ds.images[0]);
  ImageView image;
  Camera camera;
  ASSERT_TRUE(capi::ToImageView(vi, &image).ok());
  ASSERT_TRUE(capi::ToCamera(vc, &camera).ok());
  LocalizeResult r;
  std::vector<MapAnswer> answers;

  MapHint hint{0, true};
  ASSERT_TRUE(loc.Localize(image, camera, nullptr, &hint, &r, &answers).ok());
  EXPECT_EQ(r.status, StatusCode::kOk);
  EXPECT_EQ(r.map_index, 0u);
  EXPECT_LT(PositionError(r.pose, q.ds.images[0].pose), 0.25);
  EXPECT_TRUE(loc.touched(0));
  EXPECT_FALSE(loc.touched(1));
  EXPECT_FALSE(loc.touched(2));
  EXPECT_FALSE(answers[1].searched || answers[2].searched);
  const Pose alone = r.pose;
  const size_t heap_one = mallinfo2().uordblks;

  hint = MapHint{2, true};  // fox alone: the gallery query is not there
  ASSERT_TRUE(loc.Localize(image, camera, nullptr, &hint, &r, &answers).ok());
  EXPECT_EQ(r.status, StatusCode::kNotLocalised);
  EXPECT_EQ(r.confidence, 0.0);
  EXPECT_TRUE(loc.touched(2));
  EXPECT_FALSE(loc.touched(1));

  hint = MapHint{1, false};  // the wrong map first, then the others
  ASSERT_TRUE(loc.Localize(image, camera, nullptr, &hint, &r, &answers).ok());
  EXPECT_EQ(r.status, StatusCode::kOk);
  EXPECT_EQ(r.map_index, 0u);
  EXPECT_TRUE(answers[0].searched && answers[1].searched && answers[2].searched);
  EXPECT_EQ(answers[1].result.status, StatusCode::kNotLocalised);
  EXPECT_NEAR((r.pose.t - alone.t).norm(), 0.0, 1e-9);
  std::printf("heap in use after a query kept to the gallery map: %.1f MB; after every map was "
              "searched: %.1f MB\n",
              double(heap_one) / 1e6, double(mallinfo2().uordblks) / 1e6);

  hint = MapHint{3, false};
  const Status st = loc.Localize(image, camera, nullptr, &hint, &r, &answers);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("map 3"), std::string::npos) << st.message;
}

TEST(MapSet, BadArgumentsGetAStatusAndAMessage) {
  REQUIRE_DATASET("virtual-gallery");
  REQUIRE_DATASET("fox");
  MapHandle a(MapPath("virtual-gallery")), b(MapPath("fox"));
  vloc_localizer* loc = nullptr;
  char msg[256];
  const vloc_map* two[] = {a.map, b.map};
  const vloc_map* with_null[] = {a.map, nullptr};
  const vloc_map* twice[] = {a.map, b.map, a.map};
  auto expect_refused = [&](const vloc_map* const* maps, uint32_t n, const char* needle) {
    loc = reinterpret_cast<vloc_localizer*>(&msg);  // must come back NULL
    EXPECT_EQ(vloc_localizer_create_multi(maps, n, nullptr, &loc, msg, sizeof(msg)),
              VLOC_ERROR_INVALID_ARGUMENT)
        << needle;
    EXPECT_EQ(loc, nullptr);
    EXPECT_NE(std::string(msg).find(needle), std::string::npos) << msg;
  };
  expect_refused(nullptr, 2, "maps is NULL");
  expect_refused(two, 0, "num_maps");
  expect_refused(two, 100000, "num_maps");
  expect_refused(with_null, 2, "maps[1] is NULL");
  expect_refused(twice, 3, "same map");
  EXPECT_EQ(vloc_localizer_create_multi(two, 2, nullptr, nullptr, msg, sizeof(msg)),
            VLOC_ERROR_INVALID_ARGUMENT);

  ASSERT_EQ(vloc_localizer_create_multi(two, 2, nullptr, &loc, msg, sizeof(msg)), VLOC_OK) << msg;
  const Queries q = LoadQueries("virtual-gallery");
  const vloc_image img = ImageOf(q.images[0]);
  const vloc_camera cam = CameraOf(q.ds.images[0]);
  vloc_result r = NewResult();
  vloc_pose_prior prior{};
  prior.struct_size = sizeof(prior);
  prior.qw = 1;
  EXPECT_EQ(vloc_localize_with_prior(loc, &img, &cam, nullptr, &prior, &r),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find("map hint"), std::string::npos);
  vloc_map_hint hint{};
  EXPECT_EQ(vloc_localize_with_hint(loc, &img, &cam, nullptr, &hint, &r),
            VLOC_ERROR_INVALID_ARGUMENT);  // struct_size not set
  EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find("struct_size"), std::string::npos);
  hint = {sizeof(hint), 2, 0};
  EXPECT_EQ(vloc_localize_with_hint(loc, &img, &cam, nullptr, &hint, &r),
            VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(vloc_localizer_last_error(loc)).find("map 2 of a set of 2"),
            std::string::npos)
      << vloc_localizer_last_error(loc);
  hint = {sizeof(hint), 0, 1};
  EXPECT_EQ(vloc_localize_with_hint(loc, &img, &cam, nullptr, &hint, &r), VLOC_OK);
  EXPECT_EQ(r.map_index, 0u);
  hint = {sizeof(hint), 1, 1};
  EXPECT_EQ(vloc_localize_with_hint(loc, &img, &cam, nullptr, &hint, &r), VLOC_NOT_LOCALISED);
  EXPECT_EQ(vloc_localize_with_hint(nullptr, &img, &cam, nullptr, &hint, &r),
            VLOC_ERROR_INVALID_ARGUMENT);
  vloc_localizer_destroy(loc);
}

}  // namespace
}  // namespace vloc
