/* A plain C99 program using only vloc.h: opens a map and prints its info.
 * Built with -std=c99 -Wall -Wextra -Werror -pedantic against libvloc.so.
 * Exit 77 (ctest's skip) when the map file does not exist. */
#include <stdio.h>
#include <string.h>

#include "vloc/vloc.h"

int main(int argc, char** argv) {
  vloc_map* map = NULL;
  vloc_map_info info;
  char message[256];
  vloc_status status;
  FILE* probe;

  if (argc != 2) {
    fprintf(stderr, "usage: %s MAP.vloc\n", argv[0]);
    return 2;
  }
  if (vloc_version_number() != VLOC_VERSION_NUMBER) {
    fprintf(stderr, "header %d does not match library %d\n", VLOC_VERSION_NUMBER,
            vloc_version_number());
    return 1;
  }
  probe = fopen(argv[1], "rb");
  if (probe == NULL) {
    printf("SKIP: %s does not exist\n", argv[1]);
    return 77;
  }
  fclose(probe);

  status = vloc_map_open(argv[1], &map, message, sizeof(message));
  if (status != VLOC_OK) {
    fprintf(stderr, "%s: %s\n", vloc_status_str(status), message);
    return 1;
  }
  memset(&info, 0, sizeof(info));
  info.struct_size = sizeof(info);
  status = vloc_map_get_info(map, &info);
  if (status != VLOC_OK) {
    fprintf(stderr, "vloc_map_get_info: %s\n", vloc_status_str(status));
    vloc_map_close(map);
    return 1;
  }
  printf("vloc %d, schema %u: %u images, %u keypoints (%u with depth), %u points, %u-D "
         "descriptors, index %s, gravity %s, first image %s\n",
         vloc_version_number(), info.schema_version, info.num_images, info.num_keypoints,
         info.num_keypoints_with_depth, info.num_points3d, info.descriptor_dim,
         info.has_index ? "yes" : "no", info.has_gravity ? "known" : "unknown",
         vloc_map_image_name(map, 0));
  vloc_map_close(map);
  /* Errors come back as statuses, never crashes. */
  status = vloc_map_open("/nonexistent.vloc", &map, message, sizeof(message));
  if (status != VLOC_ERROR_IO || map != NULL) return 1;
  return info.num_images > 0 ? 0 : 1;
}
