#include "mapping/map_builder.h"
#include "mapping/panorama.h"
#include "mapping/photo.h"
#include "vloc/vloc.h"  // vloc_status codes (until this moves out of sdk/src)

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <unistd.h>

#include "util/parallel.h"
#include "util/progress.h"
#include "util/memory.h"
#include "common/timer.h"
#include "features/descriptor_codec.h"
#include "features/sift.h"
#include "mapping/kd_forest_builder.h"
#include "mapping/sift_store.h"
#include "mapping/triangulation.h"
#include "localize/correspondences.h"  // BorrowRadius
#include "geometry/vanishing.h"
#include "map/map_format.h"

namespace vloc {
namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct ImageFeatures {
  std::vector<Eigen::Vector2d> px;  // undistorted pinhole pixels, working resolution
  std::vector<float> size, angle;
  // The n x 128 raw SIFT bytes (rounded: lossless for SIFT) are in the SiftStore.
  Camera camera;             // working resolution, undistorted
  Pose pose;
  size_t n() const { return px.size(); }
};

Eigen::Matrix3d Intrinsics(const Camera& c) {
  Eigen::Matrix3d K;
  K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  return K;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Exact fundamental matrix from the known poses: x2^T F x1 = 0.
Eigen::Matrix3d FundamentalFromPoses(const ImageFeatures& a, const ImageFeatures& b) {
  const Eigen::Matrix3d R = b.pose.R * a.pose.R.transpose();
  const Eigen::Vector3d t = b.pose.t - R * a.pose.t;
  return Intrinsics(b.camera).inverse().transpose() * Skew(t) * R * Intrinsics(a.camera).inverse();
}

double SampsonDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& p1,
                       const Eigen::Vector2d& p2) {
  const Eigen::Vector3d x1(p1.x(), p1.y(), 1), x2(p2.x(), p2.y(), 1);
  const Eigen::Vector3d Fx1 = F * x1, Ftx2 = F.transpose() * x2;
  const double e = x2.dot(Fx1);
  const double d = Fx1.x() * Fx1.x() + Fx1.y() * Fx1.y() + Ftx2.x() * Ftx2.x() + Ftx2.y() * Ftx2.y();
  return d > 0 ? std::sqrt(e * e / d) : 1e9;
}

RowMatrixXf RootSiftMatrix(const std::vector<uint8_t>& sift) {
  const size_t n = sift.size() / kSiftDim;
  RowMatrixXf m(n, kSiftDim);
  for (size_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < kSiftDim; ++j) m(i, j) = sift[i * kSiftDim + j];
    RootSift(m.row(i).data(), kSiftDim);
  }
  return m;
}

// Stored codes (n x dim int8) as unit rows, so that MatchPair's distances are
// those of the normalised codes: how an update matches an added image with a
// kept one, whose raw SIFT the map does not hold.
RowMatrixXf CodeMatrix(const int8_t* codes, size_t n, uint32_t dim) {
  RowMatrixXf m(n, dim);
  for (size_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < dim; ++j) m(i, j) = codes[i * dim + j];
    const float norm = m.row(i).norm();
    if (norm > 0) m.row(i) /= norm;
  }
  return m;
}

