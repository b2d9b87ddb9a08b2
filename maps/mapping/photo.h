// Reading photos as vloc's inputs describe them. COLMAP and kapture give the
// intrinsics of the pixels as stored in the file, so every reader in the
// project reads those raw pixels (EXIF orientation ignored, as COLMAP does).
// Turning a photo the way its EXIF Orientation asks is an explicit choice
// (vloc-localize --exif-orientation), and then the intrinsics turn with it.
// An image whose size is not its camera's is an error: never stretched.
#ifndef VLOC_MAPPING_PHOTO_H_
#define VLOC_MAPPING_PHOTO_H_

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "mapping/kapture.h"
#include "vloc/vloc.h"

namespace vloc {

// cv::imread / cv::imdecode flags for the stored pixels: 8-bit BGR (or grey),
// EXIF orientation ignored. Every image reader of the project uses these.
int RawPixelsFlags(bool gray);
cv::Mat ReadImagePixels(const std::string& path, bool gray = false);

// What the EXIF block of a photo says about its geometry (libexif).
struct ExifGeometry {
  int orientation = 0;                 // 1..8; 0 when absent or out of range
  double focal_length_mm = 0;          // FocalLength
  double focal_length_35mm = 0;        // FocalLengthIn35mmFilm
  double focal_plane_x_px_per_mm = 0;  // FocalPlaneXResolution / unit, in pixels per mm
};
ExifGeometry ReadExifGeometry(const std::string& path);
ExifGeometry ParseExifGeometry(const uint8_t* data, size_t size);  // a JPEG file's bytes

// Intrinsics of a `width` x `height` image from its EXIF focal length:
// FocalLengthIn35mmFilm (f_px = f35 * image diagonal / 43.27 mm, the 35 mm
// frame's diagonal, as CIPA DC-008 defines the equivalent), else FocalLength x
// FocalPlaneXResolution. Principal point at the image centre ((w-1)/2,
// (h-1)/2, pixel centres at integers), no distortion. False, with `error`
// saying what is missing, when neither is there. `source` names the tags used.
bool IntrinsicsFromExif(const ExifGeometry& exif, int width, int height, vloc_camera* camera,
                        std::string* source, std::string* error);

// EXIF orientation o (1..8) as the pixel map of the stored image (w x h) to
// the image as shown: shown = A * stored + b, A a signed permutation.
struct ExifTurn {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  int width = 0, height = 0;  // of the image as shown
  bool mirrored() const { return A.determinant() < 0; }
};
ExifTurn ExifOrientationTurn(int orientation, int width, int height);
// The image as shown (cv::flip / cv::rotate / cv::transpose).
cv::Mat TurnImage(const cv::Mat& stored, int orientation);
// The camera of the image as shown, for a camera of the stored image. Camera
// frames: x_shown = M x_stored with M = [A 0; 0 1]; fx/fy and cx/cy swap, and
// a flipped axis mirrors its principal point (c' = w - 1 - c). The tangential
// coefficients turn as the vector (p2, p1); k1, k2 are unchanged. A mirrored
// turn (det A = -1) makes M a reflection: a mirror image, which no camera takes.
vloc_camera TurnCamera(const vloc_camera& stored, const ExifTurn& turn);

// The error for an image whose size is not its camera's: names both sizes and
// what to do (`turning`: --exif-orientation was given, so it is not suggested).
Status CheckImageSize(const std::string& path, int width, int height, const CameraIntrinsics& camera,
                      const std::string& camera_id, bool turning = false);

// Where a query's intrinsics come from (vloc-localize --intrinsics).
enum class IntrinsicsFrom { kKapture, kExif };

struct PhotoOptions {
  bool exif_orientation = false;  // turn image and intrinsics as EXIF Orientation says
  IntrinsicsFrom intrinsics = IntrinsicsFrom::kKapture;
};

struct Photo {
  cv::Mat bgr;  // 8-bit BGR, what vloc_localize gets
  vloc_camera camera{};
  int exif_orientation = 0;             // as in the file (0: none)
  bool turned = false;                  // --exif-orientation applied a turn
  Eigen::Matrix3d shown_from_stored = Eigen::Matrix3d::Identity();  // M
  std::string intrinsics = "kapture";   // "kapture" or "exif"
  std::string intrinsics_detail;        // e.g. "FocalLengthIn35mmFilm 28 mm"
};

// Reads `im` for localisation: raw pixels; checks the size against the
// camera; with `opt.exif_orientation` turns the image and the camera together
// (a mirroring orientation, 2, 4, 5 or 7, is refused: the view it asks for is
// a mirror image); with IntrinsicsFrom::kExif takes the intrinsics from EXIF.
// Errors name the image and say what to do. A truncated JPEG (no end-of-image
// marker after its scans) is refused rather than localised from grey fill.
Status LoadPhoto(const PosedImage& im, const PhotoOptions& opt, Photo* out);

// The pose the localizer gave for the image as shown, as the pose of the
// stored image's camera (the sensor kapture describes, whose trajectory the
// ground truth gives): R_stored = M^T R_shown, t_stored = M^T t_shown.
void PoseToStoredCamera(const Photo& photo, vloc_result* result);
// A gravity given in the stored camera's frame, in the frame of the image as shown.
void GravityToShownCamera(const Photo& photo, vloc_gravity* gravity);

// A JPEG whose scans end without the end-of-image marker (the file was cut).
// False for anything that is not a JPEG.
bool IsTruncatedJpeg(const std::vector<uint8_t>& bytes);

}  // namespace vloc

#endif  // VLOC_MAPPING_PHOTO_H_
