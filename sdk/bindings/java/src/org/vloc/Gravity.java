package org.vloc;

/** Gravity in the camera frame (x right, y down, z forward). */
public final class Gravity {
  final int kind;
  final double x, y, z;

  private Gravity(int kind, double x, double y, double z) {
    this.kind = kind;
    this.x = x;
    this.y = y;
    this.z = z;
  }

  /** A vector pointing down (any non-zero length). */
  public static Gravity direction(double x, double y, double z) {
    return new Gravity(0, x, y, z);
  }

  /**
   * The accelerometer at rest, m/s^2: the specific force, pointing away from the ground (about
   * (0, -9.8, 0) for an upright camera). Android's SensorEvent values are in the device frame: turn
   * them into the camera frame first.
   */
  public static Gravity accelerometer(double x, double y, double z) {
    return new Gravity(1, x, y, z);
  }

  double[] pack() {
    return new double[] {kind, x, y, z};
  }
}
