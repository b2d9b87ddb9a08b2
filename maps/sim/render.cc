// Software rasteriser for textured quads. For each quad: back-face cull,
// clip against the near plane, project, and walk the bounding box of the
// projection; per pixel the ray meets the quad's plane at depth
//   z = (n . O) / (n . d),  d = ((col - cx) / fx, (row - cy) / fy, 1),
// which is exact and makes the texture coordinates (a, b) perspective-correct
// (both are ratios of linear functions of the pixel). Quads are drawn nearest
// first so that the z-test rejects hidden pixels before any texture lookup.
#include "sim/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace vloc {
namespace sim {

PinholeCamera PinholeCamera::Scaled(double s) const {
  PinholeCamera c;
  c.width = std::max(1, int(std::lround(width * s)));
  c.height = std::max(1, int(std::lround(height * s)));
  const double sx = double(c.width) / width, sy = double(c.height) / height;
  c.fx = fx * sx;
  c.fy = fy * sy;
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

const Quad& QuadById(const World& world, const std::vector<Quad>& extra, int id) {
  const size_t n = world.quads.size();
  return size_t(id) < n ? world.quads[size_t(id)] : extra[size_t(id) - n];
}

namespace {

using Eigen::Vector3d;

int ClipNear(const Vector3d* in, int n, double near, Vector3d* out) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Vector3d& a = in[i];
    const Vector3d& b = in[(i + 1) % n];
    const bool ain = a.z() >= near, bin = b.z() >= near;
    if (ain) out[m++] = a;
    if (ain != bin) {
      const double t = (near - a.z()) / (b.z() - a.z());
      out[m++] = a + t * (b - a);
    }
  }
  return m;
}

inline int Wrap(int i, int n) {
  const int r = i % n;
  return r < 0 ? r + n : r;
}

// Bilinear sample at texel coordinates (x, y) of `m` (texel centres at +0.5).
inline void Bilinear(const cv::Mat& m, bool wrap, double x, double y, float out[4]) {
  const int W = m.cols, H = m.rows, ch = m.channels();
  x -= 0.5;
  y -= 0.5;
  const double fxl = std::floor(x), fyl = std::floor(y);
  const double tx = x - fxl, ty = y - fyl;
  int x0, x1, y0, y1;
  if (wrap) {
    // Keep the integers small even for far-away tiles.
    const double bx = fxl - W * std::floor(fxl / W), by = fyl - H * std::floor(fyl / H);
    x0 = Wrap(int(bx), W);
    y0 = Wrap(int(by), H);
    x1 = x0 + 1 == W ? 0 : x0 + 1;
    y1 = y0 + 1 == H ? 0 : y0 + 1;
  } else {
    const double cxl = std::min(std::max(fxl, -1.0), double(W));
    const double cyl = std::min(std::max(fyl, -1.0), double(H));
    x0 = std::min(std::max(int(cxl), 0), W - 1);
    x1 = std::min(std::max(int(cxl) + 1, 0), W - 1);
    y0 = std::min(std::max(int(cyl), 0), H - 1);
    y1 = std::min(std::max(int(cyl) + 1, 0), H - 1);
  }
  const uchar* r0 = m.ptr<uchar>(y0);
  const uchar* r1 = m.ptr<uchar>(y1);
  const uchar* p00 = r0 + x0 * ch;
  const uchar* p01 = r0 + x1 * ch;
  const uchar* p10 = r1 + x0 * ch;
  const uchar* p11 = r1 + x1 * ch;
  const float w00 = float((1 - tx) * (1 - ty)), w01 = float(tx * (1 - ty));
  const float w10 = float((1 - tx) * ty), w11 = float(tx * ty);
  for (int c = 0; c < ch; ++c) out[c] = w00 * p00[c] + w01 * p01[c] + w10 * p10[c] + w11 * p11[c];
  if (ch == 3) out[3] = 255.0f;
}

// Trilinear sample; (x0, y0) in level-0 texels.
inline void Sample(const Texture& tex, double x0, double y0, double lod, float out[4]) {
  const int levels = int(tex.levels.size());
  const cv::Mat& base = tex.levels[0];
  if (lod <= 0 || levels == 1) {
    Bilinear(base, tex.wrap, x0, y0, out);
    return;
  }
  int l = int(lod);
  double t = lod - l;
  if (l >= levels - 1) {
    l = levels - 1;
    t = 0;
  }
  const cv::Mat& a = tex.levels[size_t(l)];
  Bilinear(a, tex.wrap, x0 * a.cols / base.cols, y0 * a.rows / base.rows, out);
  if (t > 0.02) {
    const cv::Mat& b = tex.levels[size_t(l + 1)];
    float o2[4];
    Bilinear(b, tex.wrap, x0 * b.cols / base.cols, y0 * b.rows / base.rows, o2);
    const float ft = float(t);
    for (int c = 0; c < 4; ++c) out[c] = out[c] * (1 - ft) + o2[c] * ft;
  }
}

struct Item {
  int id;
  double key;
  int x0, y0, x1, y1;
};

}  // namespace

