// Readers for the two input conventions of the field: kapture 1.1 text folders
// (naver/kapture, kapture_format.adoc) and COLMAP text models (cameras.txt,
// images.txt). Both give the same list of posed images.
#ifndef VLOC_MAPPING_KAPTURE_H_
#define VLOC_MAPPING_KAPTURE_H_

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/pose.h"
#include "common/status.h"

namespace vloc {

// The camera models both formats share (COLMAP's names and parameter order).
// EQUIRECTANGULAR (vloc's own name: kapture has no panorama model) is a
// 360 x 180 degree panorama, width x height with no parameters; the map builder
// cuts it into perspective views (mapping/panorama.h).
enum class CameraModelType { kSimplePinhole, kPinhole, kSimpleRadial, kRadial, kOpenCV,
                             kEquirectangular };

struct CameraIntrinsics {
  CameraModelType model = CameraModelType::kPinhole;
  uint32_t width = 0, height = 0;
  std::vector<double> params;  // COLMAP order, e.g. OPENCV: fx fy cx cy k1 k2 p1 p2

  double fx() const;
  double fy() const;
  double cx() const;
  double cy() const;
  // OPENCV-order coefficients (k1, k2, p1, p2); zeros for models without them.
  Eigen::Vector4d Distortion() const;
  bool HasDistortion() const;
  bool IsPanorama() const { return model == CameraModelType::kEquirectangular; }
  // Pixel of the distorted camera -> pixel of the pinhole (fx, fy, cx, cy) with
  // the distortion removed (iterative inversion, exact to < 1e-6 px).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& px) const;
  // Inverse of Undistort: pinhole pixel -> distorted pixel.
  Eigen::Vector2d Distort(const Eigen::Vector2d& px) const;
};

// Parses a COLMAP/kapture model name ("PINHOLE", ...) and its parameters; checks
// the parameter count. Returns false, with `error` set, on an unknown model.
bool ParseCameraModel(const std::string& name, const std::vector<double>& params, uint32_t width,
                      uint32_t height, CameraIntrinsics* camera, std::string* error);

// The same from text fields as kapture's sensors.txt writes a camera:
// fields[first] is the MODEL, then width, height and the parameters
// ("PINHOLE, 640, 480, 500, 500, 319.5, 239.5"; vloc-map build --camera).
bool ParseCameraFields(const std::vector<std::string>& fields, size_t first,
                       CameraIntrinsics* camera, std::string* error);

struct PosedImage {
  std::string name;       // image_path as in records_camera.txt (or COLMAP's NAME)
  std::string path;       // file to read: records_data/<name>, or images_dir/<name>
  std::string sensor_id;  // camera id
  int64_t timestamp = 0;
  CameraIntrinsics camera;
  bool has_pose = false;
  Pose pose;  // world to camera; rigs already composed
  // A perspective cutout of a panorama (ExpandPanoramas): `path` is the
  // panorama's file, `panorama` its index among the dataset's panoramas
  // (-1: not a cutout), `cutout` which view (mapping/panorama.h), and
  // `panorama_width` x `panorama_height` its size.
  int32_t panorama = -1;
  int32_t cutout = -1;
  uint32_t panorama_width = 0, panorama_height = 0;
};

struct ImageDataset {
  std::vector<PosedImage> images;  // in records order
  // Accelerometer samples by timestamp (kapture records_accelerometer.txt), camera frame.
  std::map<int64_t, Eigen::Vector3d> accelerometer;
};

// Reads a kapture folder: `dir` is the split that holds sensors/ (e.g. mapping/
// or query/), or the sensors/ folder itself. `trajectories_override`, if
// non-empty, replaces sensors/trajectories.txt. A camera without its own pose
// takes its rig's (rigs.txt): world->camera = rig->camera * world->rig. When
// `require_poses`, an image without a pose is an error naming it. Errors
// (VLOC_ERROR_IO for missing files, VLOC_ERROR_INVALID_ARGUMENT for bad content)
// are one line naming the file and line. sensors/records_accelerometer.txt, when
// present, fills `accelerometer`.
Status ReadKapture(const std::string& dir, bool require_poses, ImageDataset* out,
                   const std::string& trajectories_override = "");

// Reads a COLMAP text model (cameras.txt, images.txt; points3D.txt is ignored)
// with images under `images_dir`.
Status ReadColmapText(const std::string& model_dir, const std::string& images_dir,
                      ImageDataset* out);

// Reads a COLMAP binary model (cameras.bin, images.bin; points3D.bin is
// ignored) with images under `images_dir`. The files are untrusted: counts are
// checked against the file's size, and a truncated file is an error naming it.
Status ReadColmapBinary(const std::string& model_dir, const std::string& images_dir,
                        ImageDataset* out);
// The same from the two files' bytes; `check_files` false skips the check that
// each image file exists (the fuzz target).
Status ParseColmapBinary(const uint8_t* cameras, size_t cameras_size, const uint8_t* images,
                         size_t images_size, const std::string& images_dir, bool check_files,
                         ImageDataset* out);
// The COLMAP model in `model_dir`, text or binary, whichever is there (text
// when both are).
Status ReadColmapModel(const std::string& model_dir, const std::string& images_dir,
                       ImageDataset* out);

// Poses by timestamp from one kapture trajectory file ("timestamp, device, qw,
// qx, qy, qz, tx, ty, tz" lines, world to device; the device id is not
// checked): an app's odometry, for example (vloc-localize --odometry). A
// malformed line is kInvalidArgument naming the file and line.
Status ReadTrajectoryByTimestamp(const std::string& path, std::map<int64_t, Pose>* out);

}  // namespace vloc

#endif  // VLOC_MAPPING_KAPTURE_H_
