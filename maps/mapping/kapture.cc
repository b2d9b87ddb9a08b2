// Kapture 1.1 text and COLMAP text readers. Every failure is a Status whose
// message is one line: "<file>:<line>: <what is wrong>; <what to do>". Nothing
// here throws out of the public functions.
#include "mapping/kapture.h"
#include "mapping/text_fields.h"
#include "platform/kapture_text.h"
#include "vloc/vloc.h"  // vloc_status codes (until this moves out of sdk/src)

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>
#include <set>
#include <sstream>
#include <utility>

#include <Eigen/Dense>

namespace vloc {
namespace {

namespace fs = std::filesystem;
using namespace text_fields;  // NOLINT: the readers' shared helpers

// ---------------------------------------------------------------------------
// Text helpers.

// The kapture text conventions are written once, in platform/kapture_text.h,
// which the device's replay sources use too.
using kapture::Trim;

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------------------
// Kapture.

struct SensorInfo {
  std::string type;  // lower case: "camera", "accelerometer", ...
  CameraIntrinsics camera;
  int line = 0;
};

using PoseKey = std::pair<int64_t, std::string>;  // (timestamp, device id)

Status ReadSensors(const std::string& path, std::map<std::string, SensorInfo>* sensors) {
  std::vector<Line> lines;
  Status st = ReadLines(path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(path, line.number);
    const std::vector<std::string> f = SplitCommas(line.text);
    if (f.size() < 3) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected 'sensor_id, name, sensor_type, [params]+', got " +
                           std::to_string(f.size()) + " field(s); fix the line");
    }
    if (f[0].empty()) {
      return MakeError(StatusCode::kInvalidArgument, at + "empty sensor_id; give the sensor an id");
    }
    if (sensors->count(f[0])) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "sensor " + Quote(f[0]) + " already defined on line " +
                           std::to_string((*sensors)[f[0]].line) + "; sensor ids must be unique");
    }
    SensorInfo info;
    info.type = Lower(f[2]);
    info.line = line.number;
    if (info.type == "camera") {
      if (f.size() < 6) {
        return MakeError(StatusCode::kInvalidArgument,
                         at + "camera " + Quote(f[0]) +
                             " needs 'MODEL, width, height, params...' after the sensor type; "
                             "fix the line");
      }
      std::string error;
      if (!ParseCameraFields(f, 3, &info.camera, &error)) {
        return MakeError(StatusCode::kInvalidArgument, at + "camera " + Quote(f[0]) + ": " + error);
      }
    }
    (*sensors)[f[0]] = info;
  }
  return Status::Ok();
}

// rigs.txt: rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz (rig to sensor).
Status ReadRigs(const std::string& path, std::map<std::string, std::map<std::string, Pose>>* rigs,
                std::vector<std::string>* rig_order) {
  std::vector<Line> lines;
  Status st = ReadLines(path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(path, line.number);
    const std::vector<std::string> f = SplitCommas(line.text);
    if (f.size() != 9) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected 9 fields 'rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz', got " +
                           std::to_string(f.size()) + "; fix the line");
    }
    if (f[0].empty() || f[1].empty()) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "empty rig_id or sensor_id; give both ids");
    }
    std::vector<double> v;
    std::string error;
    if (!ParseDoubles(f, 2, 7, &v, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix the rig transform");
    }
    Pose pose;
    if (!MakePose(v, &pose, &error)) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + error + "; give a valid rotation for sensor " + Quote(f[1]));
    }
    if (!rigs->count(f[0])) rig_order->push_back(f[0]);
    auto& members = (*rigs)[f[0]];
    if (members.count(f[1])) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "sensor " + Quote(f[1]) + " appears twice in rig " + Quote(f[0]) +
                           "; keep one line");
    }
    members[f[1]] = pose;
  }
  return Status::Ok();
}