void Renderer::Render(const PinholeCamera& cam, const Pose& pose, const std::vector<Quad>& extra,
                      const RenderOptions& opt, RenderResult* out) const {
  const int W = cam.width, H = cam.height;
  std::vector<double> zbuf(size_t(W) * H, std::numeric_limits<double>::infinity());
  out->ids = cv::Mat(H, W, CV_32S, cv::Scalar(-1));
  out->depth = cv::Mat(H, W, CV_32F, cv::Scalar(0));
  if (opt.colour) {
    out->colour = cv::Mat(H, W, CV_32FC3,
                          cv::Scalar(opt.background[0], opt.background[1], opt.background[2]));
  } else {
    out->colour.release();
  }
  out->quads_drawn = 0;

  const Eigen::Matrix3d& R = pose.R;
  const Vector3d& t = pose.t;
  const Vector3d C = pose.Centre();
  const int total = int(world_.quads.size() + extra.size());
  std::vector<Item> items;
  items.reserve(512);
  for (int id = 0; id < total; ++id) {
    const Quad& q = QuadById(world_, extra, id);
    const Vector3d N = q.v.cross(q.u);
    const double side = (C - q.origin).dot(N);
    if (std::fabs(side) <= 1e-12 * N.norm()) continue;  // seen edge-on
    if (!q.double_sided && side < 0) continue;
    const Vector3d Oc = R * q.origin + t, Uc = R * q.u, Vc = R * q.v;
    const Vector3d poly[4] = {Oc, Oc + Uc, Oc + Uc + Vc, Oc + Vc};
    if (poly[0].z() < opt.near && poly[1].z() < opt.near && poly[2].z() < opt.near &&
        poly[3].z() < opt.near) {
      continue;
    }
    Vector3d clipped[8];
    const int m = ClipNear(poly, 4, opt.near, clipped);
    if (m < 3) continue;
    double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300, zmin = 1e300;
    for (int i = 0; i < m; ++i) {
      const double x = cam.fx * clipped[i].x() / clipped[i].z() + cam.cx;
      const double y = cam.fy * clipped[i].y() / clipped[i].z() + cam.cy;
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
      zmin = std::min(zmin, clipped[i].z());
    }
    if (xmax < -1 || ymax < -1 || xmin > W || ymin > H) continue;
    Item it;
    it.id = id;
    it.key = zmin;
    it.x0 = int(std::max(0.0, std::floor(xmin)));
    it.x1 = int(std::min(double(W - 1), std::ceil(xmax)));
    it.y0 = int(std::max(0.0, std::floor(ymin)));
    it.y1 = int(std::min(double(H - 1), std::ceil(ymax)));
    if (it.x0 > it.x1 || it.y0 > it.y1) continue;
    items.push_back(it);
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.key != b.key ? a.key < b.key : a.id < b.id;
  });

  const double ifx = 1.0 / cam.fx, ify = 1.0 / cam.fy;
  constexpr double kEps = 1e-7;
  for (const Item& it : items) {
    const Quad& q = QuadById(world_, extra, it.id);
    const Vector3d Oc = R * q.origin + t, Uc = R * q.u, Vc = R * q.v;
    const Vector3d n = Vc.cross(Uc);
    const double h = n.dot(Oc);
    Vector3d Pa = Vc.cross(n);
    Pa /= Pa.dot(Uc);
    Vector3d Qb = Uc.cross(n);
    Qb /= Qb.dot(Vc);
    const double aoff = Oc.dot(Pa), boff = Oc.dot(Qb);
    // The texture is fetched (generated, on a cache miss) at the quad's first
    // visible pixel only: most quads in the frustum of a big mall are hidden.
    const bool textured = q.texture && (opt.colour || q.texture->alpha);
    std::shared_ptr<const Texture> tex;
    bool alpha = false;
    double su = 0, sv = 0, tu0 = 0, tv0 = 0;  // level-0 texels per unit of a, b; offsets
    const float shade = q.shade;
    bool drew = false;
    for (int y = it.y0; y <= it.y1; ++y) {
      const double dy = (y - cam.cy) * ify;
      const double den_row = n.y() * dy + n.z();
      const double a_row = Pa.y() * dy + Pa.z();
      const double b_row = Qb.y() * dy + Qb.z();
      double* zrow = &zbuf[size_t(y) * W];
      int* idrow = out->ids.ptr<int>(y);
      cv::Vec3f* crow = opt.colour ? out->colour.ptr<cv::Vec3f>(y) : nullptr;
      for (int x = it.x0; x <= it.x1; ++x) {
        const double dx = (x - cam.cx) * ifx;
        const double den = n.x() * dx + den_row;
        if (den * h <= 0) continue;  // the ray runs parallel or meets the plane behind
        const double z = h / den;
        if (z < opt.near || z >= zrow[x]) continue;
        const double A = Pa.x() * dx + a_row;
        const double a = z * A - aoff;
        if (a < -kEps || a > 1 + kEps) continue;
        const double B = Qb.x() * dx + b_row;
        const double b = z * B - boff;
        if (b < -kEps || b > 1 + kEps) continue;
        if (textured) {
          if (!tex) {
            tex = cache_->Get(*q.texture);
            alpha = tex->alpha;
            su = q.repeat_u * tex->levels[0].cols;
            sv = q.repeat_v * tex->levels[0].rows;
            tu0 = q.u0 * tex->levels[0].cols;
            tv0 = q.v0 * tex->levels[0].rows;
          }
          const double tx = tu0 + a * su, ty = tv0 + b * sv;
          double lod = 0;
          if (opt.colour) {
            // Texel footprint of the pixel: derivatives of (a, b) along x and y.
            const double ca = A / den, cb = B / den;
            const double dax = z * (Pa.x() - ca * n.x()) * ifx,
                         day = z * (Pa.y() - ca * n.y()) * ify;
            const double dbx = z * (Qb.x() - cb * n.x()) * ifx,
                         dby = z * (Qb.y() - cb * n.y()) * ify;
            const double gx = dax * dax * su * su + dbx * dbx * sv * sv;
            const double gy = day * day * su * su + dby * dby * sv * sv;
            const double rho2 = std::max(gx, gy);
            lod = rho2 > 1.0 ? 0.5 * std::log2(rho2) + opt.lod_bias : 0.0;
          }
          float s[4];
          Sample(*tex, tx, ty, lod, s);
          if (alpha && s[3] < 128.0f) continue;
          if (crow) crow[x] = cv::Vec3f(s[0] * shade, s[1] * shade, s[2] * shade);
        } else if (crow) {
          crow[x] = cv::Vec3f(128 * shade, 128 * shade, 128 * shade);
        }
        zrow[x] = z;
        idrow[x] = it.id;
        drew = true;
      }
    }
    if (drew) ++out->quads_drawn;
  }
  for (int y = 0; y < H; ++y) {
    float* d = out->depth.ptr<float>(y);
    const double* z = &zbuf[size_t(y) * W];
    for (int x = 0; x < W; ++x) d[x] = std::isfinite(z[x]) ? float(z[x]) : 0.0f;
  }
}

}  // namespace sim
}  // namespace vloc
