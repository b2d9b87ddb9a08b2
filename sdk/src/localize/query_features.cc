#include "localize/query_features.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/timer.h"
#include "features/descriptor_codec.h"
#include "features/image_convert.h"
#include "features/sift.h"

namespace vloc {

void ExtractQueryFeatures(cv::Mat* gray, const Camera& camera, const MapView& map,
                          const SiftOptions& sift, const AdaptiveContrast* adapt,
                          QueryFeatures* out) {
  cv::Mat descriptors;
  ExtractQueryKeypoints(gray, camera, sift, adapt, out, &descriptors);
  EncodeQueryCodes(descriptors, map, out);
}

void EncodeQueryCodes(const cv::Mat& descriptors, const MapView& map, QueryFeatures* out) {
  const size_t nq = out->size();
  out->codes.assign(nq * map.descriptor_dim(), 0);
  if (nq > 0) EncodeDescriptors(map.codec(), descriptors.ptr<float>(0), nq, out->codes.data());
}

void ExtractQueryKeypoints(cv::Mat* gray, const Camera& camera, const SiftOptions& sift,
                           const AdaptiveContrast* adapt, QueryFeatures* out,
                           cv::Mat* descriptors) {
  // ExtractSift(*gray, sift) in two steps, so the grey image can go in
  // between: on the working image with no further resizing, keypoints come
  // back in its pixels exactly (WorkingToOriginal at scale 1 is exact in
  // floating point), and are then mapped to the original image as it would.
  cv::Mat working;
  const double s = ResizeToWorking(*gray, sift.max_image_size, &working);
  gray->release();
  SiftOptions as_given = sift;
  as_given.max_image_size = 0;
  // vloc's SIFT keeps its candidates down to the floor, so a lower threshold
  // reselects from the same pyramid instead of building it again.
  if (adapt != nullptr) as_given.scan_contrast_threshold = adapt->floor;
  SiftFeatures sf;
  ExtractSift(working, as_given, &sf);
  out->extractions = 1;
  // A frame poor in features: the same working image, at a lower threshold.
  if (adapt != nullptr) {
    const double enough = adapt->trigger_ratio * double(as_given.max_features);
    while (double(sf.keypoints.size()) < enough && out->extractions <= adapt->max_redetections &&
           as_given.contrast_threshold > adapt->floor) {
      as_given.contrast_threshold =
          std::max(adapt->floor, as_given.contrast_threshold * adapt->step);
      if (!ReselectSift(as_given, &sf)) ExtractSift(working, as_given, &sf);
      ++out->extractions;
    }
  }
  out->contrast_threshold = as_given.contrast_threshold;
  working.release();
  out->original_px.clear();
  out->work_px.clear();
  out->angle_deg.clear();
  AppendWorkingKeypoints(sf.keypoints, s, camera, out);
  *descriptors = std::move(sf.descriptors);
}

void AppendWorkingKeypoints(const std::vector<cv::KeyPoint>& keypoints, double s,
                            const Camera& camera, QueryFeatures* out) {
  const size_t nq = keypoints.size();
  std::vector<cv::Point2f> q_px(nq);
  for (size_t i = 0; i < nq; ++i) q_px[i] = WorkingToOriginal(keypoints[i].pt, s);
  out->original_px.insert(out->original_px.end(), q_px.begin(), q_px.end());
  if (camera.has_distortion && nq > 0) {
    const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const cv::Vec4d dist(camera.k1, camera.k2, camera.p1, camera.p2);
    std::vector<cv::Point2f> und;
    cv::undistortPoints(q_px, und, K, dist, cv::noArray(), K);
    q_px = und;
  }
  out->scale = s;
  for (size_t i = 0; i < nq; ++i) {
    out->work_px.push_back((Eigen::Vector2d(q_px[i].x, q_px[i].y).array() + 0.5) * s - 0.5);
    out->angle_deg.push_back(keypoints[i].angle);
  }
  out->K = Camera{camera.fx * s, camera.fy * s, (camera.cx + 0.5) * s - 0.5,
                    (camera.cy + 0.5) * s - 0.5};
}

SiftOptions QuerySiftOptions(const LocalizerOptions& o, bool for_prior, SiftImpl impl,
                             SiftScratch* scratch) {
  SiftOptions sift;
  sift.max_image_size = for_prior ? o.prior_max_image_size : o.max_image_size;
  sift.max_features = for_prior ? o.prior_max_features : o.max_features;
  sift.scratch = scratch;
  sift.impl = impl;
  sift.fine_octave = o.fine_octave && !for_prior;  // the prior path stays cheap (types.h)
  return sift;
}

Status ExtractQuery(const ImageView& image, const Camera& camera, const SiftOptions& sift,
                    QueryFeatures* out, cv::Mat* descriptors, LocalizeResult* result,
                    void (*stage)(void* user, const char* name), void* stage_user) {
  Timer t;
  cv::Mat gray;
  const Status cs = ImageToGray(image, &gray);
  if (!cs.ok()) return {StatusCode::kInvalidArgument, cs.message};
  result->times.convert_ms += t.LapMs();
  if (stage != nullptr) stage(stage_user, "convert");
  const AdaptiveContrast adapt;  // frames poor in features are extracted again, lower
  *out = QueryFeatures();
  ExtractQueryKeypoints(&gray, camera, sift, &adapt, out, descriptors);  // releases gray
  result->num_features = uint32_t(out->size());
  result->contrast_threshold = out->contrast_threshold;
  result->extractions += out->extractions;
  result->times.extract_ms += t.LapMs();
  if (stage != nullptr) stage(stage_user, "extract");
  return Status::Ok();
}

Status ExtractTiltedKeypoints(const ImageView& image, const Camera& camera,
                              const SiftOptions& sift, TiltAxis axis, QueryFeatures* q,
                              cv::Mat* descriptors, LocalizeResult* result) {
  Timer t;
  cv::Mat gray, working, tilted;
  const Status cs = ImageToGray(image, &gray);
  if (!cs.ok()) return {StatusCode::kInvalidArgument, cs.message};
  const double s = ResizeToWorking(gray, sift.max_image_size, &working);
  gray.release();
  const bool rows = axis == TiltAxis::kRows;
  const cv::Size size(rows ? working.cols : int(std::lround(working.cols * kTilt)),
                      rows ? int(std::lround(working.rows * kTilt)) : working.rows);
  cv::resize(working, tilted, size, 0, 0, cv::INTER_AREA);  // area: the squash is anti-aliased
  const double tx = double(size.width) / working.cols, ty = double(size.height) / working.rows;
  working.release();
  SiftOptions o = sift;
  o.max_image_size = 0;
  o.max_features = std::max<uint32_t>(1, sift.max_features / 2);
  o.contrast_threshold = q->contrast_threshold;  // as low as the frame needed
  SiftFeatures sf;
  ExtractSift(tilted, o, &sf);
  for (cv::KeyPoint& k : sf.keypoints) {  // back to working pixels
    k.pt.x = float((k.pt.x + 0.5) / tx - 0.5);
    k.pt.y = float((k.pt.y + 0.5) / ty - 0.5);
  }
  AppendWorkingKeypoints(sf.keypoints, s, camera, q);
  *descriptors = std::move(sf.descriptors);
  result->num_features = uint32_t(q->size());
  result->extractions += 1;
  result->times.extract_ms += t.LapMs();
  return Status::Ok();
}

Status AppendTiltedFeatures(const ImageView& image, const Camera& camera, const SiftOptions& sift,
                            TiltAxis axis, const MapView& map, QueryFeatures* q,
                            LocalizeResult* result) {
  const size_t before = q->size();
  cv::Mat added;
  const Status st = ExtractTiltedKeypoints(image, camera, sift, axis, q, &added, result);
  if (!st.ok()) return st;
  Timer t;
  const size_t n = q->size() - before, dim = map.descriptor_dim();
  q->codes.resize((before + n) * dim, 0);
  if (n > 0) EncodeDescriptors(map.codec(), added.ptr<float>(0), n, &q->codes[before * dim]);
  result->times.extract_ms += t.LapMs();
  return Status::Ok();
}

}  // namespace vloc
