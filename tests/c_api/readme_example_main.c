/* Runs the README's C example (readme_example.c, extracted at build time) on a
 * dataset query, once with the accelerometer reading and once with NULL, as an
 * app without an IMU would call it. Both must return VLOC_OK: the query is one
 * that localises either way.
 * Usage: readme_example MAP.vloc QUERY.pgm fx fy cx cy ax ay az
 * Exit 77 (ctest's skip) when the map or the image is absent. */
#include <stdio.h>
#include <stdlib.h>

#include "vloc/vloc.h"

int localise(const char* map_path, const uint8_t* gray, uint32_t w, uint32_t h, double fx,
             double fy, double cx, double cy, const double* acc);

/* A binary PGM (P5, maxval 255), as make_query_pgm writes it. */
static uint8_t* ReadPgm(const char* path, uint32_t* w, uint32_t* h) {
  FILE* f = fopen(path, "rb");
  unsigned width = 0, height = 0, maxval = 0;
  uint8_t* pixels = NULL;
  if (f == NULL) return NULL;
  if (fscanf(f, "P5 %u %u %u", &width, &height, &maxval) == 3 && maxval == 255 && width > 0 &&
      height > 0 && fgetc(f) != EOF) {
    pixels = (uint8_t*)malloc((size_t)width * height);
    if (pixels != NULL && fread(pixels, 1, (size_t)width * height, f) != (size_t)width * height) {
      free(pixels);
      pixels = NULL;
    }
  }
  fclose(f);
  *w = width;
  *h = height;
  return pixels;
}

int main(int argc, char** argv) {
  uint32_t w = 0, h = 0;
  double k[4], acc[3];
  uint8_t* gray;
  int i, with, without;
  FILE* m;
  if (argc != 10) {
    fprintf(stderr, "usage: %s MAP.vloc QUERY.pgm fx fy cx cy ax ay az\n", argv[0]);
    return 2;
  }
  m = fopen(argv[1], "rb");
  if (m == NULL) {
    printf("SKIP: no map %s\n", argv[1]);
    return 77;
  }
  fclose(m);
  gray = ReadPgm(argv[2], &w, &h);
  if (gray == NULL) {
    printf("SKIP: no query image %s\n", argv[2]);
    return 77;
  }
  for (i = 0; i < 4; ++i) k[i] = atof(argv[3 + i]);
  for (i = 0; i < 3; ++i) acc[i] = atof(argv[7 + i]);
  with = localise(argv[1], gray, w, h, k[0], k[1], k[2], k[3], acc);
  without = localise(argv[1], gray, w, h, k[0], k[1], k[2], k[3], NULL);
  free(gray);
  printf("with the accelerometer: %s; without: %s\n", vloc_status_str((vloc_status)with),
         vloc_status_str((vloc_status)without));
  return with == VLOC_OK && without == VLOC_OK ? 0 : 1;
}
