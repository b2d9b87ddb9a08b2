// Continuous localisation (issue 11): a pose for every frame of a sequence.
// Per frame the tracker
//   - predicts the pose: from the app's relative motion when it passes one
//     (its visual-inertial or wheel odometry), else with constant velocity;
//   - localises with that prediction as the prior (localize/guided.h), and
//     globally when it has no track, and now and then to catch a drift or a
//     lock onto a look-alike;
//   - fuses the fix with the prediction in a light filter: per axis, a
//     constant-velocity Kalman filter on the camera centre, and one on the
//     rotation's error angle and angular velocity; a fix farther from the
//     prediction than the gate contradicts the motion and is not fused.
// States, per frame:
//   tracking     the frame's fix agreed with the motion and was fused
//   relocalised  the pose comes from a global fix, not (yet) confirmed by the
//                motion: after a start, a loss, or a jump two fixes agreed on
//   predicted    no usable fix this frame (dark, blurred, or a fix that
//                contradicts the motion while the track holds): the motion
//                prediction, for at most max_prediction_s after the last
//                fused fix (max_prediction_with_motion_s with the app's motion)
//   lost         no pose: also when a confident global fix contradicts the
//                track (a kidnap, until a second fix confirms it)
// "tracking" is never reported on a pose that no fix of this frame supports.
#ifndef VLOC_LOCALIZE_TRACKER_H_
#define VLOC_LOCALIZE_TRACKER_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "common/pose.h"
#include "common/status.h"
#include "localize/localizer.h"
#include "localize/types.h"
#include "map/map_reader.h"

namespace vloc {

// Values mirror vloc_tracker_options' defaults (capi/ reads them from here).
struct TrackerOptions {
  // A global localisation this often while tracking (seconds; 0: never).
  double relocalise_interval_s = 2.0;
  // Frames without a fused fix are predicted for at most this long: without
  // the app's motion (constant velocity drifts fast), and with it (odometry
  // holds for seconds).
  double max_prediction_s = 0.3;
  double max_prediction_with_motion_s = 2.0;
  // Process noise of the constant-velocity model: map units / s^2 and deg / s^2.
  // bench_tracker, seed 3 at 576 px: 1 and 2 gave jitter p99 5.1 and 5.8 mm,
  // median error 5.4 and 4.6 mm (frame by frame: 12.6 and 3.3 mm).
  double acceleration_sigma = 1.0;
  double angular_acceleration_sigma_deg = 600.0;
  // A fix's noise at 100 inliers (scaled by sqrt(100 / inliers)).
  double fix_position_sigma = 0.02;
  double fix_rotation_sigma_deg = 0.3;
  // Noise of the app's relative motion, per frame, when it passes one: a few
  // times what a phone's visual-inertial odometry drifts in a frame (about 1%
  // of the distance, 0.4 mm at walking speed and 30 fps).
  double motion_position_sigma = 0.003;
  double motion_rotation_sigma_deg = 0.1;
  // A fix farther than this many standard deviations from the prediction
  // contradicts the motion. Floors keep a settled filter from rejecting
  // everything.
  double gate_sigmas = 4.0;
  double gate_floor_position = 0.05;
  double gate_floor_rotation_deg = 1.5;
};

enum class TrackState : uint32_t { kLost = 0, kTracking = 1, kRelocalised = 2, kPredicted = 3 };
enum class FixUse : uint32_t { kNone = 0, kFused = 1, kRejected = 2 };

struct TrackResult {
  TrackState state = TrackState::kLost;
  Pose pose;  // world to camera; valid unless kLost
  double confidence = 0;
  double position_sigma = 0, rotation_sigma_deg = 0;  // the filter's, after this frame
  LocalizePath path = LocalizePath::kNone;
  FixUse fix = FixUse::kNone;
  double total_ms = 0;
};

// Relative motion since the previous frame, previous camera to this one:
// x_now = motion.R * x_prev + motion.t.
using Motion = Pose;

class Tracker {
 public:
  // `map` must outlive the tracker. Options must already be validated.
  Tracker(const MapView* map, const LocalizerOptions& localizer, const TrackerOptions& options);

  static Status ValidateOptions(const TrackerOptions& o);

  // Localises one frame. Errors (bad input, a corrupt block) leave the track
  // as it was. Timestamps (seconds) must increase. `fix` (nullptr: not
  // wanted) receives the localizer's own answer for the frame.
  Status Push(double timestamp_s, const ImageView& image, const Camera& camera,
              const GravityReading* gravity, const Motion* motion, TrackResult* result,
              LocalizeResult* fix = nullptr);

  // Forgets the track; the next frame localises globally.
  void Reset();

  Localizer& localizer() { return localizer_; }

 private:
  // One axis-shared 2x2 covariance of (value, rate) per filter.
  struct Filter {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
    Eigen::Matrix3d R_wc = Eigen::Matrix3d::Identity();  // camera to world
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();     // world frame, rad/s
    Eigen::Matrix2d P_pos = Eigen::Matrix2d::Identity(), P_rot = Eigen::Matrix2d::Identity();
    Pose WorldToCamera() const;
  };
  void Predict(double dt, const Motion* motion, Filter* f) const;
  // Starts a track at `pose` (a relocalisation).
  void StartAt(const Pose& pose, double t, double conf);
  // Whether `pose` agrees with the prediction `f` within the gate, for a fix
  // of noise (sp, sr_rad).
  bool Agrees(const Filter& f, const Pose& pose, double sp, double sr_rad) const;
  void Fuse(Filter* f, const Pose& pose, double sp, double sr_rad) const;

  Localizer localizer_;
  TrackerOptions opt_;
  bool have_track_ = false;
  Filter filter_;
  double last_time_ = 0;
  bool have_time_ = false;
  double last_fix_time_ = 0;
  bool motion_since_fix_ = true;  // every frame since the last fix came with the app's motion
  double last_global_time_ = 0;
  double last_confidence_ = 0;
  // A confident global fix that contradicted the track, waiting for a second.
  bool have_pending_ = false;
  Pose pending_;
  double pending_time_ = 0;
};

}  // namespace vloc

#endif  // VLOC_LOCALIZE_TRACKER_H_
