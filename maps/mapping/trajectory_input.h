// Robot trajectories as map-making input: a folder of images plus the poses a
// robot's own SLAM or odometry wrote, in the TUM format (TUM RGB-D benchmark,
// ORB-SLAM3's CameraTrajectory.txt) or the KITTI odometry format. Both give
// the same list of posed images as kapture and COLMAP (kapture.h).
//
//  * TUM: one line per pose, "timestamp tx ty tz qx qy qz qw" (seconds; the
//    body's pose in the world: x_world = R x_body + t). Each image's timestamp
//    is its file name ("1305031102.175304.png", as TUM RGB-D names them) or a
//    line "timestamp relative/path" of --image-list (TUM RGB-D's rgb.txt).
//    An image takes the pose with the nearest timestamp within max_dt_s;
//    images with none are left out and counted.
//  * KITTI: one line per image, the 12 numbers of a 3x4 row-major matrix
//    [R | t], x_world = R x_body + t, in image order: the image files of the
//    folder sorted by name (KITTI's 000000.png ...) or --image-list's order.
//
// `camera_to_body` is the camera's pose in the body frame (x_body = R x_cam +
// t), for a camera that is not the trajectory's body; identity otherwise.
#ifndef VLOC_MAPPING_TRAJECTORY_INPUT_H_
#define VLOC_MAPPING_TRAJECTORY_INPUT_H_

#include <cstddef>
#include <string>
#include <vector>

#include "common/pose.h"
#include "common/status.h"
#include "mapping/kapture.h"

namespace vloc {

enum class TrajectoryFormat { kTum, kKitti };

struct TrajectoryInput {
  TrajectoryFormat format = TrajectoryFormat::kTum;
  std::string poses_path;   // the TUM or KITTI file
  std::string images_dir;   // image files, or the root --image-list paths are relative to
  std::string image_list;   // optional: "timestamp relative/path" lines ('#' comments)
  CameraIntrinsics camera;  // every image's camera
  double max_dt_s = 0.02;   // TUM: the largest image-to-pose time difference
  Pose camera_to_body;      // x_body = R x_cam + t
};

struct TrajectoryReport {
  size_t poses = 0;             // lines in the trajectory file
  size_t images = 0;            // images listed
  size_t matched = 0;           // images given a pose
  size_t unmatched = 0;         // TUM: images with no pose within max_dt_s, left out
  std::string first_unmatched;  // the first of them, for the message
  double max_dt_used_s = 0;     // TUM: the largest time difference of a matched image
};

// A pose string of the command line (--camera-to-body): 7 numbers "tx ty tz qx
// qy qz qw" in TUM's order, or 12, a 3x4 row-major [R | t] as KITTI writes it;
// commas or spaces between them. The rotation must be orthonormal (1e-6).
Status ParseRigidTransform(const std::string& text, Pose* body_from_camera);

// A camera as kapture's sensors.txt writes one: "MODEL, width, height,
// params..." (--camera).
Status ParseCameraSpec(const std::string& text, CameraIntrinsics* camera);

// Reads the trajectory and the images, and gives every image with a pose
// world-to-camera (x_cam = R x_world + t), in time order (TUM) or image order
// (KITTI). Errors name the file and line and say what to do.
Status ReadTrajectoryDataset(const TrajectoryInput& input, ImageDataset* out,
                             TrajectoryReport* report);

// Keeps a frame every `metres` of travel or `degrees` of turning since the
// last one kept (the first is always kept), in dataset order: a 30 Hz robot
// log has far more frames than a map needs. Either limit <= 0 is ignored; both
// <= 0 keeps everything. Returns the number kept.
size_t SubsampleByMotion(ImageDataset* dataset, double metres, double degrees);

}  // namespace vloc

#endif  // VLOC_MAPPING_TRAJECTORY_INPUT_H_
