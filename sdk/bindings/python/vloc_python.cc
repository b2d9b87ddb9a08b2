// The Python module `vloc` (pybind11), over the C API (vloc/vloc.h) and nothing
// else, for evaluation scripts next to hloc and kapture:
//
//   import vloc
//   m = vloc.Map("gallery.vloc")
//   loc = vloc.Localizer(m)
//   r = loc.localize(image, K, gravity=None)   # image: HxW, HxWx3 or HxWx4 uint8
//   if r.ok: print(r.R, r.t, r.confidence, r.inliers)
//
// Conventions are the C API's: poses are world to camera (x_cam = R x_world +
// t), the camera centre is r.position, intrinsics are in pixels of the image
// passed. Errors raise vloc.Error (a RuntimeError) carrying .status and the C
// API's message; "not localised" is not an error (r.ok is False).
//
// Threads: localize() and Tracker.push() release the GIL while vloc works, so
// Python threads with a localizer each run in parallel. A Localizer (like the C
// API's) serves one call at a time: a second thread calling the same one waits
// for it (a mutex), it does not corrupt it. A Map is shared by any number.
#include <Eigen/Geometry>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "vloc/vloc.h"

namespace py = pybind11;

namespace {

// Numbers from any array-like (list, tuple, numpy array of any dtype), as
// contiguous doubles; empty (false) when `v` is not array-like.
using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
Doubles AsDoubles(py::handle v) { return Doubles::ensure(v); }

// vloc.Error: the status (a vloc.Status) and the message, raised for every
// error status of the C API.
// A raw pointer, created once and never freed: a py::object here would be
// released after the interpreter has gone.
PyObject* g_error_type = nullptr;

[[noreturn]] void Raise(vloc_status status, const std::string& message) {
  py::object err = py::reinterpret_borrow<py::object>(g_error_type)(message);
  err.attr("status") = py::cast(status);
  PyErr_SetObject(g_error_type, err.ptr());
  throw py::error_already_set();
}

// A finite double from a Python number, or a TypeError/ValueError naming `what`.
double Finite(py::handle v, const char* what) {
  double d = py::cast<double>(v);
  if (!std::isfinite(d)) throw py::value_error(std::string(what) + " must be finite, not " +
                                               py::str(v).cast<std::string>());
  return d;
}

std::array<double, 3> Vec3(py::handle v, const char* what) {
  Doubles a = AsDoubles(v);
  if (!a || a.size() != 3)
    throw py::value_error(std::string(what) + " must be 3 numbers (x, y, z)");
  std::array<double, 3> out{};
  for (int i = 0; i < 3; ++i) out[i] = a.data()[i];
  return out;
}

class Map {
 public:
  Map(const std::string& path, bool copy) {
    char message[512] = {0};
    vloc_map* m = nullptr;
    vloc_status st = vloc_map_open_with_flags(path.c_str(), copy ? static_cast<uint32_t>(VLOC_MAP_OPEN_COPY) : 0u, &m,
                                              message, sizeof(message));
    if (st != VLOC_OK) Raise(st, message);
    map_.reset(m);
    info_.struct_size = sizeof(info_);
    st = vloc_map_get_info(m, &info_);
    if (st != VLOC_OK) Raise(st, "vloc_map_get_info failed on " + path);
    path_ = path;
  }
  const vloc_map* get() const { return map_.get(); }
  const vloc_map_info& info() const { return info_; }
  const std::string& path() const { return path_; }
  std::optional<std::string> ImageName(uint32_t i) const {
    const char* n = vloc_map_image_name(map_.get(), i);
    if (n == nullptr) return std::nullopt;
    return std::string(n);
  }
  void Verify() const {
    char message[512] = {0};
    vloc_status st;
    {
      py::gil_scoped_release release;
      st = vloc_map_verify(map_.get(), message, sizeof(message));
    }
    if (st != VLOC_OK) Raise(st, message);
  }

