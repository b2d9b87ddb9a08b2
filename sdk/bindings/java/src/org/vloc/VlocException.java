package org.vloc;

/**
 * An error status of the C API with its message, which says what was wrong and what to do.
 * "Not localised" is not an exception: {@link Result#isLocalised()} is false.
 */
public class VlocException extends RuntimeException {
  private static final long serialVersionUID = 1L;
  private final Status status;

  public VlocException(int status, String message) {
    super(message);
    this.status = Status.of(status);
  }

  public Status getStatus() {
    return status;
  }
}
