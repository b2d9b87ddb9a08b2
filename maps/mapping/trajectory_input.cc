// TUM and KITTI trajectory readers (trajectory_input.h). Every failure is a
// Status whose message is one line: "<file>:<line>: <what is wrong>; <what to do>".
#include "mapping/trajectory_input.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <utility>

#include <Eigen/Geometry>

#include "mapping/text_fields.h"

namespace vloc {
namespace {

namespace fs = std::filesystem;
using namespace text_fields;  // NOLINT: the readers' shared helpers

struct StampedPose {
  double t = 0;
  int line = 0;
  Pose body_to_world;  // x_world = R x_body + t
};

struct ListedImage {
  double t = 0;          // seconds (TUM), or the line's timestamp
  std::string name;      // relative to images_dir
  std::string where;     // "file:line: " or the file's path, for messages
};

// A rotation from numbers that should be one: re-orthonormalised through a
// quaternion when within `tol` of orthonormal (text files keep 6 to 9 digits).
bool NearRotation(const Eigen::Matrix3d& M, double tol, Eigen::Matrix3d* R) {
  if (!M.allFinite()) return false;
  if ((M * M.transpose() - Eigen::Matrix3d::Identity()).norm() > tol || M.determinant() <= 0) {
    return false;
  }
  *R = Eigen::Quaterniond(M).normalized().toRotationMatrix();
  return true;
}

// "tx ty tz qx qy qz qw" (TUM) -> x_world = R x_body + t.
bool TumPose(const std::vector<double>& v, Pose* pose, std::string* error) {
  // MakePose takes (qw, qx, qy, qz, tx, ty, tz).
  return MakePose({v[6], v[3], v[4], v[5], v[0], v[1], v[2]}, pose, error);
}

// 12 numbers, row-major [R | t].
bool MatrixPose(const std::vector<double>& v, Pose* pose, std::string* error) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = v[size_t(r * 4 + c)];
  }
  if (!NearRotation(M, 1e-3, &pose->R)) {
    *error = "the 3x3 part is not a rotation (orthonormal to 1e-3, determinant +1)";
    return false;
  }
  pose->t = Eigen::Vector3d(v[3], v[7], v[11]);
  return true;
}

// Lines of exactly `n` numbers ('#' comments and blank lines skipped); `make`
// turns each line's numbers into a pose, or says why it cannot.
using MakeStamped = bool (*)(const std::vector<double>& v, size_t index, StampedPose* p,
                             std::string* error);
Status ReadNumberLines(const std::string& path, size_t n, const char* layout, MakeStamped make,
                       std::vector<StampedPose>* out) {
  std::vector<Line> lines;
  Status st = ReadLines(path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(path, line.number);
    const std::vector<std::string> f = SplitSpaces(line.text);
    if (f.size() != n) {
      return MakeError(StatusCode::kInvalidArgument,
                       at + "expected " + layout + ", got " + std::to_string(f.size()) +
                           "; fix the line");
    }
    std::vector<double> v;
    std::string error;
    if (!ParseDoubles(f, 0, n, &v, &error)) {
      return MakeError(StatusCode::kInvalidArgument, at + error + "; fix the line");
    }
    StampedPose p;
    p.line = line.number;
    if (!make(v, out->size(), &p, &error)) return MakeError(StatusCode::kInvalidArgument, at + error);
    out->push_back(std::move(p));
  }
  return Status::Ok();
}

Status ReadTum(const std::string& path, std::vector<StampedPose>* out) {
  Status st = ReadNumberLines(
      path, 8, "8 fields 'timestamp tx ty tz qx qy qz qw' (TUM)",
      [](const std::vector<double>& v, size_t, StampedPose* p, std::string* error) {
        p->t = v[0];
        if (TumPose({v.begin() + 1, v.end()}, &p->body_to_world, error)) return true;
        *error += "; give a valid rotation";
        return false;
      },
      out);
  if (!st.ok()) return st;
  std::stable_sort(out->begin(), out->end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  for (size_t i = 1; i < out->size(); ++i) {
    if ((*out)[i].t == (*out)[i - 1].t) {
      return MakeError(StatusCode::kInvalidArgument,
                       Where(path, (*out)[i].line) + "second pose at timestamp " +
                           Quote(std::to_string((*out)[i].t)) + " (first on line " +
                           std::to_string((*out)[i - 1].line) + "); keep one pose per timestamp");
    }
  }
  return Status::Ok();
}

Status ReadKitti(const std::string& path, std::vector<StampedPose>* out) {
  return ReadNumberLines(
      path, 12, "12 numbers, a 3x4 row-major [R | t] (KITTI)",
      [](const std::vector<double>& v, size_t index, StampedPose* p, std::string* error) {
        p->t = double(index);
        if (MatrixPose(v, &p->body_to_world, error)) return true;
        *error += "; fix the matrix";
        return false;
      },
      out);
}

bool IsImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  static const char* kExt[] = {".png", ".jpg", ".jpeg", ".pgm", ".ppm", ".pnm", ".bmp", ".tif", ".tiff"};
  return std::any_of(std::begin(kExt), std::end(kExt), [&](const char* e) { return ext == e; });
}