 private:
  struct Close {
    void operator()(vloc_map* m) const { vloc_map_close(m); }
  };
  std::unique_ptr<vloc_map, Close> map_;
  vloc_map_info info_{};
  std::string path_;
};

// The pixels of a numpy array as a vloc_image: uint8, HxW (grey), HxWx3 (RGB or
// BGR) or HxWx4 (RGBA), rows contiguous; any other layout is copied first.
struct ImageView {
  py::array array;  // keeps the pixels alive for the call
  vloc_image image{};
};

ImageView ToImage(py::handle obj, const std::string& format) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error("image must be a numpy array of uint8 pixels");
  if (!a.dtype().is(py::dtype::of<uint8_t>()))
    throw py::type_error("image must be uint8 (got " + py::str(a.dtype()).cast<std::string>() +
                         "); scale and convert it first, e.g. "
                         "np.clip(img * 255, 0, 255).astype(np.uint8)");
  const int channels = a.ndim() == 2 ? 1 : (a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 0);
  if (channels != 1 && channels != 3 && channels != 4)
    throw py::value_error("image must be HxW (grey), HxWx3 (RGB/BGR) or HxWx4 (RGBA), not shape " +
                          py::str(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())))
                              .cast<std::string>());
  // Rows may be strided (a crop), but each row's pixels must be packed.
  const bool rows_packed = a.strides(a.ndim() - 1) == 1 &&
                           (channels == 1 || a.strides(1) == channels) && a.strides(0) > 0;
  if (!rows_packed) a = py::array_t<uint8_t, py::array::c_style>::ensure(a);
  ImageView v;
  v.array = a;
  vloc_image& im = v.image;
  im.struct_size = sizeof(im);
  im.width = static_cast<uint32_t>(a.shape(1));
  im.height = static_cast<uint32_t>(a.shape(0));
  im.stride = static_cast<uint32_t>(a.strides(0));
  im.data = static_cast<const uint8_t*>(a.data());
  if (channels == 1) {
    im.format = VLOC_PIXEL_GRAY8;
  } else if (channels == 4) {
    im.format = VLOC_PIXEL_RGBA8;
  } else if (format == "rgb") {
    im.format = VLOC_PIXEL_RGB8;
  } else if (format == "bgr") {
    im.format = VLOC_PIXEL_BGR8;
  } else {
    throw py::value_error("format must be \"rgb\" or \"bgr\" for a 3-channel image, not \"" +
                          format + "\"");
  }
  return v;
}

// K as a 3x3 matrix or (fx, fy, cx, cy); distortion as (k1, k2, p1, p2).
vloc_camera ToCamera(py::handle K, py::handle distortion) {
  vloc_camera c{};
  c.struct_size = sizeof(c);
  Doubles k = AsDoubles(K);
  if (!k) throw py::type_error("K must be a 3x3 matrix or (fx, fy, cx, cy)");
  const double* d = k.data();
  if (k.size() == 9) {
    if (d[1] != 0.0 || d[3] != 0.0 || d[6] != 0.0 || d[7] != 0.0 || d[8] != 1.0)
      throw py::value_error("K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)");
    c.fx = d[0];
    c.fy = d[4];
    c.cx = d[2];
    c.cy = d[5];
  } else if (k.size() == 4) {
    c.fx = d[0];
    c.fy = d[1];
    c.cx = d[2];
    c.cy = d[3];
  } else {
    throw py::value_error("K must be a 3x3 matrix or (fx, fy, cx, cy), not " +
                          std::to_string(k.size()) + " numbers");
  }
  if (!distortion.is_none()) {
    Doubles dist = AsDoubles(distortion);
    if (!dist || dist.size() != 4)
      throw py::value_error("distortion must be (k1, k2, p1, p2), OpenCV's convention");
    c.has_distortion = 1;
    c.k1 = dist.data()[0];
    c.k2 = dist.data()[1];
    c.p1 = dist.data()[2];
    c.p2 = dist.data()[3];
  }
  return c;  // finiteness and ranges are the C API's to check, with its message
}

