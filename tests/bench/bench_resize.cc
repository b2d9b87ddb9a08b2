// ResizeAreaExact (features/image_convert.h, fixed point, the same bytes on
// every machine) against OpenCV's INTER_AREA, which it replaces for the
// fractional step to the working size: time (median of --repeats, one thread)
// and how far the two images are apart.
//
//   bench_resize [--image PATH] [--repeats 25]
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <functional>
#include <cstdio>
#include <string>
#include <vector>

#include "common/timer.h"
#include "features/image_convert.h"
#include "tool_main.h"

namespace {

double MedianMs(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    vloc::Timer timer;
    f();
    t.push_back(timer.ElapsedMs());
  }
  std::nth_element(t.begin(), t.begin() + long(t.size() / 2), t.end());
  return t[t.size() / 2];
}

int Run(const std::string& path, int repeats) {
  cv::Mat grey = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (grey.empty()) return vloc::tools::Fail("cannot read " + path);
  cv::setNumThreads(1);
  std::printf("bench_resize: %s (%dx%d), one thread, median of %d\n", path.c_str(), grey.cols,
              grey.rows, repeats);
  std::printf("%-22s %12s %12s %8s %9s %9s %10s\n", "to", "OpenCV ms", "exact ms", "ratio",
              "max |d|", "mean |d|", "pixels !=");
  for (double s : {0.83333, 0.75, 0.6, 0.5, 0.45, 0.3125}) {
    const cv::Size size(std::max(1, int(grey.cols * s + 0.5)), std::max(1, int(grey.rows * s + 0.5)));
    cv::Mat a, b;
    const double ocv = MedianMs(repeats, [&] { cv::resize(grey, a, size, 0, 0, cv::INTER_AREA); });
    const double own = MedianMs(repeats, [&] { vloc::ResizeAreaExact(grey, size, &b); });
    cv::Mat d;
    cv::absdiff(a, b, d);
    double maxd = 0;
    cv::minMaxLoc(d, nullptr, &maxd);
    char label[32];
    std::snprintf(label, sizeof(label), "%dx%d", size.width, size.height);
    std::printf("%-22s %12.2f %12.2f %8.2f %9.0f %9.4f %10d\n", label, ocv, own, own / ocv, maxd,
                cv::mean(d)[0], cv::countNonZero(d));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("ResizeAreaExact against OpenCV's INTER_AREA: median time, one thread, and the "
               "difference of the two images", "bench_resize");
  vloc::tools::ConfigureApp(&app);
  std::string image = std::string(VLOC_DATASETS_DIR) +
                      "/strecha-entry-P10/mapping/sensors/records_data/images/0000.jpg";
  int repeats = 25;
  app.add_option("--image", image, "A photo (read as grey)");
  app.add_option("--repeats", repeats, "Timed runs per size")->check(CLI::Range(1, 10000));
  return vloc::tools::RunMain(&app, argc, argv, [&] { return Run(image, repeats); });
}
