package org.vloc;

import java.nio.ByteBuffer;

/**
 * A frame's pixels in a direct ByteBuffer, borrowed (not copied) by each call. For NV12 the UV
 * plane follows the Y plane in the same buffer, at height * stride.
 */
public final class Image {
  final ByteBuffer pixels;
  final PixelFormat format;
  final int width;
  final int height;
  final int stride;

  /**
   * @param pixels a direct buffer (ByteBuffer.allocateDirect, or a camera's Image.Plane buffer)
   * @param stride bytes per row of the first plane; 0 means tightly packed
   */
  public Image(ByteBuffer pixels, PixelFormat format, int width, int height, int stride) {
    if (pixels == null || format == null) throw new IllegalArgumentException("pixels and format must not be null");
    if (!pixels.isDirect()) {
      throw new IllegalArgumentException(
          "pixels must be a direct ByteBuffer (ByteBuffer.allocateDirect): vloc reads them in place");
    }
    if (width <= 0 || height <= 0 || stride < 0) {
      throw new IllegalArgumentException("width and height must be positive and stride >= 0, not "
          + width + "x" + height + " stride " + stride);
    }
    long rowBytes = (long) width * format.bytesPerPixel;
    long s = stride == 0 ? rowBytes : stride;
    if (s < rowBytes) {
      throw new IllegalArgumentException("stride " + stride + " is less than a row of " + rowBytes + " bytes");
    }
    long need = s * (height - 1) + rowBytes;
    if (format == PixelFormat.NV12) need = s * height + s * ((height + 1) / 2);
    if (pixels.capacity() < need) {
      throw new IllegalArgumentException("a " + width + "x" + height + " " + format + " image needs "
          + need + " bytes, the buffer holds " + pixels.capacity());
    }
    this.pixels = pixels;
    this.format = format;
    this.width = width;
    this.height = height;
    this.stride = stride;
  }

  public Image(ByteBuffer pixels, PixelFormat format, int width, int height) {
    this(pixels, format, width, height, 0);
  }
}