// The image files of `dir` (not its sub-folders), sorted by name; with
// `timestamps`, each name's stem must be its time in seconds.
Status ListFolder(const std::string& dir, bool timestamps, std::vector<ListedImage>* out) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return MakeError(StatusCode::kIo, "--images " + Quote(dir) + " is not a folder; give the image folder");
  }
  std::vector<std::string> names;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec) && IsImageFile(it->path())) names.push_back(it->path().filename().string());
  }
  if (ec) return MakeError(StatusCode::kIo, "cannot list " + Quote(dir) + ": " + ec.message());
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    ListedImage im;
    im.name = name;
    im.where = Join(dir, name) + ": ";
    if (timestamps) {
      std::string error;
      if (!ParseDouble(fs::path(name).stem().string(), &im.t, &error)) {
        return MakeError(StatusCode::kInvalidArgument,
                         im.where + "no timestamp in the file name; name the images by their "
                                    "time in seconds (TUM RGB-D: 1305031102.175304.png) or pass "
                                    "--image-list FILE with 'timestamp relative/path' lines");
      }
    }
    out->push_back(std::move(im));
  }
  return Status::Ok();
}

// --image-list: "timestamp relative/path" per line (TUM RGB-D's rgb.txt); for
// KITTI a line may be the path alone.
Status ReadImageList(const std::string& path, bool need_time, std::vector<ListedImage>* out) {
  std::vector<Line> lines;
  Status st = ReadLines(path, true, &lines);
  if (!st.ok()) return st;
  for (const Line& line : lines) {
    const std::string at = Where(path, line.number);
    std::string text = kapture::Trim(line.text);
    const size_t space = text.find_first_of(" \t");
    ListedImage im;
    im.where = at;
    std::string error;
    if (space == std::string::npos) {
      if (need_time) {
        return MakeError(StatusCode::kInvalidArgument,
                         at + "expected 'timestamp relative/path'; give the image's time in seconds");
      }
      im.t = double(out->size());
      im.name = text;
    } else {
      if (!ParseDouble(text.substr(0, space), &im.t, &error)) {
        return MakeError(StatusCode::kInvalidArgument,
                         at + "timestamp: " + error + "; expected 'timestamp relative/path'");
      }
      im.name = kapture::Trim(text.substr(space + 1));
    }
    if (im.name.empty()) {
      return MakeError(StatusCode::kInvalidArgument, at + "no image path; expected 'timestamp relative/path'");
    }
    out->push_back(std::move(im));
  }
  return Status::Ok();
}

