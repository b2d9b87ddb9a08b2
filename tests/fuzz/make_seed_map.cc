// Writes small valid maps as the fuzzer's seed corpus: make_seed_map DIR
#include <cstdio>
#include <string>

#include "mapping/map_writer.h"
#include "support/synthetic_map.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seed_map DIR\n");
    return 2;
  }
  int k = 0;
  for (uint32_t images : {2u, 4u}) {
    for (bool index : {false, true}) {
      const vloc::MapData m = vloc::MakeSyntheticMap(images, 12, 8, index, 100 + k);
      const std::string path = std::string(argv[1]) + "/seed" + std::to_string(k++) + ".vloc";
      const vloc::Status st = vloc::WriteMap(m, path);
      if (!st.ok()) {
        std::fprintf(stderr, "%s\n", st.message.c_str());
        return 1;
      }
    }
  }
  return 0;
}
