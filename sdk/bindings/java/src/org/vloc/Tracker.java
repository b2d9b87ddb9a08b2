package org.vloc;

/** A pose for every frame of a sequence (vloc_tracker), with the library's default tracking options. */
public final class Tracker implements AutoCloseable {
  static {
    Native.load();
  }

  private final Map map;
  private long handle;

  public Tracker(Map map) {
    this(map, new Localizer.Options());
  }

  public Tracker(Map map, Localizer.Options options) {
    if (map == null || options == null) throw new IllegalArgumentException("map and options must not be null");
    handle = map.attach(m -> nativeCreate(m, options.packInts(), options.reprojectionErrorPx));
    this.map = map;
  }

  /** One frame; timestamps (seconds, any origin) must increase. gravity may be null. */
  public synchronized TrackResult push(double timestampS, Image image, Camera camera, Gravity gravity) {
    if (handle == 0) throw new IllegalStateException("the tracker is closed");
    if (image == null || camera == null) throw new IllegalArgumentException("image and camera must not be null");
    double[] out = new double[TrackResult.SIZE];
    double[] fix = new double[Result.SIZE];
    nativePush(handle, timestampS, image.pixels, image.format.code, image.width, image.height,
        image.stride, camera.pack(), gravity == null ? null : gravity.pack(), out, fix);
    return new TrackResult(out, fix);
  }

  /** Forgets the track: the next frame is localised globally. */
  public synchronized void reset() {
    if (handle != 0) nativeReset(handle);
  }

  @Override
  public synchronized void close() {
    if (handle == 0) return;
    nativeDestroy(handle);
    handle = 0;
    map.release();
  }

  private static native long nativeCreate(long map, long[] ints, double reprojectionErrorPx);

  private static native void nativePush(long handle, double timestampS, java.nio.ByteBuffer pixels,
      int format, int width, int height, int stride, double[] camera, double[] gravity, double[] out,
      double[] fix);

  private static native void nativeReset(long handle);

  private static native void nativeDestroy(long handle);
}
