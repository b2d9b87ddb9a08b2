/* Compatibility across releases, in plain C99: two callers localise the same
 * query. One was built against 0.1: its vloc_result is 0.1's first layout (it
 * ends before retrieval_confidence) and every struct_size is a 0.1 size. The
 * other comes from a later release: each struct is longer than this header's,
 * its tail zero (inputs) or a canary the library must not touch (outputs).
 * Both must get the same pose; neither may be written past its struct_size.
 * Usage: c99_struct_sizes MAP.vloc QUERY.pgm fx fy cx cy ax ay az
 * Exit 77 (ctest's skip) when the map or the image does not exist. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vloc/vloc.h"

/* vloc_result as 0.1 first shipped it. */
typedef struct result_0_1 {
  uint32_t struct_size;
  vloc_status status;
  double qw, qx, qy, qz;
  double tx, ty, tz;
  double position[3];
  uint32_t db_image_index;
  uint32_t num_features;
  uint32_t num_matches;
  uint32_t num_verified;
  uint32_t num_inliers;
  uint32_t ransac_iterations;
  double mean_reprojection_error_px;
  double confidence;
  uint32_t used_gravity;
  vloc_stage_times times;
} result_0_1;

#define PAD 64
#define CANARY 0xAB

/* A caller from a release after this one: every struct has grown. */
typedef struct { vloc_image s; unsigned char tail[PAD]; } image_next;
typedef struct { vloc_camera s; unsigned char tail[PAD]; } camera_next;
typedef struct { vloc_gravity s; unsigned char tail[PAD]; } gravity_next;
typedef struct { vloc_localizer_options s; unsigned char tail[PAD]; } options_next;
typedef struct { vloc_result s; unsigned char tail[PAD]; } result_next;
typedef struct { vloc_map_info s; unsigned char tail[PAD]; } map_info_next;
/* The 0.1 result, with a canary after it. */
typedef struct { result_0_1 s; unsigned char after[PAD]; } result_old;

static int failures = 0;
#define CHECK(cond)                                                  \
  do {                                                               \
    if (!(cond)) {                                                   \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                    \
    }                                                                \
  } while (0)

static int untouched(const unsigned char* p, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i) {
    if (p[i] != CANARY) return 0;
  }
  return 1;
}

/* vloc_localizer_options_default writes struct_size bytes when the caller sets
 * a known size, this header's sizeof when it is 0 or not a size; never past it.
 * (The first release's size is still sizeof: no size lies strictly between.) */
static void check_options_default(void) {
  const uint32_t first_release =
      (uint32_t)(offsetof(vloc_localizer_options, random_seed) + sizeof(uint64_t));
  /* 0.3 to 0.6 ended at prior_max_features, 0.7 and 0.8 at rematch_below_inliers,
   * 0.9 at oblique_retry. */
  const uint32_t before_rematch = (uint32_t)offsetof(vloc_localizer_options, rematch_below_inliers);
  const uint32_t before_retry = (uint32_t)offsetof(vloc_localizer_options, oblique_retry);
  const uint32_t before_fine = (uint32_t)offsetof(vloc_localizer_options, fine_octave);
  const uint32_t sizes[] = {0, first_release, before_rematch, before_retry, before_fine,
                            (uint32_t)sizeof(vloc_localizer_options),
                            (uint32_t)sizeof(options_next), 3, 0xFFFFFFFFu};
  vloc_localizer_options plain;
  options_next o;
  size_t i;
  memset(&plain, 0, sizeof(plain));
  vloc_localizer_options_default(&plain);
  CHECK(plain.struct_size == sizeof(plain));
  CHECK(plain.min_inliers >= 4 && plain.max_features > 0 && plain.reprojection_error_px > 0);
  CHECK(plain.oblique_retry == 1); /* appended in 0.9, on by default */
  CHECK(plain.fine_octave == 0);   /* appended in 0.10, off by default */
  for (i = 0; i < sizeof(sizes) / sizeof(sizes[0]); ++i) {
    const uint32_t expect = sizes[i] >= first_release && sizes[i] <= sizeof(vloc_localizer_options)
                                ? sizes[i]
                                : (uint32_t)sizeof(vloc_localizer_options);
    memset(&o, CANARY, sizeof(o));
    o.s.struct_size = sizes[i];
    vloc_localizer_options_default(&o.s);
    CHECK(o.s.struct_size == expect);
    CHECK(untouched((const unsigned char*)&o + expect, sizeof(o) - expect));
    CHECK(memcmp((const unsigned char*)&o + sizeof(uint32_t),
                 (const unsigned char*)&plain + sizeof(uint32_t), expect - sizeof(uint32_t)) == 0);
  }
}

