// bench_sift: OpenCV's SIFT against vloc's, side by side, in one process on one
// thread: time, keypoints and, where the images have ground-truth poses, quality.
//
//   bench_sift --images DIR [--sizes 512,640,800,1024] [--features 1500] [--repeats 3]
//              [--max-images N] [--reference-cache FILE] [--json]
//
// DIR is a kapture dataset (its mapping/ and query/ splits, or one split) or a
// plain folder of images (then only time and keypoints). Both extractors run on
// the same working image (the image resized so its longer side is the size, as
// the localizer does; the resize is timed apart), alternating which goes first,
// after one untimed warm-up each. Speed ratio = opencv / vloc, three ways: of
// the median wall times (the figure of record), the median over back-to-back
// pairs, and of the median thread CPU times (what a loaded, shared machine does
// not inflate). With identical extractors all three read about 1.00x; the spread
// around that is the noise floor of the run. "page faults" is the median of the
// minor page faults per call: allocation churn that the kernel charges as time
// (glibc hands large freed blocks back; MALLOC_TRIM_THRESHOLD_=2147483647 and
// MALLOC_MMAP_THRESHOLD_=33554432 in the environment keep them, to separate
// compute from that cost).
//
// Quality, at each working size, over pairs of posed images A, B:
//   - repeatability: of A's keypoints whose position in B the ground truth
//     gives (below), the share with one of B's keypoints within --px working
//     pixels of it;
//   - matching score: of the same keypoints, the share whose ratio-test nearest
//     neighbour in B (RootSIFT, --ratio) lies within --px of that position;
//   - epipolar matching score: of all A's keypoints, the share whose ratio-test
//     match is within --px of the ground-truth epipolar line in both images (a
//     looser check that needs no depth; wrong matches along the line pass).
// Each is summed over both directions of every pair before dividing.
//
// Ground-truth transfer. The shared datasets have poses but no depth maps, so
// the depth comes from triangulation with the ground-truth poses: a reference
// reconstruction built once by vloc's map builder (mapping/map_builder.h: ratio
// test, epipolar filter with the exact F, multi-view triangulation, 1 px
// reprojection check, 2 deg triangulation angle) from OpenCV's SIFT at
// --reference-size with --reference-features, over every posed image. It is
// the same for both extractors under test, and --reference-cache keeps it
// between runs. A keypoint of A at pixel p gets a depth from the plane through
// its nearest reference points in A (inverse depth is affine in the pixel on a
// plane: 1/z = a u + b v + c, fitted by least squares to the 8 nearest within 4%
// of the image's longer side, dropping the worst while any of them transfers to
// B more than half of --px off; the neighbours must span two dimensions and
// surround p, within 2.5 standard deviations); no fit, no depth, and the
// keypoint is not counted. The point so lifted is projected into B; it counts only if it lands
// inside B and B's own plane fit there agrees with its depth to 5% (else it is
// occluded or unknown in B). The share of keypoints that could be checked is
// printed as "checked". This holds for any scene that is piecewise smooth at the
// scale of the reference's point spacing; a homography holds for planar scenes
// only.
//
// Pairs: for each image, up to --pairs partners among those sharing at least 50
// reference points, at evenly spaced ranks of the shared count, so that easy
// (short-baseline) and hard (wide-baseline) pairs both count.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <sys/resource.h>
#include <time.h>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/timer.h"
#include "features/descriptor_codec.h"
#include "features/sift.h"
#include "features/vloc_sift.h"
#include "map/map_format.h"
#include "mapping/api_glue.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "mapping/map_builder.h"
#include "thread_usage.h"
#include "tool_main.h"

