/* c_app: the smallest complete vloc application, in plain C99, using nothing
 * but vloc.h and libvloc.so. It opens a map, reads one binary PGM or PPM image,
 * takes the camera intrinsics (and optionally the accelerometer reading) from
 * the command line, localises, and prints the pose.
 *
 *   c_app MAP.vloc IMAGE.pgm|IMAGE.ppm fx fy cx cy [ax ay az]
 *
 * ax ay az: the accelerometer at rest in the camera frame (x right, y down,
 * z forward), m/s^2, about (0, -9.8, 0) for an upright camera.
 * Exit status: 0 localised, 3 not localised, 1 error, 2 bad command line. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pnm.h"
#include "vloc/vloc.h"

static int parse_double(const char* s, double* v) {
  char* end = NULL;
  *v = strtod(s, &end);
  return end != s && *end == '\0' && isfinite(*v);
}

static int usage(const char* argv0) {
  fprintf(stderr, "usage: %s MAP.vloc IMAGE.pgm|IMAGE.ppm fx fy cx cy [ax ay az]\n", argv0);
  return 2;
}

int main(int argc, char** argv) {
  vloc_map* map = NULL;
  vloc_localizer* localizer = NULL;
  vloc_localizer_options options;
  vloc_image image;
  vloc_camera camera;
  vloc_gravity gravity;
  vloc_result result;
  vloc_status status;
  pnm_image pnm;
  char message[512];
  double intrinsics[4];
  double accel[3];
  int have_gravity = 0;
  int i;
  int rc = 1;

  if (argc != 7 && argc != 10) return usage(argv[0]);
  for (i = 0; i < 4; ++i) {
    if (!parse_double(argv[3 + i], &intrinsics[i])) {
      fprintf(stderr, "c_app: '%s' is not a number (fx fy cx cy)\n", argv[3 + i]);
      return 2;
    }
  }
  if (intrinsics[0] <= 0 || intrinsics[1] <= 0) {
    fprintf(stderr, "c_app: focal lengths must be positive\n");
    return 2;
  }
  if (argc == 10) {
    for (i = 0; i < 3; ++i) {
      if (!parse_double(argv[7 + i], &accel[i])) {
        fprintf(stderr, "c_app: '%s' is not a number (ax ay az)\n", argv[7 + i]);
        return 2;
      }
    }
    have_gravity = 1;
  }
  if (vloc_version_number() != VLOC_VERSION_NUMBER) {
    fprintf(stderr, "c_app: compiled against vloc %d but linked with %d\n", VLOC_VERSION_NUMBER,
            vloc_version_number());
    return 1;
  }

  if (pnm_read(argv[2], &pnm, message, sizeof(message)) != 0) {
    fprintf(stderr, "c_app: %s\n", message);
    return 1;
  }

  status = vloc_map_open(argv[1], &map, message, sizeof(message));
  if (status != VLOC_OK) {
    fprintf(stderr, "c_app: cannot open the map: %s (%s)\n", message, vloc_status_str(status));
    goto done;
  }
  options.struct_size = 0; /* this header's struct: the defaults fill all of it */
  vloc_localizer_options_default(&options);
  status = vloc_localizer_create(map, &options, &localizer, message, sizeof(message));
  if (status != VLOC_OK) {
    fprintf(stderr, "c_app: cannot create a localizer: %s (%s)\n", message, vloc_status_str(status));
    goto done;
  }

  /* The image is borrowed for the call: pixels stay ours. */
  memset(&image, 0, sizeof(image));
  image.struct_size = sizeof(image);
  image.format = pnm.channels == 1 ? VLOC_PIXEL_GRAY8 : VLOC_PIXEL_RGB8;
  image.width = pnm.width;
  image.height = pnm.height;
  image.stride = pnm.width * pnm.channels;
  image.data = pnm.pixels;

  memset(&camera, 0, sizeof(camera));
  camera.struct_size = sizeof(camera);
  camera.fx = intrinsics[0];
  camera.fy = intrinsics[1];
  camera.cx = intrinsics[2];
  camera.cy = intrinsics[3];

  memset(&gravity, 0, sizeof(gravity));
  gravity.struct_size = sizeof(gravity);
  gravity.kind = VLOC_GRAVITY_ACCELEROMETER;
  for (i = 0; i < 3; ++i) gravity.v[i] = have_gravity ? accel[i] : 0.0;

  memset(&result, 0, sizeof(result));
  result.struct_size = sizeof(result);
  status = vloc_localize(localizer, &image, &camera, have_gravity ? &gravity : NULL, &result);
  if (status == VLOC_OK) {
    const char* db = vloc_map_image_name(map, result.db_image_index);
    printf("status: %s\n", vloc_status_str(status));
    printf("pose (world to camera) qw qx qy qz tx ty tz: %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
           result.qw, result.qx, result.qy, result.qz, result.tx, result.ty, result.tz);
    printf("position: %.6f %.6f %.6f\n", result.position[0], result.position[1], result.position[2]);
    printf("confidence: %.4f\n", result.confidence);
    printf("inliers: %u of %u matches\n", result.num_inliers, result.num_matches);
    printf("database image: %s\n", db != NULL ? db : "(none)");
    printf("gravity used: %s\n", result.used_gravity ? "yes" : "no");
    printf("time: %.1f ms\n", result.times.total_ms);
    rc = 0;
  } else if (status == VLOC_NOT_LOCALISED) {
    /* Why: "ambiguous place" asks the user for a view of what differs. */
    printf("status: %s: %s (best database image %u)\n", vloc_status_str(status),
           vloc_refusal_str(result.refusal), result.db_image_index);
    rc = 3;
  } else {
    fprintf(stderr, "c_app: %s: %s\n", vloc_status_str(status), vloc_localizer_last_error(localizer));
  }

done:
  vloc_localizer_destroy(localizer);
  vloc_map_close(map);
  pnm_free(&pnm);
  return rc;
}