// Mutual nearest neighbours passing the ratio test on both sides. RootSIFT rows
// are unit vectors, so squared distance = 2 - 2 * dot.
std::vector<std::pair<uint32_t, uint32_t>> MatchPair(const RowMatrixXf& a, const RowMatrixXf& b,
                                                     double ratio) {
  std::vector<std::pair<uint32_t, uint32_t>> out;
  if (a.rows() < 2 || b.rows() < 2) return out;
  const Eigen::MatrixXf sim = a * b.transpose();
  const float r2 = float(ratio * ratio);
  auto best_two = [](const float* v, Eigen::Index n, Eigen::Index stride, Eigen::Index* best,
                     float* d1, float* d2) {
    float s1 = -2, s2 = -2;
    for (Eigen::Index j = 0; j < n; ++j) {
      const float s = v[j * stride];
      if (s > s1) { s2 = s1; s1 = s; *best = j; } else if (s > s2) { s2 = s; }
    }
    *d1 = std::max(0.f, 2 - 2 * s1);
    *d2 = std::max(0.f, 2 - 2 * s2);
  };
  // Column-major sim: column j holds b_j's similarities to every a_i.
  std::vector<Eigen::Index> best_of_b(b.rows(), -1);
  for (Eigen::Index j = 0; j < b.rows(); ++j) {
    Eigen::Index best = 0;
    float d1, d2;
    best_two(sim.data() + j * sim.rows(), sim.rows(), 1, &best, &d1, &d2);
    if (d1 < r2 * d2) best_of_b[j] = best;
  }
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    Eigen::Index best = 0;
    float d1, d2;
    best_two(sim.data() + i, sim.cols(), sim.rows(), &best, &d1, &d2);
    if (d1 < r2 * d2 && best_of_b[best] == i) out.emplace_back(uint32_t(i), uint32_t(best));
  }
  return out;
}

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t Find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Union(uint32_t a, uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

struct Observation {
  uint32_t image, keypoint;
  bool operator<(const Observation& o) const {
    return image < o.image || (image == o.image && keypoint < o.keypoint);
  }
};

// Reprojection error in pixels, or infinity behind the camera.
double ReprojectionError(const ImageFeatures& f, const Eigen::Vector3d& X, uint32_t k) {
  const Eigen::Vector3d xc = f.pose.Transform(X);
  if (xc.z() <= 1e-9) return std::numeric_limits<double>::infinity();
  const Eigen::Vector2d p(f.camera.fx * xc.x() / xc.z() + f.camera.cx,
                          f.camera.fy * xc.y() / xc.z() + f.camera.cy);
  return (p - f.px[k]).norm();
}

// Gauss-Newton on the reprojection error of one point (3 unknowns).
void RefinePoint(const std::vector<ImageFeatures>& feats, const std::vector<Observation>& obs,
                 Eigen::Vector3d* X) {
  for (int it = 0; it < 4; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const Observation& o : obs) {
      const ImageFeatures& f = feats[o.image];
      const Eigen::Vector3d xc = f.pose.Transform(*X);
      if (xc.z() <= 1e-9) return;
      const double iz = 1.0 / xc.z();
      const Eigen::Vector2d r(f.camera.fx * xc.x() * iz + f.camera.cx - f.px[o.keypoint].x(),
                              f.camera.fy * xc.y() * iz + f.camera.cy - f.px[o.keypoint].y());
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << f.camera.fx * iz, 0, -f.camera.fx * xc.x() * iz * iz, 0, f.camera.fy * iz,
          -f.camera.fy * xc.y() * iz * iz;
      const Eigen::Matrix<double, 2, 3> J = Jp * f.pose.R;
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    const Eigen::Vector3d dx = H.ldlt().solve(-g);
    if (!dx.allFinite()) return;
    *X += dx;
    if (dx.norm() < 1e-10 * (1 + X->norm())) return;
  }
}

// Pairs (i < j) of the images with these poses, each image with its
// opt.pair_neighbours nearest whose optical axes are within
// opt.max_pair_angle_deg; never two cutouts of one panorama (`panoramas`: its
// index, or -1). Images below `kept` are a base map's kept images: two of
// them were matched when it was built, and a kept image's panorama is not
// recorded, so its cutouts are known by their shared centre instead.
std::vector<std::pair<uint32_t, uint32_t>> ChoosePairs(const std::vector<Pose>& poses,
                                                       const std::vector<int32_t>& panoramas,
                                                       size_t kept, const MapBuildOptions& opt) {
  const size_t N = poses.size();
  const double cos_max = std::cos(opt.max_pair_angle_deg * M_PI / 180.0);
  std::vector<std::pair<uint32_t, uint32_t>> all;
  for (uint32_t i = 0; i < N; ++i) {
    const Eigen::Vector3d ci = poses[i].Centre();
    const Eigen::Vector3d zi = poses[i].R.row(2).transpose();
    std::vector<std::pair<double, uint32_t>> cand;
    const int32_t pano_i = panoramas[i];
    for (uint32_t j = 0; j < N; ++j) {
      if (j == i) continue;
      // Two cutouts of one panorama share a centre: no baseline to triangulate.
      if (pano_i >= 0 && panoramas[j] == pano_i) continue;
      const Eigen::Vector3d zj = poses[j].R.row(2).transpose();
      if (zi.dot(zj) < cos_max) continue;
      const double d = (poses[j].Centre() - ci).norm();
      if ((i < kept || j < kept) && d < 1e-9) continue;
      cand.emplace_back(d, j);
    }
    std::sort(cand.begin(), cand.end());
    for (size_t k = 0; k < cand.size() && k < opt.pair_neighbours; ++k) {
      if (i < kept && cand[k].second < kept) continue;
      all.emplace_back(std::min(i, cand[k].second), std::max(i, cand[k].second));
    }
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

// Per keypoint: whether it has no depth but lies within the query's borrowing
// radius of one that has (localize/correspondences.h), so that a query match
// on it becomes a 2D-3D correspondence. Buckets of the radius's size.
std::vector<char> CanBorrowDepth(const std::vector<DbKeypoint>& kps, const Camera& cam) {
  const double radius = BorrowRadius(cam);
  std::vector<char> out(kps.size(), 0);
  if (!(radius > 0)) return out;
  const int gw = int(cam.width / radius) + 3, gh = int(cam.height / radius) + 3;
  auto cell = [&](float x, float y) {
    // Clamped off the border (a keypoint may lie a little outside the image):
    // two points within the radius still fall in neighbouring cells.
    const int cx = std::clamp(int(std::floor(x / radius)) + 1, 1, gw - 2);
    const int cy = std::clamp(int(std::floor(y / radius)) + 1, 1, gh - 2);
    return std::make_pair(cx, cy);
  };
  std::vector<std::vector<uint32_t>> grid(size_t(gw) * gh);
  for (uint32_t k = 0; k < kps.size(); ++k) {
    if (!kps[k].has_depth()) continue;
    const auto [cx, cy] = cell(kps[k].x, kps[k].y);
    grid[size_t(cy) * gw + cx].push_back(k);
  }
  const double r2 = radius * radius;
  // Whether a keypoint with depth in cell (x, y) lies within the radius of k.
  auto lender_in = [&](uint32_t k, int x, int y) {
    for (uint32_t o : grid[size_t(y) * gw + x]) {
      const double dx = kps[o].x - kps[k].x, dy = kps[o].y - kps[k].y;
      if (dx * dx + dy * dy < r2) return true;
    }
    return false;
  };
  for (uint32_t k = 0; k < kps.size(); ++k) {
    if (kps[k].has_depth()) continue;
    const auto [cx, cy] = cell(kps[k].x, kps[k].y);
    for (int y = cy - 1; y <= cy + 1 && !out[k]; ++y) {
      for (int x = cx - 1; x <= cx + 1 && !out[k]; ++x) out[k] = lender_in(k, x, y);
    }
  }
  return out;
}

}  // namespace

uint32_t DefaultMaxMemoryMb() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 2048;
  return uint32_t(std::min<uint64_t>(uint64_t(pages) * uint64_t(page) / 2 >> 20, 1u << 20));
}

unsigned CalibrationThreadsFor(uint32_t max_memory_mb, uint64_t file_bytes, unsigned threads) {
  threads = std::max(1u, threads);
  if (max_memory_mb == 0) return threads;
  const uint64_t budget = uint64_t(max_memory_mb) << 20, held = kBuildBaseBytes + file_bytes;
  const uint64_t fit = budget > held ? (budget - held) / kCalibrationThreadBytes : 0;
  return unsigned(std::clamp<uint64_t>(fit, 1, threads));
}

void EndBuildStage(bool limited, const char* stage, MapBuildReport* report) {
  if (limited) ReleaseFreedMemory();
  report->memory.push_back({stage, PeakResidentKb(), ResidentKb()});
  ResetPeakResident();
}

size_t PerThreadBuildBytes(uint32_t width, uint32_t height, uint32_t max_image_size) {
  const double w = width, h = height;
  const double s = std::min(1.0, double(max_image_size) / std::max(1.0, std::max(w, h)));
  return size_t(4.0 * w * h + 64.0 * w * h * s * s);
}

namespace {

// BuildMap, and UpdateMap when `base` is set: global image i < B is kept image
// base->images[keep[i]], and i >= B is ds.images[i - B].
Status BuildOrUpdate(const ImageDataset& ds, const MapBuildOptions& opt, const MapData* base,
                     const std::vector<uint32_t>& keep, MapData* map, MapBuildReport* report) {
  MapBuildReport rep;
  Timer total, stage;
  const size_t B = base ? keep.size() : 0;
  const size_t N = B + ds.images.size();
  if (N < 2) return {StatusCode::kInvalidArgument, "need at least 2 posed images to build a map"};
  if (opt.max_image_size < 64 || opt.max_image_size > 4000) {
    return {StatusCode::kInvalidArgument, "--max-image-size must be between 64 and 4000"};
  }
  if (opt.max_features < 16) return {StatusCode::kInvalidArgument, "--max-features must be >= 16"};
  if (!MapContrastThresholdOk(opt.contrast_threshold)) {
    return {StatusCode::kInvalidArgument, "--contrast-threshold must be between 0.001 and 0.5 (default 0.04)"};
  }
  for (const PosedImage& im : ds.images) {
    if (!im.has_pose) {
      return {StatusCode::kInvalidArgument,
              "image '" + im.name + "' has no pose: every mapping image needs one in "
                                    "trajectories.txt"};
    }
  }
  const int saved_cv_threads = cv::getNumThreads();
  cv::setNumThreads(1);  // we parallelise over images; nested pools only oversubscribe
  struct RestoreThreads {
    int n;
    ~RestoreThreads() { cv::setNumThreads(n); }
  } restore{saved_cv_threads};

  // Memory: with a limit, the raw descriptors stay in memory up to a quarter
  // of it and go to a scratch file beyond, read back through a cache of a
  // sixteenth; the rest is for the images in flight, the per-keypoint arrays,
  // the map, its serialisation and the calibration.
  const bool limited = opt.max_memory_mb > 0;
  // 64-bit: 4096 MB is 2^32 bytes, past a 32-bit size_t (armhf).
  const uint64_t budget = uint64_t(opt.max_memory_mb) << 20;
  unsigned threads = ResolveThreads(opt.threads);
  if (limited) {
    double worst = 0;
    for (const PosedImage& im : ds.images) {
      worst = std::max(worst, double(PerThreadBuildBytes(im.camera.width, im.camera.height,
                                                         opt.max_image_size)));
      // A cutout's thread also holds its decoded panorama (grey, one byte a pixel).
      if (im.cutout >= 0) {
        worst = std::max(worst, double(PerThreadBuildBytes(im.camera.width, im.camera.height,
                                                           opt.max_image_size)) +
                                    double(im.panorama_width) * im.panorama_height);
      }
    }
    const uint64_t need = kBuildBaseBytes + uint64_t(worst);
    if (need > budget / 2) {
      return {StatusCode::kInvalidArgument,
              "--max-memory-mb " + std::to_string(opt.max_memory_mb) + " is too small: one image (" +
                  std::to_string(size_t(worst) >> 20) + " MB to decode and extract at " +
                  std::to_string(opt.max_image_size) + " px) and the builder's base need about " +
                  std::to_string((2 * need) >> 20) + " MB; raise it or lower --max-image-size"};
    }
    const unsigned fit = unsigned(std::min<uint64_t>(
        threads, std::max<uint64_t>(1, (budget / 2 - kBuildBaseBytes) / std::max<uint64_t>(1, uint64_t(worst)))));
    if (fit < threads) {
      if (!opt.quiet) {
        std::fprintf(stderr, "--max-memory-mb %u: %u extraction threads instead of %u (%.0f MB each)\n",
                     opt.max_memory_mb, fit, threads, worst / 1048576.0);
      }
      threads = fit;
    }
  }
  rep.threads = threads;
  auto end_stage = [&](const char* stage) { EndBuildStage(limited, stage, &rep); };
  ResetPeakResident();
  if (limited && !opt.quiet) {
    const uint64_t most = BuildMemoryNeed(uint64_t(N) * opt.max_features);
    if (most > budget) {
      std::fprintf(stderr,
                   "--max-memory-mb %u: may be too small: %zu images of up to %u features could "
                   "need %llu MB; whether they do is known after extraction\n",
                   opt.max_memory_mb, N, opt.max_features, (unsigned long long)(most >> 20));
    }
  }
  auto clamp = [](uint64_t v) { return size_t(std::min<uint64_t>(v, SIZE_MAX)); };
  const size_t ram = opt.descriptor_memory_bytes ? clamp(opt.descriptor_memory_bytes)
                     : limited                   ? clamp(budget / 4)
                                                 : SIZE_MAX;
  SiftStore store(N, ram, limited ? clamp(std::max<uint64_t>(budget / 16, 16u << 20)) : size_t(16) << 20,
                  opt.scratch_dir);

  // 1. SIFT per image, undistorted, at the working resolution.
  std::vector<ImageFeatures> feats(N);
  // Horizontal vanishing directions per database image, in the world frame
  // (only with a known gravity): the building's dominant directions come from them.
  std::vector<std::vector<WeightedDirection>> world_dirs(N);
  {
    for (size_t i = 0; i < B; ++i) {  // kept images: as the base stores them
      const MapImageData& bi = base->images[keep[i]];
      ImageFeatures& f = feats[i];
      f.camera = bi.camera;
      f.pose = bi.pose;
      f.px.reserve(bi.keypoints.size());
      f.size.reserve(bi.keypoints.size());
      f.angle.reserve(bi.keypoints.size());
      for (const DbKeypoint& k : bi.keypoints) {
        f.px.emplace_back(k.x, k.y);
        f.size.push_back(k.size);
        f.angle.push_back(k.angle_deg);
      }
    }
    Progress progress("features", N - B, opt.quiet);
    ParallelFor(N - B, threads, [&](size_t added) {
      const size_t i = B + added;
      const PosedImage& im = ds.images[added];
      std::string why;
      cv::Mat gray = ReadPosedImagePixels(im, /*gray=*/true, &why);
      if (gray.empty() && !why.empty()) throw Error(StatusCode::kInvalidArgument, why);
      if (gray.empty()) {
        throw Error(StatusCode::kIo, "cannot read image '" + im.path + "' (missing or not an image)");
      }
      if (im.cutout < 0) {
        const Status size = CheckImageSize(im.path, gray.cols, gray.rows, im.camera, im.sensor_id);
        if (!size.ok()) throw Error(size.code, size.message);
      }
      if (opt.gravity_known && !base) {
        const Camera K{im.camera.fx(), im.camera.fy(), im.camera.cx(), im.camera.cy()};
        world_dirs[i] = DetectWorldHorizontalDirections(gray, K, im.pose.R, opt.gravity_world.normalized());
      }
      SiftFeatures sf;
      SiftOptions sift;
      sift.max_image_size = opt.max_image_size;
      sift.max_features = opt.max_features;
      sift.contrast_threshold = opt.contrast_threshold;
      sift.impl = opt.sift_impl;
      ExtractSift(gray, sift, &sf);
      ImageFeatures& f = feats[i];
      const double s = sf.scale;
      f.camera = MakeCamera(uint32_t(std::lround(gray.cols * s)), uint32_t(std::lround(gray.rows * s)),
                            im.camera.fx() * s, im.camera.fy() * s, (im.camera.cx() + 0.5) * s - 0.5,
                            (im.camera.cy() + 0.5) * s - 0.5);
      f.pose = im.pose;
      // Exact sizes: push_back's doubling would leave up to half of each unused.
      f.px.reserve(sf.keypoints.size());
      f.size.reserve(sf.keypoints.size());
      f.angle.reserve(sf.keypoints.size());
      std::vector<uint8_t> raw;
      raw.reserve(sf.keypoints.size() * kSiftDim);
      for (size_t k = 0; k < sf.keypoints.size(); ++k) {
        const cv::KeyPoint& kp = sf.keypoints[k];
        Eigen::Vector2d p(kp.pt.x, kp.pt.y);
        if (im.camera.HasDistortion()) p = im.camera.Undistort(p);
        p = (p.array() + 0.5) * s - 0.5;
        if (!(std::fabs(p.x()) < kKeypointCoordLimit - 1 && std::fabs(p.y()) < kKeypointCoordLimit - 1)) {
          continue;
        }
        f.px.push_back(p);
        f.size.push_back(float(kp.size * s));
        f.angle.push_back(kp.angle);
        const float* d = sf.descriptors.ptr<float>(int(k));
        for (uint32_t j = 0; j < kSiftDim; ++j) {
          raw.push_back(uint8_t(std::clamp(std::lround(d[j]), 0L, 255L)));
        }
      }
      store.Put(uint32_t(i), std::move(raw));
      progress.Advance();
    });
    progress.Finish();
  }
  end_stage("features");
  rep.images = uint32_t(N);
  for (const ImageFeatures& f : feats) rep.keypoints += f.n();
  rep.extract_s = stage.LapMs() / 1000.0;

  // 2. Pairs from the known poses: nearest cameras whose optical axes agree.
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  {
    std::vector<Pose> poses(N);
    std::vector<int32_t> panoramas(N, -1);
    for (size_t i = 0; i < N; ++i) poses[i] = feats[i].pose;
    for (size_t i = B; i < N; ++i) panoramas[i] = ds.images[i - B].panorama;
    pairs = ChoosePairs(poses, panoramas, B, opt);
  }
  rep.pairs = uint32_t(pairs.size());

  // 3. Matching with the ratio test, then the epipolar filter with the exact F.
  std::vector<uint64_t> offsets(N + 1, 0);
  for (size_t i = 0; i < N; ++i) offsets[i + 1] = offsets[i] + feats[i].n();
  if (offsets[N] >= kNoPoint) return {StatusCode::kInvalidArgument, "too many keypoints"};
  if (limited) {
    const uint64_t need = BuildMemoryNeed(offsets[N]);
    if (need > budget) {
      return {StatusCode::kInvalidArgument,
              "--max-memory-mb " + std::to_string(opt.max_memory_mb) + " is too small for this map: " +
                  std::to_string(offsets[N]) + " keypoints need about " + std::to_string(need >> 20) +
                  " MB (their positions, tracks, the map, its file and a calibration thread); raise it, or lower "
                  "--max-features or --max-image-size"};
    }
  }
  UnionFind uf(offsets[N]);
  // An update: the kept images' tracks as the base stores them (keypoints
  // that share a point id), and the added images' codes, for their pairs with
  // kept images.
  std::vector<std::vector<int8_t>> added_codes(N - B);
  if (base) {
    std::vector<uint32_t> first(base->points.size(), kNoPoint);
    for (size_t i = 0; i < B; ++i) {
      const std::vector<DbKeypoint>& kps = base->images[keep[i]].keypoints;
      for (size_t k = 0; k < kps.size(); ++k) {
        const uint32_t id = kps[k].point_id;
        if (id >= first.size()) continue;
        const uint32_t g = uint32_t(offsets[i] + k);
        if (first[id] == kNoPoint) first[id] = g; else uf.Union(first[id], g);
      }
    }
    ParallelFor(N - B, threads, [&](size_t a) {
      const SiftStore::Block b = store.Get(uint32_t(B + a));
      const std::vector<float> raw(b->begin(), b->end());
      added_codes[a].resize(feats[B + a].n() * base->descriptor_dim);
      EncodeDescriptors(base->codec.view(), raw.data(), feats[B + a].n(), added_codes[a].data());
    });
  }
  auto code_matrix = [&](uint32_t i) {
    return i < B ? CodeMatrix(base->images[keep[i]].descriptors.data(), feats[i].n(), base->descriptor_dim)
                 : CodeMatrix(added_codes[i - B].data(), feats[i].n(), base->descriptor_dim);
  };
  {
    std::mutex mu;
    std::atomic<uint64_t> n_ratio{0}, n_epi{0};
    Progress progress("matching", pairs.size(), opt.quiet);
    ParallelFor(pairs.size(), threads, [&](size_t p) {
      const auto [i, j] = pairs[p];
      const std::vector<std::pair<uint32_t, uint32_t>> m =
          i < B ? MatchPair(code_matrix(i), code_matrix(j), opt.ratio)
                : MatchPair(RootSiftMatrix(*store.Get(i)), RootSiftMatrix(*store.Get(j)), opt.ratio);
      const Eigen::Matrix3d F = FundamentalFromPoses(feats[i], feats[j]);
      std::vector<std::pair<uint32_t, uint32_t>> kept;
      for (const auto& [a, b] : m) {
        if (SampsonDistance(F, feats[i].px[a], feats[j].px[b]) < opt.epipolar_px) kept.emplace_back(a, b);
      }
      n_ratio += m.size();
      n_epi += kept.size();
      {
        std::lock_guard<std::mutex> lock(mu);
        for (const auto& [a, b] : kept) uf.Union(uint32_t(offsets[i] + a), uint32_t(offsets[j] + b));
      }
      progress.Advance();
    });
    progress.Finish();
    rep.matches_ratio = n_ratio;
    rep.matches_epipolar = n_epi;
  }
  end_stage("matching");
  rep.match_s = stage.LapMs() / 1000.0;

  // 4. Tracks: connected keypoints. A track that sees one image twice keeps
  // neither of that image's observations (they cannot both be right).
  // Grouped by sorting (root, keypoint) pairs, 8 bytes per keypoint, instead
  // of a hash map holding a vector per root.
  std::vector<std::pair<uint32_t, uint32_t>> by_root;  // (root, global keypoint)
  by_root.reserve(offsets[N]);
  for (uint32_t g = 0; g < offsets[N]; ++g) by_root.emplace_back(uf.Find(g), g);
  std::sort(by_root.begin(), by_root.end());
  std::vector<std::vector<Observation>> tracks;
  std::vector<Observation> obs;
  for (size_t lo = 0; lo < by_root.size();) {
    size_t hi = lo;
    obs.clear();
    for (; hi < by_root.size() && by_root[hi].first == by_root[lo].first; ++hi) {
      const uint32_t g = by_root[hi].second;
      const uint32_t i = uint32_t(std::upper_bound(offsets.begin(), offsets.end(), g) - offsets.begin() - 1);
      obs.push_back({i, uint32_t(g - offsets[i])});
    }
    lo = hi;
    if (obs.size() < 2) continue;
    std::sort(obs.begin(), obs.end());
    std::vector<Observation> clean;
    for (size_t a = 0; a < obs.size();) {
      size_t b = a;
      while (b < obs.size() && obs[b].image == obs[a].image) ++b;
      if (b - a == 1) clean.push_back(obs[a]);
      a = b;
    }
    if (clean.size() >= 2) tracks.push_back(std::move(clean));
  }
  FreeStorage(&by_root);
  FreeStorage(&uf.parent);
  std::sort(tracks.begin(), tracks.end());  // deterministic order
  rep.tracks = tracks.size();

  // 5. Triangulate each track: midpoint (eq. 1) over every view, drop the worst
  // observation while any reprojects badly, polish by Gauss-Newton, then check
  // cheirality, triangulation angle and reprojection error again.
  std::vector<Eigen::Vector3d> track_point(tracks.size());
  std::vector<char> track_ok(tracks.size(), 0);
  ParallelFor(tracks.size(), threads, [&](size_t t) {
    std::vector<Observation>& obs = tracks[t];
    Eigen::Vector3d X;
    for (;;) {
      if (obs.size() < 2) return;
      std::vector<Eigen::Vector3d> origins, dirs;
      for (const Observation& o : obs) {
        const ImageFeatures& f = feats[o.image];
        const Eigen::Vector2d& p = f.px[o.keypoint];
        const Eigen::Vector3d ray((p.x() - f.camera.cx) / f.camera.fx,
                                  (p.y() - f.camera.cy) / f.camera.fy, 1.0);
        origins.push_back(f.pose.Centre());
        dirs.push_back(f.pose.R.transpose() * ray);
      }
      if (!TriangulateMidpoint(origins, dirs, &X)) return;
      size_t worst = 0;
      double worst_err = -1;
      for (size_t o = 0; o < obs.size(); ++o) {
        const double e = ReprojectionError(feats[obs[o].image], X, obs[o].keypoint);
        if (e > worst_err) { worst_err = e; worst = o; }
      }
      if (worst_err <= 4 * opt.max_reprojection_px) break;
      obs.erase(obs.begin() + long(worst));
    }
    RefinePoint(feats, obs, &X);
    // Final pruning at the strict threshold, after the polish.
    std::vector<Observation> kept;
    for (const Observation& o : obs) {
      if (ReprojectionError(feats[o.image], X, o.keypoint) <= opt.max_reprojection_px) kept.push_back(o);
    }
    if (kept.size() < 2) return;
    std::vector<Eigen::Vector3d> centres;
    for (const Observation& o : kept) centres.push_back(feats[o.image].pose.Centre());
    if (MaxTriangulationAngleDeg(centres, X) < opt.min_triangulation_angle_deg) return;
    obs = std::move(kept);
    track_point[t] = X;
    track_ok[t] = 1;
  });

  // 6. Assemble the map: points, sparse depth per keypoint.
  MapData& m = *map;
  m = MapData();
  m.max_image_size = opt.max_image_size;
  m.max_features = opt.max_features;
  m.contrast_threshold = opt.contrast_threshold;
  m.feature_extractor = uint8_t(opt.sift_impl);
  m.gravity_known = opt.gravity_known;
  m.gravity_world = opt.gravity_world.normalized();
  m.descriptor_dim = opt.descriptor_dim;
  m.images.resize(N);
  for (size_t i = 0; i < N; ++i) {
    MapImageData& mi = m.images[i];
    const ImageFeatures& f = feats[i];
    mi.name = i < B ? base->images[keep[i]].name : ds.images[i - B].name;
    mi.pose = f.pose;
    mi.camera = f.camera;
    mi.keypoints.resize(f.n());
    for (size_t k = 0; k < f.n(); ++k) {
      DbKeypoint& d = mi.keypoints[k];
      d.x = float(f.px[k].x());
      d.y = float(f.px[k].y());
      d.size = f.size[k];
      d.angle_deg = f.angle[k];
    }
  }
  for (size_t t = 0; t < tracks.size(); ++t) {
    if (!track_ok[t]) continue;
    const uint32_t id = uint32_t(m.points.size());
    m.points.push_back(track_point[t].cast<float>());
    for (const Observation& o : tracks[t]) {
      DbKeypoint& d = m.images[o.image].keypoints[o.keypoint];
      d.point_id = id;
      d.depth = float(feats[o.image].pose.Transform(track_point[t]).z());
    }
  }
  // Keypoints without a point past opt.keep_untracked per image, and past the
  // image's keypoint budget, leave the map;
  // where trimmed[i], kept_rows[i] lists the rows of image i's raw descriptors
  // that stay (none, when the image has no point); else all of them stay.
  std::vector<std::vector<uint32_t>> kept_rows(N);
  std::vector<char> trimmed(N, 0);
  if (opt.keep_untracked != kKeepAllKeypoints) {
    for (size_t i = B; i < N; ++i) {  // a kept image keeps what the base kept
      std::vector<DbKeypoint>& kps = m.images[i].keypoints;
      const std::vector<char> lends =
          opt.keep_borrowers ? CanBorrowDepth(kps, m.images[i].camera) : std::vector<char>();
      uint32_t with_point = 0;
      for (const DbKeypoint& kp : kps) with_point += kp.point_id != kNoPoint;
      // What the budget leaves for keypoints without a point.
      uint32_t others = opt.keypoint_budget > with_point ? opt.keypoint_budget - with_point : 0;
      std::vector<uint32_t> rows;
      uint32_t untracked = 0;
      for (uint32_t k = 0; k < kps.size(); ++k) {
        if (kps[k].point_id != kNoPoint) {
          rows.push_back(k);
        } else if (((!lends.empty() && lends[k]) || untracked++ < opt.keep_untracked) && others > 0) {
          --others;
          rows.push_back(k);
        }
      }
      if (rows.size() == kps.size()) continue;
      std::vector<DbKeypoint> kept;
      kept.reserve(rows.size());
      for (uint32_t k : rows) kept.push_back(kps[k]);
      rep.keypoints_left_out += kps.size() - kept.size();
      kps = std::move(kept);
      kept_rows[i] = std::move(rows);
      trimmed[i] = 1;
    }
    rep.keypoints -= rep.keypoints_left_out;
  }
  if (base) {
    m.building_directions = base->building_directions;
    m.building_weights = base->building_weights;
    m.building_manhattan = base->building_manhattan;
    rep.building_directions = uint32_t(m.building_directions.size());
    rep.building_manhattan = m.building_manhattan;
  } else if (opt.gravity_known) {
    std::vector<WeightedDirection> all;
    for (const auto& d : world_dirs) all.insert(all.end(), d.begin(), d.end());
    const DominantDirections dom = DominantWorldDirections(all, m.gravity_world);
    for (const WeightedDirection& d : dom.directions) {
      m.building_directions.push_back(d.direction.normalized());
      m.building_weights.push_back(d.weight);
    }
    m.building_manhattan = dom.manhattan;
    rep.building_directions = uint32_t(dom.directions.size());
    rep.building_manhattan = dom.manhattan;
  }
  // The tracks live on as the map's point ids and depths.
  FreeStorage(&tracks);
  FreeStorage(&track_point);
  FreeStorage(&track_ok);
  FreeStorage(&world_dirs);
  rep.points = m.points.size();
  for (const MapImageData& mi : m.images) {
    for (const DbKeypoint& d : mi.keypoints) rep.keypoints_with_depth += d.has_depth();
  }
  rep.triangulate_s = stage.LapMs() / 1000.0;

  // 7. Descriptor codec (PCA of RootSIFT) and codes; then the kd-forest.
  if (base) {  // the base's codec; the kept images' codes as stored
    m.codec = base->codec;
    for (size_t i = 0; i < B; ++i) m.images[i].descriptors = base->images[keep[i]].descriptors;
    for (size_t i = B; i < N; ++i) {
      const std::vector<uint32_t>& rows = kept_rows[i];
      std::vector<int8_t>& codes = added_codes[i - B];
      if (trimmed[i]) {
        std::vector<int8_t> kept;
        kept.reserve(rows.size() * m.descriptor_dim);
        for (uint32_t r : rows) {
          kept.insert(kept.end(), codes.begin() + long(r) * m.descriptor_dim,
                      codes.begin() + long(r + 1) * m.descriptor_dim);
        }
        codes = std::move(kept);
      }
      m.images[i].descriptors = std::move(codes);
      store.Drop(uint32_t(i));
    }
    FreeStorage(&feats);
    FreeStorage(&kept_rows);
    end_stage("encoding");
  } else {
    // Every stride-th keypoint, fetched in place (the codec strides no further
    // at 200k samples or fewer).
    // (Over every keypoint extracted, those left out of the map included.)
    const size_t stride = std::max<size_t>(1, offsets[N] / 200000);
    const size_t samples = (offsets[N] + stride - 1) / stride;
    size_t image = 0, held = 0;
    SiftStore::Block block;
    m.codec = FitDescriptorCodec(samples, opt.descriptor_dim, [&](size_t s, float* out) {
      const uint64_t g = uint64_t(s) * stride;
      if (g < offsets[image]) image = 0;  // the second pass starts again
      while (g >= offsets[image + 1]) ++image;
      if (!block || held != image) {
        block = store.Get(uint32_t(image));
        held = image;
      }
      const uint8_t* d = &(*block)[(g - offsets[image]) * kSiftDim];
      std::copy(d, d + kSiftDim, out);
    });
    block.reset();
    ParallelFor(N, threads, [&](size_t i) {
      const std::vector<uint32_t>& rows = kept_rows[i];
      const size_t n = trimmed[i] ? rows.size() : feats[i].n();
      std::vector<float> raw;
      {
        const SiftStore::Block b = store.Get(uint32_t(i));
        if (!trimmed[i]) {
          raw.assign(b->begin(), b->end());
        } else {
          raw.reserve(n * kSiftDim);
          for (uint32_t r : rows) raw.insert(raw.end(), b->begin() + long(r) * kSiftDim, b->begin() + long(r + 1) * kSiftDim);
        }
      }
      store.Drop(uint32_t(i));  // its last use
      m.images[i].descriptors.resize(n * opt.descriptor_dim);
      EncodeDescriptors(m.codec.view(), raw.data(), n, m.images[i].descriptors.data());
    });
    FreeStorage(&feats);
    FreeStorage(&kept_rows);
    end_stage("encoding");
  }
  {
    std::vector<int8_t> all;
    all.reserve(rep.keypoints * opt.descriptor_dim);
    for (const MapImageData& mi : m.images) all.insert(all.end(), mi.descriptors.begin(), mi.descriptors.end());
    const DescriptorSet codes{all.data(), size_t(rep.keypoints), opt.descriptor_dim};
    m.index = BuildKdForest(codes, opt.index);
    end_stage("index");
    rep.index_s = stage.LapMs() / 1000.0;
    if (opt.look_alikes) {
      m.look_alikes = FindLookAlikes(m, codes, opt.look_alike, threads, opt.quiet, &rep.look_alikes);
      end_stage("look-alikes");
    }
  }
  rep.spilled = store.spilled();
  rep.scratch_reads = store.reads();
  rep.descriptor_bytes = store.bytes();
  rep.total_s = total.ElapsedMs() / 1000.0;
  if (report) *report = rep;
  return Status::Ok();
}

}  // namespace

Status BuildMap(const ImageDataset& ds, const MapBuildOptions& opt, MapData* map,
                MapBuildReport* report) {
  return BuildOrUpdate(ds, opt, nullptr, {}, map, report);
}

Status UpdateMap(const MapData& base, const std::vector<uint32_t>& keep, const ImageDataset& added,
                 const MapBuildOptions& options, MapData* map, MapBuildReport* report) {
  if (added.images.empty()) {
    return {StatusCode::kInvalidArgument, "the update adds no images: give a kapture with the "
                                          "mapping images to add"};
  }
  if (base.images.empty() || base.descriptor_dim == 0 || base.codec.output_dim != base.descriptor_dim) {
    return {StatusCode::kInvalidArgument, "the map to update holds no images or no descriptor codec"};
  }
  std::vector<char> seen(base.images.size(), 0);
  for (uint32_t k : keep) {
    if (k >= base.images.size() || seen[k]) {
      return {StatusCode::kInvalidArgument, "kept image " + std::to_string(k) +
                                                " is not an image of the map, or is kept twice"};
    }
    seen[k] = 1;
  }
  // Extraction, coding and the index as the base was built, or the codes
  // would not compare.
  MapBuildOptions opt = options;
  opt.max_image_size = base.max_image_size;
  opt.max_features = base.max_features;
  opt.contrast_threshold = base.contrast_threshold;
  if (!MapContrastThresholdOk(opt.contrast_threshold)) {
    return {StatusCode::kInvalidArgument, "the map records a SIFT contrast threshold of " +
                                              std::to_string(base.contrast_threshold) +
                                              ", outside 0.001 to 0.5: the file is damaged; rebuild the map"};
  }
  opt.sift_impl = SiftImpl(base.feature_extractor);
  opt.descriptor_dim = base.descriptor_dim;
  opt.gravity_known = base.gravity_known;
  opt.gravity_world = base.gravity_world;
  if (base.index.num_trees > 0) {
    opt.index.num_trees = base.index.num_trees;
    opt.index.leaf_size = base.index.leaf_size;
  }
  Status st = BuildOrUpdate(added, opt, &base, keep, map, report);
  if (!st.ok()) return st;
  map->units = base.units;
  map->source = base.source;
  map->confidence = base.confidence;
  return Status::Ok();
}

}  // namespace vloc
