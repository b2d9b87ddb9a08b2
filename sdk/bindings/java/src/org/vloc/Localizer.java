package org.vloc;

/**
 * Localises frames against a {@link Map}. One call at a time (calls from several threads wait
 * for each other); use one Localizer per thread for parallel work.
 */
public final class Localizer implements AutoCloseable {
  static {
    Native.load();
  }

  /** vloc_localizer_options; a new Options holds the library's defaults. */
  public static final class Options {
    public int maxImageSize, maxFeatures, numCandidates, numPoseCandidates, kdMaxChecks, minInliers;
    public double reprojectionErrorPx;
    public int solver, ransacMaxIterations;
    public long randomSeed;
    public int priorMaxImageSize, priorMaxFeatures;
    /** The second look below this many inliers; 0 never, 4294967295 every pose. */
    public long rematchBelowInliers;
    /** A refused query tried once more with an oblique view's features. */
    public boolean obliqueRetry;
    /** vloc's SIFT adds an octave at the working size below its first (off by default). */
    public boolean fineOctave;

    public Options() {
      long[] o = new long[14];
      double[] d = new double[1];
      nativeDefaults(o, d);
      maxImageSize = (int) o[0];
      maxFeatures = (int) o[1];
      numCandidates = (int) o[2];
      numPoseCandidates = (int) o[3];
      kdMaxChecks = (int) o[4];
      minInliers = (int) o[5];
      solver = (int) o[6];
      ransacMaxIterations = (int) o[7];
      randomSeed = o[8];
      priorMaxImageSize = (int) o[9];
      priorMaxFeatures = (int) o[10];
      rematchBelowInliers = o[11];
      obliqueRetry = o[12] != 0;
      fineOctave = o[13] != 0;
      reprojectionErrorPx = d[0];
    }

    long[] packInts() {
      return new long[] {maxImageSize, maxFeatures, numCandidates, numPoseCandidates, kdMaxChecks,
        minInliers, solver, ransacMaxIterations, randomSeed, priorMaxImageSize, priorMaxFeatures,
        rematchBelowInliers, obliqueRetry ? 1 : 0, fineOctave ? 1 : 0};
    }
  }

  private final Map map;
  private long handle;

  public Localizer(Map map) {
    this(map, new Options());
  }

  public Localizer(Map map, Options options) {
    if (map == null || options == null) throw new IllegalArgumentException("map and options must not be null");
    handle = map.attach(m -> nativeCreate(m, options.packInts(), options.reprojectionErrorPx));
    this.map = map;
  }

  /**
   * Localises one frame. gravity may be null (no accelerometer). Returns a Result whether or not
   * it localised; throws VlocException on bad input, with the C API's message.
   */
  public synchronized Result localize(Image image, Camera camera, Gravity gravity) {
    if (handle == 0) throw new IllegalStateException("the localizer is closed");
    if (image == null || camera == null) throw new IllegalArgumentException("image and camera must not be null");
    double[] out = new double[Result.SIZE];
    nativeLocalize(handle, image.pixels, image.format.code, image.width, image.height, image.stride,
        camera.pack(), gravity == null ? null : gravity.pack(), out);
    return new Result(out);
  }

  @Override
  public synchronized void close() {
    if (handle == 0) return;
    nativeDestroy(handle);
    handle = 0;
    map.release();
  }

  private static native void nativeDefaults(long[] ints, double[] doubles);

  private static native long nativeCreate(long map, long[] ints, double reprojectionErrorPx);

  private static native void nativeLocalize(long handle, java.nio.ByteBuffer pixels, int format,
      int width, int height, int stride, double[] camera, double[] gravity, double[] out);

  private static native void nativeDestroy(long handle);
}
