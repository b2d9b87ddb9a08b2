#include "plot/match_overlay.h"
#include "vloc/vloc.h"  // vloc_status codes

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vloc {

Status DrawMatchOverlay(const cv::Mat& query_bgr, const cv::Mat& db_bgr,
                        const std::vector<OverlayMatch>& matches, const std::string& caption,
                        const std::string& png_path) {
  if (query_bgr.empty() || db_bgr.empty()) return {StatusCode::kInvalidArgument, "empty image"};
  const int H = 600;
  const double sq = double(H) / query_bgr.rows, sd = double(H) / db_bgr.rows;
  cv::Mat q, d;
  cv::resize(query_bgr, q, cv::Size(int(query_bgr.cols * sq), H), 0, 0, cv::INTER_AREA);
  cv::resize(db_bgr, d, cv::Size(int(db_bgr.cols * sd), H), 0, 0, cv::INTER_AREA);
  cv::Mat canvas(H + 40, q.cols + d.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  q.copyTo(canvas(cv::Rect(0, 0, q.cols, H)));
  d.copyTo(canvas(cv::Rect(q.cols, 0, d.cols, H)));
  cv::RNG rng(7);
  for (const OverlayMatch& m : matches) {
    const cv::Point a(int(m.query.x * sq), int(m.query.y * sq));
    const cv::Point b(int(m.db.x * sd) + q.cols, int(m.db.y * sd));
    const cv::Scalar c(rng.uniform(0, 200), rng.uniform(120, 255), rng.uniform(0, 200));
    cv::line(canvas, a, b, c, 1, cv::LINE_AA);
    cv::circle(canvas, a, 3, c, 1, cv::LINE_AA);
    cv::circle(canvas, b, 3, c, 1, cv::LINE_AA);
  }
  cv::putText(canvas, caption, cv::Point(10, H + 27), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  try {
    if (!cv::imwrite(png_path, canvas)) return {StatusCode::kIo, "cannot write '" + png_path + "'"};
  } catch (const cv::Exception& e) {
    return {StatusCode::kIo, "cannot write '" + png_path + "': " + e.what()};
  }
  return Status::Ok();
}

}  // namespace vloc
