package org.vloc;

/** Why a query was not localised: the C API's vloc_refusal codes, pinned. */
public enum Refusal {
  /** Localised. */
  NONE(0),
  /** No database image verified against the frame, or its matches gave no pose. */
  NO_POSE(1),
  /** A pose with fewer inliers than the localizer's minimum. */
  FEW_INLIERS(2),
  /** Look-alike places explain the frame about equally: a view of what differs answers. */
  AMBIGUOUS_PLACE(3),
  /** A pose below the map's calibrated confidence threshold. */
  LOW_CONFIDENCE(4);

  /** The C value. */
  public final int code;

  Refusal(int code) {
    this.code = code;
  }

  /** The Refusal of a C value; NO_POSE for a value this binding does not know. */
  public static Refusal of(int code) {
    for (Refusal r : values()) {
      if (r.code == code) return r;
    }
    return NO_POSE;
  }
}