std::optional<vloc_gravity> ToGravity(py::handle gravity, const std::string& kind) {
  if (gravity.is_none()) return std::nullopt;
  vloc_gravity g{};
  g.struct_size = sizeof(g);
  if (kind == "direction") {
    g.kind = VLOC_GRAVITY_DIRECTION;
  } else if (kind == "accelerometer") {
    g.kind = VLOC_GRAVITY_ACCELEROMETER;
  } else {
    throw py::value_error("gravity_kind must be \"direction\" (a vector pointing down) or "
                          "\"accelerometer\" (the reading at rest, pointing up), not \"" +
                          kind + "\"");
  }
  const std::array<double, 3> v = Vec3(gravity, "gravity");
  std::memcpy(g.v, v.data(), sizeof(g.v));
  return g;
}

// Rotation matrix of a unit quaternion (w, x, y, z), row-major as numpy has it.
py::array_t<double> QuatToR(double w, double x, double y, double z) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m =
      Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
  py::array_t<double> R({3, 3});
  std::memcpy(R.mutable_data(), m.data(), sizeof(double) * 9);
  return R;
}

py::array_t<double> Array3(double a, double b, double c) {
  py::array_t<double> v(3);
  auto m = v.mutable_unchecked<1>();
  m(0) = a;
  m(1) = b;
  m(2) = c;
  return v;
}

// One localisation's answer: the C struct, with numpy views of the pose.
struct Result {
  vloc_result c{};
  std::optional<std::string> db_image_name;

  void NameDbImage(const Map& map) {
    if (c.db_image_index != UINT32_MAX) db_image_name = map.ImageName(c.db_image_index);
  }

  bool ok() const { return c.status == VLOC_OK; }
  py::object R() const { return ok() ? py::object(QuatToR(c.qw, c.qx, c.qy, c.qz)) : py::none(); }
  py::object t() const { return ok() ? py::object(Array3(c.tx, c.ty, c.tz)) : py::none(); }
  py::object q() const {
    return ok() ? py::object(py::make_tuple(c.qw, c.qx, c.qy, c.qz)) : py::none();
  }
  py::object position() const {
    return ok() ? py::object(Array3(c.position[0], c.position[1], c.position[2])) : py::none();
  }
  py::dict times() const {
    py::dict d;
    d["convert_ms"] = c.times.convert_ms;
    d["extract_ms"] = c.times.extract_ms;
    d["search_ms"] = c.times.search_ms;
    d["vote_ms"] = c.times.vote_ms;
    d["verify_ms"] = c.times.verify_ms;
    d["pose_ms"] = c.times.pose_ms;
    d["total_ms"] = c.times.total_ms;
    return d;
  }
};

vloc_pose_prior ToPrior(py::handle prior) {
  // A dict: q (w, x, y, z) or R, t (world to camera), and position_sigma
  // (default 0.5 map units) and rotation_sigma_deg (default 5).
  vloc_pose_prior p{};
  p.struct_size = sizeof(p);
  py::dict d = py::isinstance<py::dict>(prior) ? prior.cast<py::dict>() : py::dict();
  if (d.empty()) throw py::type_error("prior must be a dict with q (w, x, y, z) or R, t, "
                                      "position_sigma and rotation_sigma_deg");
  if (d.contains("q")) {
    Doubles q = AsDoubles(d["q"]);
    if (!q || q.size() != 4) throw py::value_error("prior q must be (w, x, y, z)");
    p.qw = q.data()[0];
    p.qx = q.data()[1];
    p.qy = q.data()[2];
    p.qz = q.data()[3];
  } else if (d.contains("R")) {
    Doubles R = AsDoubles(d["R"]);
    if (!R || R.size() != 9) throw py::value_error("prior R must be a 3x3 rotation matrix");
    const Eigen::Quaterniond q(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data()));
    p.qw = q.w(), p.qx = q.x(), p.qy = q.y(), p.qz = q.z();
  } else {
    throw py::value_error("prior needs q (w, x, y, z) or R");
  }
  if (!d.contains("t")) throw py::value_error("prior needs t, world to camera");
  const std::array<double, 3> t = Vec3(d["t"], "prior t");
  p.tx = t[0], p.ty = t[1], p.tz = t[2];
  p.position_sigma = d.contains("position_sigma") ? Finite(d["position_sigma"], "position_sigma")
                                                  : 0.5;
  p.rotation_sigma_deg = d.contains("rotation_sigma_deg")
                             ? Finite(d["rotation_sigma_deg"], "rotation_sigma_deg")
                             : 5.0;
  return p;
}

