// Compiled (never run) as strict C++11: vloc.hpp must build for a C++11 app,
// such as one on an older Android NDK toolchain. The build fails if it does not.
#include "vloc/vloc.hpp"

int vloc_cpp11_header_check() {
  vloc::api::Map map;
  vloc::api::Localizer loc;
  vloc::api::Map moved(std::move(map));
  vloc_camera cam = vloc::api::Pinhole(500, 500, 320, 240);
  (void)loc;
  return moved.get() == nullptr && cam.fx > 0 ? 0 : 1;
}
