package org.vloc;

/** One localisation's answer. The pose is world to camera: x_cam = R x_world + t. */
public final class Result {
  static final int SIZE = 37;
  final double[] v;

  Result(double[] v) {
    this.v = v;
  }

  public Status getStatus() {
    return Status.of((int) v[0]);
  }

  /** True when a pose was verified. */
  public boolean isLocalised() {
    return v[0] == 0;
  }

  /** (w, x, y, z) of R. */
  public double[] getQuaternion() {
    return new double[] {v[1], v[2], v[3], v[4]};
  }

  /** R, world to camera, row-major 3x3. */
  public double[] getRotation() {
    double w = v[1], x = v[2], y = v[3], z = v[4];
    return new double[] {
      1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    };
  }

  /** t, world to camera. */
  public double[] getTranslation() {
    return new double[] {v[5], v[6], v[7]};
  }

  /** The camera centre in the map frame, -R^T t. */
  public double[] getPosition() {
    return new double[] {v[8], v[9], v[10]};
  }

  /** The best database image (a hint even when not localised), -1 if none. */
  public int getDbImageIndex() {
    return (int) v[11];
  }

  public int getNumFeatures() {
    return (int) v[12];
  }

  public int getNumMatches() {
    return (int) v[13];
  }

  public int getNumVerified() {
    return (int) v[14];
  }

  public int getNumInliers() {
    return (int) v[15];
  }

  public double getMeanReprojectionErrorPx() {
    return v[17];
  }

  /** In [0, 1]; a probability when the map carries a calibrated model. */
  public double getConfidence() {
    return v[18];
  }

  public boolean usedGravity() {
    return v[19] != 0;
  }

  public double getExtractMs() {
    return v[21];
  }

  public double getTotalMs() {
    return v[26];
  }

  public double getPredictedPositionError() {
    return v[29];
  }

  public boolean hasCalibratedConfidence() {
    return v[30] != 0;
  }

  /** Why there is no pose (NONE when localised). */
  public Refusal getRefusal() {
    return Refusal.of((int) v[35]);
  }

  /** The answer comes from the oblique retry: the first try was refused. */
  public boolean isRetried() {
    return v[36] != 0;
  }

  @Override
  public String toString() {
    if (!isLocalised()) return "Result{not localised: " + getRefusal() + "}";
    return String.format("Result{position (%.3f, %.3f, %.3f), %d inliers, confidence %.2f, %.1f ms}",
        v[8], v[9], v[10], getNumInliers(), getConfidence(), getTotalMs());
  }
}
