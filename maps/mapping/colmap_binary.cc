// COLMAP's binary model (src/colmap/scene/reconstruction_io.cc, little endian):
//   cameras.bin: uint64 count; per camera: int32 camera_id, int32 model_id,
//                uint64 width, uint64 height, double params[count of the model]
//   images.bin:  uint64 count; per image: uint32 image_id, double qw qx qy qz,
//                double tx ty tz (world to camera), uint32 camera_id, the name
//                NUL-terminated, uint64 num_points2D, then num_points2D x
//                (double x, double y, int64 point3D_id)
// The bytes are untrusted: every count is checked against what is left of the
// file before anything is allocated, and a short file is an error naming it.
#include <Eigen/Core>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sys/stat.h>

#include "mapping/kapture.h"

namespace vloc {
namespace {

struct Reader {
  const uint8_t* p;
  size_t left;
  bool Take(void* out, size_t n) {
    if (n > left) return false;
    std::memcpy(out, p, n);
    p += n;
    left -= n;
    return true;
  }
  template <typename T>
  bool Get(T* v) {
    return Take(v, sizeof(T));  // little endian, as COLMAP writes it on every platform vloc runs
  }
};

// COLMAP's model ids (CameraModelId) and parameter counts; those vloc reads
// have a name ParseCameraModel knows.
struct BinaryModel {
  const char* name;
  size_t params;
};
const BinaryModel* ModelOf(int32_t id) {
  static const BinaryModel kModels[] = {
      {"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4}, {"SIMPLE_RADIAL", 4}, {"RADIAL", 5},
      {"OPENCV", 8}, {"OPENCV_FISHEYE", 8}, {"FULL_OPENCV", 12}, {"FOV", 5},
      {"SIMPLE_RADIAL_FISHEYE", 4}, {"RADIAL_FISHEYE", 5}, {"THIN_PRISM_FISHEYE", 12}};
  if (id < 0 || size_t(id) >= sizeof(kModels) / sizeof(kModels[0])) return nullptr;
  return &kModels[id];
}

Status Bad(const std::string& file, const std::string& what) {
  return {StatusCode::kInvalidArgument, file + ": " + what};
}

Status Truncated(const std::string& file, const std::string& what) {
  return Bad(file, "truncated: the file ends inside " + what +
                       "; it is not a whole COLMAP binary model (write it again, or export it "
                       "as text with 'colmap model_converter --output_type TXT')");
}

bool ReadFile(const std::string& path, std::vector<uint8_t>* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string Join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  return a.back() == '/' ? a + b : a + "/" + b;
}

}  // namespace

Status ParseColmapBinary(const uint8_t* cameras, size_t cameras_size, const uint8_t* images,
                         size_t images_size, const std::string& images_dir, bool check_files,
                         ImageDataset* out) {
  const std::string cam_file = "cameras.bin", img_file = "images.bin";
  Reader r{cameras, cameras ? cameras_size : 0};
  uint64_t num_cameras = 0;
  if (!r.Get(&num_cameras)) return Truncated(cam_file, "the camera count");
  // The smallest camera record: 4 + 4 + 8 + 8 bytes and 3 parameters.
  if (num_cameras > r.left / (24 + 3 * 8)) {
    return Bad(cam_file, "says " + std::to_string(num_cameras) + " cameras, more than its " +
                             std::to_string(r.left) + " bytes can hold");
  }
  std::map<uint32_t, CameraIntrinsics> cams;
  for (uint64_t i = 0; i < num_cameras; ++i) {
    const std::string at = "camera " + std::to_string(i + 1) + " of " + std::to_string(num_cameras);
    int32_t id = 0, model_id = 0;
    uint64_t width = 0, height = 0;
    if (!r.Get(&id) || !r.Get(&model_id) || !r.Get(&width) || !r.Get(&height)) {
      return Truncated(cam_file, at);
    }
    const BinaryModel* model = ModelOf(model_id);
    if (!model) return Bad(cam_file, at + ": unknown camera model id " + std::to_string(model_id));
    std::vector<double> params(model->params);
    if (!r.Take(params.data(), params.size() * sizeof(double))) return Truncated(cam_file, at);
    if (width == 0 || height == 0 || width > 1000000 || height > 1000000) {
      return Bad(cam_file, at + ": image size " + std::to_string(width) + "x" +
                               std::to_string(height) + " is out of range (1 to 1000000)");
    }
    for (double v : params) {
      if (!std::isfinite(v)) return Bad(cam_file, at + ": a parameter is not a finite number");
    }
    CameraIntrinsics c;
    std::string error;
    if (!ParseCameraModel(model->name, params, uint32_t(width), uint32_t(height), &c, &error)) {
      return Bad(cam_file, at + " (id " + std::to_string(id) + "): " + error);
    }
    if (!cams.emplace(uint32_t(id), c).second) {
      return Bad(cam_file, "camera id " + std::to_string(id) + " appears twice");
    }
  }
  if (r.left != 0) {
    return Bad(cam_file, std::to_string(r.left) + " bytes after the last camera: not a COLMAP "
                                                  "cameras.bin");
  }

  r = Reader{images, images ? images_size : 0};
  uint64_t num_images = 0;
  if (!r.Get(&num_images)) return Truncated(img_file, "the image count");
  // The smallest image record: 4 + 7 * 8 + 4 bytes, a one-character name and
  // its NUL, and the point count.
  if (num_images > r.left / (4 + 56 + 4 + 2 + 8)) {
    return Bad(img_file, "says " + std::to_string(num_images) + " images, more than its " +
                             std::to_string(r.left) + " bytes can hold");
  }
  ImageDataset result;
  result.images.reserve(size_t(num_images));
  std::set<uint32_t> ids;
  for (uint64_t i = 0; i < num_images; ++i) {
    const std::string at = "image " + std::to_string(i + 1) + " of " + std::to_string(num_images);
    uint32_t id = 0, camera_id = 0;
    double v[7];
    if (!r.Get(&id) || !r.Take(v, sizeof(v)) || !r.Get(&camera_id)) return Truncated(img_file, at);
    const void* nul = std::memchr(r.p, 0, r.left);
    if (!nul) return Truncated(img_file, at + "'s name");
    const size_t len = size_t(static_cast<const uint8_t*>(nul) - r.p);
    std::string name(reinterpret_cast<const char*>(r.p), len);
    r.p += len + 1;
    r.left -= len + 1;
    uint64_t num_points = 0;
    if (!r.Get(&num_points)) return Truncated(img_file, at + "'s point count");
    if (num_points > r.left / 24) return Truncated(img_file, at + "'s " + std::to_string(num_points) + " points");
    r.p += num_points * 24;
    r.left -= size_t(num_points * 24);
    if (name.empty()) return Bad(img_file, at + " has an empty name");
    if (!ids.insert(id).second) {
      return Bad(img_file, "image id " + std::to_string(id) + " appears twice; ids must be unique");
    }
    for (double x : v) {
      if (!std::isfinite(x)) return Bad(img_file, at + " (" + name + "): the pose is not finite");
    }
    const double qn = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
    if (!(qn > 1e-12)) return Bad(img_file, at + " (" + name + "): the quaternion has zero norm");
    auto cam = cams.find(camera_id);
    if (cam == cams.end()) {
      return Bad(img_file, at + " (" + name + ") names camera " + std::to_string(camera_id) +
                               ", which is not in cameras.bin");
    }
    PosedImage im;
    im.name = name;
    im.timestamp = id;
    im.sensor_id = std::to_string(camera_id);
    im.camera = cam->second;
    im.pose = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
    im.has_pose = true;
    im.path = Join(images_dir, name);
    if (check_files && !Exists(im.path)) {
      return {StatusCode::kIo, img_file + ": " + at + ": image file " + im.path +
                                   " not found; check --images or the name"};
    }
    result.images.push_back(std::move(im));
  }
  if (r.left != 0) {
    return Bad(img_file, std::to_string(r.left) + " bytes after the last image: not a COLMAP images.bin");
  }
  *out = std::move(result);
  return Status::Ok();
}

Status ReadColmapBinary(const std::string& model_dir, const std::string& images_dir,
                        ImageDataset* out) {
  if (!out) return {StatusCode::kInvalidArgument, "ReadColmapBinary: out is NULL"};
  std::vector<uint8_t> cameras, images;
  const std::string cp = Join(model_dir, "cameras.bin"), ip = Join(model_dir, "images.bin");
  if (!ReadFile(cp, &cameras)) return {StatusCode::kIo, cp + ": cannot read"};
  if (!ReadFile(ip, &images)) return {StatusCode::kIo, ip + ": cannot read"};
  Status st = ParseColmapBinary(cameras.data(), cameras.size(), images.data(), images.size(),
                                images_dir, true, out);
  if (!st.ok()) st.message = model_dir + "/" + st.message;
  return st;
}

Status ReadColmapModel(const std::string& model_dir, const std::string& images_dir,
                       ImageDataset* out) {
  const bool text = Exists(Join(model_dir, "cameras.txt")) || Exists(Join(model_dir, "images.txt"));
  const bool binary = Exists(Join(model_dir, "cameras.bin")) && Exists(Join(model_dir, "images.bin"));
  if (!text && binary) return ReadColmapBinary(model_dir, images_dir, out);
  return ReadColmapText(model_dir, images_dir, out);  // its errors say what is missing
}

}  // namespace vloc
