vloc_add_module(vloc_map
  SOURCES keypoint_block.cc map_reader.cc sections.cc
  PUBLIC vloc_common vloc_index vloc_features vloc_confidence vloc_schema
  PRIVATE ${VLOC_ZSTD_TARGET})