// Options as keyword arguments named like the C struct's fields.
vloc_localizer_options ToOptions(const py::kwargs& kw) {
  vloc_localizer_options o{};
  vloc_localizer_options_default(&o);
  auto u32 = [](py::handle v, const char* name) {
    long long x = py::cast<long long>(v);
    if (x < 0 || x > 0xffffffffLL) throw py::value_error(std::string(name) + " is out of range");
    return static_cast<uint32_t>(x);
  };
  for (auto item : kw) {
    const std::string k = py::str(item.first);
    py::handle v = item.second;
    if (k == "max_image_size") o.max_image_size = u32(v, "max_image_size");
    else if (k == "max_features") o.max_features = u32(v, "max_features");
    else if (k == "num_candidates") o.num_candidates = u32(v, "num_candidates");
    else if (k == "num_pose_candidates") o.num_pose_candidates = u32(v, "num_pose_candidates");
    else if (k == "kd_max_checks") o.kd_max_checks = u32(v, "kd_max_checks");
    else if (k == "min_inliers") o.min_inliers = u32(v, "min_inliers");
    else if (k == "reprojection_error_px") o.reprojection_error_px = py::cast<double>(v);
    else if (k == "solver") o.solver = py::cast<vloc_solver>(v);
    else if (k == "ransac_max_iterations") o.ransac_max_iterations = u32(v, "ransac_max_iterations");
    else if (k == "random_seed") o.random_seed = py::cast<uint64_t>(v);
    else if (k == "prior_max_image_size") o.prior_max_image_size = u32(v, "prior_max_image_size");
    else if (k == "prior_max_features") o.prior_max_features = u32(v, "prior_max_features");
    else if (k == "rematch_below_inliers") o.rematch_below_inliers = u32(v, "rematch_below_inliers");
    else if (k == "oblique_retry") o.oblique_retry = py::cast<bool>(v) ? 1u : 0u;
    else if (k == "fine_octave") o.fine_octave = py::cast<bool>(v) ? 1u : 0u;
    else
      throw py::type_error("unknown option '" + k + "'; see help(vloc.Localizer) for the list");
  }
  return o;
}

class Localizer {
 public:
  Localizer(std::shared_ptr<Map> map, const py::kwargs& kw) : map_(std::move(map)) {
    const vloc_localizer_options o = ToOptions(kw);
    char message[512] = {0};
    vloc_localizer* l = nullptr;
    vloc_status st;
    {
      py::gil_scoped_release release;  // creation warms up: a query's worth of work
      st = vloc_localizer_create(map_->get(), &o, &l, message, sizeof(message));
    }
    if (st != VLOC_OK) Raise(st, message);
    loc_.reset(l);
  }

