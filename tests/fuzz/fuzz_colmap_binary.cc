// libFuzzer target: COLMAP's binary model (cameras.bin, images.bin) from
// arbitrary bytes. The first 4 bytes (little endian) give the length of
// cameras.bin, the rest is images.bin: both readers, and the links between
// them (camera ids), are reached.
#include <cstddef>
#include <cstdint>

#include "mapping/kapture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const size_t rest = size - 4;
  const uint32_t declared = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 |
                            uint32_t(data[3]) << 24;
  const size_t cameras = declared < rest ? declared : rest;
  vloc::ImageDataset out;
  (void)vloc::ParseColmapBinary(data + 4, cameras, data + 4 + cameras, rest - cameras, "",
                                /*check_files=*/false, &out);
  return 0;
}
