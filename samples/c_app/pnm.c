#include "pnm.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PNM_MAX_SIDE 16384u

static void set_error(char* error, size_t size, const char* path, const char* what) {
  if (error != NULL && size > 0) {
    size_t n = 0;
    const char* parts[3];
    int i;
    parts[0] = path;
    parts[1] = ": ";
    parts[2] = what;
    for (i = 0; i < 3; ++i) {
      const char* s = parts[i];
      while (*s && n + 1 < size) error[n++] = *s++;
    }
    error[n] = '\0';
  }
}

/* Skips whitespace and '#' comments, then reads a decimal number. Returns -1 at
 * a non-digit or on overflow. */
static long read_number(FILE* f) {
  int c = fgetc(f);
  long v = 0;
  int digits = 0;
  for (;;) {
    while (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') c = fgetc(f);
    if (c != '#') break;
    while (c != '\n' && c != '\r' && c != EOF) c = fgetc(f);
  }
  while (c >= '0' && c <= '9') {
    v = v * 10 + (c - '0');
    if (v > 1000000L) return -1;
    ++digits;
    c = fgetc(f);
  }
  if (digits == 0) return -1;
  /* The byte after the number must be whitespace (it is consumed, which is
   * exactly the single separator required after maxval). */
  if (!(c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f')) return -1;
  return v;
}

int pnm_read(const char* path, pnm_image* image, char* error, size_t error_size) {
  FILE* f;
  char magic[2];
  long w, h, maxval;
  size_t bytes, got;
  uint32_t channels;

  memset(image, 0, sizeof(*image));
  f = fopen(path, "rb");
  if (f == NULL) {
    set_error(error, error_size, path, "cannot open the file");
    return 1;
  }
  if (fread(magic, 1, 2, f) != 2 || magic[0] != 'P' || (magic[1] != '5' && magic[1] != '6')) {
    set_error(error, error_size, path, "not a binary PGM (P5) or PPM (P6) file");
    fclose(f);
    return 1;
  }
  channels = magic[1] == '5' ? 1u : 3u;
  w = read_number(f);
  h = read_number(f);
  maxval = read_number(f);
  if (w <= 0 || h <= 0 || maxval <= 0) {
    set_error(error, error_size, path, "bad PNM header (width, height, maxval)");
    fclose(f);
    return 1;
  }
  if ((unsigned long)w > PNM_MAX_SIDE || (unsigned long)h > PNM_MAX_SIDE) {
    set_error(error, error_size, path, "image larger than 16384 pixels a side");
    fclose(f);
    return 1;
  }
  if (maxval > 255) {
    set_error(error, error_size, path, "16-bit samples (maxval > 255) are not supported");
    fclose(f);
    return 1;
  }
  bytes = (size_t)w * (size_t)h * channels;
  image->pixels = (uint8_t*)malloc(bytes);
  if (image->pixels == NULL) {
    set_error(error, error_size, path, "out of memory");
    fclose(f);
    return 1;
  }
  got = fread(image->pixels, 1, bytes, f);
  fclose(f);
  if (got != bytes) {
    free(image->pixels);
    image->pixels = NULL;
    set_error(error, error_size, path, "truncated: the raster is shorter than the header says");
    return 1;
  }
  if (maxval != 255) { /* rescale to 0..255 */
    size_t i;
    for (i = 0; i < bytes; ++i) {
      long v = image->pixels[i] > maxval ? maxval : image->pixels[i];
      image->pixels[i] = (uint8_t)((v * 255 + maxval / 2) / maxval);
    }
  }
  image->width = (uint32_t)w;
  image->height = (uint32_t)h;
  image->channels = channels;
  return 0;
}

void pnm_free(pnm_image* image) {
  if (image != NULL) {
    free(image->pixels);
    image->pixels = NULL;
    image->width = image->height = image->channels = 0;
  }
}