// trajectories.txt: timestamp, device_id, qw, qx, qy, qz, tx, ty, tz (world to device).
Status ReadTrajectories(const std::string& path, std::map<PoseKey, Pose>* poses) {
  std::vector<Line> lines;
  Status st = ReadLines(path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(path, line.number);
    const std::vector<std::string> f = SplitCommas(line.text);
    if (f.size() != 9) {
      return MakeError(StatusCode::kInvalidArgument,
          at + "expected 9 fields 'timestamp, device_id, qw, qx, qy, qz, tx, ty, tz', got " +
              std::to_string(f.size()) + "; fix the line");
    }
    int64_t ts = 0;
    std::string error;
    if (!ParseInt64(f[0], &ts, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + "timestamp: " + error + "; fix the timestamp");
    }
    if (f[1].empty()) {
      return MakeError(StatusCode::kInvalidArgument, at + "empty device_id; name the sensor or rig");
    }
    std::vector<double> v;
    if (!ParseDoubles(f, 2, 7, &v, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix the pose");
    }
    Pose pose;
    if (!MakePose(v, &pose, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; give a valid rotation");
    }
    if (!poses->emplace(PoseKey(ts, f[1]), pose).second) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "second pose for timestamp " + f[0] + " and device " + Quote(f[1]) +
                           "; keep one line per (timestamp, device)");
    }
  }
  return Status::Ok();
}

// records_accelerometer.txt: timestamp, device_id, x_acc, y_acc, z_acc. The
// syntax is platform's reader's; what the lines mean together is checked here.
Status ReadAccelerometer(const std::string& path, const std::map<std::string, SensorInfo>& sensors,
                         const std::string& sensors_path,
                         std::map<int64_t, Eigen::Vector3d>* samples) {
  std::vector<kapture::AccelerometerRecord> records;
  std::string error;
  const vloc_status code = kapture::ReadRecordsAccelerometer(path, &records, &error);
  if (code != VLOC_OK) return MakeError(StatusCode(code), error);
  std::map<int64_t, int> seen;  // timestamp -> line
  for (const kapture::AccelerometerRecord& r : records) {
    const std::string at = Where(path, r.line);
    if (!sensors.count(r.device_id)) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "device " + Quote(r.device_id) + " is not in " + sensors_path +
                           "; add a line '" + r.device_id + ", , accelerometer' there");
    }
    auto it = seen.find(r.timestamp);
    if (it != seen.end()) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "second accelerometer sample for timestamp " + std::to_string(r.timestamp) +
                           " (first on line " + std::to_string(it->second) +
                           "); keep one sample per timestamp");
    }
    seen[r.timestamp] = r.line;
    (*samples)[r.timestamp] = Eigen::Vector3d(r.accel[0], r.accel[1], r.accel[2]);
  }
  return Status::Ok();
}

