#include "mapping/calibrate.h"
#include "mapping/panorama.h"
#include "mapping/photo.h"
#include "mapping/confidence_training.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>
#include <random>
#include <unordered_map>

#include "util/parallel.h"
#include "util/progress.h"
#include "capi/translate.h"
#include "localize/database_views.h"
#include "localize/localizer.h"
#include "map/map_format.h"
#include "mapping/api_glue.h"

namespace vloc {
namespace {

// Calibration data are often separable, so the fit needs a penalty (on
// standardised features) to keep its slopes finite and moderate. Since the
// distant view gives the model right poses with little evidence from the map's
// own images, it no longer needs a firm one to keep queries from another
// camera away from 0: at 10 it let a wrong place at 80 inliers through on the
// 10,000-image generated mall, at 3 it did not (the closing note of the stop
// that set it has the table).
constexpr double kCalibrationL2 = 3.0;
// held-out, mirrored, shuffled, cropped, distant (the last, kDistantView)
constexpr size_t kCalibrationVariants = 5;
constexpr int kDistantView = 4;

// Marks the database cameras whose centre is within `radius` of `pose`'s and
// whose optical axis is within `max_deg` of its axis.
void HideCamerasNear(const std::vector<DatabaseView>& views, const Pose& pose, double radius,
                     double max_deg, std::vector<char>* excluded) {
  const Eigen::Vector3d c = pose.Centre(), z = pose.R.row(2).transpose();
  const double cos_max = std::cos(max_deg * M_PI / 180.0);
  for (size_t j = 0; j < views.size(); ++j) {
    if ((views[j].centre - c).norm() < radius && z.dot(views[j].axis) > cos_max) (*excluded)[j] = 1;
  }
}

// Share of the candidate's 3D points that fall inside the true view.
double Covisibility(const MapView& map, uint32_t candidate, const PosedImage& truth) {
  std::vector<DbKeypoint> kps;
  if (!map.DecodeKeypoints(candidate, &kps).ok()) return 0;
  size_t with = 0, inside = 0;
  for (const DbKeypoint& k : kps) {
    if (k.point_id == kNoPoint) continue;
    ++with;
    const Eigen::Vector3d xc = truth.pose.Transform(map.point(k.point_id).cast<double>());
    if (xc.z() <= 0) continue;
    const double u = truth.camera.fx() * xc.x() / xc.z() + truth.camera.cx();
    const double v = truth.camera.fy() * xc.y() / xc.z() + truth.camera.cy();
    inside += u >= 0 && v >= 0 && u < truth.camera.width && v < truth.camera.height;
  }
  return with ? double(inside) / double(with) : 0.0;
}

cv::Mat ShuffleTiles(const cv::Mat& img, uint64_t seed) {
  const int n = 4, tw = img.cols / n, th = img.rows / n;
  std::vector<int> order(n * n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  for (int i = n * n - 1; i > 0; --i) std::swap(order[i], order[rng() % uint64_t(i + 1)]);
  cv::Mat out = img.clone();
  for (int t = 0; t < n * n; ++t) {
    const int s = order[t];
    img(cv::Rect((s % n) * tw, (s / n) * th, tw, th)).copyTo(out(cv::Rect((t % n) * tw, (t / n) * th, tw, th)));
  }
  return out;
}

// The camera of the image as given, or of its left-right mirror image.
vloc_camera CameraOf(const CameraIntrinsics& c, bool mirrored) {
  vloc_camera cam = ToVlocCamera(c);
  if (mirrored) {
    cam.cx = double(c.width) - 1 - cam.cx;
    cam.p1 = -cam.p1;  // x -> -x flips the sign of the p1 term
  }
  return cam;
}

ConfidenceModel Fit(const std::vector<const CalibrationSample*>& s) {
  std::vector<std::vector<double>> xr, xp;
  std::vector<int> yr, yp;
  std::vector<double> ye;
  for (const CalibrationSample* c : s) {
    const auto rv = c->retrieval.Values();
    xr.emplace_back(rv.begin(), rv.end());
    yr.push_back(c->retrieval_label);
    if (!c->have_pose) continue;
    const auto pv = c->pose.Values();
    xp.emplace_back(pv.begin(), pv.end());
    yp.push_back(c->pose_label);
    // Wrong answers count as 100 units off, as Liang et al. do for their negatives.
    const bool real_view = c->kind == "held-out" || c->kind == "cropped" || c->kind == "distant";
    ye.push_back(std::log(std::clamp(real_view ? c->error_m : 100.0, 1e-3, 100.0)));
  }
  ConfidenceModel m;
  m.retrieval = FitLogistic(xr, yr, kCalibrationL2);
  m.pose = FitLogistic(xp, yp, kCalibrationL2);
  m.log_error = FitLinear(xp, ye, kCalibrationL2);
  m.threshold = 0.5;
  return m;
}

}  // namespace

Status Calibrate(const MapView& map, const ImageDataset& mapping, const CalibrationOptions& opt,
                 ConfidenceModel* model, CalibrationReport* report) {
  std::unordered_map<std::string, uint32_t> index_of;
  for (uint32_t i = 0; i < map.num_images(); ++i) index_of[std::string(map.image_name(i))] = i;
  std::vector<size_t> held;  // indices into mapping.images
  const size_t n = mapping.images.size();
  if (n < kMinCalibrationImages) {
    return {StatusCode::kNotLocalised, std::to_string(n) + " mapping images: calibration needs " +
                                           std::to_string(kMinCalibrationImages) + " at least"};
  }
  if (!std::isfinite(opt.distant_separation_spacings) || opt.distant_separation_spacings < 0 ||
      !(opt.distant_separation_deg > 0 && opt.distant_separation_deg <= 180)) {
    return {StatusCode::kInvalidArgument,
            "the distant view's separation must be 0 or more camera spacings and its angle in "
            "(0, 180] degrees"};
  }
  const size_t want = std::min<size_t>(opt.max_holdout, n);
  for (size_t k = 0; k < want; ++k) held.push_back(k * n / want);
  for (size_t h : held) {
    if (!mapping.images[h].has_pose) return {StatusCode::kInvalidArgument, "calibration images need poses"};
    if (!index_of.count(mapping.images[h].name)) {
      return {StatusCode::kInvalidArgument, "image '" + mapping.images[h].name +
                                               "' is not in the map: calibrate with the map's own "
                                               "mapping folder"};
    }
  }
  const unsigned threads = ResolveThreads(opt.threads);
  LocalizerOptions localizer_options;
  Status options_st = capi::ToLocalizerOptions(opt.localizer, &localizer_options);
  if (options_st.ok()) options_st = Localizer::ValidateOptions(localizer_options);
  if (!options_st.ok()) return options_st;
  // The samples are the first try's evidence: the oblique retry of a refused
  // query (query_features.h) would retry most negatives, doubling the time,
  // and on a map of 10 images its mirrored negatives with a pose moved the
  // model enough to refuse a right strecha-castle query at 0.5. Calibrated
  // either way, the generated malls gave the same recalls with the retry on.
  localizer_options.oblique_retry = false;
  std::vector<std::unique_ptr<Localizer>> locs;
  for (unsigned t = 0; t < threads; ++t) {
    locs.emplace_back(new Localizer(&map, localizer_options));
    locs.back()->SetConfidenceModel(ConfidenceModel());  // features only; uncalibrated decisions
  }
  const std::vector<DatabaseView> views = DatabaseViews(map);
  std::vector<std::array<CalibrationSample, kCalibrationVariants>> out(held.size());
  Progress progress("calibrating", held.size(), opt.quiet);
  ParallelForWithWorker(held.size(), threads, [&](size_t k, unsigned worker) {
    const PosedImage& im = mapping.images[held[k]];
    Localizer& loc = *locs[worker];
    std::vector<char> excluded(map.num_images(), 0);
    excluded[index_of.at(im.name)] = 1;
    // A panorama's cutout: its sibling cutouts are the same capture (half of
    // each neighbour's view is its own), which no app's query ever has.
    if (im.panorama >= 0) {
      for (const PosedImage& other : mapping.images) {
        if (other.panorama != im.panorama) continue;
        auto it = index_of.find(other.name);
        if (it != index_of.end()) excluded[it->second] = 1;
      }
    }
    // Its near-duplicates too: a dense log's next frames are closer to it than
    // an app's queries will be to any mapping image, and would teach the model
    // that a right pose needs their inlier counts.
    if (opt.holdout_separation_m > 0) {
      HideCamerasNear(views, im.pose, opt.holdout_separation_m, opt.holdout_separation_deg,
                      &excluded);
    }
    // The distant view: the same image with every mapping camera near it hidden
    // as well (centre within distant_separation_spacings camera spacings, axis
    // within distant_separation_deg), so the pose must come from cameras
    // farther off, as an app's query taken away from the mapping walk does:
    // fewer inliers and larger reprojection errors for a right pose, and wrong
    // poses from the retrieval's real mistakes rather than from altered pixels.
    std::vector<char> excluded_far = excluded;
    if (opt.distant_separation_spacings > 0) {
      HideCamerasNear(views, im.pose, opt.distant_separation_spacings * loc.camera_spacing(),
                      opt.distant_separation_deg, &excluded_far);
    }
    cv::Mat bgr = ReadPosedImagePixels(im, /*gray=*/false);
    if (bgr.empty()) throw Error(StatusCode::kIo, "cannot read " + im.path);
    cv::Mat mirrored, shuffled, cropped;
    cv::flip(bgr, mirrored, 1);
    shuffled = ShuffleTiles(bgr, 1000 + k);
    // A harder positive, closer to a query from another camera: the central
    // 60% of the view, darker (gamma 1.6). Same pose, shifted principal point.
    const cv::Rect crop(int(0.2 * bgr.cols), int(0.2 * bgr.rows), int(0.6 * bgr.cols),
                        int(0.6 * bgr.rows));
    {
      cv::Mat lut(1, 256, CV_8U);
      for (int i = 0; i < 256; ++i) lut.at<uint8_t>(i) = cv::saturate_cast<uint8_t>(255.0 * std::pow(i / 255.0, 1.6));
      cv::LUT(bgr(crop), lut, cropped);
    }
    const cv::Mat* imgs[kCalibrationVariants] = {&bgr, &mirrored, &shuffled, &cropped, &bgr};
    const char* kinds[kCalibrationVariants] = {"held-out", "mirrored", "shuffled", "cropped",
                                               "distant"};
    for (int v = 0; v < int(kCalibrationVariants); ++v) {
      if (v == kDistantView && opt.distant_separation_spacings <= 0) continue;
      loc.SetExcludedImages(v == kDistantView ? excluded_far : excluded);
      const vloc_image vi = ToVlocImage(*imgs[v]);
      vloc_camera cam = CameraOf(im.camera, v == 1);
      if (v == 3) {
        cam.cx -= crop.x;
        cam.cy -= crop.y;
      }
      // Half the held-out images carry a simulated accelerometer (the true down
      // direction tilted by about 1 degree), so the model sees both regimes.
      vloc_gravity g{};
      const vloc_gravity* gp = nullptr;
      if (map.gravity_known() && k % 2 == 0) {
        std::mt19937_64 rng(77 + k);
        std::normal_distribution<double> noise(0.0, 1.0 * M_PI / 180.0);
        Eigen::Vector3d down = im.pose.R * map.gravity_world();
        down = (Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitZ()) * down).normalized();
        if (v == 1) down.x() = -down.x();  // the mirror flips x
        g.struct_size = sizeof(g);
        g.kind = VLOC_GRAVITY_DIRECTION;
        for (int a = 0; a < 3; ++a) g.v[a] = down[a];
        gp = &g;
      }
      vloc_result r{};
      r.struct_size = sizeof(r);
      std::string error;
      LocalizeDetails d;
      const vloc_status s = capi::Localize(loc, vi, cam, gp, &r, &error, &d);
      if (s != VLOC_OK && s != VLOC_NOT_LOCALISED) throw Error(StatusCode(s), im.name + ": " + error);
      CalibrationSample& c = out[k][size_t(v)];
      c.image = im.name;
      c.kind = kinds[v];
      c.retrieval = d.retrieval_features;
      c.pose = d.pose_features;
      c.have_pose = d.have_pose;
      const bool has_candidate = !d.candidates.empty() && d.candidates[0].verified > 0;
      // Mirrored views match no real camera; shuffled ones keep the right image
      // but not its geometry, so only their retrieval can be right.
      c.retrieval_label = v != 1 && has_candidate && Covisibility(map, d.candidates[0].image, im) >= 0.25;
      if ((v == 0 || v == 3 || v == kDistantView) && d.have_pose) {
        c.error_m = PositionError(d.pose, im.pose);
        c.pose_label = c.error_m <= opt.pose_threshold_m &&
                       RotationErrorDeg(d.pose, im.pose) <= opt.pose_threshold_deg;
      }
    }
    progress.Advance();
  });
  progress.Finish();

