package org.vloc;

/**
 * A .vloc map. Opened memory-mapped and used in place (or copied into memory with
 * {@link #openCopy}), shared by any number of localizers and threads. {@link #close} may be called
 * while localizers are still open: the map is released when the last of them is closed.
 */
public final class Map implements AutoCloseable {
  static {
    Native.load();
  }

  private long handle;
  private int users = 1; // this object, plus each open Localizer or Tracker
  private boolean closed;
  private final String path;
  private final long[] info = new long[6];
  private final double[] vectors = new double[9]; // bounds min, bounds max, gravity

  private Map(String path, boolean copy) {
    if (path == null) throw new IllegalArgumentException("path must not be null");
    this.path = path;
    handle = nativeOpen(path, copy ? 1 : 0);
    nativeInfo(handle, info, vectors);
  }

  /** Opens a map file, memory-mapped. Throws VlocException saying what is wrong with the file. */
  public static Map open(String path) {
    return new Map(path, false);
  }

  /** Opens a map file read into memory: the file may then be replaced or deleted. */
  public static Map openCopy(String path) {
    return new Map(path, true);
  }

  public String getPath() {
    return path;
  }

  public int getNumImages() {
    return (int) info[0];
  }

  public long getNumKeypoints() {
    return info[1];
  }

  public long getNumPoints3d() {
    return info[2];
  }

  public int getSchemaVersion() {
    return (int) info[3];
  }

  public boolean hasCalibratedConfidence() {
    return info[4] != 0;
  }

  /** The map frame's down direction, or null when the map has none. */
  public double[] getGravity() {
    return info[5] != 0 ? new double[] {vectors[6], vectors[7], vectors[8]} : null;
  }

  /** The corner of the camera centres' and points' bounding box with the smallest coordinates. */
  public double[] getBoundsMin() {
    return new double[] {vectors[0], vectors[1], vectors[2]};
  }

  /** The corner with the largest coordinates. */
  public double[] getBoundsMax() {
    return new double[] {vectors[3], vectors[4], vectors[5]};
  }

  /**
   * Checks every byte that opening left to first use (the large sections, block by block), e.g.
   * after a download. Throws VlocException naming the damaged section and block.
   */
  public void verify() {
    long h = retain();
    try {
      nativeVerify(h);
    } finally {
      release();
    }
  }

  /** The database image's name, or null when out of range. */
  public synchronized String imageName(int index) {
    return nativeImageName(checkedHandle(), index);
  }

  /**
   * Creates a native object on this map (a localizer, a tracker) with `create`, given the map's
   * handle, and counts it as a user, which must call {@link #release} when closed. Nothing is
   * counted when create throws. Creation (a warm-up query) runs outside the map's lock, so
   * threads create localizers on one map in parallel.
   */
  long attach(java.util.function.LongUnaryOperator create) {
    long m = retain();
    try {
      return create.applyAsLong(m);
    } catch (RuntimeException e) {
      release();
      throw e;
    }
  }

  private synchronized long retain() {
    long h = checkedHandle();
    users++;
    return h;
  }

  synchronized void release() {
    if (--users == 0 && handle != 0) {
      nativeClose(handle);
      handle = 0;
    }
  }

  private long checkedHandle() {
    if (closed || handle == 0) throw new IllegalStateException("the map " + path + " is closed");
    return handle;
  }

  @Override
  public synchronized void close() {
    if (closed) return;
    closed = true;
    release();
  }

  private static native long nativeOpen(String path, int flags);

  private static native void nativeInfo(long handle, long[] info, double[] vectors);

  private static native String nativeImageName(long handle, int index);

  private static native void nativeVerify(long handle);

  private static native void nativeClose(long handle);
}
