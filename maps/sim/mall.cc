// Builds the synthetic mall: corridors, shop fronts, pillars, posters, floors,
// ceilings, voids with railings. See mall.h for the frame and the layouts.
#include "sim/mall.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <utility>

namespace vloc {
namespace sim {

const char* SurfaceName(Surface s) {
  switch (s) {
    case Surface::kFloor:
      return "floor";
    case Surface::kCeiling:
      return "ceiling";
    case Surface::kWindow:
      return "window";
    case Surface::kDoor:
      return "door";
    case Surface::kFascia:
      return "fascia";
    case Surface::kSign:
      return "sign";
    case Surface::kSignEdge:
      return "sign-edge";
    case Surface::kBlade:
      return "blade-sign";
    case Surface::kPillar:
      return "pillar";
    case Surface::kPoster:
      return "poster";
    case Surface::kMural:
      return "mural";
    case Surface::kRailing:
      return "railing";
    case Surface::kSlab:
      return "slab";
    case Surface::kWall:
      return "wall";
    case Surface::kPerson:
      return "person";
    case Surface::kOther:
      return "other";
    case Surface::kShutter:
      return "shutter";
  }
  return "other";
}

bool IsFacade(Surface s) {
  switch (s) {
    case Surface::kWindow:
    case Surface::kDoor:
    case Surface::kFascia:
    case Surface::kSign:
    case Surface::kBlade:
    case Surface::kPillar:
    case Surface::kPoster:
    case Surface::kMural:
    case Surface::kWall:
      return true;
    default:
      return false;
  }
}

double PolylineLength(const std::vector<Eigen::Vector2d>& path) {
  double len = 0;
  for (size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

Eigen::Vector2d PolylinePoint(const std::vector<Eigen::Vector2d>& path, double s) {
  if (path.empty()) return Eigen::Vector2d::Zero();
  if (s <= 0) return path.front();
  for (size_t i = 1; i < path.size(); ++i) {
    const double seg = (path[i] - path[i - 1]).norm();
    if (s <= seg && seg > 0) return path[i - 1] + (path[i] - path[i - 1]) * (s / seg);
    s -= seg;
  }
  return path.back();
}

bool World::IsStandable(int floor, double x, double z, double clearance) const {
  const MallLayout& L = layout;
  const double w = L.corridor_width / 2;
  bool inside = false;
  if (!L.grid) {
    inside = Rect2{-L.end_margin, -w, L.length + L.end_margin, w}.Contains(x, z, clearance);
  } else {
    const double X1 = L.nx * L.pitch + w, Z1 = L.nz * L.pitch + w;
    for (int k = 0; k <= L.nz && !inside; ++k) {
      inside = Rect2{-w, k * L.pitch - w, X1, k * L.pitch + w}.Contains(x, z, clearance);
    }
    for (int i = 0; i <= L.nx && !inside; ++i) {
      inside = Rect2{i * L.pitch - w, -w, i * L.pitch + w, Z1}.Contains(x, z, clearance);
    }
  }
  if (!inside) return false;
  if (floor >= 1) {
    for (const Rect2& v : voids) {
      if (v.Contains(x, z, -clearance)) return false;
    }
  }
  return true;
}

std::string World::Describe() const {
  char buf[256];
  const double sx = max_corner.x() - min_corner.x(), sz = max_corner.z() - min_corner.z();
  if (layout.grid) {
    std::snprintf(
        buf, sizeof(buf),
        "grid of %dx%d blocks (corridor pitch %.0f m, width %.0f m), %d floor%s, %.0f x %.0f m, "
        "%zu stores, %zu quads",
        layout.nx, layout.nz, layout.pitch, layout.corridor_width, layout.floors,
        layout.floors > 1 ? "s" : "", sx, sz, stores.size(), quads.size());
  } else {
    std::snprintf(
        buf, sizeof(buf),
        "straight corridor (width %.0f m), %d floor%s, %.1f x %.1f m, %zu stores, %zu quads",
        layout.corridor_width, layout.floors, layout.floors > 1 ? "s" : "", sx, sz, stores.size(),
        quads.size());
  }
  return buf;
}

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Drops repeated points and the middle of straight runs.
std::vector<Vector2d> Simplify(const std::vector<Vector2d>& in) {
  std::vector<Vector2d> pts;
  for (const Vector2d& p : in) {
    if (!pts.empty() && (pts.back() - p).norm() < 1e-9) continue;
    if (pts.size() >= 2) {
      const Vector2d a = pts[pts.size() - 1] - pts[pts.size() - 2];
      const Vector2d b = p - pts.back();
      if (std::fabs(a.x() * b.y() - a.y() * b.x()) < 1e-9 && a.dot(b) > 0) pts.pop_back();
    }
    pts.push_back(p);
  }
  return pts;
}

// Right of heading d (y down): (d.z, -d.x) in the (x, z) plane.
Vector2d Right(const Vector2d& d) { return Vector2d(d.y(), -d.x()); }

std::vector<Vector2d> OffsetRight(const std::vector<Vector2d>& path, double o) {
  std::vector<Vector2d> out;
  if (path.size() < 2) return path;
  for (size_t k = 0; k < path.size(); ++k) {
    if (k == 0) {
      out.push_back(path[0] + o * Right((path[1] - path[0]).normalized()));
    } else if (k + 1 == path.size()) {
      out.push_back(path[k] + o * Right((path[k] - path[k - 1]).normalized()));
    } else {
      const Vector2d r1 = Right((path[k] - path[k - 1]).normalized());
      const Vector2d r2 = Right((path[k + 1] - path[k]).normalized());
      out.push_back(path[k] + o * (r1 + r2) / (1.0 + r1.dot(r2)));
    }
  }
  return out;
}

// Every corridor of an nx x nz grid: the rows as a serpentine, then the columns.
std::vector<Vector2d> Serpentine(int nx, int nz, double P) {
  std::vector<Vector2d> pts;
  for (int k = 0; k <= nz; ++k) {
    const bool east = k % 2 == 0;
    pts.emplace_back(east ? 0.0 : nx * P, k * P);
    pts.emplace_back(east ? nx * P : 0.0, k * P);
  }
  const bool at_east = nz % 2 == 0;
  double z = nz * P;
  for (int j = 0; j <= nx; ++j) {
    const int i = at_east ? nx - j : j;
    pts.emplace_back(i * P, z);
    z = z > 0 ? 0.0 : nz * P;
    pts.emplace_back(i * P, z);
  }
  return Simplify(pts);
}

std::vector<Rect2> Subtract(const Rect2& r, const Rect2& v) {
  if (v.x1 <= r.x0 || v.x0 >= r.x1 || v.z1 <= r.z0 || v.z0 >= r.z1) return {r};
  std::vector<Rect2> out;
  const double mx0 = std::max(r.x0, v.x0), mx1 = std::min(r.x1, v.x1);
  if (v.x0 > r.x0) out.push_back({r.x0, r.z0, v.x0, r.z1});
  if (v.x1 < r.x1) out.push_back({v.x1, r.z0, r.x1, r.z1});
  if (v.z0 > r.z0) out.push_back({mx0, r.z0, mx1, v.z0});
  if (v.z1 < r.z1) out.push_back({mx0, v.z1, mx1, r.z1});
  return out;
}

std::vector<Rect2> Chunks(const Rect2& r, double max_side) {
  std::vector<Rect2> out;
  const int nx = std::max(1, int(std::ceil(r.Width() / max_side - 1e-9)));
  const int nz = std::max(1, int(std::ceil(r.Depth() / max_side - 1e-9)));
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k)
      out.push_back({r.x0 + r.Width() * i / nx, r.z0 + r.Depth() * k / nz,
                     r.x0 + r.Width() * (i + 1) / nx, r.z0 + r.Depth() * (k + 1) / nz});
  return out;
}

struct Chain {
  std::string name, tagline;
  int category = 0;
  double sign_w = 3, sign_h = 0.6;
  TextureRef sign;
};

// The look-alike chain's front: every texture and place fixed, so that each
// branch is the same picture (MallLayout::look_alike).
struct LookAlikeFront {
  Chain chain;
  TextureRef window[2], fascia, poster;
  int door = 0;
};

class Builder {
 public:
  Builder(const MallLayout& layout, uint64_t seed, World* world)
      : L_(layout), seed_(seed), w_(world) {}

  void Build() {
    w_->layout = L_;
    w_->seed = seed_;
    MakeShared();
    Corridors();
    for (int f = 0; f < L_.floors; ++f) {
      Floors(f);
      Walls(f);
    }
    Paths();
    Bounds();
    for (Quad& q : w_->quads) q.repeated = shared_.count(q.texture.get()) > 0;
  }

 private:
  static Vector3d P3(const Vector2d& p, double y) { return Vector3d(p.x(), y, p.y()); }
  uint64_t NextSeed() { return Mix(seed_, 0x51DE5EEDull, counter_++); }

  // A vertical quad from A to B (plan view) between heights h0 < h1 above level f;
  // front normal (B - A) rotated to (uz, -ux).
  Quad& Vertical(const Vector2d& A, const Vector2d& B, double h0, double h1, int f, TextureRef tex,
                 Surface s, float shade = 1.0f) {
    Quad q;
    q.origin = P3(A, L_.FloorY(f) - h1);
    q.u = P3(B - A, 0);
    q.v = Vector3d(0, h1 - h0, 0);
    q.texture = std::move(tex);
    q.surface = s;
    q.floor = f;
    q.shade = shade;
    w_->quads.push_back(q);
    return w_->quads.back();
  }

  TextureRef Tex(TextureKind kind, double w_m, double h_m, double ppm, int style = 0,
                 std::string text = "", std::string text2 = "", bool wrap = false,
                 bool alpha = false) {
    return SeededTex(NextSeed(), kind, w_m, h_m, ppm, style, std::move(text), std::move(text2),
                     wrap, alpha);
  }
  // Tex with a seed of the caller's (a stream of its own).
  TextureRef SeededTex(uint64_t seed, TextureKind kind, double w_m, double h_m, double ppm,
                       int style = 0, std::string text = "", std::string text2 = "",
                       bool wrap = false, bool alpha = false) {
    TextureSpec s;
    s.kind = kind;
    s.seed = seed;
    s.width = std::max(2, int(std::lround(w_m * ppm)));
    s.height = std::max(2, int(std::lround(h_m * ppm)));
    s.px_per_m = ppm;
    s.style = style;
    s.text = std::move(text);
    s.text2 = std::move(text2);
    s.wrap = wrap;
    s.alpha = alpha;
    return MakeTexture(std::move(s));
  }

  void MakeShared() {
    for (int d = 0; d < 3; ++d) {
      TextureSpec s;
      s.kind = TextureKind::kDoor;
      s.seed = Mix(seed_, 0xD0042, d);
      s.style = d;
      s.px_per_m = 180;
      s.width = int(1.8 * 180);
      s.height = int(2.6 * 180);
      doors_.push_back(MakeTexture(s));
    }
    {
      TextureSpec s;
      s.kind = TextureKind::kExitDoor;
      s.seed = Mix(seed_, 0xE417);
      s.px_per_m = 160;
      s.width = int(1.2 * 160);
      s.height = int(2.5 * 160);
      exit_door_ = MakeTexture(s);
    }
    Rng r(Mix(seed_, 0x5A4ED));
    for (int f = 0; f < L_.floors; ++f) {
      pillar_style_.push_back(r.Int(4));
      TextureSpec c;
      c.kind = TextureKind::kCeiling;
      c.seed = Mix(seed_, 0xCE11, f);
      c.px_per_m = 60;
      c.width = c.height = int(2.4 * 60);
      c.wrap = true;
      ceiling_.push_back(MakeTexture(c));
      floor_style_.push_back(r.Int(4));
      floor_tiles_.push_back(Mix(seed_, 0xF1002, f));
    }
    {
      TextureSpec s;
      s.kind = TextureKind::kSkylight;
      s.seed = Mix(seed_, 0x5C1);
      s.px_per_m = 60;
      s.width = s.height = 120;
      s.wrap = true;
      skylight_ = MakeTexture(s);
      TextureSpec rl;
      rl.kind = TextureKind::kRailing;
      rl.seed = Mix(seed_, 0x4A11);
      rl.px_per_m = 150;
      rl.width = int(1.2 * 150);
      rl.height = int(std::lround(1.05 * 150));
      rl.wrap = true;
      rl.alpha = true;
      railing_ = MakeTexture(rl);
      TextureSpec sl;
      sl.kind = TextureKind::kSlab;
      sl.seed = Mix(seed_, 0x51AB);
      sl.px_per_m = 60;
      sl.width = 120;
      sl.height = 60;
      sl.wrap = true;
      slab_ = MakeTexture(sl);
      TextureSpec e;
      e.kind = TextureKind::kWall;
      e.seed = Mix(seed_, 0xED6E);
      e.style = 220;
      e.px_per_m = 40;
      e.width = e.height = 16;
      e.wrap = true;
      edge_ = MakeTexture(e);
    }
    for (const TextureRef& t : doors_) shared_.insert(t.get());
    for (const TextureRef& t : ceiling_) shared_.insert(t.get());
    for (const TextureRef* t : {&exit_door_, &skylight_, &railing_, &slab_, &edge_})
      shared_.insert(t->get());
    // Chains: a few brands with several identical branches.
    Rng cr(Mix(seed_, 0xC4A1));
    mall_name_ = RandomStoreName(cr);
    for (int k = 0; k < 3; ++k) {
      Chain c;
      c.name = RandomStoreName(cr);
      c.category = cr.Int(kNumCategories);
      c.tagline = CategoryTagline(c.category, cr);
      c.sign_w = cr.Uniform(2.4, 3.4);
      c.sign_h = cr.Uniform(0.5, 0.75);
      c.sign = Tex(TextureKind::kSign, c.sign_w, c.sign_h, 200, c.category, c.name, c.tagline);
      shared_.insert(c.sign.get());
      chains_.push_back(c);
    }
    if (L_.look_alike > 0) MakeLookAlike();
  }

  // From a stream of its own, so the rest of the mall draws what it drew
  // without look-alikes.
  void MakeLookAlike() {
    Rng r(Mix(seed_, 0x100CA1));
    uint64_t k = 0;
    auto tex = [&](TextureKind kind, double w_m, double h_m, double ppm, int style,
                   std::string text = "", std::string text2 = "") {
      TextureRef t = SeededTex(Mix(seed_, 0x100CA2, k++), kind, w_m, h_m, ppm, style,
                               std::move(text), std::move(text2));
      shared_.insert(t.get());
      return t;
    };
    LookAlikeFront& la = look_alike_;
    la.chain.name = RandomStoreName(r);
    la.chain.category = r.Int(kNumCategories);
    la.chain.tagline = CategoryTagline(la.chain.category, r);
    la.chain.sign_w = 3.0;
    la.chain.sign_h = 0.65;
    la.chain.sign = tex(TextureKind::kSign, la.chain.sign_w, la.chain.sign_h, 200,
                        la.chain.category, la.chain.name, la.chain.tagline);
    const double W = kLookAlikeWidth, door_w = 1.8, side = 0.5 * (W - door_w);
    la.window[0] = tex(TextureKind::kWindow, side, 2.6, 180, la.chain.category);
    la.window[1] = tex(TextureKind::kWindow, side, 2.6, 180, la.chain.category);
    la.fascia = tex(TextureKind::kFascia, W, L_.ceiling_height - 2.6, 100, 0);
    la.poster = tex(TextureKind::kPoster, 0.7, 1.0, 150, r.Int(0, 1079), "NEW SEASON", "");
    la.door = r.Int(3);
  }

  void Corridors() {
    const double w = L_.corridor_width / 2, vw = L_.void_width / 2;
    if (!L_.grid) {
      w_->corridors.push_back({-L_.end_margin, -w, L_.length + L_.end_margin, w});
      if (L_.floors > 1 && L_.length > 5) w_->voids.push_back({1.5, -vw, L_.length - 1.5, vw});
      return;
    }
    const double P = L_.pitch;
    for (int i = 0; i <= L_.nx; ++i)
      for (int k = 0; k <= L_.nz; ++k)
        w_->corridors.push_back({i * P - w, k * P - w, i * P + w, k * P + w});
    for (int k = 0; k <= L_.nz; ++k)
      for (int i = 0; i < L_.nx; ++i) {
        w_->corridors.push_back({i * P + w, k * P - w, (i + 1) * P - w, k * P + w});
        if (L_.floors > 1)
          w_->voids.push_back({i * P + w + 1, k * P - vw, (i + 1) * P - w - 1, k * P + vw});
      }
    for (int i = 0; i <= L_.nx; ++i)
      for (int k = 0; k < L_.nz; ++k) {
        w_->corridors.push_back({i * P - w, k * P + w, i * P + w, (k + 1) * P - w});
        if (L_.floors > 1)
          w_->voids.push_back({i * P - vw, k * P + w + 1, i * P + vw, (k + 1) * P - w - 1});
      }
  }

  std::vector<Rect2> MinusVoids(const std::vector<Rect2>& rects) const {
    std::vector<Rect2> out = rects;
    for (const Rect2& v : w_->voids) {
      std::vector<Rect2> next;
      for (const Rect2& r : out)
        for (const Rect2& p : Subtract(r, v))
          if (p.Width() > 1e-6 && p.Depth() > 1e-6) next.push_back(p);
      out.swap(next);
    }
    return out;
  }

  void FloorQuad(const Rect2& c, int f) {
    TextureSpec s;
    s.kind = TextureKind::kFloor;
    s.seed = NextSeed();
    s.px_per_m = 80;
    s.width = std::max(2, int(std::lround(c.Width() * 80)));
    s.height = std::max(2, int(std::lround(c.Depth() * 80)));
    s.style = floor_style_[f];
    s.origin_x = c.x0;
    s.origin_z = c.z1;
    s.tile_seed = floor_tiles_[f];
    Quad q;
    q.origin = Vector3d(c.x0, L_.FloorY(f), c.z1);
    q.u = Vector3d(c.Width(), 0, 0);
    q.v = Vector3d(0, 0, -c.Depth());
    q.texture = MakeTexture(s);
    q.surface = Surface::kFloor;
    q.floor = f;
    q.shade = 0.92f;
    w_->quads.push_back(q);
  }

  void CeilingQuad(const Rect2& c, int f, bool sky) {
    const double tile = sky ? 2.0 : 2.4;
    Quad q;
    q.origin = Vector3d(c.x0, L_.FloorY(f) - L_.ceiling_height, c.z0);
    q.u = Vector3d(c.Width(), 0, 0);
    q.v = Vector3d(0, 0, c.Depth());
    q.texture = sky ? skylight_ : ceiling_[f];
    q.repeat_u = c.Width() / tile;
    q.repeat_v = c.Depth() / tile;
    q.u0 = c.x0 / tile;
    q.v0 = c.z0 / tile;
    q.surface = Surface::kCeiling;
    q.floor = f;
    w_->quads.push_back(q);
  }

  void Floors(int f) {
    const bool upper = f >= 1;
    const std::vector<Rect2> floor_rects = upper ? MinusVoids(w_->corridors) : w_->corridors;
    for (const Rect2& r : floor_rects)
      for (const Rect2& c : Chunks(r, 12.0)) FloorQuad(c, f);
    const bool gap_above = f + 1 < L_.floors;
    const std::vector<Rect2> ceil_rects =
        (L_.floors > 1) ? MinusVoids(w_->corridors) : w_->corridors;
    for (const Rect2& r : ceil_rects)
      for (const Rect2& c : Chunks(r, 24.0)) CeilingQuad(c, f, false);
    if (L_.floors > 1 && !gap_above) {
      for (const Rect2& v : w_->voids) CeilingQuad(v, f, true);
    }
    if (upper) {
      const double y_top = L_.FloorY(f), y_bottom = L_.FloorY(f - 1) - L_.ceiling_height;
      for (const Rect2& v : w_->voids) {
        const Vector2d c00(v.x0, v.z0), c10(v.x1, v.z0), c11(v.x1, v.z1), c01(v.x0, v.z1);
        const std::pair<Vector2d, Vector2d> inward[4] = {
            {c10, c00}, {c01, c11}, {c00, c01}, {c11, c10}};
        for (const auto& [A, B] : inward) {
          Quad q;
          q.origin = P3(A, y_top);
          q.u = P3(B - A, 0);
          q.v = Vector3d(0, y_bottom - y_top, 0);
          q.texture = slab_;
          q.repeat_u = (B - A).norm() / 2.0;
          q.repeat_v = (y_bottom - y_top) / 1.0;
          q.surface = Surface::kSlab;
          q.floor = f;
          q.shade = 0.8f;
          w_->quads.push_back(q);
          Quad& rail = Vertical(A, B, 0.0, 1.05, f, railing_, Surface::kRailing);
          rail.double_sided = true;
          rail.repeat_u = (B - A).norm() / 1.2;
        }
      }
    }
  }

  // One straight wall with shops; n points into the corridor.
  void Run(Vector2d p0, Vector2d p1, const Vector2d& n, int f, double inset0, double inset1,
           bool end_wall) {
    const Vector2d e(-n.y(), n.x());
    if ((p1 - p0).dot(e) < 0) {
      std::swap(p0, p1);
      std::swap(inset0, inset1);
    }
    const Vector2d S = p0 + inset0 * e;
    const double len = (p1 - p0).norm() - inset0 - inset1;
    if (len <= 0.05) return;
    if (end_wall) {
      EndWall(S, e, n, len, f);
      return;
    }
    Rng r(NextSeed());
    const double pillar = 0.6;
    if (len < 3.0) {
      PlainWall(S, e, n, 0, len, f, r);
      return;
    }
    int count = std::max(1, int(std::lround(len / r.Uniform(4.5, 6.5))));
    while (count > 1 && (len - (count - 1) * pillar) / count < 3.2) --count;
    std::vector<double> weights(static_cast<size_t>(count));
    double sum = 0;
    for (double& x : weights) sum += (x = r.Uniform(0.75, 1.25));
    const double usable = len - (count - 1) * pillar;
    // Look-alike branches take their fixed width; the others share the rest.
    std::vector<char> la(static_cast<size_t>(count), 0);
    int chosen = 0;
    double la_sum = 0, other_sum = sum;
    for (int i = 0; i < count && L_.look_alike > 0; ++i) {
      if (look_alikes_made_ + chosen >= L_.look_alike) break;
      if (stores_since_look_alike_ + i < kLookAlikeGap) continue;  // too near the last one
      const int others = count - chosen - 1;
      // Another store of the run takes up what the fixed width leaves.
      if (others <= 0 || (usable - la_sum - kLookAlikeWidth) / others < 3.2) continue;
      la[size_t(i)] = 1;
      ++chosen;
      la_sum += kLookAlikeWidth;
      other_sum -= weights[size_t(i)];
      stores_since_look_alike_ = -i - 1;  // so that store j of this run is j - i - 1 after it
    }
    double s = 0;
    for (int i = 0; i < count; ++i) {
      const double width = la[size_t(i)] ? kLookAlikeWidth
                           : la_sum > 0  ? (usable - la_sum) * weights[size_t(i)] / other_sum
                                         : usable * weights[size_t(i)] / sum;
      if (la[size_t(i)]) {
        AddLookAlike(S, e, n, s, s + width, f);
      } else {
        AddStore(S, e, n, s, s + width, f);
      }
      s += width;
      if (i + 1 < count) {
        AddPillar(S, e, n, s, f, r);
        s += pillar;
      }
    }
    if (L_.look_alike > 0) stores_since_look_alike_ += count;
  }

  // A branch of the look-alike chain over [s0, s1] (kLookAlikeWidth wide):
  // LookAlikeFront's door in the middle, its two windows, a poster in the left
  // window, its fascia and its sign centred above. Its textures are shared, so
  // its quads are marked repeated: features on them are ambiguous by design.
  void AddLookAlike(const Vector2d& S, const Vector2d& e, const Vector2d& n, double s0, double s1,
                    int f) {
    auto P = [&](double x) -> Vector2d { return S + x * e; };
    const LookAlikeFront& la = look_alike_;
    const double H = L_.ceiling_height, front = 2.6, door_w = 1.8;
    Store st;
    st.floor = f;
    st.width = s1 - s0;
    st.chain = st.look_alike = true;
    st.category = la.chain.category;
    st.name = la.chain.name;
    const size_t first_quad = w_->quads.size();
    const double d0 = 0.5 * (s0 + s1 - door_w), d1 = d0 + door_w;
    Vertical(P(s0), P(d0), 0, front, f, la.window[0], Surface::kWindow);
    Vertical(P(d1), P(s1), 0, front, f, la.window[1], Surface::kWindow);
    Vertical(P(d0), P(d1), 0, front, f, doors_[size_t(la.door)], Surface::kDoor);
    Vertical(P(s0 + 0.2) + 0.02 * n, P(s0 + 0.9) + 0.02 * n, 0.9, 1.9, f, la.poster,
             Surface::kPoster);
    Vertical(P(s0), P(s1), front, H, f, la.fascia, Surface::kFascia);
    const double sw = la.chain.sign_w, sh = la.chain.sign_h, sc = 0.5 * (s0 + s1);
    const double hc = front + 0.5 * (H - front), hb = hc - sh / 2, ht = hc + sh / 2, depth = 0.08;
    Vertical(P(sc - sw / 2) + depth * n, P(sc + sw / 2) + depth * n, hb, ht, f, la.chain.sign,
             Surface::kSign);
    Vertical(P(sc - sw / 2), P(sc - sw / 2) + depth * n, hb, ht, f, edge_, Surface::kSignEdge, 0.8f);
    Vertical(P(sc + sw / 2) + depth * n, P(sc + sw / 2), hb, ht, f, edge_, Surface::kSignEdge, 0.8f);
    AddStoreRecord(&st, first_quad, P(0.5 * (s0 + s1)), P(sc) + depth * n, hc, n, e, f);
    ++look_alikes_made_;
  }

  // The store's quads from `first_quad` on are its own; its front centre
  // (1.5 m up at `mid`), sign centre (`hc` up at `sign`) and axes; then it is
  // the world's next store.
  void AddStoreRecord(Store* st, size_t first_quad, const Vector2d& mid, const Vector2d& sign,
                      double hc, const Vector2d& n, const Vector2d& e, int f) {
    const int index = int(w_->stores.size());
    for (size_t q = first_quad; q < w_->quads.size(); ++q) w_->quads[q].store = index;
    st->front_centre = P3(mid, L_.FloorY(f) - 1.5);
    st->sign_centre = P3(sign, L_.FloorY(f) - hc);
    st->normal = P3(n, 0);
    st->along = P3(e, 0);
    w_->stores.push_back(*st);
  }

  void PlainWall(const Vector2d& S, const Vector2d& e, const Vector2d& n, double s0, double s1,
                 int f, Rng& r) {
    auto P = [&](double s) -> Vector2d { return S + s * e; };
    const double H = L_.ceiling_height;
    Vertical(P(s0), P(s1), 0, H, f, Tex(TextureKind::kWall, s1 - s0, H, 60, r.Int(0, 1079)),
             Surface::kWall);
    if (s1 - s0 > 1.0) {
      const double c = 0.5 * (s0 + s1), pw = std::min(0.8, s1 - s0 - 0.2);
      Vertical(P(c - pw / 2) + 0.02 * n, P(c + pw / 2) + 0.02 * n, 0.8, 0.8 + 1.5 * pw, f,
               Tex(TextureKind::kPoster, pw, 1.5 * pw, 250), Surface::kPoster);
    }
  }

  void EndWall(const Vector2d& S, const Vector2d& e, const Vector2d& n, double len, int f) {
    auto P = [&](double s) -> Vector2d { return S + s * e; };
    const double H = L_.ceiling_height;
    Vertical(P(0), P(len), 0, H, f, Tex(TextureKind::kMural, len, H, 100, f, mall_name_),
             Surface::kMural);
    const double c = len / 2;
    Vertical(P(c - 0.6) + 0.02 * n, P(c + 0.6) + 0.02 * n, 0, 2.5, f, exit_door_, Surface::kDoor);
    for (double at : {0.15, 0.33}) {
      const double pc = at * len;
      Vertical(P(pc - 0.5) + 0.02 * n, P(pc + 0.5) + 0.02 * n, 0.7, 2.2, f,
               Tex(TextureKind::kPoster, 1.0, 1.5, 250), Surface::kPoster);
    }
  }

  void AddPillar(const Vector2d& S, const Vector2d& e, const Vector2d& n, double s, int f, Rng& r) {
    auto P = [&](double x) -> Vector2d { return S + x * e; };
    const double H = L_.ceiling_height, d = 0.3, w = 0.6;
    const TextureRef tex = PillarTexture(f);
    Vertical(P(s) + d * n, P(s + w) + d * n, 0, H, f, tex, Surface::kPillar);
    Vertical(P(s), P(s) + d * n, 0, H, f, tex, Surface::kPillar, 0.85f).repeat_u = d / w;
    Vertical(P(s + w) + d * n, P(s + w), 0, H, f, tex, Surface::kPillar, 0.85f).repeat_u = d / w;
    if (r.Chance(0.6)) {
      Vertical(P(s + 0.05) + (d + 0.01) * n, P(s + w - 0.05) + (d + 0.01) * n, 1.1, 1.85, f,
               Tex(TextureKind::kPoster, 0.5, 0.75, 400), Surface::kPoster);
    }
  }

  // Marble cladding: the level's stone, but every pillar its own slab (stone
  // is not printed), unlike the doors, railings and chain signs, which repeat.
  TextureRef PillarTexture(int f) {
    return Tex(TextureKind::kPillar, 0.6, L_.ceiling_height, 120, pillar_style_[size_t(f)], "", "",
               true);
  }

  void AddColumn(const Vector2d& c, int f) {
    const double h = 0.35, H = L_.ceiling_height;
    const Vector2d p00 = c + Vector2d(-h, -h), p10 = c + Vector2d(h, -h), p11 = c + Vector2d(h, h),
                   p01 = c + Vector2d(-h, h);
    const std::pair<Vector2d, Vector2d> faces[4] = {{p00, p10}, {p10, p11}, {p11, p01}, {p01, p00}};
    const TextureRef tex = PillarTexture(f);
    for (const auto& [A, B] : faces)
      Vertical(A, B, 0, H, f, tex, Surface::kPillar).repeat_u = 0.7 / 0.6;
  }

  void AddStore(const Vector2d& S, const Vector2d& e, const Vector2d& n, double s0, double s1,
                int f) {
    auto P = [&](double x) -> Vector2d { return S + x * e; };
    Rng r(NextSeed());
    const double H = L_.ceiling_height;
    const double width = s1 - s0;
    Store st;
    st.floor = f;
    st.width = width;
    const Chain* chain = nullptr;
    if (r.Chance(0.07) && width > 3.0) chain = &chains_[size_t(r.Int(int(chains_.size())))];
    st.chain = chain != nullptr;
    st.category = chain ? chain->category : r.Int(kNumCategories);
    st.name = chain ? chain->name : RandomStoreName(r);
    const std::string tagline =
        chain ? chain->tagline : (r.Chance(0.6) ? CategoryTagline(st.category, r) : "");
    const size_t first_quad = w_->quads.size();

    // Door and windows, 0 to 2.6 m.
    const double door_w = std::min(1.8, width - 1.0);
    const int where = r.Int(3);
    const double d0 = where == 0   ? s0 + 0.25
                      : where == 1 ? 0.5 * (s0 + s1 - door_w)
                                   : s1 - 0.25 - door_w;
    const double d1 = d0 + door_w;
    const double front = 2.6;
    for (const auto& [a, b] : {std::make_pair(s0, d0), std::make_pair(d1, s1)}) {
      if (b - a < 0.1) continue;
      Vertical(P(a), P(b), 0, front, f, Tex(TextureKind::kWindow, b - a, front, 180, st.category),
               Surface::kWindow);
    }
    Quad& door = Vertical(P(d0), P(d1), 0, front, f, doors_[size_t(r.Int(3))], Surface::kDoor);
    door.repeat_u = door_w / 1.8;
    // Fascia and the sign box in front of it.
    Vertical(P(s0), P(s1), front, H, f, Tex(TextureKind::kFascia, width, H - front, 100),
             Surface::kFascia);
    const double sw = chain ? chain->sign_w : std::min(width - 0.5, r.Uniform(2.2, 4.2));
    const double sh = chain ? chain->sign_h : std::min(H - front - 0.2, r.Uniform(0.5, 0.8));
    const double sc = 0.5 * (s0 + s1) + r.Uniform(-1, 1) * std::max(0.0, 0.5 * (width - sw) - 0.3);
    const double hc = front + 0.5 * (H - front) + r.Uniform(-0.1, 0.1);
    const double hb = hc - sh / 2, ht = hc + sh / 2, depth = 0.08;
    TextureRef sign =
        chain ? chain->sign : Tex(TextureKind::kSign, sw, sh, 200, st.category, st.name, tagline);
    Vertical(P(sc - sw / 2) + depth * n, P(sc + sw / 2) + depth * n, hb, ht, f, sign,
             Surface::kSign);
    {
      Quad q;  // bottom edge, facing down
      q.origin = P3(P(sc - sw / 2) + depth * n, L_.FloorY(f) - hb);
      q.u = P3(sw * e, 0);
      q.v = P3(-depth * n, 0);
      q.texture = edge_;
      q.surface = Surface::kSignEdge;
      q.floor = f;
      q.shade = 0.7f;
      w_->quads.push_back(q);
    }
    Vertical(P(sc - sw / 2), P(sc - sw / 2) + depth * n, hb, ht, f, edge_, Surface::kSignEdge,
             0.8f);
    Vertical(P(sc + sw / 2) + depth * n, P(sc + sw / 2), hb, ht, f, edge_, Surface::kSignEdge,
             0.8f);
    // Blade sign, perpendicular to the wall, readable from both directions.
    if (r.Chance(0.35)) {
      const double sb = r.Chance(0.5) ? s0 + 0.25 : s1 - 0.25;
      const std::string short_name = st.name.substr(0, st.name.find(' '));
      TextureRef blade = Tex(TextureKind::kBlade, 0.9, 0.45, 200, st.category, short_name);
      Vertical(P(sb - 0.01) + 0.15 * n, P(sb - 0.01) + 1.05 * n, 2.65, 3.1, f, blade,
               Surface::kBlade);
      Vertical(P(sb + 0.01) + 1.05 * n, P(sb + 0.01) + 0.15 * n, 2.65, 3.1, f, blade,
               Surface::kBlade);
    }
    AddStoreRecord(&st, first_quad, P(0.5 * (s0 + s1)), P(sc) + depth * n, hc, n, e, f);
  }

  void Walls(int f) {
    const double w = L_.corridor_width / 2;
    if (!L_.grid) {
      const double x0 = -L_.end_margin, x1 = L_.length + L_.end_margin;
      Run({x0, -w}, {x1, -w}, {0, 1}, f, 0, 0, false);
      Run({x0, w}, {x1, w}, {0, -1}, f, 0, 0, false);
      Run({x0, -w}, {x0, w}, {1, 0}, f, 0, 0, true);
      Run({x1, -w}, {x1, w}, {-1, 0}, f, 0, 0, true);
      return;
    }
    const double P = L_.pitch, X1 = L_.nx * P + w, Z1 = L_.nz * P + w;
    Run({-w, -w}, {X1, -w}, {0, 1}, f, 0, 0, false);
    Run({-w, Z1}, {X1, Z1}, {0, -1}, f, 0, 0, false);
    Run({-w, -w}, {-w, Z1}, {1, 0}, f, 0, 0, false);
    Run({X1, -w}, {X1, Z1}, {-1, 0}, f, 0, 0, false);
    const double inset = 0.35;
    for (int i = 0; i < L_.nx; ++i)
      for (int k = 0; k < L_.nz; ++k) {
        const double bx0 = i * P + w, bx1 = (i + 1) * P - w, bz0 = k * P + w, bz1 = (k + 1) * P - w;
        Run({bx0, bz0}, {bx1, bz0}, {0, -1}, f, inset, inset, false);
        Run({bx0, bz1}, {bx1, bz1}, {0, 1}, f, inset, inset, false);
        Run({bx0, bz0}, {bx0, bz1}, {-1, 0}, f, inset, inset, false);
        Run({bx1, bz0}, {bx1, bz1}, {1, 0}, f, inset, inset, false);
        for (const Vector2d& c :
             {Vector2d(bx0, bz0), Vector2d(bx1, bz0), Vector2d(bx1, bz1), Vector2d(bx0, bz1)})
          AddColumn(c, f);
      }
  }

  void Paths() { w_->walk_paths = WalkPaths(L_); }

  void Bounds() {
    Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300);
    for (const Quad& q : w_->quads)
      for (const Vector3d& p : {q.At(0, 0), q.At(1, 0), q.At(0, 1), q.At(1, 1)}) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    w_->min_corner = lo;
    w_->max_corner = hi;
  }

  const MallLayout L_;
  const uint64_t seed_;
  World* w_;
  uint64_t counter_ = 0;
  std::vector<TextureRef> doors_, ceiling_;
  std::vector<int> pillar_style_;
  std::set<const TextureSpec*> shared_;  // textures that appear more than once
  TextureRef exit_door_, skylight_, railing_, slab_, edge_;
  std::vector<int> floor_style_;
  std::vector<uint64_t> floor_tiles_;
  std::vector<Chain> chains_;
  static constexpr int kLookAlikeGap = 3;  // stores between two look-alike branches, at least
  LookAlikeFront look_alike_;
  int look_alikes_made_ = 0;
  int stores_since_look_alike_ = kLookAlikeGap;
  std::string mall_name_;
};

}  // namespace

std::vector<std::vector<Eigen::Vector2d>> WalkPaths(const MallLayout& L) {
  std::vector<Vector2d> centre;
  if (!L.grid) {
    centre = {Vector2d(0, 0), Vector2d(L.length, 0)};
  } else {
    centre = Serpentine(L.nx, L.nz, L.pitch);
  }
  std::vector<std::vector<Vector2d>> paths;
  for (int f = 0; f < L.floors; ++f) {
    if (f == 0) {
      paths.push_back(centre);
    } else if (!L.grid) {
      const double o = L.walkway_offset;
      paths.push_back(
          {Vector2d(0, -o), Vector2d(L.length, -o), Vector2d(L.length, o), Vector2d(0, o)});
    } else {
      paths.push_back(OffsetRight(centre, L.walkway_offset));
    }
  }
  return paths;
}

World BuildMall(const MallLayout& layout, uint64_t seed) {
  World world;
  Builder(layout, seed, &world).Build();
  return world;
}

}  // namespace sim
}  // namespace vloc
