#include "localize/warm_up.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "features/sift.h"
#include "map/keypoint_block.h"

namespace vloc {

cv::Mat WarmUpFrame(uint32_t longer_side) {
  const int w = int(std::max<uint32_t>(longer_side, 64));
  const int h = std::max(36, w * 9 / 16);
  cv::Mat noise(h, w, CV_8UC1);
  cv::RNG rng(0x766c6f63);  // a local generator: cv::theRNG() is left as it was
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  // Blobs a few pixels across, with the contrast of a real scene, rather than
  // pixel noise, whose extrema would swamp the detector.
  cv::Mat frame;
  cv::GaussianBlur(noise, frame, cv::Size(0, 0), 2.0);
  cv::normalize(frame, frame, 0, 255, cv::NORM_MINMAX);
  return frame;
}

void MakeWarmUpQuery(uint32_t max_image_size, WarmUpQuery* q) {
  q->frame = WarmUpFrame(std::min<uint32_t>(max_image_size, 1024));
  const cv::Mat& f = q->frame;
  q->image = ImageView();
  q->image.format = PixelFormat::kGray8;
  q->image.width = uint32_t(f.cols);
  q->image.height = uint32_t(f.rows);
  q->image.stride = uint32_t(f.step[0]);
  q->image.data = f.data;
  q->camera = MakeCamera(q->image.width, q->image.height, f.cols, f.cols, 0.5 * (f.cols - 1),
                         0.5 * (f.rows - 1));
  q->down = GravityReading();  // camera y is down: an upright camera
  q->down.v[1] = 1.0;
}

int WarmUpRuns(const MapView& map) {
  return SiftImpl(map.feature_extractor()) == SiftImpl::kOpenCv ? 2 : 1;
}

void WarmUpVerification() {
  // Two views of points on two planes, the second camera moved sideways and
  // turned a little: a non-degenerate set with an exact fundamental matrix.
  std::vector<cv::Point2f> a, b;
  const double f = 500, c = 320, angle = 0.1, s = std::sin(angle), co = std::cos(angle);
  for (int i = 0; i < 64; ++i) {
    const double x = (i % 8) - 3.5, y = (i / 8) - 3.5, z = 8.0 + 2.0 * (i % 2);
    a.emplace_back(float(f * x / z + c), float(f * y / z + c));
    const double xr = co * x + s * z - 1.0, zr = -s * x + co * z;
    b.emplace_back(float(f * xr / zr + c), float(f * y / zr + c));
  }
  std::vector<uchar> mask;
  cv::findFundamentalMat(a, b, cv::USAC_FAST, 3.0, 0.999, 100, mask);
}

void WarmUpKeypointDecoding(const MapView& map) {
  if (map.num_images() == 0) return;
  std::vector<DbKeypoint> scratch;
  (void)map.DecodeKeypoints(0, &scratch);  // a bad block is the query's to report
}

}  // namespace vloc
