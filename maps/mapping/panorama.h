// Maps from panoramas (the SPRING D2.1 report, after InLoc): each
// equirectangular panorama with a known pose becomes 36 perspective cutouts,
// 12 yaws (every 30 degrees) times 3 pitches (-30, 0, +30 degrees), each with a
// 60-degree field of view, and every cutout is a database image of its own
// that shares its panorama's centre. The builder never pairs two cutouts of
// one panorama for triangulation (they have no baseline): their depth comes
// from the other panoramas.
//
// Conventions. A panorama's camera frame is kapture's (x right, y down, z
// forward); its pose is world to that frame. Pixel (u, v) of a W x H
// panorama (W = 2H) looks at longitude lon = 2 pi (u + 0.5) / W - pi (0 at
// the centre column, along +z; positive towards +x) and latitude
// lat = pi / 2 - pi (v + 0.5) / H (positive up, towards -y): the ray
// (cos lat sin lon, -sin lat, cos lat cos lon). Cutout k has yaw 30 (k % 12)
// - 180 degrees (the centre column's longitude) and pitch -30, 0, +30 for
// k / 12 = 0, 1, 2 (positive up); it is square, W / 6 pixels a side (the
// panorama's resolution at its centre), a pinhole with no distortion.
#ifndef VLOC_MAPPING_PANORAMA_H_
#define VLOC_MAPPING_PANORAMA_H_

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

#include "common/status.h"
#include "mapping/kapture.h"

namespace vloc {

constexpr int kCutoutYaws = 12;
constexpr int kCutoutPitches = 3;
constexpr int kCutoutsPerPanorama = kCutoutYaws * kCutoutPitches;
constexpr double kCutoutFovDeg = 60.0;

struct CutoutView {
  double yaw_deg = 0, pitch_deg = 0;
};
CutoutView CutoutOf(int cutout);

// The rotation from cutout camera coordinates to panorama camera coordinates:
// x_panorama = R x_cutout.
Eigen::Matrix3d CutoutToPanorama(const CutoutView& view);

// Replaces every image whose camera is EQUIRECTANGULAR with its 36 cutouts, in
// place and in order (a panorama's cutouts follow one another, k = 0..35), named
// "<name>#yaw<+YYY>pitch<+PP>". *panoramas (optional) receives how many there were.
// A panorama whose width is not a multiple of 6 pixels at least 96 wide is
// kInvalidArgument naming it.
Status ExpandPanoramas(ImageDataset* ds, size_t* panoramas = nullptr);

// A cutout's pixels from its panorama's (grey or BGR, of the panorama's size),
// sampled bilinearly, wrapping round in longitude.
cv::Mat CutoutPixels(const cv::Mat& panorama, const PosedImage& cutout);

// What the builder and the calibration read for an image: the file's raw
// pixels, or for a cutout its panorama's (decoded once per panorama and thread,
// not 36 times) cut. Empty when the file does not read, or is not the size its
// panorama's camera says (then *why says so).
cv::Mat ReadPosedImagePixels(const PosedImage& image, bool gray, std::string* why = nullptr);

}  // namespace vloc

#endif  // VLOC_MAPPING_PANORAMA_H_
