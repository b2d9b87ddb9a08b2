#include "localize/database_views.h"

namespace vloc {

std::vector<DatabaseView> DatabaseViews(const MapView& map) {
  std::vector<DatabaseView> views(map.num_images());
  for (uint32_t i = 0; i < map.num_images(); ++i) {
    const Pose p = map.image_pose(i);
    views[i].centre = p.Centre();
    views[i].axis = p.R.row(2).transpose();
    views[i].has_depth = map.image_num_with_depth(i) > 0;
  }
  return views;
}

}  // namespace vloc
