import java.awt.image.BufferedImage;
import java.awt.image.DataBufferByte;
import java.io.File;
import java.nio.ByteBuffer;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.HashMap;
import java.util.List;
import javax.imageio.ImageIO;
import org.vloc.Camera;
import org.vloc.Gravity;
import org.vloc.Image;
import org.vloc.Localizer;
import org.vloc.Map;
import org.vloc.PixelFormat;
import org.vloc.Refusal;
import org.vloc.Result;
import org.vloc.Status;
import org.vloc.TrackResult;
import org.vloc.Tracker;
import org.vloc.VlocException;

/**
 * The Java binding against ground truth and bad input, as an Android app would use it: a JPEG
 * decoded by the platform (ImageIO here), its pixels in a direct ByteBuffer, the kapture
 * intrinsics and accelerometer reading. A plain runner: exits 1 on the first failed check.
 *
 *   java -Djava.library.path=build/lib -cp vloc.jar:tests.jar LocalizeTest MAP DATASETS_DIR
 */
public final class LocalizeTest {
  private static int checks;

  static void check(boolean ok, String what) {
    checks++;
    if (!ok) {
      System.out.println("FAIL: " + what);
      System.exit(1);
    }
  }

  interface Body {
    void run();
  }

  /** Runs body and checks that it throws `type` (and a VlocException's status). */
  static Throwable expect(Class<? extends Throwable> type, Status status, String what, Body body) {
    try {
      body.run();
    } catch (Throwable t) {
      check(type.isInstance(t), what + ": expected " + type.getSimpleName() + ", got " + t);
      if (status != null) check(((VlocException) t).getStatus() == status, what + ": status " + ((VlocException) t).getStatus());
      check(t.getMessage() != null && !t.getMessage().isEmpty(), what + ": the exception has a message");
      System.out.println("ok: " + what + ": " + t.getClass().getSimpleName() + ": " + t.getMessage());
      return t;
    }
    check(false, what + ": nothing was thrown");
    return null;
  }

  static HashMap<String, String[]> kapture(Path file) throws Exception {
    HashMap<String, String[]> rows = new HashMap<>();
    List<String> lines = Files.readAllLines(file);
    for (String l : lines) {
      if (l.startsWith("#") || l.isBlank()) continue;
      String[] f = l.split(",");
      for (int i = 0; i < f.length; i++) f[i] = f[i].trim();
      rows.putIfAbsent(f[0], f);
    }
    return rows;
  }

  static double[] rotation(double w, double x, double y, double z) {
    return new double[] {
      1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    };
  }

  /** Camera centre -R^T t. */
  static double[] centre(double[] R, double[] t) {
    double[] c = new double[3];
    for (int i = 0; i < 3; i++) c[i] = -(R[i] * t[0] + R[3 + i] * t[1] + R[6 + i] * t[2]);
    return c;
  }

  static double distance(double[] a, double[] b) {
    double s = 0;
    for (int i = 0; i < 3; i++) s += (a[i] - b[i]) * (a[i] - b[i]);
    return Math.sqrt(s);
  }

  /** Angle of Ra Rb^T, degrees. */
  static double angleDeg(double[] a, double[] b) {
    double trace = 0;
    for (int i = 0; i < 3; i++) for (int k = 0; k < 3; k++) trace += a[3 * i + k] * b[3 * i + k];
    return Math.toDegrees(Math.acos(Math.max(-1, Math.min(1, (trace - 1) / 2))));
  }

