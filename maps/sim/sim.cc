// vloc-sim: mapping walk, query planning, image development and the kapture
// writer. See sim.h.
#include "sim/sim.h"
#include "vloc/vloc.h"  // vloc_status codes (until this moves out of sdk/src)

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <unordered_map>
#include <utility>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/parallel.h"
#include "util/progress.h"
#include "common/timer.h"

namespace vloc {
namespace sim {

namespace {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kGravity = 9.81;
// A blank hard frame's textureless surface covers at least kBlankMin of the
// image (issue 10: "at least 70%") and is planned to cover at most kBlankMax:
// above that too little is left for any localiser, which tests nothing but
// the refusal to answer.
constexpr double kBlankMin = 0.7, kBlankMax = 0.8;

// Camera (or rig) to world rotation for a level view along horizontal heading h.
Matrix3d Base(const Vector2d& h) {
  Matrix3d R;
  R.col(0) = Vector3d(h.y(), 0, -h.x());
  R.col(1) = Vector3d(0, 1, 0);
  R.col(2) = Vector3d(h.x(), 0, h.y());
  return R;
}
// Pitch: positive looks up (y is down). Yaw: positive turns right. Roll: about z.
Matrix3d Rx(double a) {
  Matrix3d R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Matrix3d Ry(double a) {
  Matrix3d R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Matrix3d Rz(double a) {
  Matrix3d R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}
Vector2d RightOf(const Vector2d& h) { return Vector2d(h.y(), -h.x()); }
Vector2d Turn(const Vector2d& h, double a) { return std::cos(a) * h + std::sin(a) * RightOf(h); }

Pose CameraToWorld(const Matrix3d& R_cw, const Vector3d& centre) {
  Pose p;
  p.R = R_cw.transpose();
  p.t = -p.R * centre;
  return p;
}

std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}

// CPU time of the calling thread, ms: render costs that do not depend on the load.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

Status Fail(vloc_status code, const std::string& message) {
  Status s;
  s.code = StatusCode(code);
  s.message = message;
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------
// Layout and walk.

MallLayout ChooseLayout(int mapping_images, int floors, double spacing) {
  MallLayout L;
  L.floors = std::min(2, std::max(1, floors));
  spacing = std::min(0.5, std::max(0.05, spacing));
  const int frames = std::max(1, (mapping_images + 1) / 2);
  double len = L.floors == 1 ? (frames - 1) * spacing
                             : ((frames - 2) * spacing - 2 * L.walkway_offset) / 3.0;
  len = std::max(len, 4.0);
  if (len <= 100.0) {
    L.grid = false;
    L.length = len;
    return L;
  }
  L.grid = true;
  const double need = (frames - L.floors) * spacing;
  for (int n = 1; n < 1000; ++n) {
    for (int extra = 0; extra <= 1; ++extra) {
      L.nx = n + extra;
      L.nz = n;
      double total = 0;
      for (const auto& path : WalkPaths(L)) total += PolylineLength(path);
      if (total >= need) return L;
    }
  }
  return L;
}

Pose RoundTripPose(const Pose& pose, std::string* text) {
  const Eigen::Quaterniond q = pose.Quaternion();
  const std::string s = Format("%.12f, %.12f, %.12f, %.12f, %.9f, %.9f, %.9f", q.w(), q.x(), q.y(),
                               q.z(), pose.t.x(), pose.t.y(), pose.t.z());
  double v[7];
  const char* p = s.c_str();
  for (int k = 0; k < 7; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(p, &end);
    p = end;
    while (*p == ',' || *p == ' ') ++p;
  }
  if (text) *text = s;
  return Pose::FromQuaternion(v[0], v[1], v[2], v[3], Vector3d(v[4], v[5], v[6]));
}

std::vector<RigFrame> MappingWalk(const World& world, int frames, uint64_t seed) {
  const auto& paths = world.walk_paths;
  const int floors = int(paths.size());
  std::vector<double> lens;
  double total = 0;
  for (const auto& p : paths) total += (lens.emplace_back(PolylineLength(p)), lens.back());
  std::vector<int> count(size_t(floors), 0);
  if (floors == 1 || frames < floors || total <= 0) {
    count[0] = frames;
  } else {
    int used = 0;
    for (int f = 0; f < floors; ++f)
      used += (count[size_t(f)] = int(frames * lens[size_t(f)] / total));
    for (int f = 0; used < frames; f = (f + 1) % floors, ++used) ++count[size_t(f)];
  }
  std::vector<RigFrame> out;
  int64_t ts = 0;
  for (int f = 0; f < floors; ++f) {
    const int n = count[size_t(f)];
    if (n <= 0) continue;
    const auto& path = paths[size_t(f)];
    const double len = lens[size_t(f)];
    const double step = n > 1 ? std::min(0.5, len / (n - 1)) : 0.0;
    Rng r(Mix(seed, 0x3A1C, uint64_t(f)));
    double ph[8];
    for (double& x : ph) x = r.Uniform(0, 2 * kPi);
    for (int i = 0; i < n; ++i) {
      const double s = i * step;
      const Vector2d p = PolylinePoint(path, s);
      Vector2d h = PolylinePoint(path, s + 1.0) - PolylinePoint(path, s - 1.0);
      if (h.norm() < 1e-9) h = Vector2d(1, 0);
      h.normalize();
      // A person walking: sway, step bob, small head turns and tilts.
      const double lateral =
          0.08 * std::sin(2 * kPi * s / 7.3 + ph[0]) + 0.03 * std::sin(2 * kPi * s / 2.9 + ph[1]);
      const double height = 1.65 + 0.015 * std::sin(2 * kPi * s / 0.75 + ph[2]);
      const double yaw = 2.0 * kDeg * std::sin(2 * kPi * s / 5.1 + ph[3]);
      const double pitch = (2.0 + 1.0 * std::sin(2 * kPi * s / 3.7 + ph[4])) * kDeg;
      const double roll = 0.8 * kDeg * std::sin(2 * kPi * s / 1.5 + ph[5]);
      const Vector2d pos = p + lateral * RightOf(h);
      const Vector3d centre(pos.x(), world.layout.FloorY(f) - height, pos.y());
      const Matrix3d R_cw = Base(Turn(h, yaw)) * Rx(pitch) * Rz(roll);
      RigFrame fr;
      fr.timestamp = ts++;
      fr.floor = f;
      fr.world_to_rig = RoundTripPose(CameraToWorld(R_cw, centre), nullptr);
      fr.position = pos;
      fr.heading = h;
      fr.route_s = s;
      out.push_back(fr);
    }
  }
  return out;
}

std::vector<PanoramaStation> PanoramaStations(const World& world,
                                              const std::vector<RigFrame>& frames, uint64_t seed) {
  std::vector<PanoramaStation> out;
  Rng r(Mix(seed, 0x9A40));
  int floor = -1;
  double next = 0;
  for (const RigFrame& f : frames) {
    if (f.floor != floor) {  // a level's first frame is a station
      floor = f.floor;
      next = f.route_s;
    }
    if (f.route_s < next) continue;
    PanoramaStation st;
    st.timestamp = int64_t(out.size());
    st.floor = f.floor;
    const Vector3d centre(f.position.x(), world.layout.FloorY(f.floor) - 1.6, f.position.y());
    st.world_to_panorama = RoundTripPose(CameraToWorld(Base(f.heading), centre), nullptr);
    out.push_back(st);
    next = f.route_s + r.Uniform(2.0, 3.0);
  }
  return out;
}

cv::Mat RenderPanorama(const Renderer& renderer, int width, const Pose& pose) {
  const int height = width / 2;
  const int side = std::max(16, int(std::lround(0.3 * width)));
  PinholeCamera face;
  face.width = face.height = side;
  face.fx = face.fy = 0.5 * side;  // 90 degrees
  face.cx = face.cy = 0.5 * (side - 1);
  // Face k looks along its rotation's z: front, right, back, left, up, down.
  const Matrix3d to_panorama[6] = {Matrix3d::Identity(), Ry(0.5 * kPi), Ry(kPi),
                                   Ry(-0.5 * kPi),       Rx(0.5 * kPi), Rx(-0.5 * kPi)};
  cv::Mat faces[6];
  for (int k = 0; k < 6; ++k) {
    Pose p;
    p.R = to_panorama[k].transpose() * pose.R;
    p.t = to_panorama[k].transpose() * pose.t;
    RenderResult rr;
    renderer.Render(face, p, {}, RenderOptions(), &rr);
    faces[k] = rr.colour;
  }
  cv::Mat out(height, width, CV_32FC3);
  for (int v = 0; v < height; ++v) {
    const double lat = 0.5 * kPi - kPi * (v + 0.5) / height;
    cv::Vec3f* row = out.ptr<cv::Vec3f>(v);
    for (int u = 0; u < width; ++u) {
      const double lon = 2 * kPi * (u + 0.5) / width - kPi;
      const Vector3d d(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
      int best = 0;
      double best_z = -2;
      for (int k = 0; k < 6; ++k) {
        const double z = to_panorama[k].col(2).dot(d);
        if (z > best_z) best_z = z, best = k;
      }
      const Vector3d q = to_panorama[best].transpose() * d;
      const double x = std::clamp(face.fx * q.x() / q.z() + face.cx, 0.0, side - 1.0);
      const double y = std::clamp(face.fy * q.y() / q.z() + face.cy, 0.0, side - 1.0);
      const int x0 = std::min(int(x), side - 2), y0 = std::min(int(y), side - 2);
      const float ax = float(x - x0), ay = float(y - y0);
      const cv::Mat& f = faces[best];
      const cv::Vec3f* r0 = f.ptr<cv::Vec3f>(y0);
      const cv::Vec3f* r1 = f.ptr<cv::Vec3f>(y0 + 1);
      row[u] = (r0[x0] * (1 - ax) + r0[x0 + 1] * ax) * (1 - ay) +
               (r1[x0] * (1 - ax) + r1[x0 + 1] * ax) * ay;
    }
  }
  return out;
}

Pose RigToCamera(int camera) {
  const double yaw = (camera == 0 ? -45.0 : 45.0) * kDeg;
  const Vector3d centre_in_rig(camera == 0 ? -0.1 : 0.1, 0, 0);
  Pose p;
  p.R = Ry(yaw).transpose();  // camera to rig is Ry(yaw)
  p.t = -p.R * centre_in_rig;
  return RoundTripPose(p, nullptr);
}

const char* RigCameraId(int camera) { return camera == 0 ? "cam_left" : "cam_right"; }

PinholeCamera MappingCamera(const SimOptions& o) {
  PinholeCamera c;
  c.width = o.map_width;
  c.height = o.map_height;
  c.fx = c.fy = o.map_focal > 0 ? o.map_focal : 500.0 * o.map_width / 640.0;
  c.cx = (c.width - 1) / 2.0;
  c.cy = (c.height - 1) / 2.0;
  return c;
}

PinholeCamera QueryCamera(const SimOptions& o, bool portrait) {
  return PhoneCamera(o.query_width, o.query_height, o.query_focal, portrait);
}

PinholeCamera SequenceCamera(const SimOptions& o) {
  return PhoneCamera(o.sequence_width, o.sequence_height, 0, o.sequence_portrait);
}

PinholeCamera PhoneCamera(int width, int height, double focal, bool portrait) {
  const int w = std::max(width, height), h = std::min(width, height);
  const double f = focal > 0 ? focal : 0.8 * w;
  // A phone: square pixels, principal point a little off centre.
  const double ox = 0.0027 * w, oy = -0.0021 * w;
  PinholeCamera c;
  c.fx = c.fy = f;
  if (!portrait) {
    c.width = w;
    c.height = h;
    c.cx = (w - 1) / 2.0 + ox;
    c.cy = (h - 1) / 2.0 + oy;
  } else {
    c.width = h;
    c.height = w;
    c.cx = (h - 1) / 2.0 - oy;
    c.cy = (w - 1) / 2.0 + ox;
  }
  return c;
}

// ---------------------------------------------------------------------------
// Image development.

namespace {

// A streak `length` pixels long through the kernel's centre at `angle`: the
// segment sampled every quarter pixel, each sample splatted bilinearly.
cv::Mat MotionBlurKernel(double length, double angle) {
  const int half = int(std::ceil(0.5 * length)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
  const int samples = std::max(2, int(std::ceil(4 * length)));
  const double c = std::cos(angle), s = std::sin(angle);
  for (int i = 0; i < samples; ++i) {
    const double t = ((i + 0.5) / samples - 0.5) * length;
    const double x = half + t * c, y = half + t * s;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = float(x - x0), fy = float(y - y0);
    k.at<float>(y0, x0) += (1 - fx) * (1 - fy);
    k.at<float>(y0, x0 + 1) += fx * (1 - fy);
    k.at<float>(y0 + 1, x0) += (1 - fx) * fy;
    k.at<float>(y0 + 1, x0 + 1) += fx * fy;
  }
  return k / cv::sum(k)[0];
}

}  // namespace

cv::Mat Develop(const cv::Mat& colour, const ImageResponse& r) {
  cv::Mat src;
  cv::Mat streaked;
  if (r.motion_blur_px > 0) {
    // The kernel is point-symmetric, so correlation (filter2D) is convolution.
    cv::filter2D(colour, streaked, -1, MotionBlurKernel(r.motion_blur_px, r.motion_blur_angle),
                 cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  }
  const cv::Mat& radiance = r.motion_blur_px > 0 ? streaked : colour;
  if (r.blur_sigma > 0) {
    cv::GaussianBlur(radiance, src, cv::Size(0, 0), r.blur_sigma, r.blur_sigma,
                     cv::BORDER_REPLICATE);
  } else {
    src = radiance;
  }
  const int W = src.cols, H = src.rows;
  constexpr int kLut = 2048;
  std::vector<float> lut(kLut + 2);
  for (int i = 0; i <= kLut + 1; ++i)
    lut[size_t(i)] = float(std::pow(std::min(1.0, double(i) / kLut), r.gamma));
  Rng noise(r.seed);
  cv::Mat out(H, W, CV_8UC3);
  const double ca = std::cos(r.gradient_angle), sa = std::sin(r.gradient_angle);
  const double hx = 0.5 * (W - 1), hy = 0.5 * (H - 1), diag2 = hx * hx + hy * hy + 1e-9;
  const double sigma2 = 2.0 * r.noise_sigma;
  for (int y = 0; y < H; ++y) {
    const cv::Vec3f* s = src.ptr<cv::Vec3f>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < W; ++x) {
      const double dx = x - hx, dy = y - hy;
      const double spatial = (1.0 + r.gradient * (dx * ca + dy * sa) / std::sqrt(diag2)) *
                             (1.0 - r.vignette * (dx * dx + dy * dy) / diag2);
      for (int c = 0; c < 3; ++c) {
        double v = s[x][c] / 255.0 * r.gain * r.tint[c] * spatial;
        v = std::min(1.0, std::max(0.0, v)) * kLut;
        const int i = int(v);
        const float g = lut[size_t(i)] + float(v - i) * (lut[size_t(i) + 1] - lut[size_t(i)]);
        // Irwin-Hall(3): close to a unit normal, cheap and platform-independent.
        double n = noise.Uniform();
        n += noise.Uniform();
        n += noise.Uniform();
        n = (n - 1.5) * sigma2;
        o[x][c] = cv::saturate_cast<uchar>(g * 255.0 + n);
      }
    }
  }
  return out;
}

const char* QueryKindName(QueryKind kind) {
  switch (kind) {
    case QueryKind::kHeadOn:
      return "head-on";
    case QueryKind::kOblique:
      return "oblique";
    case QueryKind::kFree:
      return "free";
  }
  return "free";
}

// ---------------------------------------------------------------------------
// Queries.

namespace {

struct MapView {
  Pose pose;
  int floor = 0;
  Vector3d centre, axis;
};

std::vector<MapView> MapViews(const std::vector<RigFrame>& frames, int images) {
  std::vector<MapView> views;
  const Pose rig[2] = {RigToCamera(0), RigToCamera(1)};
  for (const RigFrame& f : frames) {
    for (int c = 0; c < 2 && int(views.size()) < images; ++c) {
      MapView v;
      v.pose = rig[c] * f.world_to_rig;
      v.floor = f.floor;
      v.centre = v.pose.Centre();
      v.axis = v.pose.R.row(2).transpose();
      views.push_back(v);
    }
  }
  return views;
}

// A person `height` tall standing at `foot` on `floor`, a camera-facing
// billboard for a camera looking along `dir`; `texture_seed` picks the clothes.
Quad PersonQuad(const World& world, const Vector2d& foot, const Vector2d& dir, double height,
                int floor, uint64_t texture_seed) {
  TextureSpec ts;
  ts.kind = TextureKind::kPerson;
  ts.seed = texture_seed;
  ts.px_per_m = 150;
  ts.width = 90;
  ts.height = 270;
  ts.alpha = true;
  const double width = height / 3.0;
  Quad q;
  const Vector2d left = foot - 0.5 * width * RightOf(dir);
  q.origin = Vector3d(left.x(), world.layout.FloorY(floor) - height, left.y());
  const Vector2d uu = width * RightOf(dir);
  q.u = Vector3d(uu.x(), 0, uu.y());
  q.v = Vector3d(0, height, 0);
  q.texture = MakeTexture(ts);
  q.double_sided = true;
  q.surface = Surface::kPerson;
  q.floor = floor;
  return q;
}

class QueryPlanner {
 public:
  QueryPlanner(const World& world, const std::vector<RigFrame>& frames, const SimOptions& o,
               TextureCache* cache)
      : world_(world),
        frames_(frames),
        o_(o),
        renderer_(world, cache),
        views_(MapViews(frames, o.mapping_images)) {
    map_low_ = MappingCamera(o).Scaled(80.0 / o.map_width);
  }

  QueryShot Plan(int index) {
    Rng r(Mix(o_.seed, 0x0E4E5, uint64_t(index)));
    return PlanFrom(r, index, /*people=*/true);
  }

  HardShot PlanHard(int index) {
    HardShot h;
    h.kind = HardKind(index % kNumHardKinds);
    Rng r(Mix(o_.seed, 0x4A2DF, uint64_t(index)));
    if (h.kind == HardKind::kBlur || h.kind == HardKind::kDark) {
      // A query's view, nobody in it: only the image is hard.
      h.shot = PlanFrom(r, index, /*people=*/false);
    } else {
      h.shot = PlanBlank(r, index, h.kind);
      h.blank_fraction = h.shot.occluded_fraction;
    }
    ImageResponse& resp = h.shot.response;
    if (h.kind == HardKind::kBlur) {
      const int longer = std::max(h.shot.camera.width, h.shot.camera.height);
      resp.motion_blur_px = r.Uniform(0.007, 0.017) * longer;
      resp.motion_blur_angle = r.Uniform(0, kPi);
    } else if (h.kind == HardKind::kDark) {
      DarkResponse(r, &resp);
    }
    resp.seed = Mix(o_.seed, 0x4A2D5, uint64_t(index));
    return h;
  }

  // Under-exposed, noisy (HardKind::kDark).
  static void DarkResponse(Rng& r, ImageResponse* resp) {
    resp->gain = r.Uniform(0.1, 0.2);
    resp->gamma = r.Uniform(0.95, 1.05);
    resp->noise_sigma = r.Uniform(3.0, 6.0);
  }

  // Lighting and camera response unlike the mapping run (the seed is the caller's).
  static void OrdinaryResponse(Rng& r, ImageResponse* resp) {
    resp->gain = r.Uniform(0.65, 1.35);
    resp->gamma = r.Uniform(0.8, 1.25);
    for (int k = 0; k < 3; ++k) resp->tint[k] = r.Uniform(0.88, 1.12);
    resp->gradient = r.Uniform(-0.15, 0.15);
    resp->gradient_angle = r.Uniform(0, 2 * kPi);
    resp->vignette = r.Uniform(0.1, 0.3);
    resp->blur_sigma = r.Uniform(0.5, 0.9);
    resp->noise_sigma = r.Uniform(1.5, 3.0);
  }

  // Share of the shot seen by at least two mapping images, and the rest of
  // QueryShot's fractions; on a 1/8 resolution render.
  void Score(QueryShot* shot) { ScoreShot(shot); }

 private:
  QueryShot PlanFrom(Rng& r, int index, bool people) {
    QueryShot best;
    double best_score = -1;
    for (int attempt = 0; attempt < 40; ++attempt) {
      QueryShot shot;
      if (!Propose(r, index, &shot)) continue;
      if (!people) shot.people.clear();
      Score(&shot);
      // Localisable: mostly surfaces the mapping run saw, and enough of them
      // unique (not only identical doors and railings), not hidden by people.
      const double score = std::min(1.0, shot.mapped_fraction / 0.6) +
                           std::min(1.0, shot.distinctive_fraction / 0.3) -
                           std::max(0.0, shot.occluded_fraction - 0.35);
      if (score > best_score) {
        best_score = score;
        best = shot;
      }
      if (shot.mapped_fraction >= 0.6 && shot.distinctive_fraction >= 0.3 &&
          shot.occluded_fraction <= 0.35)
        break;
    }
    if (best_score < 0) {  // no candidate at all: the first rig frame's view, upright
      const RigFrame& f = frames_.front();
      best.timestamp = index;
      best.camera = QueryCamera(o_, false);
      best.pose = RoundTripPose(RigToCamera(1) * f.world_to_rig, nullptr);
      best.floor = f.floor;
      best.accelerometer = -kGravity * (best.pose.R * Vector3d(0, 1, 0));
      Score(&best);
    }
    return best;
  }

  // A view where one textureless surface (people[0]) fills 70% to 80% of the
  // image and at least half of the rest is shop windows, signs or posters
  // that two mapping images saw alike (Score), so that the frame is hard but
  // not hopeless; the best of many tries in the band, never one under 70%.
  QueryShot PlanBlank(Rng& r, int index, HardKind kind) {
    QueryShot best;
    double best_score = -1;
    for (int attempt = 0; attempt < 400; ++attempt) {
      QueryShot shot;
      if (!ProposeBlank(r, index, kind, &shot)) continue;
      Score(&shot);
      const double blank = shot.occluded_fraction;
      if (blank < kBlankMin || blank > kBlankMax) continue;
      const double rest = 1.0 - blank;
      const double score = shot.mapped_printed_fraction / rest;
      if (score > best_score) {
        best_score = score;
        best = shot;
      }
      if (shot.mapped_printed_fraction >= 0.5 * rest) break;
    }
    if (best_score < 0) {  // nothing in the band: a head-on shutter from 0.5 m (all blank)
      const Store& st = world_.stores.front();
      const Vector2d c(st.front_centre.x(), st.front_centre.z()), n(st.normal.x(), st.normal.z());
      best.timestamp = index;
      best.camera = QueryCamera(o_, false);
      best.floor = st.floor;
      best.people = {BlankQuad(HardKind::kShutter, 0, index)};
      best.pose = RoundTripPose(
          CameraToWorld(Base(-n), Vector3d(c.x() + 0.5 * n.x(), world_.layout.FloorY(st.floor) - 1.5,
                                           c.y() + 0.5 * n.y())),
          nullptr);
      best.accelerometer = -kGravity * (best.pose.R * Vector3d(0, 1, 0));
      Score(&best);
    }
    return best;
  }

  // The textureless quad of a wall or shutter frame, over `st`'s front.
  Quad BlankQuad(HardKind kind, int store, int index) const {
    const Store& st = world_.stores[size_t(store)];
    const Vector2d c(st.front_centre.x(), st.front_centre.z());
    const Vector2d n(st.normal.x(), st.normal.z()), e(st.along.x(), st.along.z());
    // A shutter runs in front of the windows and door (0 to 2.6 m); a
    // hoarding stands clear of the sign box, floor to ceiling.
    const bool shutter = kind == HardKind::kShutter;
    const double off = shutter ? 0.03 : 0.12;
    const double top = shutter ? 2.6 : world_.layout.ceiling_height - 0.01;
    const Vector2d A = c - 0.5 * st.width * e + off * n, B = c + 0.5 * st.width * e + off * n;
    TextureSpec ts;
    ts.kind = shutter ? TextureKind::kShutter : TextureKind::kWall;
    ts.seed = Mix(o_.seed, 0x4A2DB, uint64_t(index));
    ts.px_per_m = shutter ? 120 : 60;
    ts.width = std::max(2, int(std::lround(st.width * ts.px_per_m)));
    ts.height = std::max(2, int(std::lround(top * ts.px_per_m)));
    ts.style = shutter ? 80 : int(Mix(o_.seed, 0x4A2DC, uint64_t(index)) % 1080);
    Quad q;
    q.origin = Vector3d(A.x(), world_.layout.FloorY(st.floor) - top, A.y());
    q.u = Vector3d(B.x() - A.x(), 0, B.y() - A.y());
    q.v = Vector3d(0, top, 0);
    q.texture = MakeTexture(ts);
    q.surface = shutter ? Surface::kShutter : Surface::kWall;
    q.floor = st.floor;
    q.store = store;
    return q;
  }

  bool ProposeBlank(Rng& r, int index, HardKind kind, QueryShot* shot) {
    const RigFrame& fr = frames_[size_t(r.Int(int(frames_.size())))];
    const int f = fr.floor;
    const Vector2d p = fr.position, h = fr.heading;
    const double cam_h = r.Uniform(1.35, 1.7);
    const bool portrait = r.Chance(0.4);
    const double roll = r.Uniform(-10, 10) * kDeg;
    Vector2d cam, dir;
    double pitch = 0;
    Quad blank;
    if (kind == HardKind::kFloor) {
      const double lat = f >= 1 ? 0.5 : 1.2;
      cam = p + r.Uniform(-1, 1) * h + r.Uniform(-lat, lat) * RightOf(h);
      dir = Turn(h, r.Uniform(-180, 180) * kDeg);
      pitch = -r.Uniform(30, 60) * kDeg;
      // A plain covering laid 3 mm over the tiles, 10 m square under the view
      // (what lies beyond the corridor is hidden behind the shop fronts).
      const Vector2d centre = cam + 2.0 * dir;
      TextureSpec ts;
      ts.kind = TextureKind::kWall;
      ts.seed = Mix(o_.seed, 0x4A2DB, uint64_t(index));
      ts.px_per_m = 40;
      ts.width = ts.height = 400;
      ts.style = int(Mix(o_.seed, 0x4A2DC, uint64_t(index)) % 1080);
      blank.origin = Vector3d(centre.x() - 5, world_.layout.FloorY(f) - 0.003, centre.y() + 5);
      blank.u = Vector3d(10, 0, 0);
      blank.v = Vector3d(0, 0, -10);  // front normal v x u points up (-y)
      blank.texture = MakeTexture(ts);
      blank.surface = Surface::kFloor;
      blank.floor = f;
    } else {
      std::vector<int> cands;
      for (int s = 0; s < int(world_.stores.size()); ++s) {
        const Store& st = world_.stores[size_t(s)];
        if (st.floor != f) continue;
        const Vector2d c(st.front_centre.x(), st.front_centre.z());
        const Vector2d n(st.normal.x(), st.normal.z()), e(st.along.x(), st.along.z());
        const double d = (p - c).dot(n), a = (p - c).dot(e);
        if (d > 1.0 && d < 8.0 && std::fabs(a) < 8.0) cands.push_back(s);
      }
      if (cands.empty()) return false;
      const int si = cands[size_t(r.Int(int(cands.size())))];
      const Store& st = world_.stores[size_t(si)];
      const Vector2d c(st.front_centre.x(), st.front_centre.z());
      const Vector2d n(st.normal.x(), st.normal.z()), e(st.along.x(), st.along.z());
      const double d = r.Uniform(2.0, 5.0);
      const Vector2d T = c + r.Uniform(-0.35, 0.35) * st.width * e;
      const double ang = r.Uniform(-30, 30) * kDeg;
      cam = T + d * n + d * std::tan(ang) * e;
      dir = Turn((T - cam).normalized(), r.Uniform(-25, 25) * kDeg);
      pitch = r.Uniform(-5, 15) * kDeg;
      blank = BlankQuad(kind, si, index);
    }
    if (!world_.IsStandable(f, cam.x(), cam.y(), 0.9)) return false;
    const Vector3d centre(cam.x(), world_.layout.FloorY(f) - cam_h, cam.y());
    shot->timestamp = index;
    shot->portrait = portrait;
    shot->camera = QueryCamera(o_, portrait);
    shot->pose =
        RoundTripPose(CameraToWorld(Base(dir) * Rx(pitch) * Rz(roll), centre), nullptr);
    shot->floor = f;
    shot->kind = QueryKind::kFree;
    shot->store = blank.store;
    shot->people = {blank};
    shot->accelerometer = Accelerometer(shot->pose, r);
    OrdinaryResponse(r, &shot->response);
    return true;
  }

  // Specific force (away from the ground) in the camera frame, tilted by 0.5
  // to 2 degrees about a random axis, plus white noise.
  static Vector3d Accelerometer(const Pose& pose, Rng& r) {
    const Vector3d a = -kGravity * (pose.R * Vector3d(0, 1, 0));
    Vector3d axis;
    for (int k = 0; k < 3; ++k) axis[k] = r.Normal();
    axis -= axis.dot(a.normalized()) * a.normalized();
    if (axis.norm() < 1e-9) axis = a.unitOrthogonal();
    const double tilt = r.Uniform(0.5, 2.0) * kDeg;
    Vector3d meas = Eigen::AngleAxisd(tilt, axis.normalized()) * a;
    for (int k = 0; k < 3; ++k) meas[k] += 0.02 * r.Normal();
    return meas;
  }

  bool Propose(Rng& r, int index, QueryShot* shot) {
    const RigFrame& fr = frames_[size_t(r.Int(int(frames_.size())))];
    const int f = fr.floor;
    const Vector2d p = fr.position, h = fr.heading;
    const double u = r.Uniform();
    QueryKind kind = u < 0.45  ? QueryKind::kHeadOn
                     : u < 0.8 ? QueryKind::kOblique
                               : QueryKind::kFree;
    // A look-alike mall: every other query faces one of the look-alike branches.
    const bool want_look_alike = world_.layout.look_alike > 0 && index % 2 == 0;
    if (want_look_alike && kind == QueryKind::kFree) kind = QueryKind::kHeadOn;
    const double cam_h = r.Uniform(1.35, 1.7);
    const bool portrait = r.Chance(0.4);
    const double roll = r.Uniform(-10, 10) * kDeg;
    Vector2d cam, dir;
    double pitch = 0, target_dist = 6.0;
    int store = -1;
    if (kind != QueryKind::kFree) {
      std::vector<int> cands;
      for (int s = 0; s < int(world_.stores.size()); ++s) {
        const Store& st = world_.stores[size_t(s)];
        if (st.floor != f || (want_look_alike && !st.look_alike)) continue;
        const Vector2d c(st.front_centre.x(), st.front_centre.z());
        const Vector2d n(st.normal.x(), st.normal.z()), e(st.along.x(), st.along.z());
        const double d = (p - c).dot(n), a = (p - c).dot(e);
        if (d > 1.0 && d < 8.0 && std::fabs(a) < 8.0) cands.push_back(s);
      }
      if (cands.empty() && want_look_alike) return false;  // another frame, nearer one
      if (cands.empty())
        kind = QueryKind::kFree;
      else
        store = cands[size_t(r.Int(int(cands.size())))];
    }
    if (kind != QueryKind::kFree) {
      const Store& st = world_.stores[size_t(store)];
      const Vector2d c(st.front_centre.x(), st.front_centre.z());
      const Vector2d n(st.normal.x(), st.normal.z()), e(st.along.x(), st.along.z());
      const double d = std::min(6.0, std::max(1.8, (p - c).dot(n) + r.Uniform(-0.7, 0.7)));
      const Vector2d T = c + r.Uniform(-0.3, 0.3) * st.width * e;
      double ang = 0;
      if (kind == QueryKind::kHeadOn) {
        ang = r.Uniform(-6, 6) * kDeg;
      } else {
        const double sign = r.Chance(0.5) ? 1.0 : -1.0;
        ang = sign * r.Uniform(24, 36) * kDeg;
      }
      cam = T + d * n + d * std::tan(ang) * e;
      dir = Turn((T - cam).normalized(), r.Uniform(-3, 3) * kDeg);
      const double th = kind == QueryKind::kHeadOn ? r.Uniform(1.6, 3.0) : r.Uniform(1.4, 2.8);
      const double hd = (T - cam).norm();
      target_dist = hd;
      pitch = std::min(16.0 * kDeg, std::max(-5.0 * kDeg, std::atan2(th - cam_h, hd))) +
              r.Uniform(-2, 2) * kDeg;
    } else {
      const double lat = f >= 1 ? 0.5 : 1.2;
      const double along = r.Uniform(-1, 1);
      cam = p + along * h + r.Uniform(-lat, lat) * RightOf(h);
      dir = Turn(h, r.Uniform(-70, 70) * kDeg);
      if (r.Chance(0.25)) dir = -dir;
      pitch = r.Uniform(-4, 12) * kDeg;
    }
    if (!world_.IsStandable(f, cam.x(), cam.y(), 0.9)) return false;
    const Vector3d centre(cam.x(), world_.layout.FloorY(f) - cam_h, cam.y());
    const Matrix3d R_cw = Base(dir) * Rx(pitch) * Rz(roll);
    shot->timestamp = index;
    shot->portrait = portrait;
    shot->camera = QueryCamera(o_, portrait);
    shot->pose = RoundTripPose(CameraToWorld(R_cw, centre), nullptr);
    shot->floor = f;
    shot->kind = kind;
    shot->store = store;
    // People between the camera and what it looks at.
    shot->people.clear();
    const double uc = r.Uniform();
    const int people = uc < 0.25 ? 0 : uc < 0.65 ? 1 : uc < 0.9 ? 2 : 3;
    const double half_fov = std::atan(0.5 * shot->camera.width / shot->camera.fx);
    for (int k = 0; k < people; ++k) {
      const double dp = r.Uniform(1.2, std::max(1.4, std::min(0.75 * target_dist, 5.0)));
      const double lat = r.Uniform(-1, 1) * dp * std::tan(half_fov) * 0.9;
      const double height = r.Uniform(1.55, 1.9);
      const Vector2d foot = cam + dp * dir + lat * RightOf(dir);
      if (!world_.IsStandable(f, foot.x(), foot.y(), 0.35)) continue;
      shot->people.push_back(
          PersonQuad(world_, foot, dir, height, f, Mix(o_.seed, 0x9E0F1E, uint64_t(index) * 16 + uint64_t(k))));
    }
    shot->accelerometer = Accelerometer(shot->pose, r);
    OrdinaryResponse(r, &shot->response);
    shot->response.seed = Mix(o_.seed, 0xDE7, uint64_t(index));
    return true;
  }

  const cv::Mat& MapDepth(size_t view) {
    auto it = map_depth_.find(view);
    if (it != map_depth_.end()) return it->second;
    if (map_depth_.size() > 4000) map_depth_.clear();
    RenderOptions ro;
    ro.colour = false;
    RenderResult rr;
    renderer_.Render(map_low_, views_[view].pose, {}, ro, &rr);
    return map_depth_[view] = rr.depth;
  }

  // Share of the query seen by at least two mapping images (depth-consistent),
  // share on shop fronts, share hidden by people; on a 1/8 resolution render.
  void ScoreShot(QueryShot* shot) {
    const PinholeCamera low = shot->camera.Scaled(0.125);
    RenderOptions ro;
    ro.colour = false;
    RenderResult rr;
    renderer_.Render(low, shot->pose, shot->people, ro, &rr);
    const Vector3d C = shot->pose.Centre();
    const Vector3d axis = shot->pose.R.row(2).transpose();
    std::vector<std::pair<double, size_t>> near;
    for (size_t v = 0; v < views_.size(); ++v) {
      if (views_[v].floor != shot->floor) continue;
      const double d = (views_[v].centre - C).norm();
      if (d < 15.0 && views_[v].axis.dot(axis) > std::cos(80 * kDeg)) near.emplace_back(d, v);
    }
    std::sort(near.begin(), near.end());
    if (near.size() > 24) near.resize(24);
    const size_t world_quads = world_.quads.size();
    int mapped = 0, facade = 0, distinctive = 0, occluded = 0, mapped_printed = 0;
    const int total = low.width * low.height;
    for (int y = 0; y < low.height; ++y) {
      for (int x = 0; x < low.width; ++x) {
        const int id = rr.ids.at<int>(y, x);
        if (id < 0) continue;
        if (size_t(id) >= world_quads) {
          ++occluded;
          continue;
        }
        const Quad& quad = world_.quads[size_t(id)];
        const bool unique = IsFacade(quad.surface) && !quad.repeated;
        // What a localiser can hold on to: printed, unique surfaces.
        const bool rich = unique && (quad.surface == Surface::kWindow ||
                                     quad.surface == Surface::kSign ||
                                     quad.surface == Surface::kPoster ||
                                     quad.surface == Surface::kMural ||
                                     quad.surface == Surface::kBlade);
        if (IsFacade(quad.surface)) {
          ++facade;
          distinctive += unique;
        }
        const double z = rr.depth.at<float>(y, x);
        const Vector3d X = shot->pose.R.transpose() * (z * low.Ray(x, y) - shot->pose.t);
        int seen = 0, alike = 0;
        const Vector3d ray = X - C;
        for (const auto& [d, v] : near) {
          const Vector3d Xc = views_[v].pose.Transform(X);
          if (Xc.z() < 0.1) continue;
          const Eigen::Vector2d px = map_low_.Project(Xc);
          const int u = int(std::lround(px.x())), w = int(std::lround(px.y()));
          if (u < 0 || w < 0 || u >= map_low_.width || w >= map_low_.height) continue;
          const float dm = MapDepth(v).at<float>(w, u);
          if (dm > 0 && std::fabs(dm - Xc.z()) < 0.03 * Xc.z() + 0.02) {
            ++seen;
            // Seen alike: from within 40 degrees and at half to twice the
            // distance, which SIFT matches reliably.
            const Vector3d map_ray = X - views_[v].centre;
            const double ratio = ray.norm() / std::max(1e-9, map_ray.norm());
            alike += ray.dot(map_ray) > std::cos(40 * kDeg) * ray.norm() * map_ray.norm() &&
                     ratio > 0.5 && ratio < 2.0;
            if (seen >= 2 && (!rich || alike >= 2)) break;
          }
        }
        if (seen >= 2) ++mapped;
        if (rich && alike >= 2) ++mapped_printed;
      }
    }
    shot->mapped_fraction = double(mapped) / total;
    shot->facade_fraction = double(facade) / total;
    shot->distinctive_fraction = double(distinctive) / total;
    shot->occluded_fraction = double(occluded) / total;
    shot->mapped_printed_fraction = double(mapped_printed) / total;
  }

  const World& world_;
  const std::vector<RigFrame>& frames_;
  const SimOptions& o_;
  Renderer renderer_;
  std::vector<MapView> views_;
  PinholeCamera map_low_;
  std::unordered_map<size_t, cv::Mat> map_depth_;
};

}  // namespace

std::vector<QueryShot> PlanQueries(const World& world, const std::vector<RigFrame>& frames,
                                   const SimOptions& options, TextureCache* cache) {
  std::vector<QueryShot> shots;
  if (frames.empty()) return shots;
  QueryPlanner planner(world, frames, options, cache);
  for (int q = 0; q < options.queries; ++q) shots.push_back(planner.Plan(q));
  return shots;
}

std::vector<HardShot> PlanHardFrames(const World& world, const std::vector<RigFrame>& frames,
                                     const SimOptions& options, TextureCache* cache) {
  std::vector<HardShot> shots;
  if (frames.empty() || world.stores.empty()) return shots;
  QueryPlanner planner(world, frames, options, cache);
  for (int q = 0; q < options.hard_frames; ++q) shots.push_back(planner.PlanHard(q));
  return shots;
}

const char* HardKindName(HardKind kind) {
  switch (kind) {
    case HardKind::kBlur:
      return "blur";
    case HardKind::kDark:
      return "dark";
    case HardKind::kWall:
      return "wall";
    case HardKind::kFloor:
      return "floor";
    case HardKind::kShutter:
      return "shutter";
  }
  return "blur";
}

// ---------------------------------------------------------------------------
// The 30 fps sequence (see sim.h's header comment).

const char* SequenceKindName(SequenceKind kind) {
  switch (kind) {
    case SequenceKind::kNormal:
      return "normal";
    case SequenceKind::kDark:
      return "dark";
    case SequenceKind::kBlur:
      return "blur";
    case SequenceKind::kKidnap:
      return "kidnap";
  }
  return "normal";
}

namespace {

// A smooth signal: a sum of sinusoids, amplitudes and periods as given, phases random.
struct Wave {
  std::vector<double> amp, freq, phase;
  Wave() = default;
  Wave(Rng& r, std::initializer_list<std::pair<double, double>> amp_period) {
    for (const auto& [a, p] : amp_period) {
      amp.push_back(a);
      freq.push_back(1.0 / p);
      phase.push_back(r.Uniform(0, 2 * kPi));
    }
  }
  // Hand shake: `n` sinusoids of 2 to 8 Hz whose amplitudes add up to `total`.
  static Wave Shake(Rng& r, int n, double total) {
    Wave w;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      w.amp.push_back(r.Uniform(0.3, 1.0));
      sum += w.amp.back();
      w.freq.push_back(r.Uniform(2.0, 8.0));
      w.phase.push_back(r.Uniform(0, 2 * kPi));
    }
    for (double& a : w.amp) a *= total / sum;
    return w;
  }
  double operator()(double t) const {
    double v = 0;
    for (size_t i = 0; i < amp.size(); ++i) v += amp[i] * std::sin(2 * kPi * freq[i] * t + phase[i]);
    return v;
  }
};

double Clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

// The planned yaw from the walking direction, degrees: dwell on one side, then
// a cosine pan (peak rate 35 to 60 deg/s) to the other side or elsewhere on the same.
std::vector<double> PlanPans(Rng& r, int n, double dt) {
  std::vector<double> yaw(size_t(n), 0.0);
  double side = r.Chance(0.5) ? 1.0 : -1.0;
  double cur = side * r.Uniform(30, 55);
  int k = 0;
  while (k < n) {
    const int dwell = int(r.Uniform(1.5, 4.0) / dt);
    for (int i = 0; i < dwell && k < n; ++i) yaw[size_t(k++)] = cur;
    if (r.Chance(0.75)) side = -side;
    const double next = side * r.Uniform(30, 55);
    const double rate = r.Uniform(35, 60);
    const double span = std::max(0.6, kPi * std::fabs(next - cur) / (2 * rate));
    const int steps = std::max(1, int(std::ceil(span / dt)));
    for (int i = 1; i <= steps && k < n; ++i)
      yaw[size_t(k++)] = cur + (next - cur) * 0.5 * (1 - std::cos(kPi * i / steps));
    cur = next;
  }
  return yaw;
}

double AngleBetween(const Matrix3d& a, const Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

}  // namespace

Status PlanSequence(const World& world, const std::vector<RigFrame>& rig,
                    const SimOptions& o, TextureCache* cache, Sequence* out) {
  *out = Sequence();
  const int n = o.sequence_frames;
  if (n <= 0) return Status::Ok();
  if (rig.empty() || world.walk_paths.empty())
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the sequence needs a mapping walk");
  const uint64_t seed = o.sequence_seed ? o.sequence_seed : o.seed;
  const double dt = kSequenceFrameUs * 1e-6;
  Rng rp(Mix(seed, 0x5E91));  // the walk and the hand

  // The level the walk used most, and the stretch of its route that it covered.
  std::vector<int> per_floor(world.walk_paths.size(), 0);
  for (const RigFrame& f : rig) ++per_floor[size_t(f.floor)];
  const int floor = int(std::max_element(per_floor.begin(), per_floor.end()) - per_floor.begin());
  const auto& path = world.walk_paths[size_t(floor)];
  double s_max = 0;
  for (const RigFrame& f : rig)
    if (f.floor == floor) s_max = std::max(s_max, f.route_s);
  const double lo = 0.5, hi = s_max - 0.5;
  out->floor = floor;

  // Distance walked at each frame.
  const double v_mean = rp.Uniform(1.15, 1.25);
  const Wave speed(rp, {{0.1, rp.Uniform(6, 12)}, {0.05, rp.Uniform(2.5, 4.5)}});
  std::vector<double> walked(size_t(n), 0.0);
  for (int k = 1; k < n; ++k)
    walked[size_t(k)] =
        walked[size_t(k) - 1] + Clamp(v_mean + speed((k - 1) * dt), 1.0, 1.4) * dt;

  // The kidnap and where the two stretches lie on the route.
  Rng rk(Mix(seed, 0x5E96));
  int kidnap = -1;
  if (n >= 60) {
    const int a = int(std::ceil(0.55 * n)), b = int(std::floor(0.70 * n));
    kidnap = rk.Int(a, std::max(a, b));
  }
  const double len_a = kidnap > 0 ? walked[size_t(kidnap) - 1] : walked.back();
  const double len_b = kidnap > 0 ? walked.back() - walked[size_t(kidnap)] : 0;
  if (hi - lo < std::max(len_a, len_b)) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT,
                Format("the mapped route is %.1f m long; %d frames at walking speed need %.1f m "
                       "in one stretch: use more mapping images or fewer sequence frames",
                       s_max, n, std::max(len_a, len_b)));
  }
  double s_a = rk.Uniform(lo, hi - len_a), s_b = 0;
  // The jump is measured between camera centres, which lie up to 0.4 m (and
  // a few mm of shake) to either side of the route.
  constexpr double kSideMargin = 0.85;
  if (kidnap > 0) {
    double best = -1;
    for (int t = 0; t < 400; ++t) {
      const double sa = rk.Uniform(lo, hi - len_a), sb = rk.Uniform(lo, hi - len_b);
      const double d = (PolylinePoint(path, sb) - PolylinePoint(path, sa + len_a)).norm();
      if (d > best) best = d, s_a = sa, s_b = sb;
      if (d >= 10.0 + kSideMargin) break;
    }
    if (best < 5.0 + kSideMargin) {
      return Fail(VLOC_ERROR_INVALID_ARGUMENT,
                  Format("the mapped route (%.1f m) leaves no room for a kidnap of 5 m with %d "
                         "frames: use more mapping images or fewer sequence frames",
                         s_max, n));
    }
  }

  // The hand: lateral offset, height, bob, view angles, shake.
  const Wave lateral(rp, {{0.22, rp.Uniform(8, 14)}, {0.1, rp.Uniform(3, 5)}});
  const double lateral0 = rp.Uniform(-0.08, 0.08);
  const double height0 = rp.Uniform(1.42, 1.48);
  const Wave height(rp, {{0.015, rp.Uniform(5, 9)}});
  const double step_len = rp.Uniform(0.65, 0.75), bob_phase = rp.Uniform(0, 2 * kPi);
  const std::vector<double> pans = PlanPans(rp, n, dt);
  const Wave yaw_wobble(rp, {{4.0, rp.Uniform(3, 7)}});
  const double pitch0 = rp.Uniform(-3, 4), roll0 = rp.Uniform(-2, 2);
  const Wave pitch_wave(rp, {{4.0, rp.Uniform(4, 9)}, {1.5, rp.Uniform(1.5, 3)}});
  const Wave roll_wave(rp, {{2.0, rp.Uniform(3, 8)}});
  Wave shake_rot[3], shake_pos[3];
  for (Wave& w : shake_rot) w = Wave::Shake(rp, 3, rp.Uniform(0.2, 0.6));
  for (Wave& w : shake_pos) w = Wave::Shake(rp, 2, rp.Uniform(0.001, 0.003));

  struct Plan {
    Vector3d centre;
    Vector2d heading;
    double yaw = 0, pitch = 0, roll = 0;
    Matrix3d shake;
  };
  std::vector<Plan> plan(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const double s = kidnap < 0 || k < kidnap ? s_a + walked[size_t(k)]
                                              : s_b + walked[size_t(k)] - walked[size_t(kidnap)];
    // The walking direction over 4 m of route: round a corner, the heading
    // turns at most about 40 deg/s.
    Vector2d h = PolylinePoint(path, s + 2.0) - PolylinePoint(path, s - 2.0);
    if (h.norm() < 1e-9) h = Vector2d(1, 0);
    h.normalize();
    const double d = walked[size_t(k)];
    const double lat = Clamp(lateral0 + lateral(t), -0.4, 0.4) +
                       0.005 * std::sin(kPi * d / step_len + bob_phase) + shake_pos[0](t);
    const double up = height0 + height(t) - 0.006 * std::sin(2 * kPi * d / step_len + bob_phase) +
                      shake_pos[1](t);
    const Vector2d pos = PolylinePoint(path, s) + lat * RightOf(h) + shake_pos[2](t) * h;
    Plan& p = plan[size_t(k)];
    p.centre = Vector3d(pos.x(), world.layout.FloorY(floor) - up, pos.y());
    p.heading = h;
    p.yaw = pans[size_t(k)] + yaw_wobble(t);
    p.pitch = Clamp(pitch0 + pitch_wave(t), -15, 10);
    p.roll = roll0 + roll_wave(t);
    p.shake = Ry(shake_rot[0](t) * kDeg) * Rx(shake_rot[1](t) * kDeg) * Rz(shake_rot[2](t) * kDeg);
  }
  // Yaw (degrees from the walking direction, after the correction `delta`) to a pose.
  auto pose_of = [&](int k, double delta, double* yaw_out) {
    const Plan& p = plan[size_t(k)];
    const double yaw = Clamp(p.yaw + delta, -60, 60);
    if (yaw_out) *yaw_out = yaw;
    const Matrix3d R_cw =
        Base(Turn(p.heading, yaw * kDeg)) * Rx(p.pitch * kDeg) * Rz(p.roll * kDeg) * p.shake;
    return RoundTripPose(CameraToWorld(R_cw, p.centre), nullptr);
  };

  // People walking along or across the corridor, each through the view of the
  // frame `kc` it is planned for (then seen for a few seconds around it).
  struct Walker {
    Vector2d at;   // foot at frame kc
    Vector2d vel;  // m/s
    int kc = 0, first = 0, last = -1;
    double height = 1.7;
    uint64_t texture_seed = 0;
  };
  std::vector<Walker> walkers;
  {
    Rng rw(Mix(seed, 0x5E92));
    for (int k0 = 0; k0 < n; ++k0) {
      if (!rw.Chance(0.4 * dt)) continue;  // 0.4 people a second
      Walker w;
      w.kc = std::min(n - 1, k0 + int(rw.Uniform(1.0, 2.5) / dt));
      const Pose pc = pose_of(w.kc, 0, nullptr);
      const Vector3d axis = pc.R.row(2).transpose();
      Vector2d dir(axis.x(), axis.z());
      dir = dir.norm() > 1e-6 ? dir.normalized() : plan[size_t(w.kc)].heading;
      const Vector2d cam(plan[size_t(w.kc)].centre.x(), plan[size_t(w.kc)].centre.z());
      w.at = cam + rw.Uniform(2.0, 5.5) * dir;
      const Vector2d h = plan[size_t(w.kc)].heading;
      Vector2d u = rw.Chance(0.6) ? h : RightOf(h);
      if (rw.Chance(0.5)) u = -u;
      w.vel = rw.Uniform(0.9, 1.4) * u;
      w.height = rw.Uniform(1.55, 1.9);
      w.texture_seed = Mix(seed, 0x5E97, walkers.size());
      // In the corridor and clear of the phone, on one run of frames round kc.
      auto ok = [&](int k) {
        const Vector2d foot = w.at + (k - w.kc) * dt * w.vel;
        const Vector2d c(plan[size_t(k)].centre.x(), plan[size_t(k)].centre.z());
        const bool same_side = kidnap < 0 || ((k < kidnap) == (w.kc < kidnap));
        return same_side && world.IsStandable(floor, foot.x(), foot.y(), 0.35) &&
               (foot - c).norm() > 0.8;
      };
      if (!ok(w.kc)) continue;
      const int span = int(3.0 / dt);
      w.first = w.last = w.kc;
      while (w.first > std::max(0, w.kc - span) && ok(w.first - 1)) --w.first;
      while (w.last < std::min(n - 1, w.kc + span) && ok(w.last + 1)) ++w.last;
      walkers.push_back(w);
    }
  }
  const PinholeCamera camera = SequenceCamera(o);
  const double half_fov = std::atan(0.5 * camera.width / camera.fx) + 10 * kDeg;
  auto people_at = [&](int k, const Pose& pose) {
    std::vector<Quad> people;
    const Vector3d C = pose.Centre(), axis = pose.R.row(2).transpose();
    Vector2d dir(axis.x(), axis.z());
    dir = dir.norm() > 1e-6 ? dir.normalized() : plan[size_t(k)].heading;
    for (const Walker& w : walkers) {
      if (k < w.first || k > w.last) continue;
      const Vector2d foot = w.at + (k - w.kc) * dt * w.vel;
      const Vector2d to = foot - Vector2d(C.x(), C.z());
      if (to.norm() > 15 || to.dot(dir) <= 0 ||
          std::acos(Clamp(to.normalized().dot(dir), -1, 1)) > half_fov)
        continue;
      people.push_back(PersonQuad(world, foot, to.normalized(), w.height, floor, w.texture_seed));
    }
    return people;
  };

  // Every frame scored as a query is; where too little of the view is mapped,
  // the yaw turns part of the way to the nearer rig camera direction (+-45
  // deg), the correction spread smoothly over the neighbouring frames (a
  // Gaussian of 12 frames, normalised so that overlapping ones do not add up)
  // and changing by at most 1 deg a frame (30 deg/s on top of the pans).
  constexpr double kMinMapped = 0.6;  // PlanQueries' bar
  constexpr double kSpread = 12;
  QueryPlanner planner(world, rig, o, cache);
  std::vector<QueryShot> shots(static_cast<size_t>(n));
  std::vector<double> delta(size_t(n), 0.0), yaw(size_t(n), 0.0);
  std::vector<char> dirty(size_t(n), 1);
  auto shot_of = [&](int k) {
    QueryShot q;
    q.timestamp = k;
    q.portrait = o.sequence_portrait;
    q.camera = camera;
    q.pose = pose_of(k, delta[size_t(k)], &yaw[size_t(k)]);
    q.floor = floor;
    q.kind = QueryKind::kFree;
    q.people = people_at(k, q.pose);
    return q;
  };
  {
    Progress progress("sequence planning", size_t(n), o.quiet);
    for (int iter = 0; iter < 6; ++iter) {
      for (int k = 0; k < n; ++k) {
        if (!dirty[size_t(k)]) continue;
        shots[size_t(k)] = shot_of(k);
        planner.Score(&shots[size_t(k)]);
        dirty[size_t(k)] = 0;
        if (iter == 0) progress.Advance();
      }
      std::vector<double> num(size_t(n), 0.0), den(size_t(n), 0.0);
      bool any = false;
      for (int j = 0; j < n; ++j) {
        if (shots[size_t(j)].mapped_fraction >= kMinMapped) continue;
        const double y = yaw[size_t(j)];
        const double step = 0.4 * ((y >= 0 ? 45.0 : -45.0) - y);
        if (std::fabs(step) < 1.0) continue;  // already there: not the yaw's fault
        any = true;
        const int r = int(3 * kSpread);
        for (int k = std::max(0, j - r); k <= std::min(n - 1, j + r); ++k) {
          const double w = std::exp(-0.5 * (k - j) * (k - j) / (kSpread * kSpread));
          num[size_t(k)] += w * step;
          den[size_t(k)] += w;
        }
      }
      if (!any) break;
      std::vector<double> next = delta;
      for (int k = 0; k < n; ++k) next[size_t(k)] += num[size_t(k)] / std::max(1.0, den[size_t(k)]);
      for (int k = 1; k < n; ++k)
        next[size_t(k)] = Clamp(next[size_t(k)], next[size_t(k) - 1] - 1.0, next[size_t(k) - 1] + 1.0);
      for (int k = n - 2; k >= 0; --k)
        next[size_t(k)] = Clamp(next[size_t(k)], next[size_t(k) + 1] - 1.0, next[size_t(k) + 1] + 1.0);
      for (int k = 0; k < n; ++k) {
        if (std::fabs(next[size_t(k)] - delta[size_t(k)]) < 0.05) continue;
        delta[size_t(k)] = next[size_t(k)];
        dirty[size_t(k)] = 1;
      }
    }
    progress.Finish();
  }

  // Dark and blurred frames at random, never in the first 10 nor at the kidnap.
  std::vector<SequenceKind> kind(size_t(n), SequenceKind::kNormal);
  if (kidnap > 0) kind[size_t(kidnap)] = SequenceKind::kKidnap;
  Rng rh(Mix(seed, 0x5E93));
  {
    std::vector<int> pool;
    for (int k = 10; k < n; ++k)
      if (k != kidnap) pool.push_back(k);
    for (size_t i = 0; i + 1 < pool.size(); ++i)
      std::swap(pool[i], pool[i + size_t(rh.Int(int(pool.size() - i)))]);
    const int dark = std::min(int(pool.size()), int(std::lround(0.01 * n)));
    const int blur = std::min(int(pool.size()) - dark, int(std::lround(0.02 * n)));
    for (int i = 0; i < dark + blur; ++i)
      kind[size_t(pool[size_t(i)])] = i < dark ? SequenceKind::kDark : SequenceKind::kBlur;
    out->dark = dark;
    out->blur = blur;
  }

  // The camera response: one auto-exposure for the sequence, drifting slowly.
  ImageResponse base;
  QueryPlanner::OrdinaryResponse(rp, &base);
  const Wave gain_wave(rp, {{0.04, rp.Uniform(5, 10)}});
  // The fused gravity sensor's tilt error: 0.35 to 0.65 deg about a horizontal
  // axis that turns slowly.
  const double tilt0 = rp.Uniform(0.45, 0.55), tilt_axis0 = rp.Uniform(0, 2 * kPi);
  const double tilt_period = rp.Uniform(20, 60);
  const Wave tilt_wave(rp, {{0.1, rp.Uniform(4, 12)}});
  Rng ra(Mix(seed, 0x5E95));

  // VIO: its own gravity-aligned frame (a yaw psi0 and a translation t0 from
  // the map's), its yaw drifting at `yaw_bias` with a random walk, its
  // position integrating each frame's true displacement with a scale error and
  // a slowly turning sideways error (together about 1% of the distance).
  Rng rv(Mix(seed, 0x5E94));
  const double psi0 = rv.Uniform(-kPi, kPi);
  const Vector3d t0(rv.Uniform(-20, 20), rv.Uniform(-2, 2), rv.Uniform(-20, 20));
  const double yaw_bias = (rv.Chance(0.5) ? 1 : -1) * rv.Uniform(0.05, 0.15) * kDeg;  // rad/s
  const double scale_err = rv.Uniform(-0.006, 0.006);
  double psi = 0, side_angle = rv.Uniform(0, 2 * kPi);
  Vector3d c_vio = Vector3d::Zero(), last_step = Vector3d::Zero();

  out->frames.resize(size_t(n));
  const int64_t start_us = 1000000 + int64_t(rp.Int(1000000));
  auto world_yaw = [](const Matrix3d& R_cw) {  // of the optical axis, Ry's sign
    return std::atan2(R_cw(0, 2), R_cw(2, 2));
  };
  for (int k = 0; k < n; ++k) {
    SequenceFrame& fr = out->frames[size_t(k)];
    fr.shot = shots[size_t(k)];
    QueryShot& q = fr.shot;
    q.timestamp = start_us + int64_t(k) * kSequenceFrameUs;
    fr.kind = kind[size_t(k)];
    fr.yaw_deg = yaw[size_t(k)];
    // Angular speed within the frame's own stretch of the walk.
    const bool first_b = k == kidnap, last_a = kidnap > 0 && k == kidnap - 1;
    const int ka = k == 0 || first_b ? k : k - 1, kb = k == n - 1 || last_a ? k : k + 1;
    fr.angular_speed_dps =
        kb > ka ? AngleBetween(shots[size_t(kb)].pose.R, shots[size_t(ka)].pose.R) / kDeg /
                      ((kb - ka) * dt)
                : 0;
    // Gravity as the phone's fused sensor gives it.
    const double t = k * dt;
    const double ax = tilt_axis0 + 2 * kPi * t / tilt_period;
    const Vector3d axis(std::cos(ax), 0, std::sin(ax));
    const Vector3d g_up = Eigen::AngleAxisd((tilt0 + tilt_wave(t)) * kDeg, axis) *
                          Vector3d(0, -kGravity, 0);
    q.accelerometer = q.pose.R * g_up;
    for (int i = 0; i < 3; ++i) q.accelerometer[i] += 0.01 * ra.Normal();
    // Image.
    q.response = base;
    q.response.gain = base.gain * (1 + gain_wave(t));
    q.response.seed = Mix(seed, 0x5E98, uint64_t(k));
    if (fr.kind == SequenceKind::kDark) {
      QueryPlanner::DarkResponse(rh, &q.response);
    } else if (fr.kind == SequenceKind::kBlur) {
      // The streak the view sweeps in a 20 to 33 ms exposure, along the image
      // motion of the centre ray between the neighbouring frames.
      const double exposure = rh.Uniform(0.020, 0.033);
      const int longer = std::max(camera.width, camera.height);
      q.response.motion_blur_px = std::max(
          0.007 * longer, fr.angular_speed_dps * kDeg * exposure * camera.fx);
      const Vector3d ray = q.pose.R.transpose() * Vector3d(0, 0, 1);
      const Vector2d pa = camera.Project(shots[size_t(ka)].pose.R * ray),
                     pb = camera.Project(shots[size_t(kb)].pose.R * ray);
      q.response.motion_blur_angle =
          (pb - pa).norm() > 1e-9 ? std::atan2(pb.y() - pa.y(), pb.x() - pa.x()) : 0.0;
    }
    // VIO.
    const Matrix3d R_cw = q.pose.R.transpose();
    const Vector3d c = q.pose.Centre();
    if (k > 0) {
      psi += yaw_bias * dt + 0.002 * kDeg * rv.Normal();
      const Pose& prev = shots[size_t(k) - 1].pose;
      if (first_b) {
        // The VIO does not see the jump: its yaw turns as it did the frame
        // before, and it moves as it did the frame before.
        const Pose& prev2 = shots[size_t(k) - 2].pose;
        const double wy = world_yaw(R_cw), wy1 = world_yaw(prev.R.transpose()),
                     wy2 = world_yaw(prev2.R.transpose());
        psi += (wy1 - wy2) - (wy - wy1);
        c_vio += last_step;
      } else {
        const Vector3d step = c - prev.Centre();
        side_angle += 0.05 * rv.Normal();
        const Vector3d side(std::cos(side_angle), 0.1 * std::sin(0.5 * side_angle),
                            std::sin(side_angle));
        last_step = Ry(psi) * (step * (1 + scale_err) + 0.008 * step.norm() * side);
        for (int i = 0; i < 3; ++i) last_step[i] += 0.0001 * rv.Normal();
        c_vio += last_step;
      }
    } else {
      c_vio = c;
    }
    Vector3d noise_rot, noise_pos;
    for (int i = 0; i < 3; ++i) noise_rot[i] = 0.003 * kDeg * rv.Normal();
    for (int i = 0; i < 3; ++i) noise_pos[i] = 0.0001 * rv.Normal();
    const Matrix3d R_vio = Ry(psi0) * Ry(psi) * R_cw *
                           Eigen::AngleAxisd(noise_rot.norm(), noise_rot.normalized()).matrix();
    fr.vio = RoundTripPose(CameraToWorld(R_vio, Ry(psi0) * c_vio + t0 + noise_pos), nullptr);
    if (k > 0 && !first_b) out->path_m += (c - shots[size_t(k) - 1].pose.Centre()).norm();
  }
  if (kidnap > 0) {
    out->kidnap = kidnap;
    out->jump_m = (shots[size_t(kidnap)].pose.Centre() - shots[size_t(kidnap) - 1].pose.Centre()).norm();
  }
  std::vector<double> mapped;
  for (int k = 0; k < n; ++k) {
    mapped.push_back(shots[size_t(k)].mapped_fraction);
    out->adjusted += std::fabs(delta[size_t(k)]) > 0.5;
  }
  std::sort(mapped.begin(), mapped.end());
  out->min_mapped = mapped.front();
  out->median_mapped = mapped[mapped.size() / 2];
  return Status::Ok();
}

// ---------------------------------------------------------------------------
// Writing.

namespace {

const char* kHeader = "# kapture format: 1.1\n";

Status WriteText(const std::string& path, const std::string& text) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out)
    return Fail(VLOC_ERROR_IO, path + ": cannot write; check the folder and the free space");
  return Status::Ok();
}

std::string CameraLine(const std::string& id, const std::string& name, const PinholeCamera& c) {
  return Format("%s, %s, camera, PINHOLE, %d, %d, %.6f, %.6f, %.6f, %.6f\n", id.c_str(),
                name.c_str(), c.width, c.height, c.fx, c.fy, c.cx, c.cy);
}

std::string Frame6(int64_t i) { return Format("%06lld", static_cast<long long>(i)); }

// 16-bit PNG in millimetres; 0 where nothing was hit, 65535 for 65.535 m or more.
cv::Mat DepthMillimetres(const cv::Mat& depth) {
  cv::Mat out(depth.size(), CV_16U);
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    uint16_t* o = out.ptr<uint16_t>(y);
    for (int x = 0; x < depth.cols; ++x) {
      o[x] = d[x] <= 0
                 ? 0
                 : uint16_t(std::min(65535.0, std::max(1.0, std::round(double(d[x]) * 1000.0))));
    }
  }
  return out;
}

Status PrepareOutput(const std::string& out) {
  std::error_code ec;
  const fs::path root(out);
  const fs::path readme = root / "README.txt";
  bool ours = false;
  if (fs::exists(readme, ec)) {
    std::ifstream in(readme);
    std::string first;
    std::getline(in, first);
    ours = first.rfind("vloc-sim", 0) == 0;
  }
  for (const char* sub : {"mapping", "query", "query_hard", "query_seq"}) {
    const fs::path p = root / sub;
    if (!fs::exists(p, ec)) continue;
    if (!ours && !fs::is_empty(p, ec)) {
      return Fail(
          VLOC_ERROR_INVALID_ARGUMENT,
          p.string() + " exists and was not written by vloc-sim; choose an empty --out folder");
    }
    fs::remove_all(p, ec);
    if (ec)
      return Fail(VLOC_ERROR_IO,
                  p.string() + ": cannot remove the previous output: " + ec.message());
  }
  fs::create_directories(root, ec);
  if (ec) return Fail(VLOC_ERROR_IO, out + ": cannot create the folder: " + ec.message());
  return Status::Ok();
}

// One image of a query split: its trajectory, records and accelerometer lines.
struct SplitRecord {
  int64_t timestamp = 0;
  std::string device, image;  // sensor id, path under records_data/
  Pose pose;
  Vector3d accelerometer;
};

// A query split's kapture text files (sensors, trajectories, records,
// accelerometer) and `extra` files (path under `qdir`, text).
Status WriteSplitText(const std::string& qdir, const std::string& camera_lines,
                      const std::vector<SplitRecord>& rows,
                      const std::vector<std::pair<std::string, std::string>>& extra) {
  std::string sensors = kHeader + std::string("# sensor_id, name, sensor_type, [sensor_params]+\n");
  sensors += camera_lines;
  sensors += "accel, phone accelerometer, accelerometer\n";
  std::string traj = kHeader + std::string("# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n");
  std::string records = kHeader + std::string("# timestamp, device_id, image_path\n");
  std::string accel = kHeader + std::string("# timestamp, device_id, x_acc, y_acc, z_acc\n");
  for (const SplitRecord& q : rows) {
    std::string text;
    RoundTripPose(q.pose, &text);
    traj += std::to_string(q.timestamp) + ", " + q.device + ", " + text + "\n";
    records += std::to_string(q.timestamp) + ", " + q.device + ", " + q.image + "\n";
    accel += Format("%lld, accel, %.6f, %.6f, %.6f\n", static_cast<long long>(q.timestamp),
                    q.accelerometer.x(), q.accelerometer.y(), q.accelerometer.z());
  }
  std::vector<std::pair<std::string, std::string>> files = {
      {"sensors/sensors.txt", sensors},
      {"sensors/trajectories.txt", traj},
      {"sensors/records_camera.txt", records},
      {"sensors/records_accelerometer.txt", accel}};
  files.insert(files.end(), extra.begin(), extra.end());
  for (const auto& [name, text] : files) {
    const Status st = WriteText(qdir + "/" + name, text);
    if (!st.ok()) return st;
  }
  return Status::Ok();
}

// query/ and query_hard/: sensors phone_landscape and phone_portrait, images
// named by their timestamp (a query number), and query_details.txt.
Status WriteQueryText(const std::string& qdir, const SimOptions& o,
                      const std::vector<QueryShot>& shots, const std::string& details) {
  std::vector<SplitRecord> rows;
  for (const QueryShot& q : shots) {
    SplitRecord r;
    r.timestamp = q.timestamp;
    r.device = q.portrait ? "phone_portrait" : "phone_landscape";
    r.image = "phone/" + Frame6(q.timestamp) + ".jpg";
    r.pose = q.pose;
    r.accelerometer = q.accelerometer;
    rows.push_back(r);
  }
  return WriteSplitText(qdir,
                        CameraLine("phone_landscape", "phone", QueryCamera(o, false)) +
                            CameraLine("phone_portrait", "phone", QueryCamera(o, true)),
                        rows, {{"query_details.txt", details}});
}

// query_seq/: one sensor 'phone', images named by frame index, the VIO's
// poses in sensors/odometry.txt and sequence_details.txt.
Status WriteSequenceText(const std::string& qdir, const SimOptions& o, const Sequence& seq) {
  std::vector<SplitRecord> rows;
  std::string odometry = kHeader + std::string(
                                       "# visual-inertial odometry, world-to-camera in its own "
                                       "gravity-aligned frame\n"
                                       "# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n");
  std::string details = "index timestamp kind people mapped_fraction\n";
  for (size_t k = 0; k < seq.frames.size(); ++k) {
    const SequenceFrame& f = seq.frames[k];
    SplitRecord r;
    r.timestamp = f.shot.timestamp;
    r.device = "phone";
    r.image = "phone/" + Frame6(int64_t(k)) + ".jpg";
    r.pose = f.shot.pose;
    r.accelerometer = f.shot.accelerometer;
    rows.push_back(r);
    std::string text;
    RoundTripPose(f.vio, &text);
    odometry += std::to_string(f.shot.timestamp) + ", vio, " + text + "\n";
    details += Format("%zu %lld %s %zu %.3f\n", k, static_cast<long long>(f.shot.timestamp),
                      SequenceKindName(f.kind), f.shot.people.size(), f.shot.mapped_fraction);
  }
  return WriteSplitText(qdir, CameraLine("phone", "phone", SequenceCamera(o)), rows,
                        {{"sensors/odometry.txt", odometry}, {"sequence_details.txt", details}});
}

std::string Readme(const SimOptions& o, const World& world, const SimReport& rep) {
  std::ostringstream s;
  const MallLayout& L = world.layout;
  s << "vloc-sim synthetic mall dataset (kapture 1.1)\n"
    << "==============================================\n\n"
    << "Generated by: vloc-sim --seed " << o.seed << " --mapping-images " << o.mapping_images
    << " --queries " << o.queries << " --floors " << o.floors << " --image-size " << o.map_width
    << "x" << o.map_height;
  if (o.hard_frames > 0) s << " --hard-frames " << o.hard_frames;
  if (o.sequence_frames > 0) {
    s << " --sequence-frames " << o.sequence_frames << " --sequence-size " << o.sequence_width
      << "x" << o.sequence_height;
    if (o.sequence_portrait) s << " --sequence-portrait";
    if (o.sequence_seed) s << " --sequence-seed " << o.sequence_seed;
  }
  s << "\n"
    << "World: " << world.Describe() << "\n\n"
    << "World frame\n"
    << "  Metres. +y points DOWN: gravity in the world is (0, 1, 0) (build maps with --gravity "
       "0,1,0).\n"
    << "  x and z are horizontal. Level f (0-based) has its floor at y = " << -L.floor_spacing
    << " * f and its ceiling " << L.ceiling_height << " m above it.\n";
  if (L.grid) {
    s << "  Grid layout: " << L.nx << " x " << L.nz
      << " blocks of shops; corridor centre lines at x = i * " << L.pitch << " (i = 0.." << L.nx
      << ") and z = k * " << L.pitch << " (k = 0.." << L.nz << "), corridors " << L.corridor_width
      << " m wide.\n";
  } else {
    s << "  Straight corridor along +x, centre line z = 0, " << L.corridor_width
      << " m wide; the walk runs from x = 0"
      << " to x = " << L.length << ", end walls " << L.end_margin << " m beyond.\n";
  }
  if (L.floors > 1) {
    s << "  Upper level: a " << L.void_width
      << " m wide void down the middle of each corridor segment, with "
      << "railings; its walk keeps " << L.walkway_offset << " m right of the centre line.\n";
  }
  s << "\nCameras and poses\n"
    << "  trajectories.txt: world-to-device, x_cam = R * x_world + t (kapture / COLMAP).\n"
    << "  Camera frame x right, y down, z forward (OpenCV). PINHOLE, no distortion.\n"
    << "  Pixel centres at integer coordinates (OpenCV): X projects to (fx X/Z + cx, fy Y/Z + "
       "cy).\n"
    << "  mapping/: a backpack rig 'backpack' (rigs.txt: rig-to-camera) at about 1.65 m, cameras "
       "cam_left and\n"
    << "    cam_right at -45 and +45 degrees of yaw, 0.2 m apart, one rig frame every "
    << Format("%.2f", o.spacing) << " to 0.5 m; trajectories.txt\n"
    << "    holds the rig's poses. Timestamps are frame numbers.\n"
    << "  query/: phone photos, sensors phone_landscape and phone_portrait (own intrinsics), pitch "
       "-5..16 deg,\n"
    << "    roll +-10 deg, other exposure / gamma / tint / vignetting / noise, up to 3 people in "
       "the way;\n"
    << "    head-on at shop fronts, at about 30 degrees, or free views. Ground truth in "
       "trajectories.txt.\n"
    << "    query_details.txt gives each query's kind, shop, people and the share of it the "
       "mapping sees.\n"
    << "  query/sensors/records_accelerometer.txt: specific force in the camera frame, m/s^2, "
       "pointing away\n"
    << "    from the ground: -9.81 * R * (0, 1, 0), i.e. about (0, -9.81, 0) upright, tilted by "
       "0.5 to 2\n"
    << "    degrees about a random axis, plus white noise of 0.02 m/s^2. Same timestamp as its "
       "image.\n"
    << "\nDepth\n"
    << "  mapping/depth/ and query/depth/ hold one 16-bit PNG per image, same relative path as the "
       "image\n"
    << "  with .png: z along the optical axis in MILLIMETRES (uint16), 0 where nothing was hit, "
       "65535 for\n"
    << "  65.535 m or more. Query depth includes the people.\n"
    << "\nContents\n"
    << "  mapping images: " << rep.mapping_images << " (" << rep.rig_frames << " rig frames, "
    << o.map_width << "x" << o.map_height << ")\n"
    << "  query images:   " << rep.queries << " (" << rep.head_on << " head-on, " << rep.oblique
    << " oblique, " << rep.free_view << " free; " << rep.occluded << " with people in view)\n"
    << "  stores: " << world.stores.size() << ", quads: " << world.quads.size() << "\n";
  if (rep.hard_frames > 0) {
    s << "\nHard frames (query_hard/, laid out as query/)\n"
      << "  " << rep.hard_frames << " phone frames with little to hold on to, cycling through: "
      << "blur (motion blur 0.7 to 1.7% of\n"
      << "  the longer side along a random direction), dark (gain 0.1 to 0.2, sensor noise 3 to 6 "
         "grey levels),\n"
      << "  wall (a plain hoarding over a shop front), floor (a plain floor covering, camera "
         "pitched down 30 to 60\n"
      << "  degrees) and shutter (a closed roller shutter); in the last three one textureless "
         "surface, absent from\n"
      << "  the mapping run, fills 70 to 80% of the image. query_details.txt gives each frame's "
         "kind and numbers.\n"
      << "  Counts:";
    for (int k = 0; k < kNumHardKinds; ++k)
      s << (k ? ", " : " ") << rep.hard_per_kind[k] << " " << HardKindName(HardKind(k));
    s << "\n";
  }
  if (rep.sequence_frames > 0) {
    const PinholeCamera c = SequenceCamera(o);
    s << "\nSequence (query_seq/, a kapture query split; no depth maps)\n"
      << "  " << rep.sequence_frames << " frames at 30 fps (" << c.width << "x" << c.height
      << ", one sensor 'phone'): a phone carried through the mall along the\n"
      << "  mapping walk's route (on the level the walk used most), walking at 1.0 to 1.4 m/s "
         "(varying smoothly),\n"
      << "  up to 0.4 m to either side of the route (varying slowly), held in hand at 1.4 to 1.5 "
         "m with a step bob.\n"
      << "  Timestamps are MICROSECONDS: frame k at start + k * 33333. Images are "
         "phone/NNNNNN.jpg, NNNNNN = k.\n"
      << "  The phone looks within +-60 deg of yaw from the walking direction, mostly toward the "
         "rig cameras'\n"
      << "  -45 / +45 deg, panning slowly from side to side; pitch -15..+10 deg, roll a few "
         "degrees; hand shake of\n"
      << "  0.2 to 0.6 deg (2 to 8 Hz) and 1 to 3 mm. People walk along or across the corridor "
         "through the view,\n"
      << "  drawn where they are at each frame. About 1% of the frames are dark (gain 0.1 to 0.2, "
         "noise 3 to 6 grey\n"
      << "  levels) and 2% motion-blurred (the angular speed at that frame times a 20 to 33 ms "
         "exposure, at least\n"
      << "  0.7% of the longer side), never in the first 10 frames. With 60 frames or more, one "
         "kidnap: at a frame\n"
      << "  between 55% and 70% of the sequence the camera jumps at least 10 m along the route "
         "(at least 5 m where\n"
      << "  the route is short) and walks on. Frames that would see too little mapped surface "
         "have their yaw turned,\n"
      << "  smoothly over their neighbours, toward the nearer rig camera direction.\n"
      << "  sensors/trajectories.txt: ground truth, world-to-camera as in query/.\n"
      << "  sensors/records_accelerometer.txt: a fused gravity sensor (Android TYPE_GRAVITY, "
         "ARKit gravity):\n"
      << "    -9.81 * R * (0, 1, 0) in the camera frame, m/s^2, tilted by 0.35 to 0.65 deg about "
         "a slowly turning\n"
      << "    horizontal axis, plus 0.01 m/s^2 of noise; no walking acceleration.\n"
      << "  sensors/odometry.txt: what ARCore / ARKit VIO reports, world-to-camera in its OWN "
         "gravity-aligned\n"
      << "    frame (a yaw and a translation from the map frame), integrated from the true "
         "frame-to-frame motion\n"
      << "    with drift: about 1% of the distance in position, 0.05 to 0.15 deg/s of yaw, small "
         "per-frame noise.\n"
      << "    At the kidnap the VIO does not see the jump: it reports the motion of the frame "
         "before. An app passes\n"
      << "    the relative motions T_k * T_{k-1}^-1 of these poses.\n"
      << "  sequence_details.txt: index timestamp kind people mapped_fraction, kind normal, dark, "
         "blur or kidnap\n"
      << "    (the first frame after the jump); people = occluders drawn in it.\n"
      << Format("  This one: %.1f s, %.1f m walked, %d dark, %d blur, ", rep.sequence_duration_s,
                rep.sequence_path_m, rep.sequence_dark, rep.sequence_blur);
    if (rep.sequence_kidnap >= 0)
      s << Format("kidnap at frame %d (%.1f m)", rep.sequence_kidnap, rep.sequence_jump_m);
    else
      s << "no kidnap";
    s << Format(", mapped fraction min %.2f, median %.2f, %d frames turned.\n",
                rep.sequence_min_mapped, rep.sequence_median_mapped, rep.sequence_adjusted);
  }
  return s.str();
}

}  // namespace

Status Generate(const SimOptions& o, SimReport* report) {
  SimReport rep;
  Timer total;
  if (o.out_dir.empty()) return Fail(VLOC_ERROR_INVALID_ARGUMENT, "no output folder given");
  if (o.mapping_images < 1 || o.mapping_images > 10000000) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the number of mapping images must be at least 1");
  }
  if (o.queries < 0)
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the number of queries cannot be negative");
  if (o.hard_frames < 0)
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the number of hard frames cannot be negative");
  if (o.sequence_frames < 0)
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the number of sequence frames cannot be negative");
  if (o.sequence_width < 16 || o.sequence_height < 16 || o.sequence_width > 8192 ||
      o.sequence_height > 8192) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "image sizes must be between 16 and 8192 pixels");
  }
  if (o.floors < 1 || o.floors > 2)
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "floors must be 1 or 2");
  if (o.map_width < 16 || o.map_height < 16 || o.map_width > 8192 || o.map_height > 8192 ||
      o.query_width < 16 || o.query_height < 16 || o.query_width > 8192 || o.query_height > 8192) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "image sizes must be between 16 and 8192 pixels");
  }
  if (o.panoramas && (o.panorama_width < 96 || o.panorama_width > 8192 || o.panorama_width % 6)) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT,
                "the panorama width must be a multiple of 6 between 96 and 8192 pixels (the map "
                "builder cuts 60-degree views of width / 6 pixels)");
  }
  if (!(o.spacing >= 0.1 && o.spacing <= 0.5)) {
    return Fail(VLOC_ERROR_INVALID_ARGUMENT, "the frame spacing must be between 0.1 and 0.5 m");
  }
  Status st = PrepareOutput(o.out_dir);
  if (!st.ok()) return st;

  Timer lap;
  MallLayout layout = ChooseLayout(o.mapping_images, o.floors, o.spacing);
  layout.look_alike = o.look_alike;
  const World world = BuildMall(layout, o.seed);
  const int frames_needed = (o.mapping_images + 1) / 2;
  const std::vector<RigFrame> frames = MappingWalk(world, frames_needed, Mix(o.seed, 0x3A1C));
  rep.world = world.Describe();
  rep.layout = layout;
  rep.quads = world.quads.size();
  rep.stores = world.stores.size();
  rep.rig_frames = int(frames.size());
  for (const auto& p : world.walk_paths) rep.walk_m += PolylineLength(p);
  rep.world_s = lap.LapMs() / 1000.0;

  TextureCache cache(size_t(1) << 30);
  const std::vector<QueryShot> shots = PlanQueries(world, frames, o, &cache);
  for (const QueryShot& q : shots) {
    rep.head_on += q.kind == QueryKind::kHeadOn;
    rep.oblique += q.kind == QueryKind::kOblique;
    rep.free_view += q.kind == QueryKind::kFree;
    rep.occluded += !q.people.empty();
  }
  // After the queries, from streams of their own: query/ does not change.
  const std::vector<HardShot> hard = PlanHardFrames(world, frames, o, &cache);
  std::vector<QueryShot> hard_shots;
  for (const HardShot& h : hard) {
    hard_shots.push_back(h.shot);
    ++rep.hard_per_kind[int(h.kind)];
  }
  rep.hard_frames = int(hard.size());
  rep.plan_s = lap.LapMs() / 1000.0;
  // Last, from its own streams: mapping/, query/ and query_hard/ do not change.
  Sequence seq;
  st = PlanSequence(world, frames, o, &cache, &seq);
  if (!st.ok()) return st;
  rep.sequence_frames = int(seq.frames.size());
  if (!seq.frames.empty()) {
    rep.sequence_dark = seq.dark;
    rep.sequence_blur = seq.blur;
    rep.sequence_adjusted = seq.adjusted;
    rep.sequence_kidnap = seq.kidnap;
    rep.sequence_jump_m = seq.jump_m;
    rep.sequence_path_m = seq.path_m;
    rep.sequence_duration_s = (seq.frames.size() - 1) * kSequenceFrameUs * 1e-6;
    rep.sequence_min_mapped = seq.min_mapped;
    rep.sequence_median_mapped = seq.median_mapped;
  }
  rep.sequence_plan_s = lap.LapMs() / 1000.0;

  const std::string mdir = o.out_dir + "/mapping", qdir = o.out_dir + "/query",
                    hdir = o.out_dir + "/query_hard", sdir = o.out_dir + "/query_seq";
  const PinholeCamera mcam = MappingCamera(o);
  const std::vector<PanoramaStation> stations =
      o.panoramas ? PanoramaStations(world, frames, Mix(o.seed, 0x9A40)) : std::vector<PanoramaStation>();
  // Mapping text files.
  if (o.panoramas) {
    std::string sensors =
        kHeader + std::string("# sensor_id, name, sensor_type, [sensor_params]+\n") +
        Format("tripod, tripod panorama, camera, EQUIRECTANGULAR, %d, %d\n", o.panorama_width,
               o.panorama_width / 2);
    std::string traj =
        kHeader + std::string("# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n");
    std::string records = kHeader + std::string("# timestamp, device_id, image_path\n");
    for (const PanoramaStation& p : stations) {
      std::string text;
      RoundTripPose(p.world_to_panorama, &text);
      traj += std::to_string(p.timestamp) + ", tripod, " + text + "\n";
      records += std::to_string(p.timestamp) + ", tripod, tripod/" + Frame6(p.timestamp) + ".jpg\n";
    }
    for (const auto& [name, text] :
         {std::make_pair("sensors.txt", sensors), std::make_pair("trajectories.txt", traj),
          std::make_pair("records_camera.txt", records)}) {
      st = WriteText(mdir + "/sensors/" + name, text);
      if (!st.ok()) return st;
    }
  } else {
    std::string sensors =
        kHeader + std::string("# sensor_id, name, sensor_type, [sensor_params]+\n");
    for (int c = 0; c < 2; ++c)
      sensors += CameraLine(RigCameraId(c), c == 0 ? "backpack left" : "backpack right", mcam);
    std::string rigs = kHeader + std::string("# rig_id, sensor_id, qw, qx, qy, qz, tx, ty, tz\n");
    for (int c = 0; c < 2; ++c) {
      std::string text;
      RoundTripPose(RigToCamera(c), &text);
      rigs += std::string("backpack, ") + RigCameraId(c) + ", " + text + "\n";
    }
    std::string traj =
        kHeader + std::string("# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n");
    std::string records = kHeader + std::string("# timestamp, device_id, image_path\n");
    int written = 0;
    for (const RigFrame& f : frames) {
      std::string text;
      RoundTripPose(f.world_to_rig, &text);
      traj += std::to_string(f.timestamp) + ", backpack, " + text + "\n";
      for (int c = 0; c < 2 && written < o.mapping_images; ++c, ++written) {
        records += std::to_string(f.timestamp) + ", " + RigCameraId(c) + ", " + RigCameraId(c) +
                   "/" + Frame6(f.timestamp) + ".jpg\n";
      }
    }
    for (const auto& [name, text] :
         {std::make_pair("sensors.txt", sensors), std::make_pair("rigs.txt", rigs),
          std::make_pair("trajectories.txt", traj),
          std::make_pair("records_camera.txt", records)}) {
      st = WriteText(mdir + "/sensors/" + name, text);
      if (!st.ok()) return st;
    }
  }
  // Query text files.
  {
    std::string details =
        "# timestamp, image_path, kind, floor, store, people, mapped_fraction, facade_fraction, "
        "distinctive_fraction, occluded_fraction\n";
    for (const QueryShot& q : shots) {
      details +=
          Format("%lld, %s, %s, %d, %s, %zu, %.3f, %.3f, %.3f, %.3f\n",
                 static_cast<long long>(q.timestamp), ("phone/" + Frame6(q.timestamp) + ".jpg").c_str(),
                 QueryKindName(q.kind), q.floor,
                 q.store >= 0 ? world.stores[size_t(q.store)].name.c_str() : "-", q.people.size(),
                 q.mapped_fraction, q.facade_fraction, q.distinctive_fraction, q.occluded_fraction);
    }
    st = WriteQueryText(qdir, o, shots, details);
    if (!st.ok()) return st;
  }
  if (!hard.empty()) {
    std::string details =
        "# timestamp, image_path, hard_kind, floor, store, blank_fraction, mapped_fraction, "
        "distinctive_fraction, mapped_printed_fraction, motion_blur_px, gain, noise_sigma\n";
    for (const HardShot& h : hard) {
      const QueryShot& q = h.shot;
      details += Format("%lld, %s, %s, %d, %s, %.3f, %.3f, %.3f, %.3f, %.1f, %.3f, %.2f\n",
                        static_cast<long long>(q.timestamp),
                        ("phone/" + Frame6(q.timestamp) + ".jpg").c_str(), HardKindName(h.kind),
                        q.floor, q.store >= 0 ? world.stores[size_t(q.store)].name.c_str() : "-",
                        h.blank_fraction, q.mapped_fraction, q.distinctive_fraction,
                        q.mapped_printed_fraction, q.response.motion_blur_px, q.response.gain, q.response.noise_sigma);
    }
    st = WriteQueryText(hdir, o, hard_shots, details);
    if (!st.ok()) return st;
  }
  if (!seq.frames.empty()) {
    st = WriteSequenceText(sdir, o, seq);
    if (!st.ok()) return st;
  }

  std::mutex err_mu;
  std::string error;
  auto report_error = [&](const std::string& msg) {
    std::lock_guard<std::mutex> lock(err_mu);
    if (error.empty()) error = msg;
  };
  const std::vector<int> jpeg = {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality};
  const Renderer renderer(world, &cache);
  std::mutex time_mu;
  double render_ms = 0;
  auto save = [&](const std::string& image_path, const std::string& depth_path, const cv::Mat& img,
                  const cv::Mat& depth) {
    std::error_code ec;
    fs::create_directories(fs::path(image_path).parent_path(), ec);
    if (!cv::imwrite(image_path, img, jpeg)) report_error(image_path + ": cannot write the image");
    if (!depth_path.empty()) {
      fs::create_directories(fs::path(depth_path).parent_path(), ec);
      if (!cv::imwrite(depth_path, DepthMillimetres(depth)))
        report_error(depth_path + ": cannot write the depth map");
    }
  };

  // Mapping images: the panoramas, one station at a time (each renders six
  // faces), or the rig's images.
  if (o.panoramas) {
    rep.panoramas = rep.mapping_images = int(stations.size());
    Progress progress("panoramas", stations.size(), o.quiet);
    ParallelFor(stations.size(), o.threads, [&](size_t i) {
      const double t0 = ThreadCpuMs();
      const cv::Mat colour = RenderPanorama(renderer, o.panorama_width, stations[i].world_to_panorama);
      const double ms = ThreadCpuMs() - t0;
      ImageResponse resp;
      Rng r(Mix(o.seed, 0x4A9, i));
      resp.gain = r.Uniform(0.95, 1.05);
      resp.blur_sigma = 0.6;
      resp.noise_sigma = 1.0;
      resp.seed = Mix(o.seed, 0x1A6E, i);
      save(mdir + "/sensors/records_data/tripod/" + Frame6(stations[i].timestamp) + ".jpg",
           std::string(), Develop(colour, resp), cv::Mat());
      {
        std::lock_guard<std::mutex> lock(time_mu);
        render_ms += ms;
      }
      progress.Advance();
    });
    progress.Finish();
    rep.render_ms_mapping = stations.empty() ? 0 : render_ms / stations.size();
  } else {
    const Pose rig[2] = {RigToCamera(0), RigToCamera(1)};
    std::vector<std::pair<size_t, int>> jobs;
    for (size_t f = 0; f < frames.size(); ++f)
      for (int c = 0; c < 2 && int(jobs.size()) < o.mapping_images; ++c) jobs.emplace_back(f, c);
    rep.mapping_images = int(jobs.size());
    Progress progress("mapping images", jobs.size(), o.quiet);
    ParallelFor(jobs.size(), o.threads, [&](size_t i) {
      const auto [f, c] = jobs[i];
      const RigFrame& fr = frames[f];
      RenderResult rr;
      const double t0 = ThreadCpuMs();
      renderer.Render(mcam, rig[c] * fr.world_to_rig, {}, RenderOptions(), &rr);
      const double ms = ThreadCpuMs() - t0;
      ImageResponse resp;
      Rng r(Mix(o.seed, 0x4A9, i));
      resp.gain = r.Uniform(0.95, 1.05) * (c == 0 ? 1.0 : 0.98);
      resp.tint = c == 0 ? cv::Vec3d(1.0, 1.0, 1.0) : cv::Vec3d(1.02, 1.0, 0.98);
      resp.vignette = 0.12;
      resp.blur_sigma = 0.6;
      resp.noise_sigma = 1.0;
      resp.seed = Mix(o.seed, 0x1A6E, i);
      const cv::Mat img = Develop(rr.colour, resp);
      const std::string rel = std::string(RigCameraId(c)) + "/" + Frame6(fr.timestamp);
      save(mdir + "/sensors/records_data/" + rel + ".jpg",
           o.depth ? mdir + "/depth/" + rel + ".png" : std::string(), img, rr.depth);
      {
        std::lock_guard<std::mutex> lock(time_mu);
        render_ms += ms;
      }
      progress.Advance();
    });
    progress.Finish();
    rep.render_ms_mapping = jobs.empty() ? 0 : render_ms / jobs.size();
  }
  rep.mapping_s = lap.LapMs() / 1000.0;
  if (!error.empty()) return Fail(VLOC_ERROR_IO, error);

  // Queries, the hard frames (whose blank surfaces are their "people"), then
  // the sequence (frame numbers for names, no depth).
  auto render_split = [&](const std::string& dir, const std::vector<QueryShot>& split,
                          const char* label, bool by_index, bool depth) {
    render_ms = 0;
    Progress progress(label, split.size(), o.quiet);
    ParallelFor(split.size(), o.threads, [&](size_t i) {
      const QueryShot& q = split[i];
      RenderResult rr;
      const double t0 = ThreadCpuMs();
      renderer.Render(q.camera, q.pose, q.people, RenderOptions(), &rr);
      const double ms = ThreadCpuMs() - t0;
      const cv::Mat img = Develop(rr.colour, q.response);
      const std::string rel = "phone/" + Frame6(by_index ? int64_t(i) : q.timestamp);
      save(dir + "/sensors/records_data/" + rel + ".jpg",
           depth ? dir + "/depth/" + rel + ".png" : std::string(), img, rr.depth);
      {
        std::lock_guard<std::mutex> lock(time_mu);
        render_ms += ms;
      }
      progress.Advance();
    });
    progress.Finish();
    return split.empty() ? 0.0 : render_ms / split.size();
  };
  rep.render_ms_query = render_split(qdir, shots, "query images", false, o.depth);
  rep.queries = int(shots.size());
  if (!hard_shots.empty()) render_split(hdir, hard_shots, "hard frames", false, o.depth);
  rep.query_s = lap.LapMs() / 1000.0;
  if (!error.empty()) return Fail(VLOC_ERROR_IO, error);
  if (!seq.frames.empty()) {
    std::vector<QueryShot> seq_shots;
    for (const SequenceFrame& f : seq.frames) seq_shots.push_back(f.shot);
    rep.render_ms_sequence = render_split(sdir, seq_shots, "sequence frames", true, false);
    rep.sequence_s = lap.LapMs() / 1000.0;
    if (!error.empty()) return Fail(VLOC_ERROR_IO, error);
  }
  rep.textures = cache.generated();
  st = WriteText(o.out_dir + "/README.txt", Readme(o, world, rep));
  if (!st.ok()) return st;
  rep.total_s = total.ElapsedMs() / 1000.0;
  if (report) *report = rep;
  return Status::Ok();
}

}  // namespace sim
}  // namespace vloc
