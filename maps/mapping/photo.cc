#include "mapping/photo.h"

#include "mapping/api_glue.h"

#include <libexif/exif-data.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace vloc {

int RawPixelsFlags(bool gray) {
  return (gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR) | cv::IMREAD_IGNORE_ORIENTATION;
}

cv::Mat ReadImagePixels(const std::string& path, bool gray) {
  try {
    return cv::imread(path, RawPixelsFlags(gray));
  } catch (const cv::Exception&) {
    return cv::Mat();  // OpenCV throws on some corrupt headers; same as unreadable
  }
}

namespace {

bool ReadBytes(const std::string& path, std::vector<uint8_t>* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}

double Rational(const ExifEntry* e, ExifByteOrder order) {
  if (!e || e->format != EXIF_FORMAT_RATIONAL || e->components < 1 || e->size < 8) return 0;
  const ExifRational r = exif_get_rational(e->data, order);
  return r.denominator ? double(r.numerator) / double(r.denominator) : 0;
}

int Short(const ExifEntry* e, ExifByteOrder order) {
  if (!e || e->components < 1) return 0;
  if (e->format == EXIF_FORMAT_SHORT && e->size >= 2) return exif_get_short(e->data, order);
  if (e->format == EXIF_FORMAT_LONG && e->size >= 4) return int(exif_get_long(e->data, order));
  return 0;
}

}  // namespace

ExifGeometry ParseExifGeometry(const uint8_t* data, size_t size) {
  ExifGeometry g;
  if (!data || size < 4 || size > 0xffffffffu) return g;
  ExifData* ed = exif_data_new_from_data(data, unsigned(size));
  if (!ed) return g;
  const ExifByteOrder order = exif_data_get_byte_order(ed);
  const int o = Short(exif_content_get_entry(ed->ifd[EXIF_IFD_0], EXIF_TAG_ORIENTATION), order);
  g.orientation = o >= 1 && o <= 8 ? o : 0;
  ExifContent* ex = ed->ifd[EXIF_IFD_EXIF];
  g.focal_length_mm = Rational(exif_content_get_entry(ex, EXIF_TAG_FOCAL_LENGTH), order);
  g.focal_length_35mm = Short(exif_content_get_entry(ex, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM), order);
  const double xres = Rational(exif_content_get_entry(ex, EXIF_TAG_FOCAL_PLANE_X_RESOLUTION), order);
  // FocalPlaneResolutionUnit: 2 inch (the default), 3 cm; 4 mm and 5 um are
  // written by some cameras outside the standard.
  const int unit = Short(exif_content_get_entry(ex, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT), order);
  const double mm_per_unit = unit == 3 ? 10.0 : unit == 4 ? 1.0 : unit == 5 ? 1e-3 : 25.4;
  g.focal_plane_x_px_per_mm = xres > 0 ? xres / mm_per_unit : 0;
  exif_data_unref(ed);
  if (!std::isfinite(g.focal_length_mm) || g.focal_length_mm < 0) g.focal_length_mm = 0;
  if (!std::isfinite(g.focal_plane_x_px_per_mm)) g.focal_plane_x_px_per_mm = 0;
  return g;
}

ExifGeometry ReadExifGeometry(const std::string& path) {
  std::vector<uint8_t> bytes;
  if (!ReadBytes(path, &bytes)) return {};
  return ParseExifGeometry(bytes.data(), bytes.size());
}

bool IntrinsicsFromExif(const ExifGeometry& exif, int width, int height, vloc_camera* camera,
                        std::string* source, std::string* error) {
  double f = 0;
  char buf[160];
  if (exif.focal_length_35mm > 0) {
    // The 35 mm frame is 36 x 24 mm: its diagonal is 43.27 mm.
    f = exif.focal_length_35mm * std::hypot(double(width), double(height)) / std::hypot(36.0, 24.0);
    std::snprintf(buf, sizeof(buf), "FocalLengthIn35mmFilm %.0f mm", exif.focal_length_35mm);
  } else if (exif.focal_length_mm > 0 && exif.focal_plane_x_px_per_mm > 0) {
    f = exif.focal_length_mm * exif.focal_plane_x_px_per_mm;
    std::snprintf(buf, sizeof(buf), "FocalLength %.3g mm x FocalPlaneXResolution %.4g px/mm",
                  exif.focal_length_mm, exif.focal_plane_x_px_per_mm);
  } else {
    *error = exif.focal_length_mm > 0
                 ? "its EXIF has FocalLength but neither FocalLengthIn35mmFilm nor "
                   "FocalPlaneXResolution, so the focal length in pixels is unknown"
                 : "it has no EXIF focal length (FocalLengthIn35mmFilm, or FocalLength with "
                   "FocalPlaneXResolution)";
    return false;
  }
  // A focal length outside 0.05..50 image widths is not a camera's.
  const double longer = std::max(width, height);
  if (!std::isfinite(f) || f < 0.05 * longer || f > 50 * longer) {
    *error = std::string("its EXIF focal length (") + buf + ") gives " + std::to_string(f) +
             " px for a " + std::to_string(width) + "x" + std::to_string(height) +
             " image, which no camera has";
    return false;
  }
  *camera = vloc_camera{};
  camera->struct_size = sizeof(*camera);
  camera->fx = camera->fy = f;
  camera->cx = (width - 1) / 2.0;
  camera->cy = (height - 1) / 2.0;
  *source = buf;
  return true;
}

