# Map making, end to end, offline: nothing here is in libvloc.
#   mapping/  kapture and COLMAP readers, the builder (matching, triangulation),
#             the writer, confidence training (calibrate), kapture-to-API glue
#   plot/     top-down map plots and match overlays
#   sim/      the synthetic mall and vloc-sim
#   util/     atomic file writes, progress lines, parallel loops (offline only)
#   tool/     the vloc-map program
#   schema/   the FlatBuffers schema of the map file (added from the top level,
#             since libvloc's reader needs its generated header)
vloc_add_offline_library(vloc_maps
  SOURCES mapping/api_glue.cc mapping/calibrate.cc mapping/kapture.cc mapping/colmap_binary.cc
          mapping/photo.cc mapping/panorama.cc mapping/map_builder.cc mapping/text_fields.cc mapping/trajectory_input.cc
          mapping/sift_store.cc
          mapping/map_writer.cc mapping/kd_forest_builder.cc mapping/look_alikes.cc mapping/confidence_training.cc
          util/atomic_file.cc util/progress.cc util/memory.cc
          ${PROJECT_SOURCE_DIR}/platform/kapture_text.cc mapping/triangulation.cc plot/map_plot.cc plot/match_overlay.cc
  PUBLIC vloc_core opencv_core opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d
  PRIVATE ${VLOC_ZSTD_TARGET})
# kapture_text.cc: the one reader of kapture's text conventions, shared with
# the platform's replay sources (it needs only vloc.h and the standard library).
target_include_directories(vloc_maps PRIVATE ${XXHASH_INCLUDE_DIR} ${PROJECT_SOURCE_DIR})
# libexif (Debian libexif-dev): photo.cc reads EXIF orientation and focal length.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBEXIF REQUIRED IMPORTED_TARGET GLOBAL libexif)
target_link_libraries(vloc_maps PRIVATE PkgConfig::LIBEXIF)

add_subdirectory(sim)
if(VLOC_BUILD_TOOLS)
  add_subdirectory(tool)
endif()
