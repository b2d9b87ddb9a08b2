// bench_memory: the heap a vloc_localize call needs at its peak, on frames of
// a given size (1920x1080 by default), and where it goes.
//
//   bench_memory --map FILE --kapture QUERY_DIR [--frame 1920x1080] [--size 640]
//                [--features 1500] [--threads 1] [--format bgr|gray] [--queries N]
//                [--max-query-mb MB]
//
// Each query image is centre-cropped to the frame's aspect and resized to it
// (the intrinsics follow), so any dataset gives 1080p frames; virtual-gallery's
// are 1920x1080 already. The heap is counted by heap_counter.cc (malloc and
// friends interposed), so the figures are bytes, not pages, and do not depend
// on timing. Prints three tables:
//  1. per query, through the C API with one localizer: the peak heap during
//     vloc_localize above what was live before the call, and what the call
//     left allocated (the keypoint cache, mostly); then the heap a query
//     needs: the highest the heap rose above where it was before
//     vloc_localizer_create, which counts what the localizer keeps between
//     calls (vloc's SIFT keeps its pyramid buffers, the keypoint cache) and
//     what a call allocates on top;
//  2. per stage of the query with the largest peak, with a C++ Localizer warmed up as
//     vloc_localizer_create leaves it: the heap live when the stage ends and
//     its peak within the stage;
//  3. extraction alone on the first query's grey image: the working-size
//     resize and each SIFT implementation's peak (OpenCV's image pyramid).
// "MB" is 10^6 bytes throughout. With --max-query-mb it exits 1 when the heap
// a query needs (table 1) is above it: the byte counts are deterministic for a
// given build and data set, so the ctest memory_1080p holds the 40 MB
// with it (tests/data/memory_bound.sh).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "capi/translate.h"
#include "common/image.h"
#include "common/mapped_file.h"
#include "features/image_convert.h"
#include "features/sift.h"
#include "heap_counter.h"
#include "localize/localizer.h"
#include "map/map_reader.h"
#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "tool_main.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

using bench::HeapLive;
using bench::HeapPeak;
using bench::ResetHeapPeak;

double Mb(int64_t bytes) { return double(bytes) / 1e6; }

long ProcStatusKb(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(key);
  while (std::getline(f, line)) {
    if (line.compare(0, n, key) == 0 && line.size() > n && line[n] == ':') {
      return std::stol(line.substr(n + 1));
    }
  }
  return -1;
}

// OpenCV 4.6's SIFT pyramid on a w x h working image, as sift.dispatch.cpp
// builds it: the image doubled, round(log2(shorter side) - 2) + 1 octaves,
// each halving the last (integer division), with layers + 3 Gaussian and
// layers + 2 difference-of-Gaussian float images.
void OpenCvPyramidBytes(int w, int h, int layers, int64_t* gaussian, int64_t* dog, int* octaves) {
  int cw = 2 * w, ch = 2 * h;
  *octaves = int(std::lround(std::log2(double(std::min(cw, ch))) - 2)) + 1;
  *gaussian = *dog = 0;
  for (int o = 0; o < *octaves; ++o) {
    const int64_t bytes = int64_t(cw) * ch * int64_t(sizeof(float));
    *gaussian += (layers + 3) * bytes;
    *dog += (layers + 2) * bytes;
    cw /= 2;
    ch /= 2;
  }
}

struct Frame {
  std::string name;
  cv::Mat pixels;  // BGR8 or grey, frame size
  vloc_camera camera;
  bool has_gravity = false;
  vloc_gravity gravity{};
};

