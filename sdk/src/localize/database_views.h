// Where each database image is and looks, read from the map once (a
// localizer keeps them from first use on), so that choosing images around a
// pose, or grouping the retrieval's candidates by place, costs no pose
// decoding per query.
#ifndef VLOC_LOCALIZE_DATABASE_VIEWS_H_
#define VLOC_LOCALIZE_DATABASE_VIEWS_H_

#include <Eigen/Core>
#include <vector>

#include "map/map_reader.h"

namespace vloc {

struct DatabaseView {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // optical axis, world frame
  bool has_depth = false;                           // any keypoint to project
};
std::vector<DatabaseView> DatabaseViews(const MapView& map);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_DATABASE_VIEWS_H_