Status ReadDatasetImpl(const TrajectoryInput& in, ImageDataset* out, TrajectoryReport* report) {
  const bool tum = in.format == TrajectoryFormat::kTum;
  if (!(in.max_dt_s >= 0) || !std::isfinite(in.max_dt_s)) {
    return MakeError(StatusCode::kInvalidArgument, "--max-dt must be a finite number of seconds >= 0");
  }
  if (!IsRigid(in.camera_to_body)) {
    return MakeError(StatusCode::kInvalidArgument, "--camera-to-body is not a rigid transform");
  }
  std::vector<StampedPose> poses;
  Status st = tum ? ReadTum(in.poses_path, &poses) : ReadKitti(in.poses_path, &poses);
  if (!st.ok()) return st;
  if (poses.empty()) {
    return MakeError(StatusCode::kInvalidArgument,
                     in.poses_path + ": no poses; give the trajectory the robot wrote");
  }
  std::vector<ListedImage> images;
  st = in.image_list.empty() ? ListFolder(in.images_dir, tum, &images)
                             : ReadImageList(in.image_list, tum, &images);
  if (!st.ok()) return st;
  if (images.empty()) {
    return MakeError(StatusCode::kInvalidArgument,
                     (in.image_list.empty() ? in.images_dir : in.image_list) +
                         ": no images (.png, .jpg, .pgm, ...); give the robot's image folder");
  }
  if (!tum && images.size() != poses.size()) {
    return MakeError(StatusCode::kInvalidArgument,
                     in.poses_path + " has " + std::to_string(poses.size()) + " poses but " +
                         std::to_string(images.size()) + " images are listed; KITTI gives one "
                         "pose per image, in order: list exactly those images (--image-list)");
  }
  if (tum) {
    std::stable_sort(images.begin(), images.end(),
                     [](const ListedImage& a, const ListedImage& b) { return a.t < b.t; });
  }
  TrajectoryReport rep;
  rep.poses = poses.size();
  rep.images = images.size();
  ImageDataset ds;
  for (size_t i = 0; i < images.size(); ++i) {
    const ListedImage& im = images[i];
    const StampedPose* match = &poses[i < poses.size() ? i : 0];
    if (tum) {
      auto it = std::lower_bound(poses.begin(), poses.end(), im.t,
                                 [](const StampedPose& p, double t) { return p.t < t; });
      const StampedPose* best = nullptr;
      if (it != poses.end()) best = &*it;
      if (it != poses.begin() && (!best || im.t - std::prev(it)->t <= best->t - im.t)) {
        best = &*std::prev(it);
      }
      const double dt = std::fabs(best->t - im.t);
      if (!(dt <= in.max_dt_s)) {
        if (rep.unmatched++ == 0) rep.first_unmatched = im.name;
        continue;
      }
      rep.max_dt_used_s = std::max(rep.max_dt_used_s, dt);
      match = best;
    }
    PosedImage p;
    p.name = im.name;
    p.path = Join(in.images_dir, im.name);
    if (!FileExists(p.path)) {
      return MakeError(StatusCode::kIo, im.where + "image " + Quote(p.path) +
                                            " does not exist; fix the path or --images");
    }
    p.sensor_id = "camera";
    p.timestamp = tum ? int64_t(std::llround(im.t * 1e6)) : int64_t(i);  // TUM: microseconds
    p.camera = in.camera;
    p.has_pose = true;
    // world -> camera = (world <- body <- camera)^-1.
    p.pose = (match->body_to_world * in.camera_to_body).Inverse();
    ds.images.push_back(std::move(p));
  }
  rep.matched = ds.images.size();
  if (ds.images.empty()) {
    return MakeError(StatusCode::kInvalidArgument,
                     "no image has a pose within --max-dt " + std::to_string(in.max_dt_s) +
                         " s of its timestamp (first: " + Quote(rep.first_unmatched) +
                         "); check that the images and " + in.poses_path +
                         " use the same clock and unit (seconds), or raise --max-dt");
  }
  *out = std::move(ds);
  if (report) *report = rep;
  return Status::Ok();
}

}  // namespace

Status ParseRigidTransform(const std::string& text, Pose* body_from_camera) {
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), ',', ' ');
  const std::vector<std::string> f = SplitSpaces(spaced);
  std::vector<double> v;
  std::string error;
  if ((f.size() != 7 && f.size() != 12) || !ParseDoubles(f, 0, f.size(), &v, &error)) {
    return MakeError(StatusCode::kInvalidArgument,
                     "--camera-to-body " + Quote(text) + ": " +
                         (error.empty() ? std::to_string(f.size()) + " numbers" : error) +
                         "; give 7 numbers 'tx ty tz qx qy qz qw' or 12, a 3x4 row-major [R | t]");
  }
  Pose p;
  if (f.size() == 7 ? !TumPose(v, &p, &error) : !MatrixPose(v, &p, &error)) {
    return MakeError(StatusCode::kInvalidArgument, "--camera-to-body " + Quote(text) + ": " + error);
  }
  if (body_from_camera) *body_from_camera = p;
  return Status::Ok();
}

Status ParseCameraSpec(const std::string& text, CameraIntrinsics* camera) {
  std::string error;
  if (!ParseCameraFields(SplitCommas(text), 0, camera, &error)) {
    return MakeError(StatusCode::kInvalidArgument, "--camera " + Quote(text) + ": " + error);
  }
  return Status::Ok();
}

Status ReadTrajectoryDataset(const TrajectoryInput& input, ImageDataset* out,
                             TrajectoryReport* report) {
  if (!out) return MakeError(StatusCode::kInvalidArgument, "ReadTrajectoryDataset: out is NULL");
  return Guarded("ReadTrajectoryDataset", [&] { return ReadDatasetImpl(input, out, report); });
}

size_t SubsampleByMotion(ImageDataset* ds, double metres, double degrees) {
  if (!ds || ds->images.empty() || (!(metres > 0) && !(degrees > 0))) {
    return ds ? ds->images.size() : 0;
  }
  std::vector<PosedImage> kept;
  const PosedImage* last = nullptr;
  for (PosedImage& im : ds->images) {
    const bool keep = !last || !im.has_pose || !last->has_pose ||
                      (metres > 0 && PositionError(im.pose, last->pose) >= metres) ||
                      (degrees > 0 && RotationErrorDeg(im.pose, last->pose) >= degrees);
    if (!keep) continue;
    kept.push_back(std::move(im));
    last = &kept.back();
  }
  // `last` points into `kept`, which may reallocate: it is re-read after each push.
  ds->images = std::move(kept);
  return ds->images.size();
}

}  // namespace vloc
