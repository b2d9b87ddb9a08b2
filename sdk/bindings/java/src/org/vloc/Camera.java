package org.vloc;

/** Pinhole intrinsics in pixels of the image passed, with optional OpenCV distortion. */
public final class Camera {
  final double fx, fy, cx, cy;
  final boolean hasDistortion;
  final double k1, k2, p1, p2;

  public Camera(double fx, double fy, double cx, double cy) {
    this(fx, fy, cx, cy, false, 0, 0, 0, 0);
  }

  /** With OpenCV's (k1, k2, p1, p2) distortion. */
  public Camera(double fx, double fy, double cx, double cy, double k1, double k2, double p1, double p2) {
    this(fx, fy, cx, cy, true, k1, k2, p1, p2);
  }

  private Camera(double fx, double fy, double cx, double cy, boolean d, double k1, double k2, double p1,
      double p2) {
    this.fx = fx;
    this.fy = fy;
    this.cx = cx;
    this.cy = cy;
    this.hasDistortion = d;
    this.k1 = k1;
    this.k2 = k2;
    this.p1 = p1;
    this.p2 = p2;
  }

  double[] pack() {
    return new double[] {fx, fy, cx, cy, hasDistortion ? 1 : 0, k1, k2, p1, p2};
  }
}