Status ReadKaptureImpl(const std::string& dir, bool require_poses, ImageDataset* out,
                       const std::string& trajectories_override) {
  // Locate the sensors/ folder.
  std::string sensors_dir;
  if (FileExists(Join(Join(dir, "sensors"), "sensors.txt"))) {
    sensors_dir = Join(dir, "sensors");
  } else if (FileExists(Join(dir, "sensors.txt"))) {
    sensors_dir = dir;
  } else {
    return MakeError(StatusCode::kIo, Join(Join(dir, "sensors"), "sensors.txt") +
                                        ": file not found (nor " + Join(dir, "sensors.txt") +
                                        "); pass a kapture split folder (e.g. mapping/) that "
                                        "holds sensors/sensors.txt");
  }
  const std::string sensors_path = Join(sensors_dir, "sensors.txt");
  const std::string records_path = Join(sensors_dir, "records_camera.txt");
  const std::string rigs_path = Join(sensors_dir, "rigs.txt");
  const std::string accel_path = Join(sensors_dir, "records_accelerometer.txt");
  const std::string traj_path = trajectories_override.empty()
                                    ? Join(sensors_dir, "trajectories.txt")
                                    : trajectories_override;

  std::map<std::string, SensorInfo> sensors;
  Status st = ReadSensors(sensors_path, &sensors);
  if (!st.ok()) return st;

  if (!FileExists(records_path)) {
    return MakeError(StatusCode::kIo, records_path +
                                        ": file not found; a kapture split needs "
                                        "sensors/records_camera.txt listing its images");
  }

  std::map<std::string, std::map<std::string, Pose>> rigs;
  std::vector<std::string> rig_order;
  if (FileExists(rigs_path)) {
    st = ReadRigs(rigs_path, &rigs, &rig_order);
    if (!st.ok()) return st;
  }

  std::map<PoseKey, Pose> poses;
  bool have_trajectories = FileExists(traj_path);
  if (!trajectories_override.empty() && !have_trajectories) {
    return MakeError(StatusCode::kIo, traj_path +
                                        ": trajectories file not found; check the path given "
                                        "to replace sensors/trajectories.txt");
  }
  if (have_trajectories) {
    st = ReadTrajectories(traj_path, &poses);
    if (!st.ok()) return st;
  }

  std::vector<Line> lines;
  st = ReadLines(records_path, true, &lines);
  if (!st.ok()) return st;
  ImageDataset result;
  for (const Line& line : lines) {
    const std::string at = Where(records_path, line.number);
    const std::vector<std::string> f = SplitCommas(line.text);
    if (f.size() != 3) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected 3 fields 'timestamp, device_id, image_path', got " +
                           std::to_string(f.size()) + "; fix the line");
    }
    PosedImage image;
    std::string error;
    if (!ParseInt64(f[0], &image.timestamp, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + "timestamp: " + error + "; fix the timestamp");
    }
    image.sensor_id = f[1];
    image.name = f[2];
    auto sensor = sensors.find(f[1]);
    if (sensor == sensors.end()) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "sensor " + Quote(f[1]) + " is not defined in " + sensors_path +
                           "; add it there as a camera or fix the device_id");
    }
    if (sensor->second.type != "camera") {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "sensor " + Quote(f[1]) + " is a " + Quote(sensor->second.type) +
                           ", not a camera, in " + sensors_path + " line " +
                           std::to_string(sensor->second.line) + "; fix the device_id");
    }
    if (image.name.empty()) {
      return MakeError(StatusCode::kInvalidArgument, at + "empty image_path; give the image file");
    }
    image.camera = sensor->second.camera;
    image.path = Join(Join(sensors_dir, "records_data"), image.name);
    if (!FileExists(image.path)) {
      return MakeError(StatusCode::kIo, at + "image file " + image.path +
                                          " not found; put the image under sensors/records_data/ "
                                          "or fix image_path");
    }

    // Pose: the camera's own, else through a rig that holds it.
    auto direct = poses.find(PoseKey(image.timestamp, image.sensor_id));
    if (direct != poses.end()) {
      image.pose = direct->second;
      image.has_pose = true;
    } else {
      for (const std::string& rig_id : rig_order) {
        const auto& members = rigs[rig_id];
        auto member = members.find(image.sensor_id);
        if (member == members.end()) continue;
        auto world_to_rig = poses.find(PoseKey(image.timestamp, rig_id));
        if (world_to_rig == poses.end()) continue;
        image.pose = member->second * world_to_rig->second;  // rig->sensor * world->rig
        image.has_pose = true;
        break;
      }
    }
    if (require_poses && !image.has_pose) {
      std::string rig_ids;
      for (const std::string& rig_id : rig_order) {
        if (rigs[rig_id].count(image.sensor_id)) rig_ids += (rig_ids.empty() ? "" : " or ") + Quote(rig_id);
      }
      return MakeError(StatusCode::kInvalidArgument,
          at + "no pose for image " + image.name + ": " + traj_path +
              (have_trajectories ? "" : " (file not found)") + " has no line for timestamp " + f[0] +
              " and device " + Quote(image.sensor_id) +
              (rig_ids.empty() ? std::string() : " or its rig " + rig_ids) +
              "; add the pose, or drop the record");
    }
    result.images.push_back(std::move(image));
  }

  if (FileExists(accel_path)) {
    st = ReadAccelerometer(accel_path, sensors, sensors_path, &result.accelerometer);
    if (!st.ok()) return st;
  }
  *out = std::move(result);
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// COLMAP text.

