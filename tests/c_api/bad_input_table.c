/* Every C API function against every class of bad input, as a careless or
 * hostile C caller would pass it: NULL, a short or long struct_size, zero or
 * huge sizes, NaN or Inf, unknown enum values, short buffers, a stride below
 * the row. Each case states the statuses it may return and checks that an error
 * comes with a message, that no output is written past its struct_size, and
 * that the handles stay usable: the real query still localises at the end.
 * It prints the table the README carries (function x class -> statuses).
 * Usage: bad_input_table MAP.vloc QUERY.pgm fx fy cx cy ax ay az [TMPDIR]
 * Exit 77 (ctest's skip) when the map or the image does not exist. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "vloc/vloc.h"

enum { C_NULL, C_SHORT, C_LONG, C_ZERO, C_HUGE, C_NAN, C_ENUM, C_BUFFER, C_STRIDE, NUM_CLASSES };
static const char* const kClassNames[NUM_CLASSES] = {
    "NULL", "short struct_size", "long struct_size", "zero size", "huge size",
    "NaN or Inf", "unknown enum", "short buffer", "stride < row"};

#define MAX_FUNCS 32
static const char* funcs[MAX_FUNCS];
static unsigned cells[MAX_FUNCS][NUM_CLASSES]; /* bit s+1: status s seen; bit 0: "no status" */
static int num_funcs = 0, failures = 0, cases = 0, verbose = 0;

static int func_index(const char* name) {
  int i;
  for (i = 0; i < num_funcs; ++i) {
    if (strcmp(funcs[i], name) == 0) return i;
  }
  if (num_funcs == MAX_FUNCS) {
    fprintf(stderr, "FAIL more than MAX_FUNCS functions: raise it\n");
    exit(1);
  }
  funcs[num_funcs] = name;
  return num_funcs++;
}

#define BIT(s) (1u << ((unsigned)(s) + 1u))
#define OKS (BIT(VLOC_OK) | BIT(VLOC_NOT_LOCALISED))

/* One case: `got` must be one of `allowed`; an error must carry `message`. */
static void record(const char* fn, int cls, const char* what, int got, unsigned allowed,
                   const char* message) {
  const int f = func_index(fn);
  const int is_error = got != VLOC_OK && got != VLOC_NOT_LOCALISED;
  ++cases;
  cells[f][cls] |= got < 0 ? 1u : BIT(got);
  if (got >= 0 && !(allowed & BIT(got))) {
    fprintf(stderr, "FAIL %s, %s: %s gave %s\n", fn, kClassNames[cls], what,
            vloc_status_str((vloc_status)got));
    ++failures;
  } else if (got >= 0 && is_error && message != NULL && message[0] == '\0') {
    fprintf(stderr, "FAIL %s, %s: %s gave %s with no message\n", fn, kClassNames[cls], what,
            vloc_status_str((vloc_status)got));
    ++failures;
  } else if (verbose) {
    printf("ok   %-28s %-18s %-44s %s%s%s\n", fn, kClassNames[cls], what,
           got < 0 ? "(no status)" : vloc_status_str((vloc_status)got), message ? ": " : "",
           message ? message : "");
  }
}

#define CHECK(cond, what)                                                      \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "FAIL %s:%d: %s (%s)\n", __FILE__, __LINE__, what, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

#define PAD 32
#define CANARY 0xAB
static int untouched(const unsigned char* p, size_t n) {
  size_t i;
  for (i = 0; i < n; ++i) {
    if (p[i] != CANARY) return 0;
  }
  return 1;
}

static uint8_t* read_pgm(const char* path, uint32_t* w, uint32_t* h) {
  FILE* f = fopen(path, "rb");
  unsigned ww = 0, hh = 0, maxval = 0;
  uint8_t* px;
  if (f == NULL) return NULL;
  if (fscanf(f, "P5 %u %u %u", &ww, &hh, &maxval) != 3 || maxval != 255 || fgetc(f) == EOF) {
    fclose(f);
    return NULL;
  }
  px = (uint8_t*)malloc((size_t)ww * hh);
  if (px != NULL && fread(px, 1, (size_t)ww * hh, f) != (size_t)ww * hh) {
    free(px);
    px = NULL;
  }
  fclose(f);
  *w = ww;
  *h = hh;
  return px;
}

/* ------------------------------------------------------------- the map */

static uint8_t* read_file(const char* path, size_t* size) {
  FILE* f = fopen(path, "rb");
  long n;
  uint8_t* buf;
  if (f == NULL) return NULL;
  fseek(f, 0, SEEK_END);
  n = ftell(f);
  fseek(f, 0, SEEK_SET);
  /* 8 spare bytes so that a misaligned view of the map fits */
  buf = (uint8_t*)malloc((size_t)n + 8);
  if (buf != NULL && fread(buf, 1, (size_t)n, f) != (size_t)n) {
    free(buf);
    buf = NULL;
  }
  fclose(f);
  *size = (size_t)n;
  return buf;
}