ExifTurn ExifOrientationTurn(int o, int w, int h) {
  ExifTurn t;
  const bool swap = o >= 5 && o <= 8;
  t.width = swap ? h : w;
  t.height = swap ? w : h;
  // Rows of A: which stored axis each shown axis takes, with its sign.
  //   shown (u', v') from stored (u, v):
  //   1 (u, v)  2 (w-1-u, v)  3 (w-1-u, h-1-v)  4 (u, h-1-v)
  //   5 (v, u)  6 (h-1-v, u)  7 (h-1-v, w-1-u)  8 (v, w-1-u)
  switch (o) {
    case 2: t.A << -1, 0, 0, 1; t.b << w - 1, 0; break;
    case 3: t.A << -1, 0, 0, -1; t.b << w - 1, h - 1; break;
    case 4: t.A << 1, 0, 0, -1; t.b << 0, h - 1; break;
    case 5: t.A << 0, 1, 1, 0; t.b << 0, 0; break;
    case 6: t.A << 0, -1, 1, 0; t.b << h - 1, 0; break;
    case 7: t.A << 0, -1, -1, 0; t.b << h - 1, w - 1; break;
    case 8: t.A << 0, 1, -1, 0; t.b << 0, w - 1; break;
    default: break;  // 1, or none
  }
  return t;
}

cv::Mat TurnImage(const cv::Mat& s, int o) {
  cv::Mat out;
  switch (o) {
    case 2: cv::flip(s, out, 1); break;
    case 3: cv::rotate(s, out, cv::ROTATE_180); break;
    case 4: cv::flip(s, out, 0); break;
    case 5: cv::transpose(s, out); break;
    case 6: cv::rotate(s, out, cv::ROTATE_90_CLOCKWISE); break;
    case 7: {
      cv::Mat t;
      cv::transpose(s, t);
      cv::flip(t, out, -1);
      break;
    }
    case 8: cv::rotate(s, out, cv::ROTATE_90_COUNTERCLOCKWISE); break;
    default: out = s; break;
  }
  return out;
}

vloc_camera TurnCamera(const vloc_camera& s, const ExifTurn& t) {
  vloc_camera c = s;
  const Eigen::Vector2d f(s.fx, s.fy), p(s.cx, s.cy);
  // u' = A_i. (u, v) + b_i with u = fx x + cx, and x' = A x in normalised
  // units: the sign of A goes into the frame, so both focals stay positive.
  const Eigen::Vector2d c2 = t.A * p + t.b;
  const Eigen::Matrix2d absA = t.A.cwiseAbs();
  const Eigen::Vector2d f2 = absA * f;
  c.fx = f2.x();
  c.fy = f2.y();
  c.cx = c2.x();
  c.cy = c2.y();
  const Eigen::Vector2d q = t.A * Eigen::Vector2d(s.p2, s.p1);
  c.p2 = q.x();
  c.p1 = q.y();
  return c;
}

Status CheckImageSize(const std::string& path, int width, int height, const CameraIntrinsics& camera,
                      const std::string& camera_id, bool turning) {
  if (uint32_t(width) == camera.width && uint32_t(height) == camera.height) return Status::Ok();
  std::string hint;
  if (uint32_t(width) == camera.height && uint32_t(height) == camera.width) {
    hint = turning ? "; the image is turned 90 degrees from its camera: with --exif-orientation "
                     "the camera is still that of the pixels as stored in the file, and turns "
                     "with them"
                   : "; the image is turned 90 degrees from its camera: give the camera of the "
                     "pixels as stored in the file (vloc reads them without EXIF rotation), or "
                     "turn both with --exif-orientation";
  } else {
    hint = "; vloc never stretches an image to its camera: give the camera of this image (for a "
           "resized copy, its intrinsics scaled by the same factor) or the original image";
  }
  return {StatusCode::kInvalidArgument,
          "image '" + path + "' is " + std::to_string(width) + "x" + std::to_string(height) +
              " but its camera '" + camera_id + "' is " + std::to_string(camera.width) + "x" +
              std::to_string(camera.height) + hint};
}