Status ReadColmapImpl(const std::string& model_dir, const std::string& images_dir,
                      ImageDataset* out) {
  const std::string cameras_path = Join(model_dir, "cameras.txt");
  const std::string images_path = Join(model_dir, "images.txt");
  for (const std::string& p : {cameras_path, images_path}) {
    if (!FileExists(p)) {
      std::string hint = "; pass the folder of a COLMAP text model (cameras.txt, images.txt)";
      if (FileExists(Join(model_dir, "cameras.bin"))) {
        hint = "; only a binary model is there: convert it with 'colmap model_converter "
               "--input_path M --output_path M --output_type TXT'";
      }
      return MakeError(StatusCode::kIo, p + ": file not found" + hint);
    }
  }

  // cameras.txt: CAMERA_ID MODEL WIDTH HEIGHT PARAMS...
  std::map<std::string, CameraIntrinsics> cameras;
  std::vector<Line> lines;
  Status st = ReadLines(cameras_path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(cameras_path, line.number);
    const std::vector<std::string> f = SplitSpaces(line.text);
    if (f.size() < 5) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS...', got " +
                           std::to_string(f.size()) + " field(s); fix the line");
    }
    std::string error;
    int64_t id = 0;
    if (!ParseInt64(f[0], &id, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + "CAMERA_ID: " + error + "; fix the id");
    }
    uint32_t width = 0, height = 0;
    if (!ParseDimension(f[2], &width, &error) || !ParseDimension(f[3], &height, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix WIDTH and HEIGHT");
    }
    std::vector<double> params;
    if (!ParseDoubles(f, 4, f.size() - 4, &params, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix the parameter");
    }
    CameraIntrinsics camera;
    if (!ParseCameraModel(f[1], params, width, height, &camera, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + "camera " + f[0] + ": " + error);
    }
    const std::string key = std::to_string(id);
    if (cameras.count(key)) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "CAMERA_ID " + key + " defined twice; camera ids must be unique");
    }
    cameras[key] = camera;
  }

  // images.txt: pairs of lines. The second (POINTS2D) may be empty, so blank
  // lines cannot simply be skipped: after an image line the next line is always
  // its points, whatever it holds.
  st = ReadLines(images_path, false, &lines);
  if (!st.ok()) return st;
  ImageDataset result;
  std::set<int64_t> image_ids;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string text = Trim(lines[i].text);
    if (text.empty() || text[0] == '#') continue;  // header comments, trailing blank lines
    const std::string at = Where(images_path, lines[i].number);
    std::vector<std::string> f = SplitSpaces(text);
    if (f.size() < 10) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME', got " +
                           std::to_string(f.size()) +
                           " field(s); each image takes two lines (the second, POINTS2D, may be "
                           "empty)");
    }
    std::string error;
    PosedImage image;
    if (!ParseInt64(f[0], &image.timestamp, &error)) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "IMAGE_ID: " + error +
                           "; fix the id (or a POINTS2D line is missing before this line)");
    }
    if (!image_ids.insert(image.timestamp).second) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "IMAGE_ID " + f[0] + " appears twice; image ids must be unique");
    }
    std::vector<double> v;
    if (!ParseDoubles(f, 1, 7, &v, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix the pose");
    }
    if (!MakePose(v, &image.pose, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; give a valid rotation");
    }
    image.has_pose = true;
    int64_t camera_id = 0;
    if (!ParseInt64(f[8], &camera_id, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + "CAMERA_ID: " + error + "; fix the id");
    }
    image.sensor_id = std::to_string(camera_id);
    auto camera = cameras.find(image.sensor_id);
    if (camera == cameras.end()) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "CAMERA_ID " + f[8] + " is not in " + cameras_path +
                           "; add the camera or fix the id");
    }
    image.camera = camera->second;
    // NAME is the rest of the line after the ninth field (names may hold spaces).
    {
      size_t pos = 0;
      for (int k = 0; k < 9; ++k) {
        pos = text.find_first_not_of(" \t", pos);
        pos = text.find_first_of(" \t", pos);
      }
      image.name = Trim(text.substr(pos));
    }
    image.path = Join(images_dir, image.name);
    if (!FileExists(image.path)) {
      return MakeError(StatusCode::kIo, at + "image file " + image.path +
                                          " not found; check images_dir or the NAME field");
    }
    // The POINTS2D line: X Y POINT3D_ID triples (ignored), possibly empty.
    if (i + 1 < lines.size()) {
      ++i;
      const std::vector<std::string> points = SplitSpaces(lines[i].text);
      if (points.size() % 3 != 0) {
        return MakeError(StatusCode::kInvalidArgument,
                         Where(images_path, lines[i].number) +
                             "POINTS2D line must hold 'X Y POINT3D_ID' triples, got " +
                             std::to_string(points.size()) +
                             " field(s); each image line must be followed by its POINTS2D line "
                             "(empty when it has none)");
      }
    }
    result.images.push_back(std::move(image));
  }
  *out = std::move(result);
  return Status::Ok();
}

}  // namespace

// ---------------------------------------------------------------------------
// CameraIntrinsics.

namespace {
double Param(const std::vector<double>& p, size_t i) { return i < p.size() ? p[i] : 0.0; }
}  // namespace

double CameraIntrinsics::fx() const { return Param(params, 0); }

double CameraIntrinsics::fy() const {
  switch (model) {
    case CameraModelType::kPinhole:
    case CameraModelType::kOpenCV: return Param(params, 1);
    default: return Param(params, 0);
  }
}

double CameraIntrinsics::cx() const {
  switch (model) {
    case CameraModelType::kPinhole:
    case CameraModelType::kOpenCV: return Param(params, 2);
    default: return Param(params, 1);
  }
}

