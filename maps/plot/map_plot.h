// Top-down pictures of a map, like Liang et al., IPIN 2013, Fig. 5 (sparse points, camera
// positions and headings) and the SPRING D2.1 report's Fig. 12 (true and estimated query
// positions joined by lines, coloured by error).
#ifndef VLOC_PLOT_MAP_PLOT_H_
#define VLOC_PLOT_MAP_PLOT_H_

#include <string>
#include <vector>

#include "common/pose.h"
#include "common/status.h"
#include "map/map_reader.h"

namespace vloc {

struct PlotQuery {
  Pose truth;
  bool has_estimate = false;
  Pose estimate;
};

// "Down" is the map's gravity when known, else the mean of the database
// cameras' down axes (cameras are held roughly upright in practice).
Status PlotMapTopDown(const MapView& map, const std::vector<PlotQuery>& queries,
                      const std::string& png_path);

}  // namespace vloc

#endif  // VLOC_PLOT_MAP_PLOT_H_