  CalibrationReport rep;
  std::vector<const CalibrationSample*> all, fold[2];
  for (size_t k = 0; k < out.size(); ++k) {
    for (const CalibrationSample& c : out[k]) {
      if (c.kind.empty()) continue;  // a variant that is off
      rep.samples.push_back(c);
      all.push_back(&c);
      fold[k % 2].push_back(&c);
    }
  }
  size_t right_poses = 0, wrong_poses = 0;
  for (const CalibrationSample* c : all) {
    rep.retrieval_samples += 1;
    rep.pose_samples += c->have_pose;
    right_poses += c->have_pose && c->pose_label;
    wrong_poses += c->have_pose && !c->pose_label;
  }
  // The pose model is fitted on the samples that got a pose; with none, or with
  // only one kind of label, it would be empty or say the same for every query.
  if (rep.pose_samples == 0) {
    return {StatusCode::kNotLocalised,
            "no calibration sample got a pose (" + std::to_string(held.size()) +
                " mapping images held out): the confidence cannot be calibrated on this map"};
  }
  if (right_poses == 0 || wrong_poses == 0) {
    return {StatusCode::kNotLocalised,
            std::to_string(right_poses) + " right and " + std::to_string(wrong_poses) +
                " wrong poses among " + std::to_string(rep.pose_samples) +
                " calibration samples: the confidence needs both to be calibrated"};
  }
  size_t nr = 0, np = 0, no = 0, okr = 0, okp = 0;
  size_t oko[3] = {0, 0, 0}, false_loc[3] = {0, 0, 0};  // by combination
  double brier[3] = {0, 0, 0};
  for (int f = 0; f < 2; ++f) {
    if (fold[1 - f].empty()) continue;
    ConfidenceModel m = Fit(fold[1 - f]);
    for (const CalibrationSample* c : fold[f]) {
      ++nr;
      ++no;
      for (int comb = 0; comb < 3; ++comb) {
        m.combination = Combination(comb);
        const ConfidenceOutput o = Evaluate(m, c->retrieval, c->pose);
        const double overall = c->have_pose ? o.overall : 0.0;
        const bool localised = c->have_pose && overall >= m.threshold;
        oko[comb] += localised == bool(c->pose_label);
        false_loc[comb] += localised && !c->pose_label;
        brier[comb] += (overall - c->pose_label) * (overall - c->pose_label);
        if (comb) continue;
        okr += (o.retrieval >= 0.5) == bool(c->retrieval_label);
        if (c->have_pose) {
          ++np;
          okp += (o.pose >= 0.5) == bool(c->pose_label);
        }
      }
    }
  }
  auto share = [](double a, size_t b) { return b ? a / double(b) : 0.0; };
  rep.retrieval_accuracy = share(double(okr), nr);
  rep.pose_accuracy = share(double(okp), np);
  int best = 1;
  for (int comb = 0; comb < 3; ++comb) {
    rep.overall_accuracy[comb] = share(double(oko[comb]), no);
    rep.false_localised_rate[comb] = share(double(false_loc[comb]), no);
    rep.brier[comb] = share(brier[comb], no);
    if (rep.brier[comb] < rep.brier[best] - 1e-12) best = comb;
  }
  *model = Fit(all);
  model->combination = Combination(best);
  const std::string problem = model->Problem();
  if (!problem.empty()) return {StatusCode::kInternal, "the fitted confidence model is unusable: " + problem};
  rep.chosen = model->combination;
  if (report) *report = std::move(rep);
  return Status::Ok();
}

}  // namespace vloc
