/* A tiny reader for binary PGM (P5, grey) and PPM (P6, RGB) images with 8-bit
 * samples (maxval 1..255), so that the sample needs no image library.
 * Netpbm format: magic, width, height, maxval as whitespace-separated ASCII
 * with '#' comments, one whitespace byte, then the raster, rows top to bottom. */
#ifndef VLOC_SAMPLES_C_APP_PNM_H_
#define VLOC_SAMPLES_C_APP_PNM_H_

#include <stddef.h>
#include <stdint.h>

typedef struct pnm_image {
  uint32_t width;
  uint32_t height;
  uint32_t channels; /* 1 for P5, 3 for P6 */
  uint8_t* pixels;   /* width * height * channels bytes, owned; free with pnm_free */
} pnm_image;

/* Reads `path` into `image`. Returns 0 on success; otherwise non-zero with a
 * NUL-terminated message in `error` (up to `error_size` bytes) and `image`
 * left empty. */
int pnm_read(const char* path, pnm_image* image, char* error, size_t error_size);

/* Accepts an image that pnm_read left empty. */
void pnm_free(pnm_image* image);

#endif /* VLOC_SAMPLES_C_APP_PNM_H_ */
