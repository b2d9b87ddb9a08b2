// Trains a map's confidence model (Liang et al., IPIN 2013, section IV) from the map's own
// mapping images, so nothing external is needed: each held-out mapping image is
// localised with itself excluded from the candidates (a positive when the pose
// comes out right), and two altered copies that no real camera could have taken
// are localised as negatives (Liang et al., IPIN 2013, use 50 images from elsewhere): the image
// mirrored left-right, and the image cut into a 4x4 grid of shuffled tiles. A
// darker central crop of each adds a harder positive, and the same image with
// the mapping cameras near it hidden as well (the distant view) a positive, or
// a real mistake, like those of a query taken away from the mapping walk.
#ifndef VLOC_MAPPING_CALIBRATE_H_
#define VLOC_MAPPING_CALIBRATE_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "confidence/confidence.h"
#include "map/map_reader.h"
#include "mapping/kapture.h"
#include "vloc/vloc.h"

namespace vloc {

struct CalibrationOptions {
  uint32_t max_holdout = 150;       // mapping images localised (evenly spaced)
  double pose_threshold_m = 1.0;    // a pose is "right" within this and...
  double pose_threshold_deg = 10.0; // ...and this: (1 m, 10 deg), the looser of the benchmark thresholds
  // A held-out image also hides the mapping images that nearly duplicate it:
  // centre within this distance and optical axis within this angle (a dense
  // robot log's neighbouring frames). 0 hides the image alone.
  double holdout_separation_m = 0.3;
  double holdout_separation_deg = 15.0;
  // Each held-out image is localised once more with the mapping cameras near
  // it hidden too (calibrate.cc, the distant view): centre within this many
  // camera spacings (the map's median nearest-neighbour distance) and optical
  // axis within distant_separation_deg. 0 leaves that view out.
  double distant_separation_spacings = 8.0;
  double distant_separation_deg = 45.0;
  unsigned threads = 0;
  bool quiet = false;
  vloc_localizer_options localizer{};  // as the app will run it
};

struct CalibrationSample {
  std::string image;
  std::string kind;  // "held-out", "mirrored", "shuffled", "cropped", "distant"
  RetrievalFeatures retrieval{};
  PoseFeatures pose{};
  bool have_pose = false;
  int retrieval_label = 0;  // best candidate overlaps the true view
  int pose_label = 0;       // pose within the thresholds
  double error_m = 0;
};

struct CalibrationReport {
  std::vector<CalibrationSample> samples;
  // Two-fold cross-validated label accuracy (folds by held-out image).
  double retrieval_accuracy = 0, pose_accuracy = 0;
  // By combination (confidence.h: mean, product, pose): label accuracy, false
  // 'localised' rate and Brier score of the overall confidence, cross-validated.
  double overall_accuracy[3] = {0, 0, 0};
  double false_localised_rate[3] = {0, 0, 0};
  double brier[3] = {0, 0, 0};
  Combination chosen = Combination::kProduct;
  size_t retrieval_samples = 0, pose_samples = 0;
};

// Each held-out image is localised against the others: with fewer mapping
// images than this there is too little to learn from.
constexpr size_t kMinCalibrationImages = 4;

// kNotLocalised when the data cannot calibrate a model (fewer than
// kMinCalibrationImages images, no sample with a pose, or no right or no wrong
// pose among them): `model` is left as it was. Other codes for other failures.
Status Calibrate(const MapView& map, const ImageDataset& mapping, const CalibrationOptions& opt,
                 ConfidenceModel* model, CalibrationReport* report);

}  // namespace vloc

#endif  // VLOC_MAPPING_CALIBRATE_H_