// `image` centre-cropped to the aspect of width x height and resized to it;
// the intrinsics of `c` follow the crop and the scale.
Frame FitToFrame(const PosedImage& im, const cv::Mat& image, int width, int height) {
  Frame f;
  f.name = im.name;
  f.camera = ToVlocCamera(im.camera);
  const double aspect = double(width) / double(height);
  cv::Rect crop(0, 0, image.cols, image.rows);
  if (double(image.cols) / image.rows > aspect) {
    crop.width = std::min(image.cols, int(std::lround(image.rows * aspect)));
    crop.x = (image.cols - crop.width) / 2;
  } else {
    crop.height = std::min(image.rows, int(std::lround(image.cols / aspect)));
    crop.y = (image.rows - crop.height) / 2;
  }
  f.camera.cx -= crop.x;
  f.camera.cy -= crop.y;
  const cv::Mat roi = image(crop);
  if (roi.cols == width && roi.rows == height) {
    f.pixels = roi.clone();
  } else {
    const bool shrink = roi.cols > width;
    cv::resize(roi, f.pixels, cv::Size(width, height), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    const double sx = double(width) / roi.cols, sy = double(height) / roi.rows;
    f.camera.fx *= sx;
    f.camera.fy *= sy;
    f.camera.cx = (f.camera.cx + 0.5) * sx - 0.5;
    f.camera.cy = (f.camera.cy + 0.5) * sy - 0.5;
  }
  return f;
}

struct Args {
  std::string map, kapture, frame = "1920x1080", format = "bgr";
  unsigned size = 0, features = 0, queries = 0;
  int threads = 1;
  double max_query_mb = 0;
};

struct StageMark {
  const char* stage;
  int64_t live;  // when the stage ended
  int64_t peak;  // within the stage
};

void OnStage(void* user, const char* stage) {
  auto* marks = static_cast<std::vector<StageMark>*>(user);
  marks->push_back({stage, HeapLive(), HeapPeak()});
  ResetHeapPeak();
}

int Run(const Args& args) {
  int width = 0, height = 0;
  if (std::sscanf(args.frame.c_str(), "%dx%d", &width, &height) != 2 || width < 16 ||
      height < 16) {
    return tools::Fail("--frame must be WIDTHxHEIGHT, e.g. 1920x1080");
  }
  if (args.format != "bgr" && args.format != "gray") {
    return tools::Fail("--format must be bgr or gray");
  }
  if (!bench::HeapCounterActive()) return tools::Fail("the counting heap is not in use");
  if (args.threads > 0) cv::setNumThreads(args.threads);

  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  const Status st = ReadKapture(qdir, false, &ds);
  if (!st.ok()) return tools::Fail(st.message);
  std::vector<Frame> frames;
  for (const PosedImage& im : ds.images) {
    if (args.queries > 0 && frames.size() >= args.queries) break;
    const cv::Mat bgr = vloc::ReadImagePixels(im.path);
    if (bgr.empty()) return tools::Fail("cannot read " + im.path);
    Frame f = FitToFrame(im, bgr, width, height);
    if (args.format == "gray") cv::cvtColor(f.pixels, f.pixels, cv::COLOR_BGR2GRAY);
    const auto g = ds.accelerometer.find(im.timestamp);
    if (g != ds.accelerometer.end()) {
      f.gravity = ToVlocGravity(g->second);
      f.has_gravity = true;
    }
    frames.push_back(std::move(f));
  }
  if (frames.empty()) return tools::Fail("no query images in " + qdir);

  vloc_localizer_options options{};
  vloc_localizer_options_default(&options);
  if (args.size) options.max_image_size = args.size;
  if (args.features) options.max_features = args.features;
  std::printf("bench_memory: %s, %zu queries as %dx%d %s frames, working size %u, %u features, "
              "OpenCV threads %d%s\n",
              args.map.c_str(), frames.size(), width, height, args.format == "bgr" ? "BGR8" : "GRAY8",
              options.max_image_size, options.max_features, cv::getNumThreads(),
              args.threads > 0 ? "" : " (OpenCV's default)");
  std::printf("heap: bytes in malloc'ed blocks (malloc_usable_size), counted by interposing "
              "malloc; MB = 10^6 bytes\n\n");

  // 1. Through the C API, one localizer, the queries in order.
  const long rss_start_kb = ProcStatusKb("VmRSS");
  vloc_map* map = nullptr;
  char msg[512];
  if (vloc_map_open(args.map.c_str(), &map, msg, sizeof(msg)) != VLOC_OK) return tools::Fail(msg);
  vloc_localizer* loc = nullptr;
  const int64_t before_create = HeapLive();
  int64_t live0 = before_create;
  ResetHeapPeak();
  if (vloc_localizer_create(map, &options, &loc, msg, sizeof(msg)) != VLOC_OK) {
    return tools::Fail(msg);
  }
  const int64_t kept = HeapLive() - before_create;
  std::printf("vloc_localizer_create: peak %.2f MB (its warm-up), keeps %.2f MB; VmHWM %.1f MB\n\n",
              Mb(HeapPeak() - live0), Mb(kept), double(ProcStatusKb("VmHWM")) / 1e3 * 1.024);
  std::printf("%-34s %-14s %-8s %9s %12s %12s %11s\n", "vloc_localize, query", "status",
              "retried", "peak MB", "retained MB", "allocations", "VmHWM MB");
  int64_t worst = 0, needed = 0;
  size_t worst_query = 0, retried = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    const vloc_image vi = ToVlocImage(f.pixels);
    vloc_result res{};
    res.struct_size = sizeof(res);
    const uint64_t calls0 = bench::HeapAllocations();
    live0 = HeapLive();
    ResetHeapPeak();
    const vloc_status s =
        vloc_localize(loc, &vi, &f.camera, f.has_gravity ? &f.gravity : nullptr, &res);
    const int64_t peak = HeapPeak() - live0;
    if (peak > worst) worst_query = i;
    worst = std::max(worst, peak);
    needed = std::max(needed, HeapPeak() - before_create);
    retried += res.retried != 0;
    std::printf("%-34s %-14s %-8s %9.2f %12.2f %12llu %11.1f\n", f.name.substr(0, 34).c_str(),
                vloc_status_str(s), res.retried ? "yes" : "no", Mb(peak), Mb(HeapLive() - live0),
                static_cast<unsigned long long>(bench::HeapAllocations() - calls0),
                double(ProcStatusKb("VmHWM")) / 1e3 * 1.024);
  }
  std::printf("%-34s %-14s %-8s %9.2f\n", "largest", "", "", Mb(worst));
  std::printf("retried (the oblique retry of a refused query): %zu of %zu\n", retried,
              frames.size());
  std::printf("heap a query needs: %.2f MB (the most above the heap before vloc_localizer_create; "
              "%.2f MB of it kept by the localizer after creation)\n",
              Mb(needed), Mb(kept));
  std::printf("(VmHWM: the process's peak resident set, %.1f MB when the map was opened; it "
              "includes the decoded frames, the libraries and the mapped map)\n\n",
              double(rss_start_kb) / 1e3 * 1.024);
  vloc_localizer_destroy(loc);
  vloc_map_close(map);

  // 2. By stage, the query with the largest peak, a new localizer warmed up
  // as the C API does it, through the C++ core to observe the stages.
  MappedFile file;
  MapView view;
  Status ost = file.Open(args.map);
  if (ost.ok()) ost = MapView::Open(file.data(), file.size(), &view);
  if (!ost.ok()) return tools::Fail(ost.message);
  LocalizerOptions lo;
  lo.max_image_size = options.max_image_size;
  lo.max_features = options.max_features;
  {
    live0 = HeapLive();
    Localizer localizer(&view, lo);
    localizer.WarmUp();
    const int64_t held = HeapLive() - live0;
    std::vector<StageMark> marks;
    marks.reserve(16);
    localizer.SetStageObserver(&OnStage, &marks);
    const Frame& f = frames[worst_query];
    // The C API's own translation, so the core sees what vloc_localize passes.
    ImageView image;
    Camera cam;
    GravityReading g;
    Status ts = capi::ToImageView(ToVlocImage(f.pixels), &image);
    if (ts.ok()) ts = capi::ToCamera(f.camera, &cam);
    if (ts.ok() && f.has_gravity) ts = capi::ToGravityReading(f.gravity, &g);
    if (!ts.ok()) return tools::Fail(ts.message);
    LocalizeResult result;
    live0 = HeapLive();
    ResetHeapPeak();
    const Status ls = localizer.Localize(image, cam, f.has_gravity ? &g : nullptr, &result);
    if (!ls.ok()) return tools::Fail(ls.message);
    const int64_t live_end = HeapLive();
    std::printf("%-12s %16s %14s %15s   (Localizer::Localize on %s, a new localizer after "
                "WarmUp, which holds %.2f MB; relative to the call's start)\n",
                "stage", "live at start MB", "peak in it MB", "live at end MB", f.name.c_str(),
                Mb(held));
    int64_t before = live0, peak_all = 0;
    for (const StageMark& m : marks) {
      std::printf("%-12s %16.2f %14.2f %15.2f\n", m.stage, Mb(before - live0), Mb(m.peak - live0),
                  Mb(m.live - live0));
      peak_all = std::max(peak_all, m.peak);
      before = m.live;
    }
    std::printf("%-12s %16s %14.2f %15.2f   (after the call's locals are freed)\n\n", "whole call",
                "", Mb(peak_all - live0), Mb(live_end - live0));
    localizer.SetStageObserver(nullptr, nullptr);
  }

  // 3. Extraction alone, on the first frame's grey image.
  {
    ImageView image;
    if (!capi::ToImageView(ToVlocImage(frames[0].pixels), &image).ok()) {
      return tools::Fail("bad image");
    }
    live0 = HeapLive();
    ResetHeapPeak();
    cv::Mat gray;
    if (!ImageToGray(image, &gray).ok()) return tools::Fail("ImageToGray failed");
    std::printf("%-52s %9s %12s\n", "extraction on its own", "peak MB", "result MB");
    std::printf("%-52s %9.2f %12.2f\n",
                (std::string("grey image from ") + (args.format == "bgr" ? "BGR8" : "GRAY8") +
                 " (ImageToGray)").c_str(),
                Mb(HeapPeak() - live0), Mb(HeapLive() - live0));
    live0 = HeapLive();
    ResetHeapPeak();
    cv::Mat working;
    ResizeToWorking(gray, options.max_image_size, &working);
    std::printf("%-52s %9.2f %12.2f\n",
                ("working image " + std::to_string(working.cols) + "x" +
                 std::to_string(working.rows) + " (ResizeToWorking)").c_str(),
                Mb(HeapPeak() - live0), Mb(HeapLive() - live0));
    for (SiftImpl impl : {SiftImpl::kOpenCv, SiftImpl::kVloc}) {
      SiftOptions so;
      so.max_image_size = options.max_image_size;
      so.max_features = options.max_features;
      so.impl = impl;
      live0 = HeapLive();
      ResetHeapPeak();
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat descriptors;
      DetectAndDescribe(working, so, &keypoints, &descriptors);
      std::printf("%-52s %9.2f %12.2f\n",
                  (std::string(impl == SiftImpl::kOpenCv ? "SiftImpl::kOpenCv" : "SiftImpl::kVloc") +
                   " on the working image, " + std::to_string(keypoints.size()) + " keypoints")
                      .c_str(),
                  Mb(HeapPeak() - live0), Mb(HeapLive() - live0));
    }
    int64_t gaussian = 0, dog = 0;
    int octaves = 0;
    OpenCvPyramidBytes(working.cols, working.rows, 3, &gaussian, &dog, &octaves);
    std::printf("%-52s %9.2f\n",
                ("  OpenCV's pyramid, computed: " + std::to_string(octaves) + " octaves from " +
                 std::to_string(2 * working.cols) + "x" + std::to_string(2 * working.rows))
                    .c_str(),
                Mb(gaussian + dog));
    std::printf("%-52s %9.2f\n", "    6 Gaussian images per octave", Mb(gaussian));
    std::printf("%-52s %9.2f\n", "    5 difference-of-Gaussian images per octave", Mb(dog));
    std::printf("(result: what is still allocated when the step returns: its output)\n");
  }
  if (args.max_query_mb > 0) {
    const bool ok = Mb(needed) <= args.max_query_mb;
    std::printf("\n%s: the heap a query needs, %.2f MB, is %s --max-query-mb %.2f\n",
                ok ? "ok" : "FAIL", Mb(needed), ok ? "within" : "above", args.max_query_mb);
    if (!ok) return 1;
  }
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Peak heap of vloc_localize on frames of a given size, per query and per stage.",
               "bench_memory");
  vloc::tools::ConfigureApp(&app);
  vloc::Args a;
  app.add_option("--map", a.map, "The .vloc map")->required();
  app.add_option("--kapture", a.kapture, "kapture query folder")->required();
  app.add_option("--frame", a.frame, "Frame size the queries are cropped and resized to");
  app.add_option("--size", a.size, "Working size (default: the library's)");
  app.add_option("--features", a.features, "SIFT features (default: the library's)");
  app.add_option("--threads", a.threads, "OpenCV threads; 0: OpenCV's default")
      ->check(CLI::Range(0, 256));
  app.add_option("--format", a.format, "Pixel format passed: bgr or gray");
  app.add_option("--queries", a.queries, "At most this many queries (0: all)");
  app.add_option("--max-query-mb", a.max_query_mb,
                 "Exit 1 when the heap a query needs (localizer and call) is above this");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
