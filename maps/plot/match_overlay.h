// A match overlay: the query beside its database image, inlier matches drawn.
#ifndef VLOC_PLOT_MATCH_OVERLAY_H_
#define VLOC_PLOT_MATCH_OVERLAY_H_

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "common/status.h"

namespace vloc {

struct OverlayMatch {
  cv::Point2f query;  // query image pixels
  cv::Point2f db;     // database image pixels
};

// Scales both images to the same height, side by side, and draws each match as
// a line with end circles; `caption` goes along the bottom.
Status DrawMatchOverlay(const cv::Mat& query_bgr, const cv::Mat& db_bgr,
                        const std::vector<OverlayMatch>& matches, const std::string& caption,
                        const std::string& png_path);

}  // namespace vloc

#endif  // VLOC_PLOT_MATCH_OVERLAY_H_
