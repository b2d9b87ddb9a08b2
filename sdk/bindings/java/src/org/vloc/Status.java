package org.vloc;

/** The C API's vloc_status codes, pinned: never renumbered. */
public enum Status {
  OK(0), NOT_LOCALISED(1), INVALID_ARGUMENT(2), IO(3), OUT_OF_MEMORY(4), MAP_BAD_IDENTIFIER(5),
  MAP_UNSUPPORTED_VERSION(6), MAP_TRUNCATED(7), MAP_CORRUPT(8), MAP_CHECKSUM(9), UNSUPPORTED(10),
  INTERNAL(11);

  /** The C value. */
  public final int code;

  Status(int code) {
    this.code = code;
  }

  /** The Status of a C value; INTERNAL for a value this binding does not know. */
  public static Status of(int code) {
    for (Status s : values()) {
      if (s.code == code) return s;
    }
    return INTERNAL;
  }
}
