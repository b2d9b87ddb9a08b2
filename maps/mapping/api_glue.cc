#include "mapping/api_glue.h"

#include <sys/stat.h>

namespace vloc {

vloc_camera ToVlocCamera(const CameraIntrinsics& c) {
  vloc_camera cam{};
  cam.struct_size = sizeof(cam);
  cam.fx = c.fx();
  cam.fy = c.fy();
  cam.cx = c.cx();
  cam.cy = c.cy();
  if (c.HasDistortion()) {
    const Eigen::Vector4d d = c.Distortion();
    cam.has_distortion = 1;
    cam.k1 = d[0];
    cam.k2 = d[1];
    cam.p1 = d[2];
    cam.p2 = d[3];
  }
  return cam;
}

vloc_image ToVlocImage(const cv::Mat& bgr) {
  vloc_image v{};
  v.struct_size = sizeof(v);
  v.format = bgr.channels() == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_BGR8;
  v.width = uint32_t(bgr.cols);
  v.height = uint32_t(bgr.rows);
  v.stride = uint32_t(bgr.step[0]);
  v.data = bgr.data;
  return v;
}

vloc_gravity ToVlocGravity(const Eigen::Vector3d& a) {
  vloc_gravity g{};
  g.struct_size = sizeof(g);
  g.kind = VLOC_GRAVITY_ACCELEROMETER;
  for (int k = 0; k < 3; ++k) g.v[k] = a[k];
  return g;
}

bool IsDirectory(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool IsRegularFile(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string ResolveKaptureSplit(const std::string& dir, const char* split) {
  if (!IsDirectory(dir + "/sensors") && IsDirectory(dir + "/" + split + "/sensors")) {
    return dir + "/" + split;
  }
  return dir;
}

}  // namespace vloc