  Result Localize(py::handle image, py::handle K, py::handle gravity, py::handle distortion,
                  const std::string& format, const std::string& gravity_kind, py::handle prior) {
    ImageView view = ToImage(image, format);
    const vloc_camera camera = ToCamera(K, distortion);
    const std::optional<vloc_gravity> g = ToGravity(gravity, gravity_kind);
    std::optional<vloc_pose_prior> p;
    if (!prior.is_none()) p = ToPrior(prior);
    Result r;
    r.c.struct_size = sizeof(r.c);
    vloc_status st;
    std::string error;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      st = vloc_localize_with_prior(loc_.get(), &view.image, &camera, g ? &*g : nullptr,
                                    p ? &*p : nullptr, &r.c);
      if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) error = vloc_localizer_last_error(loc_.get());
    }
    if (st != VLOC_OK && st != VLOC_NOT_LOCALISED) Raise(st, error);
    r.NameDbImage(*map_);
    return r;
  }

 private:
  struct Destroy {
    void operator()(vloc_localizer* l) const { vloc_localizer_destroy(l); }
  };
  std::shared_ptr<Map> map_;  // the map outlives the localizer
  std::unique_ptr<vloc_localizer, Destroy> loc_;
  std::mutex mutex_;
};

struct TrackResult {
  vloc_track_result c{};
  Result fix;
  bool has_pose() const { return c.state != VLOC_TRACK_LOST; }
};

class Tracker {
 public:
  Tracker(std::shared_ptr<Map> map, const py::kwargs& kw) : map_(std::move(map)) {
    const vloc_localizer_options o = ToOptions(kw);
    vloc_tracker_options to{};
    vloc_tracker_options_default(&to);
    char message[512] = {0};
    vloc_tracker* t = nullptr;
    vloc_status st;
    {
      py::gil_scoped_release release;
      st = vloc_tracker_create(map_->get(), &o, &to, &t, message, sizeof(message));
    }
    if (st != VLOC_OK) Raise(st, message);
    tracker_.reset(t);
  }

  TrackResult Push(double timestamp_s, py::handle image, py::handle K, py::handle gravity,
                   py::handle distortion, const std::string& format,
                   const std::string& gravity_kind) {
    ImageView view = ToImage(image, format);
    const vloc_camera camera = ToCamera(K, distortion);
    const std::optional<vloc_gravity> g = ToGravity(gravity, gravity_kind);
    TrackResult r;
    r.c.struct_size = sizeof(r.c);
    r.fix.c.struct_size = sizeof(r.fix.c);
    vloc_status st;
    std::string error;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      st = vloc_tracker_push(tracker_.get(), timestamp_s, &view.image, &camera, g ? &*g : nullptr,
                             nullptr, &r.c, &r.fix.c);
      if (st != VLOC_OK) error = vloc_tracker_last_error(tracker_.get());
    }
    if (st != VLOC_OK) Raise(st, error);
    r.fix.NameDbImage(*map_);
    return r;
  }

  void Reset() {
    std::lock_guard<std::mutex> lock(mutex_);
    vloc_tracker_reset(tracker_.get());
  }

 private:
  struct Destroy {
    void operator()(vloc_tracker* t) const { vloc_tracker_destroy(t); }
  };
  std::shared_ptr<Map> map_;
  std::unique_ptr<vloc_tracker, Destroy> tracker_;
  std::mutex mutex_;
};

}  // namespace