namespace vloc {
namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Args {
  std::string images;
  std::vector<unsigned> sizes{512, 640, 800, 1024};
  unsigned features = 1500, repeats = 3, max_images = 0, pairs = 3;
  unsigned reference_size = 1600, reference_features = 6000, threads = 2;
  double px = 1.5, ratio = 0.8;
  std::string reference_cache;
  bool json = false;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

std::string Basename(const std::string& p) {
  std::string s = p;
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  const size_t k = s.find_last_of('/');
  return k == std::string::npos ? s : s.substr(k + 1);
}

bool HasSensors(const std::string& dir) { return IsRegularFile(dir + "/sensors/records_camera.txt"); }

// Every image of a kapture dataset (both splits when DIR holds them), or the
// image files of a plain folder (no camera, no pose).
Status ListImages(const std::string& dir, ImageDataset* out, bool* kapture) {
  *kapture = false;
  std::vector<std::string> splits;
  if (HasSensors(dir)) splits.push_back(dir);
  for (const char* s : {"mapping", "query"}) {
    if (HasSensors(dir + "/" + s)) splits.push_back(dir + "/" + s);
  }
  if (!splits.empty()) {
    *kapture = true;
    for (const std::string& s : splits) {
      ImageDataset ds;
      Status st = ReadKapture(s, /*require_poses=*/false, &ds);
      if (!st.ok()) return st;
      out->images.insert(out->images.end(), ds.images.begin(), ds.images.end());
    }
    return Status::Ok();
  }
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return {StatusCode::kIo, "cannot open folder '" + dir + "'"};
  std::vector<std::string> names;
  while (dirent* e = readdir(d)) {
    std::string n = e->d_name, lower = n;
    for (char& c : lower) c = char(std::tolower(c));
    for (const char* ext : {".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"}) {
      const size_t k = std::strlen(ext);
      if (lower.size() > k && lower.compare(lower.size() - k, k, ext) == 0) names.push_back(n);
    }
  }
  closedir(d);
  std::sort(names.begin(), names.end());
  for (const std::string& n : names) {
    PosedImage im;
    im.name = n;
    im.path = dir + "/" + n;
    out->images.push_back(im);
  }
  if (out->images.empty()) return {StatusCode::kInvalidArgument, "no images in '" + dir + "'"};
  return Status::Ok();
}

// One image's keypoints from one extractor, in the geometry frame: pixels of the
// ORIGINAL image with the distortion removed (the pinhole of im.camera).
struct Keypoints {
  std::vector<Eigen::Vector2d> px;
  RowMatrixXf root_sift;  // n x 128, unit rows
};

Keypoints ToGeometryFrame(const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc, double scale,
                          const CameraIntrinsics& camera) {
  Keypoints k;
  k.px.reserve(kps.size());
  k.root_sift.resize(Eigen::Index(kps.size()), kSiftDim);
  for (size_t i = 0; i < kps.size(); ++i) {
    const cv::Point2f p = WorkingToOriginal(kps[i].pt, scale);
    Eigen::Vector2d q(p.x, p.y);
    if (!camera.params.empty() && camera.HasDistortion()) q = camera.Undistort(q);
    k.px.push_back(q);
    const float* d = desc.ptr<float>(int(i));
    float* r = k.root_sift.row(Eigen::Index(i)).data();
    std::copy(d, d + kSiftDim, r);
    RootSift(r, kSiftDim);
  }
  return k;
}

// Points in a uniform grid, for radius queries.
class PointGrid {
 public:
  void Build(const std::vector<Eigen::Vector2d>* pts, double cell) {
    pts_ = pts;
    cell_ = cell;
    cells_.clear();
    for (uint32_t i = 0; i < pts->size(); ++i) cells_[Key((*pts)[i])].push_back(i);
  }
  // Indices of the up to `k` nearest points within `radius`, nearest first.
  void Nearest(const Eigen::Vector2d& p, double radius, size_t k, std::vector<uint32_t>* out) const {
    std::vector<std::pair<double, uint32_t>> c;
    const int r = int(std::ceil(radius / cell_));
    const auto [cx, cy] = Cell(p);
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        auto it = cells_.find(Pack(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (uint32_t i : it->second) {
          const double d2 = ((*pts_)[i] - p).squaredNorm();
          if (d2 <= radius * radius) c.emplace_back(d2, i);
        }
      }
    }
    const size_t n = std::min(k, c.size());
    std::partial_sort(c.begin(), c.begin() + long(n), c.end());
    out->clear();
    for (size_t i = 0; i < n; ++i) out->push_back(c[i].second);
  }
  bool AnyWithin(const Eigen::Vector2d& p, double radius) const {
    std::vector<uint32_t> n;
    Nearest(p, radius, 1, &n);
    return !n.empty();
  }

 private:
  std::pair<int, int> Cell(const Eigen::Vector2d& p) const {
    return {int(std::floor(p.x() / cell_)), int(std::floor(p.y() / cell_))};
  }
  static int64_t Pack(int x, int y) { return (int64_t(x) << 32) ^ int64_t(uint32_t(y)); }
  int64_t Key(const Eigen::Vector2d& p) const {
    const auto [x, y] = Cell(p);
    return Pack(x, y);
  }
  const std::vector<Eigen::Vector2d>* pts_ = nullptr;
  double cell_ = 1;
  std::map<int64_t, std::vector<uint32_t>> cells_;
};

// The ground truth one posed image carries: its reference points (world, and
// projected with the ground-truth pose into its undistorted pixels).
struct GeoImage {
  Pose pose;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double width = 0, height = 0;
  std::vector<Eigen::Vector3d> ref_world;
  std::vector<Eigen::Vector2d> ref_px;
  std::vector<double> ref_inv_depth;
  std::vector<uint32_t> ref_id;
  PointGrid grid;

  Eigen::Vector2d Project(const Eigen::Vector3d& X, double* z) const {
    const Eigen::Vector3d c = pose.Transform(X);
    *z = c.z();
    return {fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy};
  }
  Eigen::Vector3d Lift(const Eigen::Vector2d& p, double inv_depth) const {
    const Eigen::Vector3d c((p.x() - cx) / fx / inv_depth, (p.y() - cy) / fy / inv_depth, 1.0 / inv_depth);
    return pose.R.transpose() * (c - pose.t);
  }
  double Radius() const { return 0.04 * std::max(width, height); }
};

// Inverse depth at `p` from the plane through the nearest reference points of
// `g`: fits 1/z = a u + b v + c; `residual(i, coeffs)` says how far off
// reference point i (an index into g.ref_*) is under a fit, in the caller's
// unit; the worst is dropped while any exceeds `tol`. False when no fit holds.
template <typename Residual>
bool PlaneInverseDepth(const GeoImage& g, const Eigen::Vector2d& p, double tol, Residual residual,
                       double* inv_depth) {
  std::vector<uint32_t> nb;
  g.grid.Nearest(p, g.Radius(), 8, &nb);
  while (nb.size() >= 5) {
    // Interpolation only: the neighbours must span two dimensions (collinear
    // ones leave the plane's tilt free) and p must lie among them.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (uint32_t i : nb) mean += g.ref_px[i] / double(nb.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (uint32_t i : nb) cov += (g.ref_px[i] - mean) * (g.ref_px[i] - mean).transpose() / double(nb.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d ev = eig.eigenvalues();  // ascending
    if (!(ev(0) > 0.15 * 0.15 * ev(1))) return false;
    if ((p - mean).dot(cov.inverse() * (p - mean)) > 2.5 * 2.5) return false;
    Eigen::MatrixXd A(nb.size(), 3);
    Eigen::VectorXd b(nb.size());
    for (size_t i = 0; i < nb.size(); ++i) {
      A.row(Eigen::Index(i)) << g.ref_px[nb[i]].x(), g.ref_px[nb[i]].y(), 1.0;
      b(Eigen::Index(i)) = g.ref_inv_depth[nb[i]];
    }
    const Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
    size_t worst = 0;
    double worst_r = -1;
    for (size_t i = 0; i < nb.size(); ++i) {
      const double r = residual(nb[i], c);
      if (r > worst_r) {
        worst_r = r;
        worst = i;
      }
    }
    if (worst_r <= tol) {
      *inv_depth = c.x() * p.x() + c.y() * p.y() + c.z();
      return *inv_depth > 0;
    }
    nb.erase(nb.begin() + long(worst));
  }
  return false;
}

// Where the ground truth puts keypoint `p` of A in B (undistorted pixels of B);
// false if A's plane fit fails, it leaves B, or B sees something else there.
bool TransferPoint(const GeoImage& A, const GeoImage& B, const Eigen::Vector2d& p, double tol_b,
                   Eigen::Vector2d* in_b) {
  double w = 0;
  auto residual_in_b = [&](uint32_t i, const Eigen::Vector3d& c) {
    const Eigen::Vector2d& u = A.ref_px[i];
    const double wi = c.x() * u.x() + c.y() * u.y() + c.z();
    if (!(wi > 0)) return 1e9;
    double z1, z2;
    const Eigen::Vector2d a = B.Project(A.Lift(u, wi), &z1), b = B.Project(A.ref_world[i], &z2);
    return z1 > 0 && z2 > 0 ? (a - b).norm() : 1e9;
  };
  if (!PlaneInverseDepth(A, p, tol_b, residual_in_b, &w)) return false;
  double zb;
  const Eigen::Vector2d q = B.Project(A.Lift(p, w), &zb);
  if (!(zb > 0) || q.x() < 0 || q.y() < 0 || q.x() > B.width - 1 || q.y() > B.height - 1) return false;
  // B's own surface at q must be where the point is (else occluded, or unknown).
  double wb = 0;
  auto relative = [&](uint32_t i, const Eigen::Vector3d& c) {
    const Eigen::Vector2d& u = B.ref_px[i];
    return std::fabs((c.x() * u.x() + c.y() * u.y() + c.z()) / B.ref_inv_depth[i] - 1.0);
  };
  if (!PlaneInverseDepth(B, q, 0.02, relative, &wb)) return false;
  if (std::fabs(wb * zb - 1.0) > 0.05) return false;
  *in_b = q;
  return true;
}

Eigen::Matrix3d Fundamental(const GeoImage& a, const GeoImage& b) {
  auto K = [](const GeoImage& g) {
    Eigen::Matrix3d k;
    k << g.fx, 0, g.cx, 0, g.fy, g.cy, 0, 0, 1;
    return k;
  };
  const Eigen::Matrix3d R = b.pose.R * a.pose.R.transpose();
  const Eigen::Vector3d t = b.pose.t - R * a.pose.t;
  Eigen::Matrix3d S;
  S << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return K(b).inverse().transpose() * S * R * K(a).inverse();
}

// Distance of x to the line l (homogeneous), pixels.
double LineDistance(const Eigen::Vector3d& l, const Eigen::Vector2d& x) {
  return std::fabs(l.x() * x.x() + l.y() * x.y() + l.z()) / std::max(1e-12, std::hypot(l.x(), l.y()));
}

struct Counts {
  uint64_t keypoints = 0, checked = 0, repeated = 0, correct = 0, epipolar_correct = 0;
  void Add(const Counts& o) {
    keypoints += o.keypoints;
    checked += o.checked;
    repeated += o.repeated;
    correct += o.correct;
    epipolar_correct += o.epipolar_correct;
  }
  double Rep() const { return checked ? double(repeated) / double(checked) : 0; }
  double Ms() const { return checked ? double(correct) / double(checked) : 0; }
  double MsEpi() const { return keypoints ? double(epipolar_correct) / double(keypoints) : 0; }
  double Checked() const { return keypoints ? double(checked) / double(keypoints) : 0; }
};

// One direction A -> B of one pair; thresholds in B's (and A's) working pixels.
Counts ScoreDirected(const GeoImage& A, const GeoImage& B, const Keypoints& ka, const Keypoints& kb,
                     double scale_a, double scale_b, const Args& args) {
  Counts c;
  c.keypoints = ka.px.size();
  if (ka.px.empty() || kb.px.size() < 2) return c;
  const double thr_b = args.px / scale_b, thr_a = args.px / scale_a;
  // Ratio-test nearest neighbours A -> B (unit rows: d^2 = 2 - 2 dot).
  const Eigen::MatrixXf sim = ka.root_sift * kb.root_sift.transpose();
  const float r2 = float(args.ratio * args.ratio);
  std::vector<int> match(ka.px.size(), -1);
  for (Eigen::Index i = 0; i < sim.rows(); ++i) {
    float s1 = -2, s2 = -2;
    Eigen::Index best = 0;
    for (Eigen::Index j = 0; j < sim.cols(); ++j) {
      const float s = sim(i, j);
      if (s > s1) {
        s2 = s1;
        s1 = s;
        best = j;
      } else if (s > s2) {
        s2 = s;
      }
    }
    if (std::max(0.f, 2 - 2 * s1) < r2 * std::max(0.f, 2 - 2 * s2)) match[size_t(i)] = int(best);
  }
  const Eigen::Matrix3d F = Fundamental(A, B);
  PointGrid kb_grid;
  kb_grid.Build(&kb.px, std::max(4.0, 2 * thr_b));
  for (size_t i = 0; i < ka.px.size(); ++i) {
    if (match[i] >= 0) {
      const Eigen::Vector2d& xa = ka.px[i];
      const Eigen::Vector2d& xb = kb.px[size_t(match[i])];
      const double db = LineDistance(F * xa.homogeneous(), xb);
      const double da = LineDistance(F.transpose() * xb.homogeneous(), xa);
      c.epipolar_correct += db <= thr_b && da <= thr_a;
    }
    Eigen::Vector2d q;
    if (!TransferPoint(A, B, ka.px[i], 0.5 * thr_b, &q)) continue;
    ++c.checked;
    c.repeated += kb_grid.AnyWithin(q, thr_b);
    c.correct += match[i] >= 0 && (kb.px[size_t(match[i])] - q).norm() <= thr_b;
  }
  return c;
}

// The ground-truth reconstruction: world points, and which of them each posed
// image sees (in the order of the posed images).
struct Reference {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<uint32_t>> seen;
};

Status BuildReference(const ImageDataset& posed, const Args& args, Reference* out) {
  MapBuildOptions mo;
  mo.max_image_size = args.reference_size;
  mo.max_features = args.reference_features;
  mo.sift_impl = SiftImpl::kOpenCv;  // fixed, whatever is under test
  mo.threads = args.threads;
  mo.quiet = true;
  mo.pair_neighbours = 6;
  mo.max_reprojection_px = 1.0;
  mo.min_triangulation_angle_deg = 2.0;
  mo.index.num_trees = 1;
  MapData ref;
  MapBuildReport rep;
  Status st;
  try {
    st = BuildMap(posed, mo, &ref, &rep);
  } catch (const Error& e) {
    st = {e.code(), e.what()};
  }
  if (!st.ok()) return st;
  if (!args.json) {
    std::fprintf(stderr, "reference: features %.1f s, matching %.1f s, triangulation %.1f s\n",
                 rep.extract_s, rep.match_s, rep.triangulate_s);
  }
  out->points.clear();
  for (const Eigen::Vector3f& p : ref.points) out->points.push_back(p.cast<double>());
  out->seen.assign(ref.images.size(), {});
  for (size_t r = 0; r < ref.images.size(); ++r) {
    for (const DbKeypoint& k : ref.images[r].keypoints) {
      if (k.point_id != kNoPoint) out->seen[r].push_back(k.point_id);
    }
  }
  return Status::Ok();
}

// The reference as text: the key line, the image names, the points, then per
// image the ids it sees. Loaded only when key and names are the same.
Status SaveReference(const std::string& path, const std::string& key,
                     const std::vector<std::string>& names, const Reference& ref) {
  std::ofstream f(path + ".tmp");
  f << key << "\n" << names.size() << "\n";
  for (const std::string& n : names) f << n << "\n";
  f << ref.points.size() << "\n";
  f.precision(17);
  for (const Eigen::Vector3d& p : ref.points) f << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (const auto& s : ref.seen) {
    f << s.size();
    for (uint32_t id : s) f << " " << id;
    f << "\n";
  }
  f.close();
  if (!f || std::rename((path + ".tmp").c_str(), path.c_str()) != 0) {
    return {StatusCode::kIo, "cannot write " + path};
  }
  return Status::Ok();
}

bool LoadReference(const std::string& path, const std::string& key,
                   const std::vector<std::string>& names, Reference* ref) {
  std::ifstream f(path);
  std::string line;
  if (!std::getline(f, line) || line != key) return false;
  size_t n = 0;
  if (!(f >> n) || n != names.size()) return false;
  std::getline(f, line);
  for (const std::string& name : names) {
    if (!std::getline(f, line) || line != name) return false;
  }
  size_t np = 0;
  if (!(f >> np)) return false;
  ref->points.resize(np);
  for (Eigen::Vector3d& p : ref->points) {
    if (!(f >> p.x() >> p.y() >> p.z())) return false;
  }
  ref->seen.assign(names.size(), {});
  for (auto& s : ref->seen) {
    size_t k = 0;
    if (!(f >> k)) return false;
    s.resize(k);
    for (uint32_t& id : s) {
      if (!(f >> id) || id >= np) return false;
    }
  }
  return true;
}

using bench::ThreadCpuMs;
using bench::ThreadMinorFaults;

struct ImageRun {
  std::vector<double> opencv_ms, vloc_ms, opencv_cpu_ms, vloc_cpu_ms, opencv_faults, vloc_faults;
  std::vector<double> paired_ratio;  // opencv / vloc, per repeat, run back to back
  double resize_ms = 0, scale = 1;
  Keypoints opencv, vloc;
  bool deterministic = true;
};

int Run(const Args& args) {
  ImageDataset ds;
  bool kapture = false;
  Status st = ListImages(args.images, &ds, &kapture);
  if (!st.ok()) return tools::Fail(st.message);
  if (args.max_images > 0 && ds.images.size() > args.max_images) {
    // Evenly spaced, so both splits and the whole trajectory are represented.
    std::vector<PosedImage> keep;
    for (unsigned k = 0; k < args.max_images; ++k) {
      keep.push_back(ds.images[size_t(double(k) * double(ds.images.size()) / args.max_images)]);
    }
    ds.images = keep;
  }
  const size_t N = ds.images.size();
  std::vector<cv::Mat> gray(N);
  for (size_t i = 0; i < N; ++i) {
    gray[i] = vloc::ReadImagePixels(ds.images[i].path, /*gray=*/true);
    if (gray[i].empty()) return tools::Fail("cannot read image '" + ds.images[i].path + "'");
  }

  // Ground truth: the reference reconstruction over the posed images.
  std::vector<size_t> posed;
  for (size_t i = 0; i < N; ++i) {
    if (kapture && ds.images[i].has_pose) posed.push_back(i);
  }
  std::vector<GeoImage> geo(N);
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  double reference_s = 0;
  size_t reference_points = 0;
  std::string reference_note;
  if (posed.size() >= 2) {
    Timer t;
    Reference ref;
    std::vector<std::string> names;
    for (size_t i : posed) names.push_back(ds.images[i].name);
    const std::string key = "vloc-bench-sift-reference 1 size " + std::to_string(args.reference_size) +
                            " features " + std::to_string(args.reference_features);
    bool cached = !args.reference_cache.empty() && LoadReference(args.reference_cache, key, names, &ref);
    if (!cached) {
      ImageDataset ref_ds;
      for (size_t i : posed) ref_ds.images.push_back(ds.images[i]);
      st = BuildReference(ref_ds, args, &ref);
      if (!st.ok()) return tools::Fail("reference reconstruction: " + st.message);
      if (!args.reference_cache.empty()) {
        st = SaveReference(args.reference_cache, key, names, ref);
        if (!st.ok()) return tools::Fail(st.message);
      }
    }
    reference_points = ref.points.size();
    reference_note = cached ? "cached in " + args.reference_cache : "";
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> shared;
    std::vector<std::vector<uint32_t>> seen_by(ref.points.size());
    for (size_t r = 0; r < posed.size(); ++r) {
      const PosedImage& im = ds.images[posed[r]];
      GeoImage& g = geo[posed[r]];
      g.pose = im.pose;
      g.fx = im.camera.fx();
      g.fy = im.camera.fy();
      g.cx = im.camera.cx();
      g.cy = im.camera.cy();
      g.width = im.camera.width;
      g.height = im.camera.height;
      for (uint32_t id : ref.seen[r]) {
        const Eigen::Vector3d& X = ref.points[id];
        double z;
        const Eigen::Vector2d p = g.Project(X, &z);
        if (!(z > 0)) continue;
        g.ref_world.push_back(X);
        g.ref_px.push_back(p);
        g.ref_inv_depth.push_back(1.0 / z);
        g.ref_id.push_back(id);
        seen_by[id].push_back(uint32_t(posed[r]));
      }
      g.grid.Build(&g.ref_px, g.Radius());
    }
    for (const auto& s : seen_by) {
      for (size_t a = 0; a < s.size(); ++a) {
        for (size_t b = a + 1; b < s.size(); ++b) ++shared[{std::min(s[a], s[b]), std::max(s[a], s[b])}];
      }
    }
    std::set<std::pair<uint32_t, uint32_t>> chosen;
    for (size_t i : posed) {
      std::vector<std::pair<uint32_t, uint32_t>> cand;  // (shared, partner)
      for (const auto& [p, n] : shared) {
        if (n < 50) continue;
        if (p.first == i) cand.emplace_back(n, p.second);
        if (p.second == i) cand.emplace_back(n, p.first);
      }
      std::sort(cand.rbegin(), cand.rend());
      const size_t k = std::min<size_t>(args.pairs, cand.size());
      for (size_t r = 0; r < k; ++r) {
        const size_t rank = k == 1 ? 0 : r * (cand.size() - 1) / (k - 1);
        const uint32_t j = cand[rank].second;
        chosen.insert({std::min(uint32_t(i), j), std::max(uint32_t(i), j)});
      }
    }
    pairs.assign(chosen.begin(), chosen.end());
    reference_s = t.ElapsedMs() / 1000.0;
  }

  // Timing: one thread, both extractors on the same working image.
  cv::setNumThreads(1);
  const bool quality = !pairs.empty();
  const std::string dataset = Basename(args.images);
  if (!args.json) {
    std::printf("bench_sift %s: %zu images (%s), %u features, %u repeats, one thread; speed "
                "ratio = opencv / vloc: of the median wall times, the median of back-to-back pairs, "
                "of the median thread CPU times\n",
                dataset.c_str(), N, kapture ? "kapture" : "plain folder", args.features, args.repeats);
    if (quality) {
      std::printf("ground truth: %zu reference points (OpenCV SIFT %u px, %u features, GT poses; "
                  "%.1f s%s%s), %zu pairs; repeatability and matching score within %.1f working px\n",
                  reference_points, args.reference_size, args.reference_features, reference_s,
                  reference_note.empty() ? "" : ", ", reference_note.c_str(), pairs.size(), args.px);
    } else {
      std::printf("no ground-truth poses: time and keypoints only\n");
    }
    std::printf("\n%5s %7s | %-15s %-15s | %-20s | %-13s | %-11s | %-13s %-13s %-13s %-11s\n",
                "size", "resize", "opencv ms", "vloc ms", "speed ratio", "page faults",
                "keypoints", "repeatability", "match score", "epipolar MS", "checked");
    std::printf("%5s %7s | %-15s %-15s | %-20s | %-13s | %-11s | %-13s %-13s %-13s %-11s\n", "",
                "ms", " median     p90", " median     p90", "median paired   cpu", "opencv   vloc",
                "opencv vloc", "opencv  vloc", "opencv  vloc", "opencv  vloc", "opencv vloc");
  }
  // vloc's buffers persist between calls, as in the localizer (one per thread).
  SiftScratchPtr scratch = MakeSiftScratch();
  for (unsigned size : args.sizes) {
    std::vector<ImageRun> runs(N);
    for (size_t i = 0; i < N; ++i) {
      ImageRun& run = runs[i];
      cv::Mat working;
      Timer rt;
      run.scale = ResizeToWorking(gray[i], size, &working);
      run.resize_ms = rt.ElapsedMs();
      SiftOptions o;
      o.max_image_size = 0;
      o.max_features = args.features;
      o.scratch = scratch.get();  // OpenCV's path ignores it
      std::vector<cv::KeyPoint> kp[2];
      cv::Mat desc[2];
      const SiftImpl impls[2] = {SiftImpl::kOpenCv, SiftImpl::kVloc};
      if (i == 0) {  // warm-up: first-call costs (allocation, page faults) excluded
        for (SiftImpl m : impls) {
          o.impl = m;
          DetectAndDescribe(working, o, &kp[0], &desc[0]);
        }
      }
      size_t first_count[2] = {0, 0};
      for (unsigned r = 0; r < args.repeats; ++r) {
        double wall[2] = {0, 0};
        for (int k = 0; k < 2; ++k) {
          const int m = (r + i + k) % 2;  // alternate which goes first
          o.impl = impls[m];
          std::vector<cv::KeyPoint> kps;
          cv::Mat d;
          const double f0 = ThreadMinorFaults(), c0 = ThreadCpuMs();
          Timer t;
          DetectAndDescribe(working, o, &kps, &d);
          wall[m] = t.ElapsedMs();
          (m == 0 ? run.opencv_faults : run.vloc_faults).push_back(ThreadMinorFaults() - f0);
          (m == 0 ? run.opencv_ms : run.vloc_ms).push_back(wall[m]);
          (m == 0 ? run.opencv_cpu_ms : run.vloc_cpu_ms).push_back(ThreadCpuMs() - c0);
          if (r == 0) {
            kp[m] = std::move(kps);
            desc[m] = d;
            first_count[m] = kp[m].size();
          } else if (kps.size() != first_count[m]) {
            run.deterministic = false;
          }
        }
        run.paired_ratio.push_back(wall[0] / std::max(1e-9, wall[1]));
      }
      run.opencv = ToGeometryFrame(kp[0], desc[0], run.scale, ds.images[i].camera);
      run.vloc = ToGeometryFrame(kp[1], desc[1], run.scale, ds.images[i].camera);
    }
    std::vector<double> t_ocv, t_vloc, t_resize, c_ocv, c_vloc, paired, f_ocv, f_vloc;
    double n_ocv = 0, n_vloc = 0;
    bool deterministic = true;
    for (const ImageRun& r : runs) {
      t_ocv.insert(t_ocv.end(), r.opencv_ms.begin(), r.opencv_ms.end());
      t_vloc.insert(t_vloc.end(), r.vloc_ms.begin(), r.vloc_ms.end());
      c_ocv.insert(c_ocv.end(), r.opencv_cpu_ms.begin(), r.opencv_cpu_ms.end());
      c_vloc.insert(c_vloc.end(), r.vloc_cpu_ms.begin(), r.vloc_cpu_ms.end());
      paired.insert(paired.end(), r.paired_ratio.begin(), r.paired_ratio.end());
      f_ocv.insert(f_ocv.end(), r.opencv_faults.begin(), r.opencv_faults.end());
      f_vloc.insert(f_vloc.end(), r.vloc_faults.begin(), r.vloc_faults.end());
      t_resize.push_back(r.resize_ms);
      n_ocv += double(r.opencv.px.size()) / double(N);
      n_vloc += double(r.vloc.px.size()) / double(N);
      deterministic = deterministic && r.deterministic;
    }
    Counts q_ocv, q_vloc;
    for (const auto& [a, b] : pairs) {
      for (int dir = 0; dir < 2; ++dir) {
        const uint32_t x = dir ? b : a, y = dir ? a : b;
        q_ocv.Add(ScoreDirected(geo[x], geo[y], runs[x].opencv, runs[y].opencv, runs[x].scale,
                                runs[y].scale, args));
        q_vloc.Add(ScoreDirected(geo[x], geo[y], runs[x].vloc, runs[y].vloc, runs[x].scale,
                                 runs[y].scale, args));
      }
    }
    const double m_ocv = Quantile(t_ocv, 0.5), m_vloc = Quantile(t_vloc, 0.5);
    const double cm_ocv = Quantile(c_ocv, 0.5), cm_vloc = Quantile(c_vloc, 0.5);
    const double ratio = m_vloc > 0 ? m_ocv / m_vloc : 0.0;
    const double cpu_ratio = cm_vloc > 0 ? cm_ocv / cm_vloc : 0.0;
    const double paired_ratio = Quantile(paired, 0.5);
    if (args.json) {
      nlohmann::json j{{"dataset", dataset},
                       {"size", size},
                       {"images", N},
                       {"features", args.features},
                       {"repeats", args.repeats},
                       {"resize_ms", Quantile(t_resize, 0.5)},
                       {"opencv_ms", m_ocv},
                       {"opencv_p90_ms", Quantile(t_ocv, 0.9)},
                       {"vloc_ms", m_vloc},
                       {"vloc_p90_ms", Quantile(t_vloc, 0.9)},
                       {"speed_ratio", ratio},
                       {"speed_ratio_paired", paired_ratio},
                       {"opencv_cpu_ms", cm_ocv},
                       {"vloc_cpu_ms", cm_vloc},
                       {"speed_ratio_cpu", cpu_ratio},
                       {"opencv_minor_faults", Quantile(f_ocv, 0.5)},
                       {"vloc_minor_faults", Quantile(f_vloc, 0.5)},
                       {"opencv_keypoints", n_ocv},
                       {"vloc_keypoints", n_vloc},
                       {"deterministic", deterministic}};
      if (quality) {
        j["pairs"] = pairs.size();
        j["px"] = args.px;
        j["opencv_repeatability"] = q_ocv.Rep();
        j["vloc_repeatability"] = q_vloc.Rep();
        j["opencv_matching_score"] = q_ocv.Ms();
        j["vloc_matching_score"] = q_vloc.Ms();
        j["opencv_matching_score_epipolar"] = q_ocv.MsEpi();
        j["vloc_matching_score_epipolar"] = q_vloc.MsEpi();
        j["opencv_checked"] = q_ocv.Checked();
        j["vloc_checked"] = q_vloc.Checked();
      }
      std::printf("%s\n", j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      std::fflush(stdout);
      continue;
    }
    char qual[160] = "";
    if (quality) {
      std::snprintf(qual, sizeof(qual), "%5.1f%% %5.1f%%  %5.1f%% %5.1f%%  %5.1f%% %5.1f%%  %4.0f%% %4.0f%%",
                    100 * q_ocv.Rep(), 100 * q_vloc.Rep(), 100 * q_ocv.Ms(), 100 * q_vloc.Ms(),
                    100 * q_ocv.MsEpi(), 100 * q_vloc.MsEpi(), 100 * q_ocv.Checked(),
                    100 * q_vloc.Checked());
    } else {
      std::snprintf(qual, sizeof(qual), "%-13s %-13s %-13s %-11s", "-", "-", "-", "-");
    }
    std::printf("%5u %7.2f | %7.1f %7.1f %7.1f %7.1f | %5.2fx %5.2fx %5.2fx | %6.0f %6.0f | %6.0f %4.0f | %s%s\n",
                size, Quantile(t_resize, 0.5), m_ocv, Quantile(t_ocv, 0.9), m_vloc,
                Quantile(t_vloc, 0.9), ratio, paired_ratio, cpu_ratio, Quantile(f_ocv, 0.5),
                Quantile(f_vloc, 0.5), n_ocv, n_vloc, qual,
                deterministic ? "" : "  (keypoint counts differ between repeats)");
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("OpenCV's SIFT and vloc's on the same working images, one thread: time, keypoints, "
               "and repeatability and matching score against ground-truth poses.",
               "bench_sift");
  vloc::tools::ConfigureApp(&app);
  vloc::Args a;
  app.add_option("--images", a.images, "kapture dataset (or split), or a folder of images")->required();
  app.add_option("--sizes", a.sizes, "Working sizes (longer side), comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(64u, 8192u));
  app.add_option("--features", a.features, "SIFT features kept per image")->check(CLI::Range(16u, 65536u));
  app.add_option("--repeats", a.repeats, "Timed runs per image and extractor")->check(CLI::Range(1u, 1000u));
  app.add_option("--max-images", a.max_images, "Use at most this many images, evenly spaced (0: all)");
  app.add_option("--pairs", a.pairs, "Quality pairs per image")->check(CLI::Range(1u, 100u));
  app.add_option("--px", a.px, "Repeatability / correct-match threshold, working pixels")
      ->check(vloc::tools::PositiveReal());
  app.add_option("--ratio", a.ratio, "Lowe's ratio for the matching score")->check(vloc::tools::RealRange(0.1, 1.0));
  app.add_option("--reference-size", a.reference_size, "Working size of the ground-truth reconstruction")
      ->check(CLI::Range(64u, 4000u));
  app.add_option("--reference-features", a.reference_features, "Its SIFT features per image")
      ->check(CLI::Range(16u, 65536u));
  app.add_option("--reference-cache", a.reference_cache,
                 "Keep the reference reconstruction in this file; reused while the images and "
                 "reference options are the same");
  app.add_option("--threads", a.threads, "Threads for the reference reconstruction only (0: all)");
  app.add_flag("--json", a.json, "One JSON object per size, one per line");
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
