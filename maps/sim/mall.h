// The synthetic shopping mall of vloc-sim: a list of textured planar quads.
//
// World frame: metres, +y points DOWN (gravity (0, 1, 0)), x and z horizontal,
// like virtual-gallery. Level f's floor is the plane y = -f * floor_spacing; its
// ceiling is ceiling_height above (y = -f * floor_spacing - ceiling_height).
//
// Layouts:
//  - straight: one corridor along +x, centre line z = 0, walk from x = 0 to
//    x = length, end walls `end_margin` beyond; shops on both long sides.
//  - grid: nx x nz blocks of shops between corridors; corridor centre lines at
//    x = i * pitch (i = 0..nx) and z = k * pitch (k = 0..nz); shops face every
//    corridor, including the inner side of the outer wall.
// With floors = 2 the upper level has a void down the middle of each corridor
// segment (railings round it, a skylight above, a gap in the ceiling below);
// its walkers keep to the walkways beside the void.
#ifndef VLOC_SIM_MALL_H_
#define VLOC_SIM_MALL_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/texture.h"

namespace vloc {
namespace sim {

enum class Surface : uint8_t {
  kFloor,
  kCeiling,
  kWindow,
  kDoor,
  kFascia,
  kSign,
  kSignEdge,
  kBlade,
  kPillar,
  kPoster,
  kMural,
  kRailing,
  kSlab,
  kWall,
  kPerson,
  kOther,
  kShutter,  // a closed roller shutter over a shop front (hard frames only)
};
const char* SurfaceName(Surface s);
// Surfaces with the texture that makes images localisable (shop fronts, signs,
// posters, pillars), as opposed to floor, ceiling, people.
bool IsFacade(Surface s);

// A planar parallelogram (in practice a rectangle): the points
// origin + a * u + b * v for a, b in [0, 1]. Seen from its front, u points right
// and v down, so the front normal is normalize(v x u). Texture coordinates are
// (u0 + a * repeat_u, v0 + b * repeat_v) in texture tiles.
struct Quad {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();
  TextureRef texture;
  double repeat_u = 1, repeat_v = 1, u0 = 0, v0 = 0;
  float shade = 1.0f;         // brightness factor
  bool double_sided = false;  // else back faces are culled
  Surface surface = Surface::kOther;
  int floor = 0;
  int store = -1;  // index into World::stores, or -1
  // Its texture appears elsewhere too (identical doors, railings, chain-store
  // signs, ceiling tiles): features on it are ambiguous.
  bool repeated = false;

  Eigen::Vector3d Normal() const { return v.cross(u).normalized(); }
  Eigen::Vector3d At(double a, double b) const { return origin + a * u + b * v; }
  Eigen::Vector3d Centre() const { return At(0.5, 0.5); }
};

struct Store {
  std::string name;
  int floor = 0;
  int category = 0;
  bool chain = false;            // shares its sign with other branches
  bool look_alike = false;       // its whole front is the look-alike chain's (MallLayout::look_alike)
  Eigen::Vector3d front_centre;  // middle of the shop front at 1.5 m above the floor
  Eigen::Vector3d sign_centre;
  Eigen::Vector3d normal;  // horizontal, from the front into the corridor
  Eigen::Vector3d along;   // horizontal, left to right seen from the corridor
  double width = 0;
};

// Axis-aligned rectangle of the (x, z) plane.
constexpr double kLookAlikeWidth = 4.6;  // metres of a look-alike branch's front

struct Rect2 {
  double x0 = 0, z0 = 0, x1 = 0, z1 = 0;
  bool Contains(double x, double z, double margin = 0) const {
    return x >= x0 + margin && x <= x1 - margin && z >= z0 + margin && z <= z1 - margin;
  }
  double Width() const { return x1 - x0; }
  double Depth() const { return z1 - z0; }
};

struct MallLayout {
  int floors = 1;
  bool grid = false;
  int nx = 1, nz = 1;  // blocks (grid layout)
  double length = 20;  // walked length (straight layout)
  double pitch = 20;   // corridor centre spacing (grid)
  double corridor_width = 8;
  double ceiling_height = 4;
  double floor_spacing = 5;
  double void_width = 2;
  double end_margin = 3.5;      // straight: end wall beyond the walk's ends
  double walkway_offset = 2.5;  // upper levels: walk this far right of the centre line
  // Look-alike branches (issue 13, part 3): this many shop fronts, at least
  // three stores apart along the walls, are one chain store's front repeated
  // exactly: the same width (kLookAlikeWidth), door, window displays, a poster
  // in the window, fascia and sign, at the same places. 0: none (the mall is
  // then the same as before this option).
  int look_alike = 0;
  double FloorY(int f) const { return -floor_spacing * f; }
};

struct World {
  MallLayout layout;
  uint64_t seed = 0;
  std::vector<Quad> quads;
  std::vector<Store> stores;
  // Per level: the mapping walk's route, a polyline in (x, z).
  std::vector<std::vector<Eigen::Vector2d>> walk_paths;
  std::vector<Rect2> corridors;  // their union is every level's floor plan
  std::vector<Rect2> voids;      // holes in the floors of levels >= 1
  Eigen::Vector3d min_corner = Eigen::Vector3d::Zero(), max_corner = Eigen::Vector3d::Zero();

  // Whether a person can stand at (x, z) on `floor`, at least `clearance` metres
  // from walls, shop fronts and (upper levels) the void.
  bool IsStandable(int floor, double x, double z, double clearance) const;
  std::string Describe() const;  // one line: layout, size, counts
};

// Builds the mall; deterministic in (layout, seed). Textures are specs only:
// nothing is drawn until a renderer asks the cache.
World BuildMall(const MallLayout& layout, uint64_t seed);

// The mapping walk's route per level, in (x, z): the corridor centre line on the
// ground floor (a serpentine over every row, then every column, of the grid),
// the walkway right of it on upper levels. World::walk_paths holds the same.
std::vector<std::vector<Eigen::Vector2d>> WalkPaths(const MallLayout& layout);

double PolylineLength(const std::vector<Eigen::Vector2d>& path);
// The point at arc length s (clamped to the ends).
Eigen::Vector2d PolylinePoint(const std::vector<Eigen::Vector2d>& path, double s);

}  // namespace sim
}  // namespace vloc

#endif  // VLOC_SIM_MALL_H_
