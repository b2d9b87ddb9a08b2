// libFuzzer target: the COLMAP text model reader (ReadColmapText in
// maps/mapping/kapture.cc). The input is cameras.txt and images.txt cut at the
// first NUL byte (no NUL: images.txt is absent). The images the model names
// are created empty under images/ when the name stays inside it. Seeds: small
// models written by scripts/fuzz.sh from the shared datasets' poses.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "mapping/kapture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static vloc::fuzz::ScratchDir dir;
  if (size > 65536) return 0;
  dir.Reset();
  const std::vector<std::string> parts = vloc::fuzz::SplitParts(data, size, 2);
  dir.Write("model/cameras.txt", parts[0]);
  if (parts.size() > 1) {
    dir.Write("model/images.txt", parts[1]);
    // images.txt: IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then a POINTS2D line.
    std::istringstream in(parts[1]);
    std::string line;
    int made = 0;
    while (std::getline(in, line) && made < 16) {
      std::istringstream f(line);
      std::string w[10];
      int n = 0;
      while (n < 10 && f >> w[n]) ++n;
      if (n == 10 && !w[9].empty() && w[9].size() <= 64 && w[9][0] != '/' &&
          w[9].find("..") == std::string::npos && w[9].back() != '/') {
        dir.Write("images/" + w[9], "");
        ++made;
      }
    }
  }
  vloc::ImageDataset dataset;
  (void)vloc::ReadColmapText(dir.path() + "/model", dir.path() + "/images", &dataset);
  return 0;
}