bool IsTruncatedJpeg(const std::vector<uint8_t>& b) {
  const size_t n = b.size();
  if (n < 2 || b[0] != 0xFF || b[1] != 0xD8) return false;
  size_t i = 2;
  bool scanned = false;
  while (i + 1 < n) {
    if (b[i] != 0xFF) {
      if (!scanned) return true;  // garbage where a marker should be: not a whole JPEG
      ++i;                        // entropy-coded data of the last scan
      continue;
    }
    const uint8_t m = b[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    if (m == 0xD9) return false;  // end of image
    if (m == 0x00 || (m >= 0xD0 && m <= 0xD7)) {  // stuffed byte or restart marker
      i += 2;
      continue;
    }
    if (i + 3 >= n) return true;
    const size_t len = (size_t(b[i + 2]) << 8) | b[i + 3];
    if (len < 2) return true;
    i += 2 + len;  // the segment, APP1 (EXIF, with its own thumbnail's markers) included
    if (m == 0xDA) scanned = true;
  }
  return true;
}

Status LoadPhoto(const PosedImage& im, const PhotoOptions& opt, Photo* out) {
  *out = Photo();
  std::vector<uint8_t> bytes;
  if (!ReadBytes(im.path, &bytes)) return {StatusCode::kIo, "cannot read " + im.path};
  if (IsTruncatedJpeg(bytes)) {
    return {StatusCode::kInvalidArgument,
            "image '" + im.path + "' is a truncated JPEG (its scans end without the end-of-image "
            "marker): the file is incomplete; copy it again"};
  }
  try {
    out->bgr = cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8UC1, bytes.data()), RawPixelsFlags(false));
  } catch (const cv::Exception&) {
    out->bgr.release();
  }
  if (out->bgr.empty()) {
    return {StatusCode::kIo, "cannot read " + im.path + " (not an image OpenCV can decode, or corrupt)"};
  }
  const ExifGeometry exif = ParseExifGeometry(bytes.data(), bytes.size());
  out->exif_orientation = exif.orientation;
  const int w = out->bgr.cols, h = out->bgr.rows;
  if (opt.intrinsics == IntrinsicsFrom::kExif) {
    std::string error;
    if (!IntrinsicsFromExif(exif, w, h, &out->camera, &out->intrinsics_detail, &error)) {
      return {StatusCode::kInvalidArgument,
              "image '" + im.path + "' has no intrinsics: " + error +
                  "; give them in the kapture sensors.txt (leave out --intrinsics exif)"};
    }
    out->intrinsics = "exif";
  } else {
    const Status st = CheckImageSize(im.path, w, h, im.camera, im.sensor_id, opt.exif_orientation);
    if (!st.ok()) return st;
    out->camera = ToVlocCamera(im.camera);
  }
  if (opt.exif_orientation && exif.orientation > 1) {
    const ExifTurn turn = ExifOrientationTurn(exif.orientation, w, h);
    if (turn.mirrored()) {
      return {StatusCode::kInvalidArgument,
              "image '" + im.path + "' has EXIF orientation " + std::to_string(exif.orientation) +
                  ", which shows it mirrored: a mirror image is no camera's view, so it cannot be "
                  "localised turned; leave out --exif-orientation to localise the pixels as stored"};
    }
    out->bgr = TurnImage(out->bgr, exif.orientation);
    out->camera = TurnCamera(out->camera, turn);
    out->shown_from_stored.setIdentity();
    out->shown_from_stored.topLeftCorner<2, 2>() = turn.A;
    out->turned = true;
  }
  return Status::Ok();
}

void PoseToStoredCamera(const Photo& photo, vloc_result* r) {
  if (!photo.turned) return;
  const Eigen::Matrix3d MT = photo.shown_from_stored.transpose();
  const Eigen::Quaterniond q(r->qw, r->qx, r->qy, r->qz);
  const Eigen::Quaterniond qs(MT * q.normalized().toRotationMatrix());
  const Eigen::Vector3d t = MT * Eigen::Vector3d(r->tx, r->ty, r->tz);
  r->qw = qs.w();
  r->qx = qs.x();
  r->qy = qs.y();
  r->qz = qs.z();
  r->tx = t.x();
  r->ty = t.y();
  r->tz = t.z();
}

void GravityToShownCamera(const Photo& photo, vloc_gravity* g) {
  if (!photo.turned) return;
  const Eigen::Vector3d v = photo.shown_from_stored * Eigen::Vector3d(g->v[0], g->v[1], g->v[2]);
  for (int k = 0; k < 3; ++k) g->v[k] = v[k];
}

}  // namespace vloc
