// Glue between the tools' data (kapture records, OpenCV images) and the public
// C API's structs, written once for every tool, test and benchmark.
#ifndef VLOC_MAPPING_API_GLUE_H_
#define VLOC_MAPPING_API_GLUE_H_

#include <opencv2/core.hpp>

#include <string>

#include "mapping/kapture.h"
#include "vloc/vloc.h"

namespace vloc {

// Intrinsics of `camera`, for an image of the camera's own size. They are never
// scaled to another size: an image of another size is an error
// (CheckImageSize in mapping/photo.h), since stretching one axis more than the
// other gives a confident wrong pose.
vloc_camera ToVlocCamera(const CameraIntrinsics& camera);

// A BGR8 view of `bgr` (continuous or not), borrowed.
vloc_image ToVlocImage(const cv::Mat& bgr);

// An accelerometer reading as the C API takes it.
vloc_gravity ToVlocGravity(const Eigen::Vector3d& accelerometer);

// The kapture split folder `dir` names: itself if it holds sensors/, else its
// `split` subfolder (mapping/ or query/) when that does.
std::string ResolveKaptureSplit(const std::string& dir, const char* split);

bool IsDirectory(const std::string& path);
bool IsRegularFile(const std::string& path);

}  // namespace vloc

#endif  // VLOC_MAPPING_API_GLUE_H_