double CameraIntrinsics::cy() const {
  switch (model) {
    case CameraModelType::kPinhole:
    case CameraModelType::kOpenCV: return Param(params, 3);
    default: return Param(params, 2);
  }
}

Eigen::Vector4d CameraIntrinsics::Distortion() const {
  switch (model) {
    case CameraModelType::kSimpleRadial: return Eigen::Vector4d(Param(params, 3), 0, 0, 0);
    case CameraModelType::kRadial:
      return Eigen::Vector4d(Param(params, 3), Param(params, 4), 0, 0);
    case CameraModelType::kOpenCV:
      return Eigen::Vector4d(Param(params, 4), Param(params, 5), Param(params, 6),
                             Param(params, 7));
    default: return Eigen::Vector4d::Zero();
  }
}

bool CameraIntrinsics::HasDistortion() const { return !Distortion().isZero(0.0); }

namespace {
// OpenCV's model on normalised coordinates, with its Jacobian.
Eigen::Vector2d DistortNormalised(const Eigen::Vector4d& d, const Eigen::Vector2d& p,
                                  Eigen::Matrix2d* jacobian) {
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3];
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const Eigen::Vector2d out(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (jacobian) {
    const double dradial = 2.0 * (k1 + 2.0 * k2 * r2);  // d radial / d x = x * dradial
    (*jacobian)(0, 0) = radial + x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
    (*jacobian)(0, 1) = x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    (*jacobian)(1, 0) = x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    (*jacobian)(1, 1) = radial + y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return out;
}
}  // namespace

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& px) const {
  const Eigen::Vector4d d = Distortion();
  const double fx_ = fx(), fy_ = fy();
  if (d.isZero(0.0) || fx_ == 0.0 || fy_ == 0.0) return px;
  const Eigen::Vector2d n((px.x() - cx()) / fx_, (px.y() - cy()) / fy_);
  const Eigen::Vector2d nd = DistortNormalised(d, n, nullptr);
  return Eigen::Vector2d(nd.x() * fx_ + cx(), nd.y() * fy_ + cy());
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& px) const {
  const Eigen::Vector4d d = Distortion();
  const double fx_ = fx(), fy_ = fy();
  if (d.isZero(0.0) || fx_ == 0.0 || fy_ == 0.0 || !px.allFinite()) return px;
  const Eigen::Vector2d target((px.x() - cx()) / fx_, (px.y() - cy()) / fy_);
  // Gauss-Newton (a 2x2 Newton step) from the distorted point; keeps the best
  // iterate so a pathological model never makes things worse.
  Eigen::Vector2d n = target;
  Eigen::Vector2d best = n;
  double best_err = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < 50; ++iter) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = DistortNormalised(d, n, &J) - target;
    const double err = r.squaredNorm();
    if (!std::isfinite(err)) break;
    if (err < best_err) {
      best_err = err;
      best = n;
    }
    if (err < 1e-30) break;
    const double det = J.determinant();
    if (!(std::fabs(det) > 1e-12)) break;
    const Eigen::Vector2d step = J.inverse() * r;
    n -= step;
    if (step.squaredNorm() < 1e-32) {
      const Eigen::Vector2d r2 = DistortNormalised(d, n, nullptr) - target;
      if (r2.squaredNorm() < best_err) best = n;
      break;
    }
  }
  return Eigen::Vector2d(best.x() * fx_ + cx(), best.y() * fy_ + cy());
}