static void map_cases(const char* map_path, const char* tmp) {
  char msg[256], path[512];
  unsigned char small[8 + PAD];
  vloc_map* m = (vloc_map*)0x1;
  size_t size = 0;
  uint8_t* bytes = read_file(map_path, &size);
  int st;
  FILE* f;

  st = vloc_map_open(NULL, &m, msg, sizeof(msg));
  record("vloc_map_open", C_NULL, "path NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  CHECK(m == NULL, "a failed open leaves *out_map NULL");
  st = vloc_map_open(map_path, NULL, msg, sizeof(msg));
  record("vloc_map_open", C_NULL, "out_map NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  st = vloc_map_open("/nonexistent/x.vloc", &m, NULL, 64);
  record("vloc_map_open", C_NULL, "error_message NULL, size 64", st, BIT(VLOC_ERROR_IO), NULL);
  snprintf(path, sizeof(path), "%s/empty.vloc", tmp);
  f = fopen(path, "wb");
  if (f != NULL) fclose(f);
  st = vloc_map_open(path, &m, msg, sizeof(msg));
  record("vloc_map_open", C_ZERO, "an empty file", st, BIT(VLOC_ERROR_MAP_TRUNCATED), msg);
  memset(msg, CANARY, sizeof(msg));
  st = vloc_map_open(path, &m, msg, 0);
  record("vloc_map_open", C_ZERO, "error_message_size 0", st, BIT(VLOC_ERROR_MAP_TRUNCATED), NULL);
  CHECK(untouched((unsigned char*)msg, sizeof(msg)), "error_message_size 0: nothing written");
  memset(small, CANARY, sizeof(small));
  st = vloc_map_open(path, &m, (char*)small, 8);
  record("vloc_map_open", C_BUFFER, "error_message of 8 bytes", st, BIT(VLOC_ERROR_MAP_TRUNCATED),
         NULL);
  CHECK(small[7] == '\0' && strlen((char*)small) == 7 && untouched(small + 8, PAD),
        "a short message buffer gets a truncated, terminated message and nothing past it");
  st = vloc_map_open(tmp, &m, msg, sizeof(msg));
  record("vloc_map_open", C_ENUM, "a directory", st, BIT(VLOC_ERROR_IO), msg);
  snprintf(path, sizeof(path), "%s/fifo.vloc", tmp);
  unlink(path);
  if (mkfifo(path, 0600) == 0) {
    /* Used to block for ever in open() before the regular-file check. */
    st = vloc_map_open(path, &m, msg, sizeof(msg));
    record("vloc_map_open", C_ENUM, "a FIFO", st, BIT(VLOC_ERROR_IO), msg);
    CHECK(strstr(msg, "FIFO") != NULL, "the message says it is a FIFO");
    unlink(path);
  }
  st = vloc_map_open("/dev/zero", &m, msg, sizeof(msg));
  record("vloc_map_open", C_ENUM, "a character device", st, BIT(VLOC_ERROR_IO), msg);
  st = vloc_map_open_with_flags(map_path, 0x80000000u, &m, msg, sizeof(msg));
  record("vloc_map_open_with_flags", C_ENUM, "flags 0x80000000", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  CHECK(m == NULL, "a refused open leaves *out_map NULL");
  st = vloc_map_open_with_flags(NULL, VLOC_MAP_OPEN_COPY, &m, msg, sizeof(msg));
  record("vloc_map_open_with_flags", C_NULL, "path NULL, COPY", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  st = vloc_map_open_with_flags(tmp, VLOC_MAP_OPEN_COPY, &m, msg, sizeof(msg));
  record("vloc_map_open_with_flags", C_ENUM, "a directory, COPY", st, BIT(VLOC_ERROR_IO), msg);
  st = vloc_map_open_with_flags("/dev/zero", VLOC_MAP_OPEN_COPY, &m, msg, sizeof(msg));
  record("vloc_map_open_with_flags", C_ENUM, "a character device, COPY", st, BIT(VLOC_ERROR_IO),
         msg);
  snprintf(path, sizeof(path), "%s/empty.vloc", tmp);
  st = vloc_map_open_with_flags(path, VLOC_MAP_OPEN_COPY, &m, msg, sizeof(msg));
  record("vloc_map_open_with_flags", C_ZERO, "an empty file, COPY", st,
         BIT(VLOC_ERROR_MAP_TRUNCATED), msg);
  st = vloc_map_open_with_flags(map_path, VLOC_MAP_OPEN_COPY, &m, msg, sizeof(msg));
  CHECK(st == VLOC_OK, "the intact map opens with VLOC_MAP_OPEN_COPY");
  vloc_map_close(m);

  if (bytes == NULL) {
    fprintf(stderr, "FAIL cannot read %s\n", map_path);
    ++failures;
    return;
  }
  st = vloc_map_open_buffer(NULL, size, &m, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_NULL, "data NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  st = vloc_map_open_buffer(bytes, size, NULL, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_NULL, "out_map NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  st = vloc_map_open_buffer(bytes, 0, &m, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_ZERO, "size 0", st, BIT(VLOC_ERROR_MAP_TRUNCATED), msg);
  st = vloc_map_open_buffer(bytes, size / 2, &m, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_BUFFER, "the first half of a map", st,
         BIT(VLOC_ERROR_MAP_TRUNCATED), msg);
  st = vloc_map_open_buffer(bytes, 40, &m, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_BUFFER, "40 bytes of a map", st, BIT(VLOC_ERROR_MAP_TRUNCATED),
         msg);
  memmove(bytes + 1, bytes, size);
  st = vloc_map_open_buffer(bytes + 1, size, &m, msg, sizeof(msg));
  record("vloc_map_open_buffer", C_ENUM, "data not 8-byte aligned", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  memmove(bytes, bytes + 1, size);
  bytes[size / 3] ^= 0x10;
  /* Open checks the tables and small sections; a large section's flip is
   * caught by its block's first use, or at once by vloc_map_verify. */
  st = vloc_map_open_buffer(bytes, size, &m, msg, sizeof(msg));
  if (st == VLOC_OK) {
    st = vloc_map_verify(m, msg, sizeof(msg));
    vloc_map_close(m);
  }
  record("vloc_map_verify", C_BUFFER, "one bit flipped (open, then verify)", st,
         BIT(VLOC_ERROR_MAP_CHECKSUM) | BIT(VLOC_ERROR_MAP_CORRUPT), msg);
  st = vloc_map_verify(NULL, msg, sizeof(msg));
  record("vloc_map_verify", C_NULL, "map NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bytes[size / 3] ^= 0x10;
  st = vloc_map_open_buffer(bytes, size, &m, msg, sizeof(msg));
  CHECK(st == VLOC_OK, "the intact map opens from a buffer");
  vloc_map_close(m);
  free(bytes);
  vloc_map_close(NULL);
  record("vloc_map_close", C_NULL, "NULL", -1, 0, NULL);
}

static void info_cases(const vloc_map* map) {
  struct {
    vloc_map_info s;
    unsigned char tail[PAD];
  } next;
  vloc_map_info info;
  int st;
  memset(&info, 0, sizeof(info));
  info.struct_size = sizeof(info);
  st = vloc_map_get_info(NULL, &info);
  record("vloc_map_get_info", C_NULL, "map NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), NULL);
  st = vloc_map_get_info(map, NULL);
  record("vloc_map_get_info", C_NULL, "info NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), NULL);
  info.struct_size = 4;
  st = vloc_map_get_info(map, &info);
  record("vloc_map_get_info", C_SHORT, "struct_size 4", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), NULL);
  info.struct_size = 0;
  st = vloc_map_get_info(map, &info);
  record("vloc_map_get_info", C_ZERO, "struct_size 0", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), NULL);
  memset(&next, CANARY, sizeof(next));
  next.s.struct_size = sizeof(next);
  st = vloc_map_get_info(map, &next.s);
  record("vloc_map_get_info", C_LONG, "a newer caller's larger struct", st, BIT(VLOC_OK), NULL);
  CHECK(untouched(next.tail, PAD) && next.s.num_images > 0, "nothing written past this struct");

  CHECK(vloc_map_image_name(NULL, 0) == NULL, "image name of a NULL map is NULL");
  record("vloc_map_image_name", C_NULL, "map NULL -> NULL", -1, 0, NULL);
  CHECK(vloc_map_image_name(map, 0xFFFFFFFFu) == NULL, "an index past the end is NULL");
  record("vloc_map_image_name", C_HUGE, "index 2^32-1 -> NULL", -1, 0, NULL);

  CHECK(strcmp(vloc_status_str((vloc_status)-1), "unknown status") == 0, "status -1");
  CHECK(strcmp(vloc_status_str((vloc_status)1000), "unknown status") == 0, "status 1000");
  record("vloc_status_str", C_ENUM, "-1 and 1000 -> \"unknown status\"", -1, 0, NULL);
}

static void options_cases(const vloc_map* map) {
  vloc_localizer_options o, bad;
  vloc_localizer* loc = (vloc_localizer*)0x1;
  char msg[256];
  int st;
  struct {
    vloc_localizer_options s;
    unsigned char tail[PAD];
  } next;

  vloc_localizer_options_default(NULL);
  record("vloc_localizer_options_default", C_NULL, "NULL", -1, 0, NULL);
  memset(&o, 0, sizeof(o));
  o.struct_size = 3;
  vloc_localizer_options_default(&o);
  CHECK(o.struct_size == sizeof(o), "an unknown struct_size gets this header's struct");
  record("vloc_localizer_options_default", C_SHORT, "struct_size 3 -> sizeof", -1, 0, NULL);

  st = vloc_localizer_create(NULL, NULL, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_NULL, "map NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  CHECK(loc == NULL, "a failed create leaves *out NULL");
  st = vloc_localizer_create(map, NULL, NULL, msg, sizeof(msg));
  record("vloc_localizer_create", C_NULL, "out NULL", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.struct_size = 8;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_SHORT, "options struct_size 8", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.max_image_size = 0;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ZERO, "max_image_size 0", st, BIT(VLOC_ERROR_INVALID_ARGUMENT),
         msg);
  bad = o;
  bad.min_inliers = 0;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ZERO, "min_inliers 0", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.max_features = 0xFFFFFFFFu;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_HUGE, "max_features 2^32-1", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.num_candidates = 0xFFFFFFFFu;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_HUGE, "num_candidates 2^32-1", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.reprojection_error_px = NAN;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_NAN, "reprojection_error_px NaN", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.reprojection_error_px = INFINITY;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_NAN, "reprojection_error_px Inf", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.solver = (vloc_solver)77;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ENUM, "solver 77", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.solver = (vloc_solver)-1;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ENUM, "solver -1", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  bad = o;
  bad.oblique_retry = 2;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ENUM, "oblique_retry 2", st, BIT(VLOC_ERROR_INVALID_ARGUMENT),
         msg);
  CHECK(strstr(msg, "oblique_retry") != NULL, "oblique_retry 2: the message names it");
  bad = o;
  bad.fine_octave = 7;
  st = vloc_localizer_create(map, &bad, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_ENUM, "fine_octave 7", st, BIT(VLOC_ERROR_INVALID_ARGUMENT), msg);
  CHECK(strstr(msg, "fine_octave") != NULL, "fine_octave 7: the message names it");
  memset(msg, CANARY, sizeof(msg));
  bad.solver = (vloc_solver)77;
  st = vloc_localizer_create(map, &bad, &loc, msg, 0);
  record("vloc_localizer_create", C_BUFFER, "error_message_size 0", st,
         BIT(VLOC_ERROR_INVALID_ARGUMENT), NULL);
  CHECK(untouched((unsigned char*)msg, sizeof(msg)), "error_message_size 0: nothing written");
  memset(&next, 0, sizeof(next));
  next.s = o;
  next.s.struct_size = sizeof(next);
  st = vloc_localizer_create(map, &next.s, &loc, msg, sizeof(msg));
  record("vloc_localizer_create", C_LONG, "options from a newer caller, tail 0", st, BIT(VLOC_OK),
         msg);
  vloc_localizer_destroy(loc);
  vloc_localizer_destroy(NULL);
  record("vloc_localizer_destroy", C_NULL, "NULL", -1, 0, NULL);
  CHECK(strcmp(vloc_localizer_last_error(NULL), "") != 0, "last_error(NULL) says so");
  record("vloc_localizer_last_error", C_NULL, "NULL -> \"localizer is NULL\"", -1, 0, NULL);
}

/* ------------------------------------------------------ localisation */

typedef struct {
  vloc_localizer* loc;
  vloc_image image;
  vloc_camera camera;
  vloc_gravity gravity;
  vloc_pose_prior prior;
} query;

static vloc_result no_result; /* loc_case's marker for "pass NULL as the result" */

static void loc_case(query* q, int cls, const char* what, const vloc_image* im,
                     const vloc_camera* cam, const vloc_gravity* g, const vloc_pose_prior* p,
                     vloc_result* r, unsigned allowed) {
  vloc_result local;
  const char* fn = p ? "vloc_localize_with_prior" : "vloc_localize";
  int st;
  if (r == &no_result) {
    r = NULL;
  } else if (r == NULL) {
    memset(&local, 0, sizeof(local));
    local.struct_size = sizeof(local);
    r = &local;
  }
  st = p ? vloc_localize_with_prior(q->loc, im, cam, g, p, r) : vloc_localize(q->loc, im, cam, g, r);
  record(fn, cls, what, st, allowed, vloc_localizer_last_error(q->loc));
  if (r != NULL && r->struct_size >= sizeof(local) && st != VLOC_OK && st != VLOC_NOT_LOCALISED &&
      im != NULL && cam != NULL) {
    CHECK((int)r->status == st, "result->status is the returned status");
  }
}

#define INV BIT(VLOC_ERROR_INVALID_ARGUMENT)

static void localize_cases(query* q) {
  vloc_image im;
  vloc_camera cam;
  vloc_gravity g;
  vloc_pose_prior p;
  vloc_result short_result;
  uint8_t tiny[16] = {0};
  struct {
    vloc_result s;
    unsigned char tail[PAD];
  } next_result;
  struct {
    vloc_image s;
    unsigned char tail[PAD];
  } next_image;
  struct {
    vloc_pose_prior s;
    unsigned char tail[PAD];
  } next_prior;
  int st;

  st = vloc_localize(NULL, &q->image, &q->camera, NULL, NULL);
  record("vloc_localize", C_NULL, "localizer NULL", st, INV, NULL);
  loc_case(q, C_NULL, "image NULL", NULL, &q->camera, NULL, NULL, NULL, INV);
  loc_case(q, C_NULL, "camera NULL", &q->image, NULL, NULL, NULL, NULL, INV);
  loc_case(q, C_NULL, "result NULL", &q->image, &q->camera, NULL, NULL, &no_result, INV);
  im = q->image;
  im.data = NULL;
  loc_case(q, C_NULL, "image data NULL", &im, &q->camera, NULL, NULL, NULL, INV);

  im = q->image;
  im.struct_size = 4;
  loc_case(q, C_SHORT, "image struct_size 4", &im, &q->camera, NULL, NULL, NULL, INV);
  cam = q->camera;
  cam.struct_size = 0;
  loc_case(q, C_SHORT, "camera struct_size 0", &q->image, &cam, NULL, NULL, NULL, INV);
  g = q->gravity;
  g.struct_size = 2;
  loc_case(q, C_SHORT, "gravity struct_size 2", &q->image, &q->camera, &g, NULL, NULL, INV);
  memset(&short_result, 0, sizeof(short_result));
  short_result.struct_size = 8;
  loc_case(q, C_SHORT, "result struct_size 8", &q->image, &q->camera, NULL, NULL, &short_result, INV);

  memset(&next_image, 0, sizeof(next_image));
  next_image.s = q->image;
  next_image.s.struct_size = sizeof(next_image);
  memset(&next_result, CANARY, sizeof(next_result));
  next_result.s.struct_size = sizeof(next_result);
  loc_case(q, C_LONG, "image and result from a newer caller", &next_image.s, &q->camera,
           &q->gravity, NULL, &next_result.s, BIT(VLOC_OK));
  CHECK(untouched(next_result.tail, PAD), "nothing written past the result");

  im = q->image;
  im.width = 0;
  loc_case(q, C_ZERO, "width 0", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.height = 0;
  loc_case(q, C_ZERO, "height 0", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.width = im.height = 1;
  im.data = tiny;
  im.stride = 0;
  loc_case(q, C_ZERO, "a 1x1 image", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.height = 1;
  loc_case(q, C_ZERO, "a 1-row image (1920x1)", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.width = 15;
  im.stride = q->image.width;
  loc_case(q, C_ZERO, "15 pixels wide", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.width = 70000;
  im.stride = 70000;
  loc_case(q, C_HUGE, "width 70000", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.height = 0xFFFFFFFFu;
  loc_case(q, C_HUGE, "height 2^32-1", &im, &q->camera, NULL, NULL, NULL, INV);
  cam = q->camera;
  cam.fx = 1e300;
  cam.fy = 1e300;
  loc_case(q, C_HUGE, "focal length 1e300", &q->image, &cam, NULL, NULL, NULL,
           INV | BIT(VLOC_NOT_LOCALISED));
  cam = q->camera;
  cam.has_distortion = 1;
  cam.k1 = 1e30;
  loc_case(q, C_HUGE, "k1 1e30", &q->image, &cam, NULL, NULL, NULL, INV);

  cam = q->camera;
  cam.fx = NAN;
  loc_case(q, C_NAN, "fx NaN", &q->image, &cam, NULL, NULL, NULL, INV);
  cam = q->camera;
  cam.cy = INFINITY;
  loc_case(q, C_NAN, "cy Inf", &q->image, &cam, NULL, NULL, NULL, INV);
  cam = q->camera;
  cam.fy = -cam.fy;
  loc_case(q, C_NAN, "fy negative", &q->image, &cam, NULL, NULL, NULL, INV);
  cam = q->camera;
  cam.has_distortion = 1;
  cam.k2 = NAN;
  loc_case(q, C_NAN, "k2 NaN", &q->image, &cam, NULL, NULL, NULL, INV);
  g = q->gravity;
  g.v[1] = NAN;
  loc_case(q, C_NAN, "gravity NaN", &q->image, &q->camera, &g, NULL, NULL, INV);
  g = q->gravity;
  g.v[0] = -INFINITY;
  loc_case(q, C_NAN, "gravity -Inf", &q->image, &q->camera, &g, NULL, NULL, INV);
  g = q->gravity;
  g.v[0] = g.v[1] = g.v[2] = 0;
  loc_case(q, C_ZERO, "gravity of length 0", &q->image, &q->camera, &g, NULL, NULL, INV);

  im = q->image;
  im.format = (vloc_pixel_format)42;
  loc_case(q, C_ENUM, "pixel format 42", &im, &q->camera, NULL, NULL, NULL, INV);
  im.format = (vloc_pixel_format)-5;
  loc_case(q, C_ENUM, "pixel format -5", &im, &q->camera, NULL, NULL, NULL, INV);
  g = q->gravity;
  g.kind = (vloc_gravity_kind)9;
  loc_case(q, C_ENUM, "gravity kind 9", &q->image, &q->camera, &g, NULL, NULL, INV);
  im = q->image;
  im.stride = im.width - 1;
  loc_case(q, C_STRIDE, "stride = width - 1", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.format = VLOC_PIXEL_RGB8;
  im.stride = im.width * 2;
  loc_case(q, C_STRIDE, "RGB8 with stride 2 x width", &im, &q->camera, NULL, NULL, NULL, INV);
  im = q->image;
  im.format = VLOC_PIXEL_NV12;
  im.width -= 1;
  loc_case(q, C_STRIDE, "NV12 of odd width", &im, &q->camera, NULL, NULL, NULL, INV);

  /* Priors. */
  {
    vloc_result r;
    memset(&r, 0, sizeof(r));
    r.struct_size = sizeof(r);
    st = vloc_localize_with_prior(q->loc, &q->image, &q->camera, &q->gravity, NULL, &r);
    record("vloc_localize_with_prior", C_NULL, "prior NULL (= vloc_localize)", st, BIT(VLOC_OK),
           vloc_localizer_last_error(q->loc));
    CHECK(r.path == VLOC_PATH_GLOBAL, "no prior: the global path");
  }
  p = q->prior;
  p.struct_size = 4;
  loc_case(q, C_SHORT, "prior struct_size 4", &q->image, &q->camera, NULL, &p, NULL, INV);
  memset(&next_prior, 0, sizeof(next_prior));
  next_prior.s = q->prior;
  next_prior.s.struct_size = sizeof(next_prior);
  loc_case(q, C_LONG, "a newer caller's prior", &q->image, &q->camera, &q->gravity, &next_prior.s,
           NULL, BIT(VLOC_OK));
  p = q->prior;
  p.tx = NAN;
  loc_case(q, C_NAN, "prior tx NaN", &q->image, &q->camera, NULL, &p, NULL, INV);
  p = q->prior;
  p.position_sigma = INFINITY;
  loc_case(q, C_NAN, "prior sigma Inf", &q->image, &q->camera, NULL, &p, NULL, INV);
  p = q->prior;
  p.rotation_sigma_deg = -1;
  loc_case(q, C_NAN, "prior sigma negative", &q->image, &q->camera, NULL, &p, NULL, INV);
  p = q->prior;
  p.qw *= 2;
  loc_case(q, C_HUGE, "prior quaternion of norm 2", &q->image, &q->camera, NULL, &p, NULL, INV);
  p = q->prior;
  p.qw = p.qx = p.qy = p.qz = 0;
  loc_case(q, C_ZERO, "prior quaternion 0", &q->image, &q->camera, NULL, &p, NULL, INV);
  p = q->prior;
  p.position_sigma = 1e6;
  p.rotation_sigma_deg = 1e6;
  loc_case(q, C_HUGE, "prior sigmas 1e6", &q->image, &q->camera, &q->gravity, &p, NULL,
           BIT(VLOC_OK));
}

static void tracker_cases(query* q, const vloc_map* map) {
  vloc_tracker_options to, bad;
  vloc_tracker* t = (vloc_tracker*)0x1;
  vloc_track_result r, short_r;
  vloc_result short_fix;
  vloc_motion m;
  vloc_image im;
  char msg[256];
  int st;
  struct {
    vloc_track_result s;
    unsigned char tail[PAD];
  } next_r;

  vloc_tracker_options_default(NULL);
  record("vloc_tracker_options_default", C_NULL, "NULL", -1, 0, NULL);
  memset(&to, 0, sizeof(to));
  vloc_tracker_options_default(&to);
  st = vloc_tracker_create(NULL, NULL, NULL, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_NULL, "map NULL", st, INV, msg);
  CHECK(t == NULL, "a failed create leaves *out NULL");
  st = vloc_tracker_create(map, NULL, NULL, NULL, msg, sizeof(msg));
  record("vloc_tracker_create", C_NULL, "out NULL", st, INV, msg);
  bad = to;
  bad.struct_size = 4;
  st = vloc_tracker_create(map, NULL, &bad, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_SHORT, "options struct_size 4", st, INV, msg);
  bad = to;
  bad.gate_sigmas = NAN;
  st = vloc_tracker_create(map, NULL, &bad, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_NAN, "gate_sigmas NaN", st, INV, msg);
  bad = to;
  bad.max_prediction_s = INFINITY;
  st = vloc_tracker_create(map, NULL, &bad, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_NAN, "max_prediction_s Inf", st, INV, msg);
  bad = to;
  bad.acceleration_sigma = 0;
  st = vloc_tracker_create(map, NULL, &bad, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_ZERO, "acceleration_sigma 0", st, INV, msg);
  bad = to;
  bad.relocalise_interval_s = 1e300;
  st = vloc_tracker_create(map, NULL, &bad, &t, msg, sizeof(msg));
  record("vloc_tracker_create", C_HUGE, "relocalise_interval_s 1e300", st,
         BIT(VLOC_OK) | INV, msg);
  vloc_tracker_destroy(t);
  t = NULL;
  st = vloc_tracker_create(map, NULL, &to, &t, msg, sizeof(msg));
  CHECK(st == VLOC_OK && t != NULL, "a tracker with the defaults");
  if (t == NULL) return;

  memset(&r, 0, sizeof(r));
  r.struct_size = sizeof(r);
  st = vloc_tracker_push(NULL, 1.0, &q->image, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_NULL, "tracker NULL", st, INV, NULL);
  st = vloc_tracker_push(t, 1.0, NULL, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_NULL, "image NULL", st, INV, vloc_tracker_last_error(t));
  st = vloc_tracker_push(t, 1.0, &q->image, NULL, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_NULL, "camera NULL", st, INV, vloc_tracker_last_error(t));
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, NULL, NULL, NULL);
  record("vloc_tracker_push", C_NULL, "result NULL", st, INV, vloc_tracker_last_error(t));
  short_r = r;
  short_r.struct_size = 4;
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, NULL, &short_r, NULL);
  record("vloc_tracker_push", C_SHORT, "result struct_size 4", st, INV, vloc_tracker_last_error(t));
  memset(&short_fix, 0, sizeof(short_fix));
  short_fix.struct_size = 8;
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, NULL, &r, &short_fix);
  record("vloc_tracker_push", C_SHORT, "fix struct_size 8", st, INV, vloc_tracker_last_error(t));
  m.struct_size = 4;
  m.qw = 1;
  m.qx = m.qy = m.qz = m.tx = m.ty = m.tz = 0;
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, &m, &r, NULL);
  record("vloc_tracker_push", C_SHORT, "motion struct_size 4", st, INV, vloc_tracker_last_error(t));
  st = vloc_tracker_push(t, NAN, &q->image, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_NAN, "timestamp NaN", st, INV, vloc_tracker_last_error(t));
  st = vloc_tracker_push(t, INFINITY, &q->image, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_NAN, "timestamp Inf", st, INV, vloc_tracker_last_error(t));
  m.struct_size = sizeof(m);
  m.ty = NAN;
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, &m, &r, NULL);
  record("vloc_tracker_push", C_NAN, "motion ty NaN", st, INV, vloc_tracker_last_error(t));
  m.ty = 0;
  m.qw = 0;
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, NULL, &m, &r, NULL);
  record("vloc_tracker_push", C_ZERO, "motion quaternion 0", st, INV, vloc_tracker_last_error(t));
  im = q->image;
  im.format = (vloc_pixel_format)1234;
  st = vloc_tracker_push(t, 1.0, &im, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_ENUM, "pixel format 1234", st, INV, vloc_tracker_last_error(t));
  im = q->image;
  im.stride = 1;
  st = vloc_tracker_push(t, 1.0, &im, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_STRIDE, "stride 1", st, INV, vloc_tracker_last_error(t));
  im = q->image;
  im.width = 0;
  st = vloc_tracker_push(t, 1.0, &im, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_ZERO, "width 0", st, INV, vloc_tracker_last_error(t));
  memset(&next_r, CANARY, sizeof(next_r));
  next_r.s.struct_size = sizeof(next_r);
  st = vloc_tracker_push(t, 1.0, &q->image, &q->camera, &q->gravity, NULL, &next_r.s, NULL);
  record("vloc_tracker_push", C_LONG, "a newer caller's result", st, BIT(VLOC_OK),
         vloc_tracker_last_error(t));
  CHECK(untouched(next_r.tail, PAD), "nothing written past the track result");
  CHECK(next_r.s.state != VLOC_TRACK_LOST, "the errors before left the tracker usable");
  st = vloc_tracker_push(t, 0.5, &q->image, &q->camera, NULL, NULL, &r, NULL);
  record("vloc_tracker_push", C_HUGE, "a timestamp going back", st, INV, vloc_tracker_last_error(t));
  vloc_tracker_reset(NULL);
  record("vloc_tracker_reset", C_NULL, "NULL", -1, 0, NULL);
  vloc_tracker_destroy(t);
  vloc_tracker_destroy(NULL);
  record("vloc_tracker_destroy", C_NULL, "NULL", -1, 0, NULL);
  CHECK(strcmp(vloc_tracker_last_error(NULL), "") != 0, "last_error(NULL) says so");
  record("vloc_tracker_last_error", C_NULL, "NULL -> \"tracker is NULL\"", -1, 0, NULL);
}

static const char* short_name(int s) {
  switch (s) {
    case VLOC_OK: return "OK";
    case VLOC_NOT_LOCALISED: return "NOT_LOCALISED";
    case VLOC_ERROR_INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case VLOC_ERROR_IO: return "IO";
    case VLOC_ERROR_MAP_TRUNCATED: return "MAP_TRUNCATED";
    case VLOC_ERROR_MAP_CORRUPT: return "MAP_CORRUPT";
    case VLOC_ERROR_MAP_CHECKSUM: return "MAP_CHECKSUM";
    default: return vloc_status_str((vloc_status)s);
  }
}

static void print_table(void) {
  int f, c, s;
  printf("| function |");
  for (c = 0; c < NUM_CLASSES; ++c) printf(" %s |", kClassNames[c]);
  printf("\n|---|");
  for (c = 0; c < NUM_CLASSES; ++c) printf("---|");
  printf("\n");
  for (f = 0; f < num_funcs; ++f) {
    printf("| `%s` |", funcs[f]);
    for (c = 0; c < NUM_CLASSES; ++c) {
      const char* sep = " ";
      if (cells[f][c] == 0) {
        printf(" |");
        continue;
      }
      if (cells[f][c] & 1u) {
        printf(" no crash");
        sep = ", ";
      }
      for (s = 0; s < 31; ++s) {
        if (cells[f][c] & BIT(s)) {
          printf("%s%s", sep, short_name(s));
          sep = ", ";
        }
      }
      printf(" |");
    }
    printf("\n");
  }
}

int main(int argc, char** argv) {
  vloc_map* map = NULL;
  vloc_localizer_options o;
  query q;
  char msg[256];
  const char* tmp;
  uint32_t w = 0, h = 0;
  uint8_t* pixels;
  vloc_result r;
  int i;
  FILE* probe;
  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "-v") == 0) {
      verbose = 1;
      memmove(argv + i, argv + i + 1, (size_t)(argc - i) * sizeof(char*));
      --argc;
    }
  }
  if (argc < 10) {
    fprintf(stderr, "usage: %s [-v] MAP.vloc QUERY.pgm fx fy cx cy ax ay az [TMPDIR]\n", argv[0]);
    return 2;
  }
  tmp = argc > 10 ? argv[10] : "/tmp";
  probe = fopen(argv[1], "rb");
  if (probe == NULL) {
    fprintf(stderr, "skip: %s is absent\n", argv[1]);
    return 77;
  }
  fclose(probe);
  pixels = read_pgm(argv[2], &w, &h);
  if (pixels == NULL) {
    fprintf(stderr, "skip: cannot read %s\n", argv[2]);
    return 77;
  }
  if (vloc_map_open(argv[1], &map, msg, sizeof(msg)) != VLOC_OK) {
    fprintf(stderr, "cannot open the map: %s\n", msg);
    return 1;
  }
  memset(&o, 0, sizeof(o));
  vloc_localizer_options_default(&o);
  memset(&q, 0, sizeof(q));
  if (vloc_localizer_create(map, &o, &q.loc, msg, sizeof(msg)) != VLOC_OK) {
    fprintf(stderr, "cannot create a localizer: %s\n", msg);
    return 1;
  }
  q.image.struct_size = sizeof(q.image);
  q.image.format = VLOC_PIXEL_GRAY8;
  q.image.width = w;
  q.image.height = h;
  q.image.data = pixels;
  q.camera.struct_size = sizeof(q.camera);
  q.camera.fx = atof(argv[3]);
  q.camera.fy = atof(argv[4]);
  q.camera.cx = atof(argv[5]);
  q.camera.cy = atof(argv[6]);
  q.gravity.struct_size = sizeof(q.gravity);
  q.gravity.kind = VLOC_GRAVITY_ACCELEROMETER;
  q.gravity.v[0] = atof(argv[7]);
  q.gravity.v[1] = atof(argv[8]);
  q.gravity.v[2] = atof(argv[9]);

  /* The control: the query localises, and its pose is the prior of the cases. */
  memset(&r, 0, sizeof(r));
  r.struct_size = sizeof(r);
  if (vloc_localize(q.loc, &q.image, &q.camera, &q.gravity, &r) != VLOC_OK) {
    fprintf(stderr, "FAIL the control query does not localise: %s\n", vloc_localizer_last_error(q.loc));
    return 1;
  }
  q.prior.struct_size = sizeof(q.prior);
  q.prior.qw = r.qw;
  q.prior.qx = r.qx;
  q.prior.qy = r.qy;
  q.prior.qz = r.qz;
  q.prior.tx = r.tx;
  q.prior.ty = r.ty;
  q.prior.tz = r.tz;
  q.prior.position_sigma = 0.1;
  q.prior.rotation_sigma_deg = 2;

  map_cases(argv[1], tmp);
  info_cases(map);
  options_cases(map);
  localize_cases(&q);
  tracker_cases(&q, map);

  /* After every refusal the localizer gives the control's pose again. */
  {
    vloc_result again;
    memset(&again, 0, sizeof(again));
    again.struct_size = sizeof(again);
    CHECK(vloc_localize(q.loc, &q.image, &q.camera, &q.gravity, &again) == VLOC_OK &&
              fabs(again.tx - r.tx) < 1e-9 && fabs(again.ty - r.ty) < 1e-9 &&
              fabs(again.tz - r.tz) < 1e-9 && vloc_localizer_last_error(q.loc)[0] == '\0',
          "the localizer is unchanged by the bad calls");
  }
  vloc_localizer_destroy(q.loc);
  vloc_map_close(map);
  free(pixels);
  print_table();
  printf("%d cases, %d failures\n", cases, failures);
  return failures == 0 ? 0 : 1;
}