  public static void main(String[] args) throws Exception {
    if (args.length != 2) {
      System.out.println("usage: LocalizeTest MAP.vloc DATASETS_DIR");
      System.exit(2);
    }
    String mapPath = args[0];
    Path query = Path.of(args[1], "virtual-gallery", "query");
    if (!new File(mapPath).isFile() || !Files.isDirectory(query)) {
      System.out.println("SKIP: " + mapPath + " or " + query + " is absent");
      System.exit(77);
    }
    String ts = "267";
    Path sensors = query.resolve("sensors");
    String[] traj = kapture(sensors.resolve("trajectories.txt")).get(ts);
    String[] cam = kapture(sensors.resolve("sensors.txt")).get(traj[1]);
    String[] acc = kapture(sensors.resolve("records_accelerometer.txt")).get(ts);
    String[] rec = kapture(sensors.resolve("records_camera.txt")).get(ts);
    double[] Rgt = rotation(Double.parseDouble(traj[2]), Double.parseDouble(traj[3]),
        Double.parseDouble(traj[4]), Double.parseDouble(traj[5]));
    double[] cgt = centre(Rgt, new double[] {Double.parseDouble(traj[6]), Double.parseDouble(traj[7]),
      Double.parseDouble(traj[8])});
    Camera camera = new Camera(Double.parseDouble(cam[6]), Double.parseDouble(cam[7]),
        Double.parseDouble(cam[8]), Double.parseDouble(cam[9]));
    Gravity gravity = Gravity.accelerometer(Double.parseDouble(acc[2]), Double.parseDouble(acc[3]),
        Double.parseDouble(acc[4]));

    // The JPEG as the platform decodes it, BGR interleaved, into a direct buffer.
    BufferedImage decoded = ImageIO.read(sensors.resolve("records_data").resolve(rec[2]).toFile());
    BufferedImage bgr = new BufferedImage(decoded.getWidth(), decoded.getHeight(), BufferedImage.TYPE_3BYTE_BGR);
    bgr.getGraphics().drawImage(decoded, 0, 0, null);
    byte[] bytes = ((DataBufferByte) bgr.getRaster().getDataBuffer()).getData();
    ByteBuffer pixels = ByteBuffer.allocateDirect(bytes.length);
    pixels.put(bytes).flip();
    int w = bgr.getWidth(), h = bgr.getHeight();
    Image image = new Image(pixels, PixelFormat.BGR8, w, h);

    try (Map map = Map.open(mapPath); Localizer loc = new Localizer(map)) {
      System.out.println("map " + mapPath + ": " + map.getNumImages() + " images, " + map.getNumPoints3d() + " points");
      check(map.getNumImages() > 0 && map.imageName(0) != null && map.imageName(-1) == null
          && map.imageName(map.getNumImages()) == null, "map info and image names");
      double[] lo = map.getBoundsMin(), hi = map.getBoundsMax(), down = map.getGravity();
      check(down != null && Math.abs(down[1] - 1) < 1e-9, "the map's gravity is +y, as built");
      for (int i = 0; i < 3; i++) {
        check(Double.isFinite(lo[i]) && lo[i] < hi[i], "the map's bounds are a box");
      }
      Result r = loc.localize(image, camera, gravity);
      double dist = distance(r.getPosition(), cgt);
      double ang = angleDeg(r.getRotation(), Rgt);
      System.out.printf("query %s (%dx%d BGR): %.1f cm, %.2f deg, %d inliers, confidence %.2f, %.1f ms%n",
          ts, w, h, dist * 100, ang, r.getNumInliers(), r.getConfidence(), r.getTotalMs());
      check(r.isLocalised() && r.getStatus() == Status.OK, "the query is localised");
      check(dist < 0.25 && ang < 2.0, "within 0.25 m and 2 deg of the ground truth");
      check(distance(centre(r.getRotation(), r.getTranslation()), r.getPosition()) < 1e-9,
          "position is -R^T t");
      check(r.getNumInliers() >= 12 && r.getConfidence() > 0 && r.getConfidence() <= 1
          && r.getDbImageIndex() >= 0, "inliers, confidence and the database image");

      // The same pixels as grey, through a strided view of a wider buffer.
      int stride = w + 64;
      ByteBuffer grey = ByteBuffer.allocateDirect(stride * h);
      for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++) {
          int i = 3 * (y * w + x);
          int v = (29 * (bytes[i] & 255) + 150 * (bytes[i + 1] & 255) + 77 * (bytes[i + 2] & 255) + 128) >> 8;
          grey.put(y * stride + x, (byte) v);
        }
      }
      Result g = loc.localize(new Image(grey, PixelFormat.GRAY8, w, h, stride), camera, null);
      System.out.printf("query %s grey, stride %d, no gravity: %.1f cm%n", ts, stride, distance(g.getPosition(), cgt) * 100);
      check(g.isLocalised() && distance(g.getPosition(), cgt) < 0.25, "the grey, strided query without gravity");
      check(g.getRefusal() == Refusal.NONE && !g.isRetried(), "a localised query has no refusal");
      Result blank = loc.localize(new Image(ByteBuffer.allocateDirect(w * h), PixelFormat.GRAY8, w, h), camera, null);
      check(!blank.isLocalised() && blank.getRefusal() == Refusal.NO_POSE,
          "a black frame is not localised, for want of a pose: " + blank.getRefusal());
      check(blank.isRetried(), "a refused frame was tried again with the oblique view");
      Localizer.Options once = new Localizer.Options();
      check(once.obliqueRetry, "the oblique retry is on by default");
      check(!once.fineOctave, "the fine octave is off by default");
      once.obliqueRetry = false;
      try (Localizer noRetry = new Localizer(map, once)) {
        Result b2 = noRetry.localize(new Image(ByteBuffer.allocateDirect(w * h), PixelFormat.GRAY8, w, h), camera, null);
        check(!b2.isLocalised() && !b2.isRetried(), "with the retry off, a refused frame is not tried again");
      }
      Localizer.Options fineOpt = new Localizer.Options();
      fineOpt.fineOctave = true;
      fineOpt.maxImageSize = 640;
      try (Localizer fine = new Localizer(map, fineOpt)) {
        Result f = fine.localize(new Image(grey, PixelFormat.GRAY8, w, h, stride), camera, null);
        check(f.isLocalised() && distance(f.getPosition(), cgt) < 0.25, "the fine octave at 640 px");
      }

