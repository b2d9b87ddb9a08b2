/* memory_probe: where a localisation's memory goes, through the public C API.
 *
 *   memory_probe MAP.vloc IMAGE.pgm|IMAGE.ppm fx fy cx cy [ax ay az]
 *
 * Prints the process's resident set (VmRSS) and its peak (VmHWM) from
 * /proc/self/status after each step: start (libraries loaded), map opened,
 * localizer created, image read, first and second vloc_localize. Under
 * qemu-user these are the emulator's numbers (its own memory included), so
 * compare steps, not absolute values, with the host's. Then it localises the
 * image kTimedCalls more times and prints the median extraction and total
 * times of calls 2 to kTimedCalls + 1 (vloc_result.times), for comparing an
 * emulated build with the host's as a ratio. Exit status: 0 when every call
 * localised, 3 when one did not, 1 on an error, 2 on a bad command line.
 * Plain C99; scripts/cross-test.sh builds it with the cross compiler against
 * the cross-built libvloc.so. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vloc/vloc.h"

static long status_kb(const char* key) {
  char line[256];
  long kb = -1;
  size_t n = strlen(key);
  FILE* f = fopen("/proc/self/status", "r");
  if (f == NULL) return -1;
  while (fgets(line, sizeof line, f) != NULL) {
    if (strncmp(line, key, n) == 0 && line[n] == ':') {
      kb = strtol(line + n + 1, NULL, 10);
      break;
    }
  }
  fclose(f);
  return kb;
}

enum { kTimedCalls = 5 };

/* The median of n values (n odd), reordering them. */
static double median(double* v, int n) {
  int i, j;
  for (i = 1; i < n; ++i) {
    double x = v[i];
    for (j = i; j > 0 && v[j - 1] > x; --j) v[j] = v[j - 1];
    v[j] = x;
  }
  return v[n / 2];
}

static void report(const char* step) {
  printf("memory_probe: %-22s VmRSS %7ld KB  VmHWM %7ld KB\n", step, status_kb("VmRSS"),
         status_kb("VmHWM"));
}

/* Binary PGM (P5) or PPM (P6), maxval 255. Returns malloc'ed pixels or NULL. */
static unsigned char* read_pnm(const char* path, unsigned* w, unsigned* h, unsigned* channels) {
  FILE* f = fopen(path, "rb");
  char magic[3] = {0};
  unsigned maxval = 0;
  unsigned char* pixels = NULL;
  size_t bytes;
  int c;
  if (f == NULL) return NULL;
  if (fscanf(f, "%2s", magic) != 1 || (strcmp(magic, "P5") != 0 && strcmp(magic, "P6") != 0)) {
    fclose(f);
    return NULL;
  }
  *channels = magic[1] == '5' ? 1u : 3u;
  /* width, height, maxval; '#' comments may come between them */
  {
    unsigned* fields[3];
    int i;
    fields[0] = w;
    fields[1] = h;
    fields[2] = &maxval;
    for (i = 0; i < 3; ++i) {
      while ((c = fgetc(f)) == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '#') {
        if (c == '#') {
          while ((c = fgetc(f)) != EOF && c != '\n') {
          }
        }
      }
      if (c == EOF) break;
      ungetc(c, f);
      if (fscanf(f, "%u", fields[i]) != 1) break;
    }
    if (i != 3 || maxval != 255 || *w == 0 || *h == 0) {
      fclose(f);
      return NULL;
    }
  }
  fgetc(f); /* the single whitespace before the pixels */
  bytes = (size_t)*w * *h * *channels;
  pixels = (unsigned char*)malloc(bytes);
  if (pixels != NULL && fread(pixels, 1, bytes, f) != bytes) {
    free(pixels);
    pixels = NULL;
  }
  fclose(f);
  return pixels;
}

int main(int argc, char** argv) {
  vloc_map* map = NULL;
  vloc_localizer* localizer = NULL;
  vloc_image image;
  vloc_camera camera;
  vloc_gravity gravity;
  vloc_result result;
  vloc_status status = VLOC_OK;
  char message[512];
  unsigned w = 0, h = 0, channels = 0;
  unsigned char* pixels;
  int i, rc = 0;
  double extract_ms[kTimedCalls], total_ms[kTimedCalls];

  if (argc != 7 && argc != 10) {
    fprintf(stderr, "usage: %s MAP.vloc IMAGE.pgm|IMAGE.ppm fx fy cx cy [ax ay az]\n", argv[0]);
    return 2;
  }
  report("start");
  if (vloc_map_open(argv[1], &map, message, sizeof message) != VLOC_OK) {
    fprintf(stderr, "memory_probe: %s\n", message);
    return 1;
  }
  report("map opened");
  if (vloc_localizer_create(map, NULL, &localizer, NULL, 0) != VLOC_OK) {
    fprintf(stderr, "memory_probe: cannot create a localizer\n");
    vloc_map_close(map);
    return 1;
  }
  report("localizer created");
  pixels = read_pnm(argv[2], &w, &h, &channels);
  if (pixels == NULL) {
    fprintf(stderr, "memory_probe: %s is not a binary 8-bit PGM or PPM\n", argv[2]);
    vloc_localizer_destroy(localizer);
    vloc_map_close(map);
    return 1;
  }
  report("image read");

  memset(&image, 0, sizeof image);
  image.struct_size = sizeof image;
  image.format = channels == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_RGB8;
  image.width = w;
  image.height = h;
  image.stride = w * channels;
  image.data = pixels;
  memset(&camera, 0, sizeof camera);
  camera.struct_size = sizeof camera;
  camera.fx = atof(argv[3]);
  camera.fy = atof(argv[4]);
  camera.cx = atof(argv[5]);
  camera.cy = atof(argv[6]);
  memset(&gravity, 0, sizeof gravity);
  gravity.struct_size = sizeof gravity;
  gravity.kind = VLOC_GRAVITY_ACCELEROMETER;
  if (argc == 10) {
    for (i = 0; i < 3; ++i) gravity.v[i] = atof(argv[7 + i]);
  }

  for (i = 0; i < 1 + kTimedCalls; ++i) {
    memset(&result, 0, sizeof result);
    result.struct_size = sizeof result;
    status = vloc_localize(localizer, &image, &camera, argc == 10 ? &gravity : NULL, &result);
    if (i > 0) {
      extract_ms[i - 1] = result.times.extract_ms;
      total_ms[i - 1] = result.times.total_ms;
    }
    if (i >= 2) {
      if (status != VLOC_OK) rc = status == VLOC_NOT_LOCALISED ? 3 : 1;
      continue;
    }
    report(i == 0 ? "localised (1st call)" : "localised (2nd call)");
    if (status == VLOC_OK) {
      printf("memory_probe: position %.3f %.3f %.3f, %u inliers, %.1f ms\n", result.position[0],
             result.position[1], result.position[2], result.num_inliers, result.times.total_ms);
    } else if (status == VLOC_NOT_LOCALISED) {
      printf("memory_probe: not localised\n");
      rc = 3;
    } else {
      fprintf(stderr, "memory_probe: %s: %s\n", vloc_status_str(status),
              vloc_localizer_last_error(localizer));
      rc = 1;
    }
  }
  printf("memory_probe: times, median of calls 2 to %d: extraction %.2f ms, total %.2f ms\n",
         1 + kTimedCalls, median(extract_ms, kTimedCalls), median(total_ms, kTimedCalls));
  free(pixels);
  vloc_localizer_destroy(localizer);
  vloc_map_close(map);
  return rc;
}
