package org.vloc;

/** One tracked frame: the filtered pose (world to camera) and the localizer's own fix. */
public final class TrackResult {
  static final int SIZE = 17;

  /** vloc_track_state. */
  public enum State { LOST, TRACKING, RELOCALISED, PREDICTED }

  final double[] v;
  final Result fix;

  TrackResult(double[] v, double[] fix) {
    this.v = v;
    this.fix = new Result(fix);
  }

  public State getState() {
    int s = (int) v[0];
    return s >= 0 && s < State.values().length ? State.values()[s] : State.LOST;
  }

  public boolean hasPose() {
    return getState() != State.LOST;
  }

  public double[] getQuaternion() {
    return new double[] {v[1], v[2], v[3], v[4]};
  }

  public double[] getTranslation() {
    return new double[] {v[5], v[6], v[7]};
  }

  public double[] getPosition() {
    return new double[] {v[8], v[9], v[10]};
  }

  public double getConfidence() {
    return v[11];
  }

  public double getPositionSigma() {
    return v[12];
  }

  public double getRotationSigmaDeg() {
    return v[13];
  }

  public double getTotalMs() {
    return v[16];
  }

  /** The localizer's answer for this frame. */
  public Result getFix() {
    return fix;
  }
}
