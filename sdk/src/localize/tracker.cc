#include "localize/tracker.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "common/timer.h"

namespace vloc {
namespace {

constexpr double kDeg = M_PI / 180.0;
// A gap longer than this without odometry makes the constant-velocity
// prediction worthless: the track is dropped and the frame localised globally.
constexpr double kMaxGapS = 1.0;
// The prior the tracker gives the localizer is at least this uncertain (the
// filter can be more sure of itself than the guided window should be).
constexpr double kMinPriorPosition = 0.02, kMinPriorRotationDeg = 0.5;
constexpr double kMaxPriorPosition = 1.0, kMaxPriorRotationDeg = 20.0;
// A contradicting fix is confirmed by a second one within this of it (plus
// walking speed and turning rate times the time between them).
constexpr double kPendingPosition = 0.3, kPendingSpeed = 2.0;
constexpr double kPendingRotationDeg = 10.0, kPendingTurnDegPerS = 120.0;
constexpr double kPendingLifeS = 1.0;
// A global check's noise, in units of a prior-path fix's (see Push).
constexpr double kCheckNoiseScale = 3.0;
// The prior around a pending fix, for the frame that may confirm it.
constexpr double kPendingPriorPosition = 0.3, kPendingPriorRotationDeg = 5.0;

Status Invalid(const std::string& why) { return {StatusCode::kInvalidArgument, why}; }

Eigen::Matrix3d Exp(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Vector3d Log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Constant-velocity prediction of a (value, rate) covariance over dt with
// white acceleration noise of density q (per axis).
void PredictCovariance(double dt, double q, Eigen::Matrix2d* P) {
  Eigen::Matrix2d F;
  F << 1, dt, 0, 1;
  Eigen::Matrix2d Q;
  const double q2 = q * q;
  Q << q2 * dt * dt * dt * dt / 4, q2 * dt * dt * dt / 2, q2 * dt * dt * dt / 2, q2 * dt * dt;
  *P = F * (*P) * F.transpose() + Q;
}

// Kalman update of (value, rate) with a measurement of the value of variance
// r, per axis; `innovation` is measured minus predicted value.
void Update(const Eigen::Vector3d& innovation, double r, Eigen::Matrix2d* P,
            Eigen::Vector3d* value_correction, Eigen::Vector3d* rate_correction) {
  const double s = (*P)(0, 0) + r;
  const Eigen::Vector2d K((*P)(0, 0) / s, (*P)(1, 0) / s);
  *value_correction = K(0) * innovation;
  *rate_correction = K(1) * innovation;
  Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity();
  IKH(0, 0) -= K(0);
  IKH(1, 0) -= K(1);
  *P = IKH * (*P);
}

// A fix's noise: its sigma at 100 inliers, scaled by sqrt(100 / inliers).
double FixScale(uint32_t inliers) {
  return std::sqrt(100.0 / std::clamp<double>(inliers, 20.0, 2000.0));
}

}  // namespace

Pose Tracker::Filter::WorldToCamera() const {
  Pose p;
  p.R = R_wc.transpose();
  p.t = -p.R * centre;
  return p;
}

Tracker::Tracker(const MapView* map, const LocalizerOptions& localizer,
                 const TrackerOptions& options)
    : localizer_(map, localizer), opt_(options) {}

Status Tracker::ValidateOptions(const TrackerOptions& o) {
  const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  const auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!nonneg(o.relocalise_interval_s)) return Invalid("relocalise_interval_s must be >= 0");
  if (!nonneg(o.max_prediction_s) || !nonneg(o.max_prediction_with_motion_s)) {
    return Invalid("max_prediction_s and max_prediction_with_motion_s must be >= 0");
  }
  if (!pos(o.acceleration_sigma) || !pos(o.angular_acceleration_sigma_deg)) {
    return Invalid("acceleration_sigma and angular_acceleration_sigma_deg must be > 0");
  }
  if (!pos(o.fix_position_sigma) || !pos(o.fix_rotation_sigma_deg)) {
    return Invalid("fix_position_sigma and fix_rotation_sigma_deg must be > 0");
  }
  if (!pos(o.motion_position_sigma) || !pos(o.motion_rotation_sigma_deg)) {
    return Invalid("motion_position_sigma and motion_rotation_sigma_deg must be > 0");
  }
  if (!pos(o.gate_sigmas)) return Invalid("gate_sigmas must be > 0");
  if (!nonneg(o.gate_floor_position) || !nonneg(o.gate_floor_rotation_deg)) {
    return Invalid("gate_floor_position and gate_floor_rotation_deg must be >= 0");
  }
  return Status::Ok();
}

void Tracker::Reset() {
  have_track_ = false;
  have_pending_ = false;
  have_time_ = false;
}

void Tracker::Predict(double dt, const Motion* motion, Filter* f) const {
  if (motion != nullptr) {
    // The app measured the motion: x_now = M * x_prev.
    const Pose now = (*motion) * f->WorldToCamera();
    const Eigen::Vector3d c = now.Centre();
    const Eigen::Matrix3d R_wc = now.R.transpose();
    if (dt > 0) {
      f->velocity = (c - f->centre) / dt;
      f->omega = Log(R_wc * f->R_wc.transpose()) / dt;
    }
    f->centre = c;
    f->R_wc = R_wc;
    f->P_pos(0, 0) += opt_.motion_position_sigma * opt_.motion_position_sigma;
    const double sr = opt_.motion_rotation_sigma_deg * kDeg;
    f->P_rot(0, 0) += sr * sr;
    return;
  }
  f->centre += f->velocity * dt;
  f->R_wc = Exp(f->omega * dt) * f->R_wc;
  PredictCovariance(dt, opt_.acceleration_sigma, &f->P_pos);
  PredictCovariance(dt, opt_.angular_acceleration_sigma_deg * kDeg, &f->P_rot);
}

void Tracker::StartAt(const Pose& pose, double t, double conf) {
  have_track_ = true;
  have_pending_ = false;
  filter_ = Filter();
  filter_.centre = pose.Centre();
  filter_.R_wc = pose.R.transpose();
  const double sp = opt_.fix_position_sigma, sr = opt_.fix_rotation_sigma_deg * kDeg;
  // The velocity is not known yet: walking speed and a brisk turn, one sigma.
  filter_.P_pos << sp * sp, 0, 0, 1.0;
  filter_.P_rot << sr * sr, 0, 0, std::pow(60.0 * kDeg, 2);
  last_fix_time_ = t;
  last_confidence_ = conf;
  motion_since_fix_ = true;
}

bool Tracker::Agrees(const Filter& f, const Pose& pose, double sp, double sr) const {
  const double dp = (pose.Centre() - f.centre).norm();
  const double dr = Log(pose.R.transpose() * f.R_wc.transpose()).norm();
  return dp <= opt_.gate_sigmas * std::sqrt(f.P_pos(0, 0) + sp * sp) + opt_.gate_floor_position &&
         dr <= opt_.gate_sigmas * std::sqrt(f.P_rot(0, 0) + sr * sr) +
                   opt_.gate_floor_rotation_deg * kDeg;
}

void Tracker::Fuse(Filter* f, const Pose& pose, double sp, double sr) const {
  Eigen::Vector3d dv, dr;
  Update(pose.Centre() - f->centre, sp * sp, &f->P_pos, &dv, &dr);
  f->centre += dv;
  f->velocity += dr;
  const Eigen::Matrix3d R_wc = pose.R.transpose();
  Update(Log(R_wc * f->R_wc.transpose()), sr * sr, &f->P_rot, &dv, &dr);
  f->R_wc = Exp(dv) * f->R_wc;
  f->omega += dr;
}

Status Tracker::Push(double t, const ImageView& image, const Camera& camera,
                     const GravityReading* gravity, const Motion* motion, TrackResult* result,
                     LocalizeResult* fix_out) {
  Timer timer;
  *result = TrackResult();
  if (!std::isfinite(t)) return Invalid("timestamp must be finite");
  if (have_time_ && !(t > last_time_)) {
    return Invalid("timestamps must increase (got " + std::to_string(t) + " after " +
                   std::to_string(last_time_) + ")");
  }
  if (motion != nullptr && !IsRigid(*motion)) {
    return Invalid("motion: must be a finite rigid motion (a unit quaternion and a translation)");
  }
  const double dt = have_time_ ? t - last_time_ : 0;
  bool track = have_track_;
  if (track && motion == nullptr && dt > kMaxGapS) track = false;
  Filter pred = filter_;
  if (track) Predict(dt, motion, &pred);
  if (have_pending_ && t - pending_time_ > kPendingLifeS) have_pending_ = false;

  // The prior: a pending contradiction's pose, to confirm or refute it
  // cheaply; else the prediction, unless a global check is due.
  PosePrior prior;
  const PosePrior* pp = nullptr;
  const bool check_due = opt_.relocalise_interval_s > 0 &&
                         t - last_global_time_ >= opt_.relocalise_interval_s;
  const bool pending = have_pending_;
  if (pending) {
    prior.pose = pending_;
    prior.position_sigma = kPendingPriorPosition;
    prior.rotation_sigma_deg = kPendingPriorRotationDeg;
    pp = &prior;
  } else if (track && !check_due) {
    prior.pose = pred.WorldToCamera();
    prior.position_sigma =
        std::clamp(std::sqrt(pred.P_pos(0, 0)), kMinPriorPosition, kMaxPriorPosition);
    prior.rotation_sigma_deg = std::clamp(std::sqrt(pred.P_rot(0, 0)) / kDeg,
                                          kMinPriorRotationDeg, kMaxPriorRotationDeg);
    pp = &prior;
  }
  LocalizeResult fix;
  const Status st = localizer_.Localize(image, camera, gravity, pp, &fix);
  if (fix_out) *fix_out = fix;
  if (!st.ok()) return st;  // the track is as it was
  if (motion == nullptr) motion_since_fix_ = false;
  const double max_prediction =
      motion_since_fix_ ? opt_.max_prediction_with_motion_s : opt_.max_prediction_s;

  last_time_ = t;
  have_time_ = true;
  if (fix.path != LocalizePath::kPrior) last_global_time_ = t;
  result->path = fix.path;
  const bool ok = fix.status == StatusCode::kOk;
  // A global check while tracking is extracted at the full working size, not
  // the prior path's: its bias differs from the track's fixes, so it counts
  // for less (its job is to catch a drift or a look-alike, not to refine).
  const double check_weight = track && fix.path == LocalizePath::kGlobal ? kCheckNoiseScale : 1.0;
  const double scale = FixScale(fix.num_inliers) * check_weight;
  const double sp = opt_.fix_position_sigma * scale, sr = opt_.fix_rotation_sigma_deg * kDeg * scale;

  if (!track) {
    have_track_ = false;
    have_pending_ = false;
    if (ok) {
      StartAt(fix.pose, t, fix.confidence);
      result->state = TrackState::kRelocalised;
      result->fix = FixUse::kFused;
    }
  } else if (ok && Agrees(pred, fix.pose, sp, sr)) {
    filter_ = pred;
    Fuse(&filter_, fix.pose, sp, sr);
    last_fix_time_ = t;
    motion_since_fix_ = true;
    last_confidence_ = fix.confidence;
    have_pending_ = false;
    result->state = TrackState::kTracking;
    result->fix = FixUse::kFused;
  } else if (ok) {
    // The fix contradicts the motion. Around a pending fix's pose, a fix on
    // the prior path confirms it (it lies within that prior's gate).
    const bool confirms =
        pending && (fix.path == LocalizePath::kPrior ||
                    (PositionError(fix.pose, pending_) <=
                         kPendingPosition + kPendingSpeed * (t - pending_time_) &&
                     RotationErrorDeg(fix.pose, pending_) <=
                         kPendingRotationDeg + kPendingTurnDegPerS * (t - pending_time_)));
    // A track with no fused fix for longer than the prediction holds is no
    // evidence against a fix: it is replaced, as when lost.
    const bool stale = t - last_fix_time_ > max_prediction;
    if (confirms || stale) {
      StartAt(fix.pose, t, fix.confidence);  // two fixes agree: the camera jumped
      result->state = TrackState::kRelocalised;
      result->fix = FixUse::kFused;
    } else {
      filter_ = pred;
      result->fix = FixUse::kRejected;
      // A global fix elsewhere waits for a second one to confirm it.
      if (fix.path != LocalizePath::kPrior) {
        have_pending_ = true;
        pending_ = fix.pose;
        pending_time_ = t;
      }
      // The track holds, predicted, when the fix came from around the
      // prediction (the prior path: a blurred frame's biased pose) or from a
      // global check that did not try the prior; when the prior failed and a
      // global fix says elsewhere, the frame is lost.
      result->state = fix.path != LocalizePath::kPriorThenGlobal ? TrackState::kPredicted
                                                                 : TrackState::kLost;
    }
  } else {
    filter_ = pred;
    if (t - last_fix_time_ <= max_prediction) {
      result->state = TrackState::kPredicted;
    } else {
      have_track_ = false;
      have_pending_ = false;
    }
  }

  switch (result->state) {
    case TrackState::kTracking:
    case TrackState::kRelocalised:
      result->pose = result->state == TrackState::kTracking ? filter_.WorldToCamera() : fix.pose;
      result->confidence = fix.confidence;
      break;
    case TrackState::kPredicted:
      result->pose = filter_.WorldToCamera();
      result->confidence =
          last_confidence_ *
          std::exp(-(t - last_fix_time_) / std::max(max_prediction, 1e-3));
      break;
    case TrackState::kLost:
      break;
  }
  if (result->state != TrackState::kLost) {
    result->position_sigma = std::sqrt(filter_.P_pos(0, 0));
    result->rotation_sigma_deg = std::sqrt(filter_.P_rot(0, 0)) / kDeg;
  }
  result->total_ms = timer.ElapsedMs();
  return Status::Ok();
}

}  // namespace vloc
