package org.vloc;

/** The SDK's pixel formats (vloc_pixel_format); NV12 is what Android cameras give. */
public enum PixelFormat {
  GRAY8(0, 1), RGB8(1, 3), BGR8(2, 3), RGBA8(3, 4), NV12(4, 1), YUYV(5, 2);

  final int code;
  final int bytesPerPixel; // of the first plane

  PixelFormat(int code, int bytesPerPixel) {
    this.code = code;
    this.bytesPerPixel = bytesPerPixel;
  }
}