bool ParseCameraModel(const std::string& name, const std::vector<double>& params, uint32_t width,
                      uint32_t height, CameraIntrinsics* camera, std::string* error) {
  struct ModelSpec {
    const char* name;
    CameraModelType type;
    size_t count;
    const char* order;
  };
  static const ModelSpec kModels[] = {
      {"SIMPLE_PINHOLE", CameraModelType::kSimplePinhole, 3, "f cx cy"},
      {"PINHOLE", CameraModelType::kPinhole, 4, "fx fy cx cy"},
      {"SIMPLE_RADIAL", CameraModelType::kSimpleRadial, 4, "f cx cy k"},
      {"RADIAL", CameraModelType::kRadial, 5, "f cx cy k1 k2"},
      {"OPENCV", CameraModelType::kOpenCV, 8, "fx fy cx cy k1 k2 p1 p2"},
      {"EQUIRECTANGULAR", CameraModelType::kEquirectangular, 0, "none: width and height only"},
  };
  std::string dummy;
  if (!error) error = &dummy;
  const std::string upper = Upper(Trim(name));
  const ModelSpec* spec = nullptr;
  for (const ModelSpec& m : kModels) {
    if (upper == m.name) spec = &m;
  }
  if (!spec) {
    *error = "unknown camera model " + Quote(name) +
             "; use one of SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, "
             "EQUIRECTANGULAR (undistort the images first for other models)";
    return false;
  }
  if (params.size() != spec->count) {
    *error = std::string(spec->name) + " takes " + std::to_string(spec->count) + " parameters (" +
             spec->order + "), got " + std::to_string(params.size()) + "; fix the parameter list";
    return false;
  }
  for (size_t i = 0; i < params.size(); ++i) {
    if (!std::isfinite(params[i])) {
      *error = std::string(spec->name) + " parameter " + std::to_string(i + 1) +
               " is not finite; fix the parameter list";
      return false;
    }
  }
  if (width == 0 || height == 0) {
    *error = "width and height must be positive; fix the image size";
    return false;
  }
  CameraIntrinsics c;
  c.model = spec->type;
  c.width = width;
  c.height = height;
  c.params = params;
  if (c.IsPanorama()) {
    if (width != 2 * height) {
      *error = "an EQUIRECTANGULAR panorama is 360 x 180 degrees: its width must be twice its "
               "height (got " + std::to_string(width) + " x " + std::to_string(height) + ")";
      return false;
    }
    if (camera) *camera = c;
    return true;
  }
  if (!(c.fx() > 0.0) || !(c.fy() > 0.0)) {
    *error = std::string(spec->name) + " focal length must be positive (" + spec->order +
             "); fix the parameter list";
    return false;
  }
  if (camera) *camera = c;
  return true;
}

bool ParseCameraFields(const std::vector<std::string>& fields, size_t first,
                       CameraIntrinsics* camera, std::string* error) {
  std::string dummy;
  if (!error) error = &dummy;
  if (fields.size() < first + 3) {
    *error = "expected 'MODEL, width, height, params...'; give the model, the image size and "
             "its parameters";
    return false;
  }
  uint32_t width = 0, height = 0;
  if (!ParseDimension(fields[first + 1], &width, error) ||
      !ParseDimension(fields[first + 2], &height, error)) {
    *error += "; fix width and height";
    return false;
  }
  std::vector<double> params;
  if (!ParseDoubles(fields, first + 3, fields.size() - first - 3, &params, error)) {
    *error += "; fix the parameter";
    return false;
  }
  return ParseCameraModel(fields[first], params, width, height, camera, error);
}

Status ReadKapture(const std::string& dir, bool require_poses, ImageDataset* out,
                   const std::string& trajectories_override) {
  if (!out) return MakeError(StatusCode::kInvalidArgument, "ReadKapture: out is NULL");
  return Guarded("ReadKapture", [&] {
    return ReadKaptureImpl(dir, require_poses, out, trajectories_override);
  });
}

Status ReadColmapText(const std::string& model_dir, const std::string& images_dir,
                      ImageDataset* out) {
  if (!out) return MakeError(StatusCode::kInvalidArgument, "ReadColmapText: out is NULL");
  return Guarded("ReadColmapText", [&] { return ReadColmapImpl(model_dir, images_dir, out); });
}

Status ReadTrajectoryByTimestamp(const std::string& path, std::map<int64_t, Pose>* out) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return {StatusCode::kIo, "cannot read " + path};
  char line[1024];
  int lineno = 0;
  Status st;
  while (std::fgets(line, sizeof(line), f)) {
    ++lineno;
    const char* p = line;
    while (*p == ' ' || *p == '\t') ++p;
    if (*p == '#' || *p == '\n' || *p == '\0') continue;
    char* end = nullptr;
    const long long ts = std::strtoll(p, &end, 10);
    p = end;
    while (*p == ',' || *p == ' ') ++p;
    while (*p && *p != ',') ++p;  // the device id
    double v[7];
    int k = 0;
    for (; k < 7; ++k) {
      while (*p == ',' || *p == ' ') ++p;
      v[k] = std::strtod(p, &end);
      if (end == p || !std::isfinite(v[k])) break;
      p = end;
    }
    if (k < 7) {
      st = {StatusCode::kInvalidArgument,
            path + ":" + std::to_string(lineno) +
                ": expected 'timestamp, device, qw, qx, qy, qz, tx, ty, tz'"};
      break;
    }
    (*out)[ts] = Pose::FromQuaternion(v[0], v[1], v[2], v[3], Eigen::Vector3d(v[4], v[5], v[6]));
  }
  std::fclose(f);
  return st;
}

}  // namespace vloc