/* A binary PGM (P5, maxval 255, no comments), as make_query_pgm writes it. */
static uint8_t* read_pgm(const char* path, uint32_t* w, uint32_t* h) {
  FILE* f = fopen(path, "rb");
  unsigned width = 0, height = 0, maxval = 0;
  uint8_t* pixels;
  if (f == NULL) return NULL;
  if (fscanf(f, "P5 %u %u %u", &width, &height, &maxval) != 3 || maxval != 255 ||
      fgetc(f) == EOF) {
    fclose(f);
    return NULL;
  }
  pixels = (uint8_t*)malloc((size_t)width * height);
  if (pixels == NULL || fread(pixels, 1, (size_t)width * height, f) != (size_t)width * height) {
    free(pixels);
    fclose(f);
    return NULL;
  }
  fclose(f);
  *w = width;
  *h = height;
  return pixels;
}

int main(int argc, char** argv) {
  vloc_map* map = NULL;
  vloc_localizer* old_loc = NULL;
  vloc_localizer* new_loc = NULL;
  char message[256];
  uint8_t* pixels;
  uint32_t w = 0, h = 0;
  FILE* probe;
  vloc_status s;
  double fx, fy, cx, cy, acc[3];
  /* The 0.1 caller. */
  vloc_image im_old;
  vloc_camera cam_old;
  vloc_gravity g_old;
  vloc_localizer_options opt_old;
  result_old r_old;
  vloc_map_info info_old;
  /* The later caller. */
  image_next im_new;
  camera_next cam_new;
  gravity_next g_new;
  options_next opt_new;
  result_next r_new;
  map_info_next info_new;

  if (argc != 10) {
    fprintf(stderr, "usage: %s MAP.vloc QUERY.pgm fx fy cx cy ax ay az\n", argv[0]);
    return 2;
  }
  check_options_default();
  probe = fopen(argv[1], "rb");
  if (probe == NULL) {
    printf("SKIP: %s does not exist\n", argv[1]);
    return 77;
  }
  fclose(probe);
  pixels = read_pgm(argv[2], &w, &h);
  if (pixels == NULL) {
    printf("SKIP: cannot read %s\n", argv[2]);
    return 77;
  }
  fx = atof(argv[3]);
  fy = atof(argv[4]);
  cx = atof(argv[5]);
  cy = atof(argv[6]);
  acc[0] = atof(argv[7]);
  acc[1] = atof(argv[8]);
  acc[2] = atof(argv[9]);

  s = vloc_map_open(argv[1], &map, message, sizeof(message));
  if (s != VLOC_OK) {
    fprintf(stderr, "%s: %s\n", vloc_status_str(s), message);
    return 1;
  }

  /* Map info: a 0.1 size is accepted, a longer struct keeps its tail. */
  memset(&info_old, 0, sizeof(info_old));
  info_old.struct_size = sizeof(info_old);
  CHECK(vloc_map_get_info(map, &info_old) == VLOC_OK);
  memset(&info_new, CANARY, sizeof(info_new));
  info_new.s.struct_size = sizeof(info_new);
  CHECK(vloc_map_get_info(map, &info_new.s) == VLOC_OK);
  CHECK(info_new.s.struct_size == sizeof(info_new));
  CHECK(info_new.s.num_images == info_old.num_images && info_old.num_images > 0);
  CHECK(untouched(info_new.tail, PAD));
  info_old.struct_size = 4;
  CHECK(vloc_map_get_info(map, &info_old) == VLOC_ERROR_INVALID_ARGUMENT);

  /* The 0.1 caller: the structs it knew, at their 0.1 sizes. */
  opt_old.struct_size = sizeof(vloc_localizer_options); /* unchanged since 0.1 */
  vloc_localizer_options_default(&opt_old);
  CHECK(opt_old.struct_size == sizeof(vloc_localizer_options));
  s = vloc_localizer_create(map, &opt_old, &old_loc, message, sizeof(message));
  CHECK(s == VLOC_OK);
  memset(&im_old, 0, sizeof(im_old));
  im_old.struct_size = sizeof(im_old);
  im_old.format = VLOC_PIXEL_GRAY8;
  im_old.width = w;
  im_old.height = h;
  im_old.data = pixels;
  memset(&cam_old, 0, sizeof(cam_old));
  cam_old.struct_size = sizeof(cam_old);
  cam_old.fx = fx;
  cam_old.fy = fy;
  cam_old.cx = cx;
  cam_old.cy = cy;
  memset(&g_old, 0, sizeof(g_old));
  g_old.struct_size = sizeof(g_old);
  g_old.kind = VLOC_GRAVITY_ACCELEROMETER;
  g_old.v[0] = acc[0];
  g_old.v[1] = acc[1];
  g_old.v[2] = acc[2];
  memset(&r_old, CANARY, sizeof(r_old));
  r_old.s.struct_size = sizeof(result_0_1);

  /* The later caller: everything longer, zero tails on the inputs. */
  memset(&opt_new, 0, sizeof(opt_new));
  vloc_localizer_options_default(&opt_new.s);
  opt_new.s.struct_size = sizeof(opt_new);
  s = vloc_localizer_create(map, &opt_new.s, &new_loc, message, sizeof(message));
  CHECK(s == VLOC_OK);
  memset(&im_new, 0, sizeof(im_new));
  im_new.s = im_old;
  im_new.s.struct_size = sizeof(im_new);
  memset(&cam_new, 0, sizeof(cam_new));
  cam_new.s = cam_old;
  cam_new.s.struct_size = sizeof(cam_new);
  memset(&g_new, 0, sizeof(g_new));
  g_new.s = g_old;
  g_new.s.struct_size = sizeof(g_new);
  memset(&r_new, CANARY, sizeof(r_new));
  r_new.s.struct_size = sizeof(r_new);

  if (old_loc == NULL || new_loc == NULL) {
    fprintf(stderr, "cannot create the localizers: %s\n", message);
    return 1;
  }
  s = vloc_localize(old_loc, &im_old, &cam_old, &g_old, (vloc_result*)&r_old.s);
  CHECK(s == VLOC_OK);
  CHECK(r_old.s.status == VLOC_OK);
  CHECK(r_old.s.struct_size == sizeof(result_0_1));
  CHECK(untouched(r_old.after, PAD)); /* nothing written past the 0.1 layout */

  s = vloc_localize(new_loc, &im_new.s, &cam_new.s, &g_new.s, &r_new.s);
  CHECK(s == VLOC_OK);
  CHECK(r_new.s.status == VLOC_OK);
  CHECK(r_new.s.struct_size == sizeof(r_new));
  CHECK(untouched(r_new.tail, PAD));
  CHECK(r_new.s.solver != VLOC_SOLVER_AUTO);
  CHECK(r_new.s.refusal == VLOC_REFUSAL_NONE); /* appended in 0.8 */
  CHECK(r_new.s.retried == 0); /* appended in 0.9: localised at the first try */
  CHECK(strcmp(vloc_refusal_str(VLOC_REFUSAL_LOW_CONFIDENCE), "low confidence") == 0);
  /* How the features were extracted (appended after solver): at least one
   * run, at a threshold no higher than the default. */
  CHECK(r_new.s.extractions >= 1);
  CHECK(r_new.s.contrast_threshold > 0 && r_new.s.contrast_threshold <= 0.04);
  CHECK(r_new.s.used_gravity == (r_new.s.solver == VLOC_SOLVER_UPRIGHT ||
                                 r_new.s.solver == VLOC_SOLVER_VP_HOMOGRAPHY ||
                                 r_new.s.solver == VLOC_SOLVER_VP_TRANSLATION));

  /* A caller whose vloc_result ends at `solver` (before `extractions` was
   * appended): served, and nothing written past its size. */
  {
    const size_t mid = offsetof(vloc_result, extractions);
    result_next r_mid;
    memset(&r_mid, CANARY, sizeof(r_mid));
    r_mid.s.struct_size = (uint32_t)mid;
    CHECK(vloc_localize(new_loc, &im_new.s, &cam_new.s, &g_new.s, &r_mid.s) == VLOC_OK);
    CHECK(r_mid.s.solver == r_new.s.solver && r_mid.s.tx == r_new.s.tx);
    CHECK(untouched((const unsigned char*)&r_mid + mid, sizeof(r_mid) - mid));
  }

  /* The same pose, bit for bit: the same computation whatever the sizes. */
  CHECK(r_old.s.qw == r_new.s.qw && r_old.s.qx == r_new.s.qx && r_old.s.qy == r_new.s.qy &&
        r_old.s.qz == r_new.s.qz);
  CHECK(r_old.s.tx == r_new.s.tx && r_old.s.ty == r_new.s.ty && r_old.s.tz == r_new.s.tz);
  CHECK(r_old.s.num_inliers == r_new.s.num_inliers && r_old.s.num_inliers > 0);
  CHECK(r_old.s.used_gravity == r_new.s.used_gravity);
  printf("0.1 caller and later caller: q = (%.6f %.6f %.6f %.6f), t = (%.4f %.4f %.4f), "
         "%u inliers, solver %u\n",
         r_new.s.qw, r_new.s.qx, r_new.s.qy, r_new.s.qz, r_new.s.tx, r_new.s.ty, r_new.s.tz,
         r_new.s.num_inliers, r_new.s.solver);

  /* Smaller than any release: refused, with a message. */
  r_old.s.struct_size = 8;
  CHECK(vloc_localize(old_loc, &im_old, &cam_old, &g_old, (vloc_result*)&r_old.s) ==
        VLOC_ERROR_INVALID_ARGUMENT);
  r_old.s.struct_size = sizeof(result_0_1);
  cam_old.struct_size = 8;
  CHECK(vloc_localize(old_loc, &im_old, &cam_old, &g_old, (vloc_result*)&r_old.s) ==
        VLOC_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(vloc_localizer_last_error(old_loc), "vloc_camera") != NULL);
  cam_old.struct_size = sizeof(cam_old);
  /* An enum out of range is refused as an integer, never loaded as the enum. */
  memcpy((unsigned char*)&im_old + offsetof(vloc_image, format), "\x07\x00\x00\x00", 4);
  CHECK(vloc_localize(old_loc, &im_old, &cam_old, &g_old, (vloc_result*)&r_old.s) ==
        VLOC_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(vloc_localizer_last_error(old_loc), "pixel format") != NULL);
  /* A bad option is named in the message. */
  opt_old.min_inliers = 1;
  vloc_localizer_destroy(old_loc);
  s = vloc_localizer_create(map, &opt_old, &old_loc, message, sizeof(message));
  CHECK(s == VLOC_ERROR_INVALID_ARGUMENT && old_loc == NULL);
  CHECK(strstr(message, "min_inliers") != NULL);

  vloc_localizer_destroy(old_loc);
  vloc_localizer_destroy(new_loc);
  vloc_map_close(map);
  free(pixels);
  if (failures) return 1;
  printf("ok\n");
  return 0;
}
