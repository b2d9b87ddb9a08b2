package org.vloc;

/** Loads libvloc_jni (System.loadLibrary, so java.library.path or Android's APK lib folder). */
final class Native {
  private static boolean loaded;

  static synchronized void load() {
    if (loaded) return;
    String path = System.getProperty("vloc.jni.library");
    if (path != null && !path.isEmpty()) {
      System.load(path);
    } else {
      System.loadLibrary("vloc_jni");
    }
    loaded = true;
  }

  private Native() {}
}
