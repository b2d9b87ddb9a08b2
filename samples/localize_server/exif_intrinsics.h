// Intrinsics from a JPEG's EXIF focal length (libexif), for a request that
// gives none. The rule is vloc-localize --intrinsics exif's
// (maps/mapping/photo.cc, kept apart since the samples build against the
// installed public headers only): FocalLengthIn35mmFilm, f_px = f35 * image
// diagonal / 43.27 mm (the 35 mm frame's diagonal); else FocalLength x
// FocalPlaneXResolution. Principal point at the image centre, no distortion.
#ifndef VLOC_SAMPLES_EXIF_INTRINSICS_H_
#define VLOC_SAMPLES_EXIF_INTRINSICS_H_

#include <libexif/exif-data.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "vloc/vloc.h"

namespace exif_intrinsics {

inline double Number(ExifContent* c, ExifTag tag, ExifByteOrder order) {
  ExifEntry* e = exif_content_get_entry(c, tag);
  if (!e || e->components < 1) return 0;
  if (e->format == EXIF_FORMAT_RATIONAL && e->size >= 8) {
    const ExifRational r = exif_get_rational(e->data, order);
    return r.denominator ? double(r.numerator) / r.denominator : 0;
  }
  if (e->format == EXIF_FORMAT_SHORT && e->size >= 2) return exif_get_short(e->data, order);
  return 0;
}

// False, with `error` saying what is missing, when the EXIF gives no focal length.
inline bool FromJpeg(const std::string& bytes, int width, int height, vloc_camera* cam,
                     std::string* error) {
  ExifData* ed = bytes.size() < 0xffffffffu
                     ? exif_data_new_from_data(reinterpret_cast<const unsigned char*>(bytes.data()),
                                               unsigned(bytes.size()))
                     : nullptr;
  double f35 = 0, fmm = 0, xres = 0, unit = 2;
  if (ed) {
    const ExifByteOrder o = exif_data_get_byte_order(ed);
    ExifContent* ex = ed->ifd[EXIF_IFD_EXIF];
    f35 = Number(ex, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM, o);
    fmm = Number(ex, EXIF_TAG_FOCAL_LENGTH, o);
    xres = Number(ex, EXIF_TAG_FOCAL_PLANE_X_RESOLUTION, o);
    if (exif_content_get_entry(ex, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT)) {
      unit = Number(ex, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT, o);
    }
    exif_data_unref(ed);
  }
  const double mm_per_unit = unit == 3 ? 10.0 : unit == 4 ? 1.0 : unit == 5 ? 1e-3 : 25.4;
  double f = 0;
  if (f35 > 0) {
    f = f35 * std::hypot(double(width), double(height)) / std::hypot(36.0, 24.0);
  } else if (fmm > 0 && xres > 0) {
    f = fmm * xres / mm_per_unit;
  } else {
    *error = "missing fx, fy, cx, cy: give the intrinsics (pixels of the image sent) as query "
             "parameters or form fields; the image has no EXIF focal length to take them from "
             "(FocalLengthIn35mmFilm, or FocalLength with FocalPlaneXResolution)";
    return false;
  }
  const double longer = std::max(width, height);
  if (!std::isfinite(f) || f < 0.05 * longer || f > 50 * longer) {
    *error = "the image's EXIF focal length gives " + std::to_string(f) + " px for a " +
             std::to_string(width) + "x" + std::to_string(height) +
             " image, which no camera has: give fx, fy, cx, cy";
    return false;
  }
  *cam = vloc_camera{};
  cam->struct_size = sizeof(*cam);
  cam->fx = cam->fy = f;
  cam->cx = (width - 1) / 2.0;
  cam->cy = (height - 1) / 2.0;
  return true;
}

}  // namespace exif_intrinsics

#endif  // VLOC_SAMPLES_EXIF_INTRINSICS_H_