PYBIND11_MODULE(vloc, m) {
  m.doc() = "vloc: on-device visual localisation (Python binding of the C API)";
  m.attr("__version__") = std::to_string(VLOC_VERSION_MAJOR) + "." +
                          std::to_string(VLOC_VERSION_MINOR) + "." +
                          std::to_string(VLOC_VERSION_PATCH);
  m.def("library_version", &vloc_version_number,
        "VLOC_VERSION_NUMBER of the libvloc actually loaded");

  py::enum_<vloc_status>(m, "Status")
      .value("OK", VLOC_OK)
      .value("NOT_LOCALISED", VLOC_NOT_LOCALISED)
      .value("INVALID_ARGUMENT", VLOC_ERROR_INVALID_ARGUMENT)
      .value("IO", VLOC_ERROR_IO)
      .value("OUT_OF_MEMORY", VLOC_ERROR_OUT_OF_MEMORY)
      .value("MAP_BAD_IDENTIFIER", VLOC_ERROR_MAP_BAD_IDENTIFIER)
      .value("MAP_UNSUPPORTED_VERSION", VLOC_ERROR_MAP_UNSUPPORTED_VERSION)
      .value("MAP_TRUNCATED", VLOC_ERROR_MAP_TRUNCATED)
      .value("MAP_CORRUPT", VLOC_ERROR_MAP_CORRUPT)
      .value("MAP_CHECKSUM", VLOC_ERROR_MAP_CHECKSUM)
      .value("UNSUPPORTED", VLOC_ERROR_UNSUPPORTED)
      .value("INTERNAL", VLOC_ERROR_INTERNAL);
  py::enum_<vloc_solver>(m, "Solver")
      .value("AUTO", VLOC_SOLVER_AUTO)
      .value("PNP", VLOC_SOLVER_PNP)
      .value("UPRIGHT", VLOC_SOLVER_UPRIGHT)
      .value("VP_HOMOGRAPHY", VLOC_SOLVER_VP_HOMOGRAPHY)
      .value("VP_TRANSLATION", VLOC_SOLVER_VP_TRANSLATION);

  g_error_type = PyErr_NewExceptionWithDoc(
      "vloc.Error", "A vloc error: .status (vloc.Status) and the message", PyExc_RuntimeError,
      nullptr);
  m.attr("Error") = py::reinterpret_borrow<py::object>(g_error_type);

  py::class_<Map, std::shared_ptr<Map>>(m, "Map",
                                        "A .vloc map, memory-mapped (copy=True reads it into "
                                        "memory instead, so the file may then change)")
      .def(py::init<const std::string&, bool>(), py::arg("path"), py::arg("copy") = false)
      .def_property_readonly("path", &Map::path)
      .def_property_readonly("num_images", [](const Map& s) { return s.info().num_images; })
      .def_property_readonly("num_keypoints", [](const Map& s) { return s.info().num_keypoints; })
      .def_property_readonly("num_points3d", [](const Map& s) { return s.info().num_points3d; })
      .def_property_readonly("schema_version", [](const Map& s) { return s.info().schema_version; })
      .def_property_readonly("file_size_bytes", [](const Map& s) { return s.info().file_size_bytes; })
      .def_property_readonly("has_calibrated_confidence",
                             [](const Map& s) { return s.info().has_calibrated_confidence != 0; })
      .def_property_readonly("gravity", [](const Map& s) -> py::object {
        const vloc_map_info& i = s.info();
        if (!i.has_gravity) return py::none();
        return Array3(i.gravity_world[0], i.gravity_world[1], i.gravity_world[2]);
      })
      .def_property_readonly("bounds", [](const Map& s) {
        const vloc_map_info& i = s.info();
        return py::make_tuple(Array3(i.bounds_min[0], i.bounds_min[1], i.bounds_min[2]),
                              Array3(i.bounds_max[0], i.bounds_max[1], i.bounds_max[2]));
      })
      .def("verify", &Map::Verify,
           "check every byte that opening left to first use (every block of the large "
           "sections); raises vloc.Error naming the damaged section and block")
      .def("image_name", &Map::ImageName, py::arg("index"),
           "the database image's name, None when out of range")
      .def("__len__", [](const Map& s) { return s.info().num_images; })
      .def("__repr__", [](const Map& s) {
        return "<vloc.Map '" + s.path() + "': " + std::to_string(s.info().num_images) +
               " images, " + std::to_string(s.info().num_points3d) + " points>";
      });

  py::class_<Result>(m, "Result", "One localisation's answer; the pose is world to camera")
      .def_property_readonly("ok", &Result::ok, "True when a pose was verified")
      .def_property_readonly("status", [](const Result& r) { return r.c.status; })
      .def_property_readonly("R", &Result::R, "3x3 rotation, world to camera (None if not ok)")
      .def_property_readonly("t", &Result::t, "translation, world to camera (None if not ok)")
      .def_property_readonly("q", &Result::q, "(w, x, y, z) of R (None if not ok)")
      .def_property_readonly("position", &Result::position, "camera centre, -R^T t")
      .def_property_readonly("confidence", [](const Result& r) { return r.c.confidence; })
      .def_property_readonly("inliers", [](const Result& r) { return r.c.num_inliers; })
      .def_property_readonly("features", [](const Result& r) { return r.c.num_features; })
      .def_property_readonly("matches", [](const Result& r) { return r.c.num_matches; })
      .def_property_readonly("verified", [](const Result& r) { return r.c.num_verified; })
      .def_property_readonly("ransac_iterations",
                             [](const Result& r) { return r.c.ransac_iterations; })
      .def_property_readonly("mean_reprojection_error_px",
                             [](const Result& r) { return r.c.mean_reprojection_error_px; })
      .def_property_readonly("db_image", [](const Result& r) -> py::object {
        if (r.c.db_image_index == UINT32_MAX) return py::none();
        return py::cast(r.c.db_image_index);
      })
      .def_readonly("db_image_name", &Result::db_image_name)
      .def_property_readonly("used_gravity", [](const Result& r) { return r.c.used_gravity != 0; })
      .def_property_readonly("solver", [](const Result& r) {
        return static_cast<vloc_solver>(r.c.solver);
      })
      .def_property_readonly("retrieval_confidence",
                             [](const Result& r) { return r.c.retrieval_confidence; })
      .def_property_readonly("pose_confidence", [](const Result& r) { return r.c.pose_confidence; })
      .def_property_readonly("predicted_position_error",
                             [](const Result& r) { return r.c.predicted_position_error; })
      .def_property_readonly("has_calibrated_confidence",
                             [](const Result& r) { return r.c.has_calibrated_confidence != 0; })
      .def_property_readonly("extractions", [](const Result& r) { return r.c.extractions; })
      .def_property_readonly("contrast_threshold",
                             [](const Result& r) { return r.c.contrast_threshold; })
      .def_property_readonly("path", [](const Result& r) {
        switch (r.c.path) {
          case VLOC_PATH_GLOBAL: return "global";
          case VLOC_PATH_PRIOR: return "prior";
          case VLOC_PATH_PRIOR_THEN_GLOBAL: return "prior_then_global";
          default: return "none";
        }
      })
      .def_property_readonly(
          "refusal",
          [](const Result& r) -> py::object {
            if (r.ok()) return py::none();
            return py::str(vloc_refusal_str(r.c.refusal));
          },
          "why there is no pose ('no pose', 'few inliers', 'ambiguous place', 'low confidence'); "
          "None when localised")
      .def_property_readonly(
          "retried", [](const Result& r) { return r.c.retried != 0; },
          "the answer comes from the oblique retry (the first try was refused)")
      .def_property_readonly("times", &Result::times, "milliseconds per stage")
      .def("__repr__", [](const Result& r) {
        if (!r.ok()) return std::string("<vloc.Result not localised: ") + vloc_refusal_str(r.c.refusal) + ">";
        char b[200];
        std::snprintf(b, sizeof(b), "<vloc.Result position (%.3f, %.3f, %.3f), %u inliers, "
                      "confidence %.2f>", r.c.position[0], r.c.position[1], r.c.position[2],
                      r.c.num_inliers, r.c.confidence);
        return std::string(b);
      });

  const char* localize_doc =
      "localize(image, K, gravity=None, distortion=None, format='rgb', "
      "gravity_kind='direction', prior=None) -> Result\n\n"
      "image: HxW (grey), HxWx3 (format 'rgb' or 'bgr') or HxWx4 (RGBA) uint8 array.\n"
      "K: 3x3 intrinsics or (fx, fy, cx, cy), pixels of this image.\n"
      "gravity: 3-vector in the camera frame (x right, y down, z forward): the down\n"
      "  direction, or with gravity_kind='accelerometer' the reading at rest.\n"
      "distortion: (k1, k2, p1, p2), OpenCV's convention.\n"
      "prior: dict(q=(w,x,y,z) or R=..., t=..., position_sigma=0.5, rotation_sigma_deg=5).\n"
      "Releases the GIL while it runs. Raises vloc.Error on bad input.";
  py::class_<Localizer>(m, "Localizer",
                        "Localizes frames against a Map. Keyword options are the C API's "
                        "vloc_localizer_options fields: max_image_size, max_features, "
                        "num_candidates, num_pose_candidates, kd_max_checks, min_inliers, "
                        "reprojection_error_px, solver, ransac_max_iterations, random_seed, "
                        "prior_max_image_size, prior_max_features, rematch_below_inliers, "
                        "oblique_retry (bool), fine_octave (bool).")
      .def(py::init<std::shared_ptr<Map>, const py::kwargs&>(), py::arg("map"))
      .def("localize", &Localizer::Localize, localize_doc, py::arg("image"), py::arg("K"),
           py::arg("gravity") = py::none(), py::arg("distortion") = py::none(),
           py::arg("format") = "rgb", py::arg("gravity_kind") = "direction",
           py::arg("prior") = py::none());

  py::class_<TrackResult>(m, "TrackResult", "One tracked frame")
      .def_property_readonly("state", [](const TrackResult& r) {
        switch (r.c.state) {
          case VLOC_TRACK_TRACKING: return "tracking";
          case VLOC_TRACK_RELOCALISED: return "relocalised";
          case VLOC_TRACK_PREDICTED: return "predicted";
          default: return "lost";
        }
      })
      .def_property_readonly("has_pose", &TrackResult::has_pose)
      .def_property_readonly("R", [](const TrackResult& r) -> py::object {
        return r.has_pose() ? py::object(QuatToR(r.c.qw, r.c.qx, r.c.qy, r.c.qz)) : py::none();
      })
      .def_property_readonly("t", [](const TrackResult& r) -> py::object {
        return r.has_pose() ? py::object(Array3(r.c.tx, r.c.ty, r.c.tz)) : py::none();
      })
      .def_property_readonly("position", [](const TrackResult& r) -> py::object {
        return r.has_pose() ? py::object(Array3(r.c.position[0], r.c.position[1], r.c.position[2]))
                            : py::none();
      })
      .def_property_readonly("confidence", [](const TrackResult& r) { return r.c.confidence; })
      .def_property_readonly("position_sigma",
                             [](const TrackResult& r) { return r.c.position_sigma; })
      .def_property_readonly("rotation_sigma_deg",
                             [](const TrackResult& r) { return r.c.rotation_sigma_deg; })
      .def_property_readonly("total_ms", [](const TrackResult& r) { return r.c.total_ms; })
      .def_readonly("fix", &TrackResult::fix, "the localizer's own answer for the frame");

  py::class_<Tracker>(m, "Tracker",
                      "A pose for every frame of a sequence; keyword options as Localizer's")
      .def(py::init<std::shared_ptr<Map>, const py::kwargs&>(), py::arg("map"))
      .def("push", &Tracker::Push, py::arg("timestamp_s"), py::arg("image"), py::arg("K"),
           py::arg("gravity") = py::none(), py::arg("distortion") = py::none(),
           py::arg("format") = "rgb", py::arg("gravity_kind") = "direction",
           "one frame (timestamps must increase); releases the GIL while it runs")
      .def("reset", &Tracker::Reset, "forget the track: the next frame is localised globally");
}