      // Bad input: exceptions with messages, and the localizer still works after them.
      expect(IllegalArgumentException.class, null, "a heap ByteBuffer",
          () -> new Image(ByteBuffer.allocate(w * h), PixelFormat.GRAY8, w, h));
      expect(IllegalArgumentException.class, null, "a buffer too small for the image",
          () -> new Image(ByteBuffer.allocateDirect(100), PixelFormat.RGB8, w, h));
      expect(VlocException.class, Status.INVALID_ARGUMENT, "NaN gravity",
          () -> loc.localize(image, camera, Gravity.direction(Double.NaN, 1, 0)));
      expect(VlocException.class, Status.INVALID_ARGUMENT, "NaN focal length",
          () -> loc.localize(image, new Camera(Double.NaN, 1000, 959.5, 539.5), gravity));
      expect(VlocException.class, Status.INVALID_ARGUMENT, "an 8x8 image",
          () -> loc.localize(new Image(ByteBuffer.allocateDirect(64), PixelFormat.GRAY8, 8, 8),
              new Camera(8, 8, 4, 4), null));
      expect(VlocException.class, Status.IO, "a missing map file",
          () -> Map.open(mapPath + ".absent"));
      Path junk = Files.createTempFile("vloc-java", ".vloc");
      Files.write(junk, "not a map at all".repeat(100).getBytes());
      expect(VlocException.class, Status.MAP_BAD_IDENTIFIER, "a file that is not a map",
          () -> Map.open(junk.toString()));
      Files.delete(junk);
      map.verify();  // intact: no exception
      byte[] mapBytes = Files.readAllBytes(Path.of(mapPath));
      mapBytes[mapBytes.length / 2] ^= 0x10;  // in a large section: open leaves it to first use
      Path flipped = Files.createTempFile("vloc-java", ".vloc");
      Files.write(flipped, mapBytes);
      try (Map damaged = Map.open(flipped.toString())) {
        expect(VlocException.class, Status.MAP_CHECKSUM, "verify on a map with one bit flipped",
            damaged::verify);
      }
      Files.delete(flipped);
      Localizer.Options bad = new Localizer.Options();
      bad.maxFeatures = 0;
      expect(VlocException.class, Status.INVALID_ARGUMENT, "max_features 0",
          () -> new Localizer(map, bad));
      check(loc.localize(image, camera, gravity).isLocalised(), "the localizer works after the refusals");

      // A tracker: a pose for every frame.
      try (Tracker tracker = new Tracker(map)) {
        for (int i = 0; i < 3; i++) {
          TrackResult t = tracker.push(i / 30.0, image, camera, gravity);
          System.out.println("tracker frame " + i + ": " + t.getState());
          check(t.hasPose() && distance(t.getPosition(), cgt) < 0.25, "tracked frame " + i);
        }
        expect(VlocException.class, Status.INVALID_ARGUMENT, "a timestamp going back",
            () -> tracker.push(0.0, image, camera, gravity));
      }
    }
    // Closing the map while a localizer is open keeps it alive until the localizer closes.
    Map map = Map.open(mapPath);
    Localizer loc = new Localizer(map);
    map.close();
    check(loc.localize(image, camera, gravity).isLocalised(), "a localizer outlives its map's close()");
    loc.close();
    expect(IllegalStateException.class, null, "a closed localizer", () -> loc.localize(image, camera, gravity));
    expect(IllegalStateException.class, null, "a closed map", () -> new Localizer(map));
    System.out.println("LocalizeTest: " + checks + " checks passed");
  }
}
