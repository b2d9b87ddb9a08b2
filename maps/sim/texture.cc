// Procedural textures for the synthetic mall. Everything is drawn with OpenCV
// primitives (rectangles, polygons, circles, cv::putText with the Hershey fonts)
// plus value noise, from a generator seeded by the spec: the same spec always
// gives the same texels.
#include "sim/texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

namespace vloc {
namespace sim {

double Rng::Normal() {
  double u1 = Uniform();
  while (u1 <= 1e-300) u1 = Uniform();
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

namespace {
uint64_t SplitMix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
}  // namespace

uint64_t Mix(uint64_t a, uint64_t b) { return SplitMix(SplitMix(a) ^ (b * 0xD6E8FEB86659FD93ull)); }
uint64_t Mix(uint64_t a, uint64_t b, uint64_t c) { return Mix(Mix(a, b), c); }

void TextureSpec::Finalize() {
  uint64_t h = Mix(uint64_t(kind) + 1, seed);
  h = Mix(h, uint64_t(uint32_t(width)), uint64_t(uint32_t(height)));
  uint64_t bits = 0;
  std::memcpy(&bits, &px_per_m, sizeof(bits));
  h = Mix(h, bits, (uint64_t(wrap) << 1) | uint64_t(alpha));
  h = Mix(h, uint64_t(uint32_t(style)));
  for (const std::string* s : {&text, &text2}) {
    h = Mix(h, s->size());
    for (char c : *s) h = Mix(h, uint64_t(uint8_t(c)));
  }
  std::memcpy(&bits, &origin_x, sizeof(bits));
  h = Mix(h, bits);
  std::memcpy(&bits, &origin_z, sizeof(bits));
  h = Mix(h, bits, tile_seed);
  key = h;
}

TextureRef MakeTexture(TextureSpec spec) {
  spec.width = std::max(2, spec.width);
  spec.height = std::max(2, spec.height);
  spec.Finalize();
  return std::make_shared<const TextureSpec>(std::move(spec));
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------
// Colours, text, noise.

cv::Scalar Hsv(double h, double s, double v) {
  h = std::fmod(h, 360.0);
  if (h < 0) h += 360.0;
  const double c = v * s;
  const double x = c * (1.0 - std::fabs(std::fmod(h / 60.0, 2.0) - 1.0));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  if (h < 60) {
    r = c;
    g = x;
  } else if (h < 120) {
    r = x;
    g = c;
  } else if (h < 180) {
    g = c;
    b = x;
  } else if (h < 240) {
    g = x;
    b = c;
  } else if (h < 300) {
    r = x;
    b = c;
  } else {
    r = c;
    b = x;
  }
  return cv::Scalar((b + m) * 255.0, (g + m) * 255.0, (r + m) * 255.0);
}

// Note: C++ leaves the order in which function arguments are evaluated
// unspecified, so no call below takes two random draws as arguments; they are
// drawn into locals first, in a fixed order.
cv::Scalar HsvR(Rng& r, double h0, double h1, double s0, double s1, double v0, double v1) {
  const double h = r.Uniform(h0, h1);
  const double s = r.Uniform(s0, s1);
  const double v = r.Uniform(v0, v1);
  return Hsv(h, s, v);
}
cv::Point RandPoint(Rng& r, int w, int h) {
  const int x = r.Int(w);
  const int y = r.Int(h);
  return cv::Point(x, y);
}
cv::Scalar Vivid(Rng& r) { return HsvR(r, 0, 360, 0.55, 1.0, 0.55, 1.0); }
cv::Scalar Pastel(Rng& r) { return HsvR(r, 0, 360, 0.1, 0.4, 0.8, 1.0); }
cv::Scalar Dark(Rng& r) { return HsvR(r, 0, 360, 0.2, 0.9, 0.08, 0.35); }
cv::Scalar Neutral(Rng& r) { return HsvR(r, 0, 360, 0.0, 0.15, 0.35, 0.9); }
cv::Scalar AnyColour(Rng& r) {
  switch (r.Int(4)) {
    case 0:
      return Vivid(r);
    case 1:
      return Pastel(r);
    case 2:
      return Dark(r);
    default:
      return Neutral(r);
  }
}
double Luma(const cv::Scalar& c) { return 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2]; }
cv::Scalar Contrast(const cv::Scalar& bg, Rng& r) {
  if (Luma(bg) > 120) {
    return r.Chance(0.5) ? Dark(r) : HsvR(r, 0, 360, 0.7, 1.0, 0.25, 0.5);
  }
  return r.Chance(0.5) ? cv::Scalar(245, 245, 245) : HsvR(r, 0, 360, 0.3, 0.9, 1.0, 1.0);
}
cv::Scalar Scale(const cv::Scalar& c, double k) {
  return cv::Scalar(std::min(255.0, c[0] * k), std::min(255.0, c[1] * k),
                    std::min(255.0, c[2] * k));
}
cv::Scalar Lerp(const cv::Scalar& a, const cv::Scalar& b, double t) {
  return a * (1.0 - t) + b * t;
}

const int kFonts[] = {cv::FONT_HERSHEY_SIMPLEX,        cv::FONT_HERSHEY_DUPLEX,
                      cv::FONT_HERSHEY_COMPLEX,        cv::FONT_HERSHEY_TRIPLEX,
                      cv::FONT_HERSHEY_SCRIPT_SIMPLEX, cv::FONT_HERSHEY_SCRIPT_COMPLEX,
                      cv::FONT_HERSHEY_PLAIN,          cv::FONT_HERSHEY_COMPLEX_SMALL};
int RandomFont(Rng& r) {
  int f = kFonts[r.Int(8)];
  if (r.Chance(0.2)) f |= cv::FONT_ITALIC;
  return f;
}
int PlainFont(Rng& r) {
  static const int kPlain[] = {cv::FONT_HERSHEY_SIMPLEX, cv::FONT_HERSHEY_DUPLEX,
                               cv::FONT_HERSHEY_PLAIN, cv::FONT_HERSHEY_COMPLEX_SMALL};
  return kPlain[r.Int(4)];
}

// Draws `text` as large as fits in `box`; align 0 centres, -1 left-aligns.
// `weight` is the stroke thickness per unit of font scale.
void PutTextFit(cv::Mat& img, const std::string& text, const cv::Rect& box, int font,
                const cv::Scalar& colour, double weight, int align = 0,
                const cv::Scalar* outline = nullptr) {
  if (text.empty() || box.width < 4 || box.height < 4) return;
  int base = 0;
  const cv::Size s1 = cv::getTextSize(text, font, 1.0, 1, &base);
  if (s1.width <= 0 || s1.height <= 0) return;
  double scale = std::min(box.width / double(s1.width), box.height / double(s1.height + base));
  if (scale < 0.12) return;
  int thick = std::max(1, int(std::lround(scale * weight)));
  cv::Size s = cv::getTextSize(text, font, scale, thick, &base);
  for (int it = 0; it < 4 && (s.width > box.width || s.height + base > box.height); ++it) {
    scale *= 0.92;
    thick = std::max(1, int(std::lround(scale * weight)));
    s = cv::getTextSize(text, font, scale, thick, &base);
  }
  const int x = align == 0 ? box.x + (box.width - s.width) / 2 : box.x;
  const int top = box.y + (box.height - (s.height + base)) / 2;
  const cv::Point org(x, top + s.height);
  if (outline) {
    cv::putText(img, text, org, font, scale, *outline, thick + 2 * std::max(1, thick / 2),
                cv::LINE_AA);
  }
  cv::putText(img, text, org, font, scale, colour, thick, cv::LINE_AA);
}

// Small random text: "A7 X2", prices, codes.
std::string RandomCode(Rng& r, int len) {
  static const char kChars[] = "ABCDEFGHJKLMNPQRSTUVWXYZ0123456789";
  std::string s;
  for (int i = 0; i < len; ++i) s += kChars[r.Int(int(sizeof(kChars)) - 1)];
  return s;
}
std::string RandomPrice(Rng& r) {
  const int euros = r.Chance(0.5) ? r.Int(1, 99) : r.Int(100, 999);
  static const char* kCents[] = {".99", ".95", ".50", ".00", ".49"};
  return std::to_string(euros) + kCents[r.Int(5)];
}

const std::vector<std::string>& Words() {
  static const std::vector<std::string> kWords = {
      "NEW",     "SALE",    "OPEN",       "STYLE",    "FRESH",  "SUMMER",  "WINTER",
      "BEST",    "PRICE",   "ONLY",       "TODAY",    "FREE",   "GIFT",    "CARD",
      "LIMITED", "EDITION", "COLLECTION", "SPRING",   "DEALS",  "WEEKEND", "CLUB",
      "MEMBERS", "SAVE",    "MORE",       "LESS",     "SMART",  "LIVE",    "PLAY",
      "TASTE",   "LOOK",    "FEEL",       "GOOD",     "HAPPY",  "HOURS",   "MEGA",
      "SUPER",   "ULTRA",   "CLASSIC",    "ORIGINAL", "DESIGN", "LOCAL",   "GREEN",
      "CITY",    "NIGHT",   "MARKET",     "FASHION",  "WEEK",   "BACK",    "SCHOOL"};
  return kWords;
}
std::string RandomWords(Rng& r, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += (i ? " " : "") + r.Pick(Words());
  return s;
}

// Smooth value noise, roughly in [-1, 1]: octaves of upsampled random grids.
// With `wrap` the noise tiles seamlessly (periodic in both directions).
cv::Mat Noise(int w, int h, Rng& rng, double cell, int octaves, bool wrap, double aspect = 1.0) {
  cv::Mat acc = cv::Mat::zeros(h, w, CV_32F);
  double amp = 1.0, total = 0.0;
  for (int o = 0; o < octaves; ++o) {
    const double cx = std::max(1.5, cell / std::pow(2.0, o));
    const double cy = std::max(1.5, cx * aspect);
    if (!wrap) {
      const int gw = std::max(2, int(std::ceil(w / cx)) + 1);
      const int gh = std::max(2, int(std::ceil(h / cy)) + 1);
      cv::Mat grid(gh, gw, CV_32F);
      for (int y = 0; y < gh; ++y)
        for (int x = 0; x < gw; ++x) grid.at<float>(y, x) = float(rng.Uniform() * 2.0 - 1.0);
      cv::Mat up;
      cv::resize(grid, up, cv::Size(int(gw * cx), int(gh * cy)), 0, 0, cv::INTER_CUBIC);
      acc += float(amp) * up(cv::Rect(0, 0, w, h));
    } else {
      const int gw = std::max(1, int(std::lround(w / cx)));
      const int gh = std::max(1, int(std::lround(h / cy)));
      std::vector<float> grid(size_t(gw) * gh);
      for (float& g : grid) g = float(rng.Uniform() * 2.0 - 1.0);
      for (int y = 0; y < h; ++y) {
        const double gy = double(y) * gh / h;
        const int y0 = int(gy);
        double ty = gy - y0;
        ty = ty * ty * (3 - 2 * ty);
        const int ya = y0 % gh, yb = (y0 + 1) % gh;
        float* row = acc.ptr<float>(y);
        for (int x = 0; x < w; ++x) {
          const double gx = double(x) * gw / w;
          const int x0 = int(gx);
          double tx = gx - x0;
          tx = tx * tx * (3 - 2 * tx);
          const int xa = x0 % gw, xb = (x0 + 1) % gw;
          const double v0 = grid[size_t(ya) * gw + xa] * (1 - tx) + grid[size_t(ya) * gw + xb] * tx;
          const double v1 = grid[size_t(yb) * gw + xa] * (1 - tx) + grid[size_t(yb) * gw + xb] * tx;
          row[x] += float(amp * (v0 * (1 - ty) + v1 * ty));
        }
      }
    }
    total += amp;
    amp *= 0.55;
  }
  acc *= float(1.0 / total);
  return acc;
}

// img (8UC3) += amp * noise, per channel gains `tint` (default grey).
void AddNoise(cv::Mat& img, const cv::Mat& noise, double amp,
              const cv::Vec3d& tint = cv::Vec3d(1, 1, 1)) {
  for (int y = 0; y < img.rows; ++y) {
    cv::Vec3b* p = img.ptr<cv::Vec3b>(y);
    const float* n = noise.ptr<float>(y);
    for (int x = 0; x < img.cols; ++x) {
      for (int c = 0; c < 3; ++c) {
        p[x][c] = cv::saturate_cast<uchar>(p[x][c] + amp * tint[c] * n[x]);
      }
    }
  }
}

void FillGradient(cv::Mat& img, const cv::Scalar& a, const cv::Scalar& b, bool vertical) {
  const int n = vertical ? img.rows : img.cols;
  for (int i = 0; i < n; ++i) {
    const cv::Scalar c = Lerp(a, b, n > 1 ? double(i) / (n - 1) : 0.0);
    if (vertical)
      img.row(i).setTo(c);
    else
      img.col(i).setTo(c);
  }
}

// Blends `colour` over img where `mask` (8U) is set, with opacity alpha.
void BlendPoly(cv::Mat& img, const std::vector<cv::Point>& poly, const cv::Scalar& colour,
               double alpha) {
  cv::Mat overlay = img.clone();
  std::vector<std::vector<cv::Point>> polys{poly};
  cv::fillPoly(overlay, polys, colour, cv::LINE_AA);
  cv::addWeighted(overlay, alpha, img, 1.0 - alpha, 0.0, img);
}

void Star(cv::Mat& img, cv::Point c, double r_out, double r_in, int points, double rot,
          const cv::Scalar& colour) {
  std::vector<cv::Point> pts;
  for (int i = 0; i < 2 * points; ++i) {
    const double a = rot + kPi * i / points;
    const double r = (i % 2 == 0) ? r_out : r_in;
    pts.emplace_back(int(c.x + r * std::cos(a)), int(c.y + r * std::sin(a)));
  }
  std::vector<std::vector<cv::Point>> polys{pts};
  cv::fillPoly(img, polys, colour, cv::LINE_AA);
}

void RegularPolygon(cv::Mat& img, cv::Point c, double r, int sides, double rot,
                    const cv::Scalar& colour, int thickness = -1) {
  std::vector<cv::Point> pts;
  for (int i = 0; i < sides; ++i) {
    const double a = rot + 2 * kPi * i / sides;
    pts.emplace_back(int(c.x + r * std::cos(a)), int(c.y + r * std::sin(a)));
  }
  std::vector<std::vector<cv::Point>> polys{pts};
  if (thickness < 0)
    cv::fillPoly(img, polys, colour, cv::LINE_AA);
  else
    cv::polylines(img, polys, true, colour, thickness, cv::LINE_AA);
}

// A logo: a shape with an initial letter, in a square box.
void Logo(cv::Mat& img, const cv::Rect& box, const std::string& name, Rng& r) {
  const cv::Point c(box.x + box.width / 2, box.y + box.height / 2);
  const double rad = 0.45 * std::min(box.width, box.height);
  const cv::Scalar fg = Vivid(r);
  const cv::Scalar ink = Contrast(fg, r);
  switch (r.Int(6)) {
    case 0:
      cv::circle(img, c, int(rad), fg, -1, cv::LINE_AA);
      break;
    case 1:
      cv::circle(img, c, int(rad), fg, std::max(2, int(rad * 0.2)), cv::LINE_AA);
      break;
    case 2: {
      const int points = r.Int(5, 8);
      Star(img, c, rad, rad * 0.5, points, r.Uniform(0, kPi), fg);
      break;
    }
    case 3:
      RegularPolygon(img, c, rad, 4, kPi / 4 + r.Uniform(-0.3, 0.3), fg);
      break;
    case 4:
      RegularPolygon(img, c, rad, 6, r.Uniform(0, kPi), fg);
      break;
    default:
      cv::rectangle(img, cv::Rect(c.x - int(rad), c.y - int(rad), int(2 * rad), int(2 * rad)), fg,
                    -1, cv::LINE_AA);
      break;
  }
  const std::string initial = name.empty() ? "X" : name.substr(0, 1);
  const int side = int(rad * 1.1);
  const int font = RandomFont(r);
  PutTextFit(img, initial, cv::Rect(c.x - side / 2, c.y - side / 2, side, side), font, ink,
             1.2 * r.Uniform(0.8, 2.0));
}

// A QR-like block of random modules.
void CodeBlock(cv::Mat& img, const cv::Rect& box, Rng& r) {
  cv::rectangle(img, box, cv::Scalar(255, 255, 255), -1);
  const int n = 17;
  const double cell = (std::min(box.width, box.height) - 4) / double(n);
  if (cell < 1) return;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const bool finder = (x < 4 && y < 4) || (x >= n - 4 && y < 4) || (x < 4 && y >= n - 4);
      bool on = r.Chance(0.5);
      if (finder) {
        const int fx = x < 4 ? x : x - (n - 4), fy = y < 4 ? y : y - (n - 4);
        on = (fx == 0 || fx == 3 || fy == 0 || fy == 3) || (fx == 1 && fy == 1) ||
             (fx == 2 && fy == 2) || (fx == 1 && fy == 2) || (fx == 2 && fy == 1);
      }
      if (on) {
        cv::rectangle(img,
                      cv::Rect(box.x + 2 + int(x * cell), box.y + 2 + int(y * cell),
                               std::max(1, int(cell + 0.5)), std::max(1, int(cell + 0.5))),
                      cv::Scalar(20, 20, 20), -1);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Generators. Each receives the spec and a generator seeded from it.

cv::Mat GenFloor(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double ppm = s.px_per_m;
  static const double kTile[] = {0.6, 0.5, 0.8, 0.75};
  const double tile = kTile[s.style % 4];
  // The level's palette comes from tile_seed so that every piece of floor of a
  // level shares it; tile colours hash the world tile index (seamless pieces).
  Rng pr(s.tile_seed);
  const double hue = pr.Uniform(0, 360);
  std::vector<cv::Vec3d> palette;
  for (int i = 0; i < 4; ++i) {
    const cv::Scalar c = HsvR(pr, hue - 25, hue + 25, 0.03, 0.25, 0.45, 0.92);
    palette.emplace_back(c[0], c[1], c[2]);
  }
  const cv::Scalar accent_s = HsvR(pr, 0, 360, 0.2, 0.6, 0.2, 0.5);
  const cv::Vec3d accent(accent_s[0], accent_s[1], accent_s[2]);
  const int band = pr.Int(5, 9);
  const cv::Mat marble = Noise(W, H, r, std::max(8.0, 0.35 * ppm), 4, false);
  const cv::Mat fine = Noise(W, H, r, 3.0, 2, false);
  const cv::Mat vein = Noise(W, H, r, std::max(6.0, 0.8 * ppm), 3, false);
  const double grout = std::max(1.2 / ppm, 0.006);
  cv::Mat img(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    cv::Vec3b* out = img.ptr<cv::Vec3b>(y);
    const float* m = marble.ptr<float>(y);
    const float* f = fine.ptr<float>(y);
    const float* v = vein.ptr<float>(y);
    const double wz = s.origin_z - (y + 0.5) / ppm;
    const double tz = wz / tile;
    const int64_t iz = int64_t(std::floor(tz));
    const double fz = tz - double(iz);
    for (int x = 0; x < W; ++x) {
      const double wx = s.origin_x + (x + 0.5) / ppm;
      const double tx = wx / tile;
      const int64_t ix = int64_t(std::floor(tx));
      const double fx = tx - double(ix);
      const uint64_t h = Mix(s.tile_seed, uint64_t(ix + (1 << 20)), uint64_t(iz + (1 << 20)));
      cv::Vec3d c = palette[h % palette.size()];
      const double jitter = double((h >> 8) % 1000) / 1000.0 - 0.5;
      const bool is_accent =
          ((ix + 1000 * band) % band == 0 && (iz % 3 == 0)) || ((h >> 20) % 23 == 0);
      if (is_accent) c = accent;
      const double gain = 1.0 + 0.12 * jitter;
      const double veins =
          std::pow(std::fabs(std::sin(6.0 * v[x] + 9.0 * (wx + 0.3 * wz) / tile)), 0.25);
      double k = gain * (1.0 + 0.10 * m[x] + 0.05 * f[x]) * (0.8 + 0.2 * veins);
      const double dx = std::min(fx, 1.0 - fx) * tile, dz = std::min(fz, 1.0 - fz) * tile;
      if (dx < grout || dz < grout) k *= 0.55;
      for (int ch = 0; ch < 3; ++ch) out[x][ch] = cv::saturate_cast<uchar>(c[ch] * k);
    }
  }
  return img;
}

cv::Mat GenCeiling(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;  // one repeat, 2.4 m
  const double ppm = s.px_per_m;
  const cv::Scalar base = HsvR(r, 30, 60, 0.0, 0.08, 0.78, 0.9);
  cv::Mat img(H, W, CV_8UC3, base);
  AddNoise(img, Noise(W, H, r, 4.0, 3, true), 10);
  const int n = 4;  // 0.6 m panels
  for (int i = 0; i < n; ++i) {
    const int p = i * W / n;
    cv::line(img, cv::Point(p, 0), cv::Point(p, H - 1), Scale(base, 0.72),
             std::max(1, int(0.015 * ppm)));
    const int q = i * H / n;
    cv::line(img, cv::Point(0, q), cv::Point(W - 1, q), Scale(base, 0.72),
             std::max(1, int(0.015 * ppm)));
  }
  // A light panel (1.2 x 0.6 m), a vent, sprinklers.
  const int li = r.Int(n - 1), lj = r.Int(n);
  const cv::Rect light(li * W / n + 2, lj * H / n + 2, 2 * W / n - 4, H / n - 4);
  cv::rectangle(img, light, cv::Scalar(252, 252, 250), -1);
  cv::rectangle(img, light, Scale(base, 0.6), 2);
  for (int k = 1; k < 4; ++k) {
    const int x = light.x + k * light.width / 4;
    cv::line(img, cv::Point(x, light.y), cv::Point(x, light.y + light.height),
             cv::Scalar(225, 225, 225), 1);
  }
  int vi = r.Int(n), vj = r.Int(n);
  if (vj == lj && (vi == li || vi == li + 1)) vj = (lj + 2) % n;
  const cv::Rect vent(vi * W / n + 4, vj * H / n + 4, W / n - 8, H / n - 8);
  cv::rectangle(img, vent, Scale(base, 0.85), -1);
  for (int k = 0; k < 6; ++k) {
    const int y = vent.y + 2 + k * (vent.height - 4) / 6;
    cv::line(img, cv::Point(vent.x + 2, y), cv::Point(vent.x + vent.width - 3, y),
             Scale(base, 0.45), 1);
  }
  for (int k = 0; k < 2; ++k) {
    const cv::Point c = RandPoint(r, W, H);
    cv::circle(img, c, std::max(2, int(0.03 * ppm)), Scale(base, 0.5), -1, cv::LINE_AA);
  }
  return img;
}

cv::Mat GenSkylight(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  cv::Mat img(H, W, CV_8UC3);
  FillGradient(img, Hsv(205, 0.35, 0.98), Hsv(210, 0.2, 1.0), true);
  AddNoise(img, Noise(W, H, r, W / 3.0, 3, true), 14);
  const cv::Scalar frame(70, 70, 75);
  const int t = std::max(2, int(0.04 * s.px_per_m));
  cv::rectangle(img, cv::Rect(0, 0, W, H), frame, t);
  cv::line(img, cv::Point(W / 2, 0), cv::Point(W / 2, H), frame, t / 2 + 1);
  cv::line(img, cv::Point(0, H / 2), cv::Point(W, H / 2), frame, t / 2 + 1);
  return img;
}

void Products(cv::Mat& img, const cv::Rect& area, double ppm, int category, Rng& r) {
  // Shelves with boxes, bottles, books and round things.
  const int shelves = r.Int(4, 6);
  const double gap = area.height / double(shelves);
  const cv::Scalar shelf_colour = r.Chance(0.5) ? Hsv(30, 0.5, r.Uniform(0.4, 0.7)) : Neutral(r);
  for (int k = 0; k < shelves; ++k) {
    const int base_y = area.y + int((k + 1) * gap);
    const int thick = std::max(2, int(0.03 * ppm));
    int x = area.x + r.Int(2, 10);
    while (x < area.x + area.width - 8) {
      const int type = (category == 3) ? (r.Chance(0.8) ? 2 : 0) : r.Int(5);
      int pw = int(r.Uniform(0.05, 0.22) * ppm);
      int ph = int(r.Uniform(0.35, 0.9) * (gap - thick - 2));
      if (type == 2) pw = int(r.Uniform(0.025, 0.06) * ppm);  // book spine
      pw = std::max(3, std::min(pw, area.x + area.width - 4 - x));
      ph = std::max(4, ph);
      const cv::Rect pr(x, base_y - ph, pw, ph);
      const cv::Scalar c = r.Chance(0.7) ? Vivid(r) : AnyColour(r);
      switch (type) {
        case 0:
        case 4: {  // box with a label band and a code
          cv::rectangle(img, pr, c, -1);
          cv::rectangle(img, pr, Scale(c, 0.5), 1);
          const int band_y = pr.y + int(pr.height * r.Uniform(0.2, 0.6));
          const int band_h = std::max(2, int(pr.height * 0.25));
          const cv::Scalar bc = Contrast(c, r);
          cv::rectangle(img, cv::Rect(pr.x, band_y, pr.width, band_h), bc, -1);
          if (pr.width > 14) {
            const std::string code = RandomCode(r, r.Int(2, 4));
            PutTextFit(img, code, cv::Rect(pr.x + 1, band_y, pr.width - 2, band_h), PlainFont(r), c,
                       1.0);
          }
          break;
        }
        case 1: {  // bottle
          const int neck = std::max(2, pw / 3);
          const int body_h = int(ph * 0.7);
          cv::rectangle(img, cv::Rect(pr.x, pr.y + ph - body_h, pw, body_h), c, -1, cv::LINE_AA);
          cv::rectangle(img, cv::Rect(pr.x + (pw - neck) / 2, pr.y, neck, ph - body_h),
                        Scale(c, 0.8), -1);
          cv::circle(img, cv::Point(pr.x + pw / 2, pr.y), std::max(1, neck / 2 + 1), Contrast(c, r),
                     -1, cv::LINE_AA);
          cv::rectangle(img, cv::Rect(pr.x, pr.y + ph - body_h / 2 - body_h / 6, pw, body_h / 3),
                        cv::Scalar(240, 240, 240), -1);
          break;
        }
        case 2: {  // book spine
          cv::rectangle(img, pr, c, -1);
          cv::line(img, cv::Point(pr.x, pr.y + ph / 6), cv::Point(pr.x + pw, pr.y + ph / 6),
                   Contrast(c, r), 1);
          cv::line(img, cv::Point(pr.x, pr.y + 5 * ph / 6), cv::Point(pr.x + pw, pr.y + 5 * ph / 6),
                   Contrast(c, r), 1);
          cv::rectangle(img, pr, Scale(c, 0.4), 1);
          break;
        }
        default: {  // round item
          const int rad = std::max(2, std::min(pw, ph) / 2);
          cv::circle(img, cv::Point(pr.x + pw / 2, base_y - rad), rad, c, -1, cv::LINE_AA);
          cv::circle(img, cv::Point(pr.x + pw / 2, base_y - rad), std::max(1, rad / 2),
                     Contrast(c, r), 1, cv::LINE_AA);
          break;
        }
      }
      x += pw + r.Int(0, std::max(1, int(0.04 * ppm)));
    }
    cv::rectangle(img, cv::Rect(area.x, base_y, area.width, thick), shelf_colour, -1);
    cv::line(img, cv::Point(area.x, base_y + thick), cv::Point(area.x + area.width, base_y + thick),
             Scale(shelf_colour, 0.5), 1);
    // Price strips on the shelf edge.
    for (int px = area.x + r.Int(5, 40); px < area.x + area.width - 30;
         px += int(r.Uniform(0.25, 0.6) * ppm)) {
      const cv::Rect tag(px, base_y, std::max(10, int(0.06 * ppm)), thick + 2);
      cv::rectangle(img, tag, cv::Scalar(250, 250, 250), -1);
      PutTextFit(img, RandomPrice(r), tag, cv::FONT_HERSHEY_PLAIN, cv::Scalar(20, 20, 200), 1.0);
    }
  }
}

void Garments(cv::Mat& img, const cv::Rect& area, double ppm, Rng& r) {
  const int rail_y = area.y + int(area.height * r.Uniform(0.15, 0.3));
  cv::line(img, cv::Point(area.x, rail_y), cv::Point(area.x + area.width, rail_y),
           cv::Scalar(190, 190, 195), std::max(2, int(0.025 * ppm)), cv::LINE_AA);
  int x = area.x + r.Int(5, 20);
  while (x < area.x + area.width - int(0.3 * ppm)) {
    const int gw = int(r.Uniform(0.3, 0.5) * ppm);
    const int gl = int(r.Uniform(0.6, 1.1) * ppm);
    const cv::Scalar c = AnyColour(r);
    const int top = rail_y + int(0.06 * ppm);
    std::vector<cv::Point> poly = {{x + gw / 4, top},      {x + 3 * gw / 4, top},
                                   {x + gw, top + gl / 5}, {x + gw - gw / 8, top + gl},
                                   {x + gw / 8, top + gl}, {x, top + gl / 5}};
    std::vector<std::vector<cv::Point>> polys{poly};
    cv::fillPoly(img, polys, c, cv::LINE_AA);
    cv::polylines(img, polys, true, Scale(c, 0.55), 1, cv::LINE_AA);
    // Pattern: stripes, checks or a printed word.
    const int pattern = r.Int(4);
    const cv::Scalar pc = Contrast(c, r);
    if (pattern == 0) {
      for (int yy = top + 6; yy < top + gl; yy += std::max(4, int(0.05 * ppm))) {
        cv::line(img, cv::Point(x + gw / 8, yy), cv::Point(x + gw - gw / 8, yy), pc, 1);
      }
    } else if (pattern == 1) {
      const int step = std::max(4, int(0.06 * ppm));
      for (int xx = x + gw / 8; xx < x + gw - gw / 8; xx += step)
        cv::line(img, cv::Point(xx, top + gl / 5), cv::Point(xx, top + gl), pc, 1);
      for (int yy = top + gl / 5; yy < top + gl; yy += step)
        cv::line(img, cv::Point(x + gw / 8, yy), cv::Point(x + gw - gw / 8, yy), pc, 1);
    } else if (pattern == 2) {
      const std::string word = RandomWords(r, 1);
      PutTextFit(img, word, cv::Rect(x + gw / 6, top + gl / 4, 2 * gw / 3, gl / 4), RandomFont(r),
                 pc, 1.5);
    }
    // Hanger.
    cv::line(img, cv::Point(x + gw / 2, rail_y), cv::Point(x + gw / 4, top), cv::Scalar(60, 60, 60),
             1, cv::LINE_AA);
    cv::line(img, cv::Point(x + gw / 2, rail_y), cv::Point(x + 3 * gw / 4, top),
             cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    x += gw + r.Int(-gw / 3, gw / 4);
  }
  // Mannequins.
  const int count = r.Int(1, 2);
  for (int k = 0; k < count; ++k) {
    const int cx = area.x + int(area.width * r.Uniform(0.15, 0.85));
    const int foot = area.y + area.height;
    const int hgt = int(1.75 * ppm);
    const int head = foot - hgt + int(0.11 * ppm);
    const cv::Scalar skin = r.Chance(0.5) ? cv::Scalar(235, 235, 235) : cv::Scalar(40, 40, 40);
    cv::circle(img, cv::Point(cx, head), int(0.1 * ppm), skin, -1, cv::LINE_AA);
    const cv::Scalar top_c = AnyColour(r), bottom_c = Dark(r);
    std::vector<cv::Point> body = {{cx - int(0.22 * ppm), head + int(0.18 * ppm)},
                                   {cx + int(0.22 * ppm), head + int(0.18 * ppm)},
                                   {cx + int(0.17 * ppm), head + int(0.75 * ppm)},
                                   {cx - int(0.17 * ppm), head + int(0.75 * ppm)}};
    std::vector<std::vector<cv::Point>> polys{body};
    cv::fillPoly(img, polys, top_c, cv::LINE_AA);
    cv::rectangle(
        img,
        cv::Rect(cx - int(0.16 * ppm), head + int(0.75 * ppm), int(0.32 * ppm), int(0.75 * ppm)),
        bottom_c, -1);
    cv::line(img, cv::Point(cx, head + int(0.75 * ppm)), cv::Point(cx, foot - int(0.05 * ppm)),
             Scale(bottom_c, 0.5), 2);
    cv::rectangle(
        img, cv::Rect(cx - int(0.2 * ppm), foot - int(0.05 * ppm), int(0.4 * ppm), int(0.05 * ppm)),
        cv::Scalar(120, 120, 120), -1);
  }
}

void Counter(cv::Mat& img, const cv::Rect& area, double ppm, Rng& r) {
  // Menu boards above a counter with cups, pendant lamps.
  const int boards = r.Int(2, 4);
  const int bw = area.width / boards;
  for (int k = 0; k < boards; ++k) {
    const cv::Rect b(area.x + k * bw + 6, area.y + int(0.1 * ppm), bw - 12, int(0.7 * ppm));
    const cv::Scalar bg = r.Chance(0.6) ? cv::Scalar(35, 40, 35) : Dark(r);
    cv::rectangle(img, b, bg, -1);
    cv::rectangle(img, b, cv::Scalar(150, 150, 150), 2);
    const int lines = r.Int(4, 7);
    const int lh = b.height / (lines + 1);
    const std::string title = RandomWords(r, 1);
    const int title_font = RandomFont(r);
    PutTextFit(img, title, cv::Rect(b.x + 4, b.y + 2, b.width - 8, lh), title_font, Pastel(r), 1.6);
    for (int l = 1; l < lines; ++l) {
      const cv::Rect row(b.x + 6, b.y + 4 + l * lh, b.width * 2 / 3, lh - 2);
      const std::string item = RandomWords(r, 1 + r.Int(2));
      PutTextFit(img, item, row, PlainFont(r), cv::Scalar(230, 230, 230), 1.0, -1);
      PutTextFit(img, RandomPrice(r),
                 cv::Rect(b.x + b.width * 3 / 4, row.y, b.width / 4 - 6, lh - 2),
                 cv::FONT_HERSHEY_PLAIN, cv::Scalar(120, 230, 240), 1.0, -1);
    }
  }
  const int top = area.y + area.height - int(1.0 * ppm);
  const cv::Scalar wood = HsvR(r, 20, 40, 0.4, 0.7, 0.3, 0.6);
  cv::Mat counter = img(cv::Rect(area.x, top, area.width, area.y + area.height - top));
  counter.setTo(wood);
  AddNoise(counter, Noise(counter.cols, counter.rows, r, 40, 3, false, 0.08), 30);
  cv::line(img, cv::Point(area.x, top), cv::Point(area.x + area.width, top), Scale(wood, 1.5), 3);
  for (int x = area.x + r.Int(5, 30); x < area.x + area.width - 20;
       x += int(r.Uniform(0.12, 0.35) * ppm)) {
    const int cw = int(r.Uniform(0.06, 0.1) * ppm), ch = int(r.Uniform(0.08, 0.14) * ppm);
    const cv::Scalar c = r.Chance(0.5) ? cv::Scalar(245, 245, 245) : Vivid(r);
    cv::rectangle(img, cv::Rect(x, top - ch, cw, ch), c, -1, cv::LINE_AA);
    cv::line(img, cv::Point(x, top - ch), cv::Point(x + cw, top - ch), Scale(c, 0.6), 1);
  }
  for (int k = 0; k < boards; ++k) {
    const int x = area.x + k * bw + bw / 2;
    const int y = area.y + int(1.05 * ppm);
    cv::line(img, cv::Point(x, area.y + int(0.8 * ppm)), cv::Point(x, y), cv::Scalar(30, 30, 30),
             1);
    cv::ellipse(img, cv::Point(x, y), cv::Size(int(0.12 * ppm), int(0.07 * ppm)), 0, 180, 360,
                Vivid(r), -1, cv::LINE_AA);
  }
}

cv::Mat GenWindow(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double ppm = s.px_per_m;
  const int category = s.style % kNumCategories;
  cv::Mat img(H, W, CV_8UC3);
  const cv::Scalar top = r.Chance(0.5) ? Neutral(r) : Pastel(r);
  FillGradient(img, Scale(top, 0.75), Scale(top, 0.45), true);
  AddNoise(img, Noise(W, H, r, 0.3 * ppm, 4, false), 14);
  // Back-wall panels.
  for (int k = r.Int(1, 3); k > 0; --k) {
    const int pw = int(r.Uniform(0.4, 1.2) * ppm), ph = int(r.Uniform(0.3, 0.8) * ppm);
    const int px = r.Int(std::max(1, W - pw));
    const cv::Rect p(px, int(r.Uniform(0.05, 0.3) * H), pw, ph);
    const cv::Scalar c = AnyColour(r);
    cv::rectangle(img, p, c, -1);
    const std::string word = RandomWords(r, 1);
    const int font = RandomFont(r);
    PutTextFit(img, word, cv::Rect(p.x + 4, p.y + 4, p.width - 8, p.height / 2), font,
               Contrast(c, r), 1.4);
  }
  const cv::Rect area(0, int(0.12 * ppm), W, H - int(0.42 * ppm));
  if (category == 0 || category == 7) {
    Garments(img, area, ppm, r);
  } else if (category == 2 || category == 6) {
    Counter(img, area, ppm, r);
  } else {
    Products(img, area, ppm, category, r);
  }
  // Display plinth.
  const cv::Scalar plinth = r.Chance(0.5) ? Dark(r) : Neutral(r);
  cv::rectangle(img, cv::Rect(0, H - int(0.3 * ppm), W, int(0.3 * ppm)), plinth, -1);
  {
    cv::Mat plinth_rows = img.rowRange(H - int(0.3 * ppm), H);
    AddNoise(plinth_rows, Noise(W, plinth_rows.rows, r, 12, 2, false), 10);
  }
  // Window posters and vinyl lettering.
  for (int k = r.Int(1, 2); k > 0; --k) {
    const int pw = int(r.Uniform(0.45, 0.9) * ppm), ph = int(r.Uniform(0.6, 1.1) * ppm);
    const int px = r.Int(std::max(1, W - pw));
    const cv::Rect p(px, int(r.Uniform(0.3, 0.9) * ppm), std::min(pw, W - 1), ph);
    const cv::Scalar c = Vivid(r);
    cv::rectangle(img, p, c, -1);
    cv::rectangle(img, p, Contrast(c, r), 3);
    static const char* kHead[] = {"SALE",    "-30%", "NEW IN", "OPEN",
                                  "2 FOR 1", "-50%", "BEST",   "HELLO"};
    const char* head = kHead[r.Int(8)];
    const int head_font = RandomFont(r);
    const cv::Scalar head_ink = Contrast(c, r);
    PutTextFit(img, head, cv::Rect(p.x + 6, p.y + 6, p.width - 12, p.height / 2), head_font,
               head_ink, 1.8);
    const std::string words = RandomWords(r, 2);
    const int words_font = PlainFont(r);
    const cv::Scalar words_ink = Contrast(c, r);
    PutTextFit(img, words, cv::Rect(p.x + 6, p.y + p.height / 2 + 4, p.width - 12, p.height / 5),
               words_font, words_ink, 1.0);
    const std::string price = RandomPrice(r);
    const int price_font = PlainFont(r);
    const cv::Scalar price_ink = Contrast(c, r);
    PutTextFit(img, price, cv::Rect(p.x + 6, p.y + 3 * p.height / 4, p.width / 2, p.height / 5),
               price_font, price_ink, 1.2);
  }
  if (r.Chance(0.35)) {
    const cv::Scalar c = r.Chance(0.5) ? cv::Scalar(250, 250, 250) : cv::Scalar(40, 40, 220);
    const std::string words = RandomWords(r, 1 + r.Int(2));
    PutTextFit(img, words, cv::Rect(W / 10, int(0.15 * ppm), 8 * W / 10, int(0.3 * ppm)),
               RandomFont(r), c, 2.0);
  }
  // Opening-hours sticker.
  {
    const int sw = int(0.22 * ppm), sh = int(0.14 * ppm);
    const cv::Rect st(r.Chance(0.5) ? 8 : W - sw - 8, H - int(0.3 * ppm) - sh - 8, sw, sh);
    cv::rectangle(img, st, cv::Scalar(245, 245, 245), -1);
    PutTextFit(img, "MON-SAT", cv::Rect(st.x + 2, st.y + 1, st.width - 4, st.height / 2 - 1),
               cv::FONT_HERSHEY_PLAIN, cv::Scalar(30, 30, 30), 1.0);
    const int open = r.Int(8, 10);
    const int close = r.Int(19, 22);
    PutTextFit(img, std::to_string(open) + ":00-" + std::to_string(close) + ":00",
               cv::Rect(st.x + 2, st.y + st.height / 2, st.width - 4, st.height / 2 - 1),
               cv::FONT_HERSHEY_PLAIN, cv::Scalar(30, 30, 30), 1.0);
  }
  // Glass reflections.
  for (int k = r.Int(1, 3); k > 0; --k) {
    const int x0 = r.Int(W), wband = int(r.Uniform(0.1, 0.4) * ppm),
              skew = int(r.Uniform(0.3, 0.8) * H);
    BlendPoly(img, {{x0, 0}, {x0 + wband, 0}, {x0 + wband - skew, H}, {x0 - skew, H}},
              cv::Scalar(255, 255, 255), r.Uniform(0.06, 0.16));
  }
  // Mullions and frame.
  const cv::Scalar metal = r.Chance(0.5) ? cv::Scalar(45, 45, 48) : cv::Scalar(170, 172, 175);
  const int bar = std::max(3, int(0.05 * ppm));
  const double spacing = r.Uniform(1.2, 1.8) * ppm;
  const int panes = std::max(1, int(std::lround(W / spacing)));
  for (int k = 0; k <= panes; ++k) {
    const int x = std::min(W - bar, std::max(0, int(k * double(W) / panes) - bar / 2));
    cv::rectangle(img, cv::Rect(x, 0, bar, H), metal, -1);
  }
  cv::rectangle(img, cv::Rect(0, 0, W, bar), metal, -1);
  cv::rectangle(img, cv::Rect(0, H - int(0.3 * ppm) - bar / 2, W, bar), metal, -1);
  return img;
}

cv::Mat GenDoor(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;  // 1.8 x 2.6 m
  const double ppm = s.px_per_m;
  const int design = s.style % 3;
  cv::Mat img(H, W, CV_8UC3);
  // Generic interior behind tinted glass.
  FillGradient(img, cv::Scalar(120, 115, 105), cv::Scalar(70, 68, 62), true);
  AddNoise(img, Noise(W, H, r, 0.25 * ppm, 4, false), 25);
  for (int k = 0; k < 8; ++k) {
    const int bx = r.Int(W);
    const int by = int(r.Uniform(0.3, 0.9) * H);
    const int bw = int(r.Uniform(0.1, 0.4) * ppm);
    const cv::Rect b(bx, by, bw, int(r.Uniform(0.1, 0.5) * ppm));
    cv::rectangle(img, b, Scale(AnyColour(r), 0.7), -1);
  }
  const cv::Scalar tint = design == 0   ? cv::Scalar(200, 190, 160)
                          : design == 1 ? cv::Scalar(170, 200, 180)
                                        : cv::Scalar(190, 190, 190);
  cv::Mat overlay(H, W, CV_8UC3, tint);
  cv::addWeighted(overlay, 0.35, img, 0.65, 0, img);
  const cv::Scalar frame = design == 1 ? cv::Scalar(30, 30, 30) : cv::Scalar(175, 178, 182);
  const int f = int(0.07 * ppm);
  const int transom = int(0.35 * ppm);
  cv::rectangle(img, cv::Rect(0, 0, W, transom), frame, -1);
  PutTextFit(img, design == 2 ? "WELCOME" : "ENTRANCE",
             cv::Rect(W / 6, transom / 5, 2 * W / 3, 3 * transom / 5),
             design == 0 ? cv::FONT_HERSHEY_DUPLEX : cv::FONT_HERSHEY_COMPLEX,
             design == 1 ? cv::Scalar(230, 230, 230) : cv::Scalar(40, 40, 40), 1.2);
  cv::rectangle(img, cv::Rect(0, 0, f, H), frame, -1);
  cv::rectangle(img, cv::Rect(W - f, 0, f, H), frame, -1);
  cv::rectangle(img, cv::Rect(W / 2 - f / 2, transom, f, H - transom), frame, -1);
  cv::rectangle(img, cv::Rect(0, H - f, W, f), frame, -1);
  // Handles and stickers.
  const cv::Scalar steel(215, 215, 220);
  for (int side = -1; side <= 1; side += 2) {
    const int x = W / 2 + side * int(0.15 * ppm);
    cv::rectangle(img, cv::Rect(x - 3, int(0.9 * ppm) + transom / 2, 6, int(0.6 * ppm)), steel, -1);
    cv::rectangle(img, cv::Rect(x - 3, int(0.9 * ppm) + transom / 2, 6, int(0.6 * ppm)),
                  cv::Scalar(90, 90, 90), 1);
    const cv::Rect sticker(W / 2 + (side < 0 ? -int(0.45 * ppm) : int(0.25 * ppm)), int(1.35 * ppm),
                           int(0.2 * ppm), int(0.08 * ppm));
    cv::rectangle(img, sticker, cv::Scalar(245, 245, 245), -1);
    PutTextFit(img, side < 0 ? "PUSH" : "PULL", sticker, cv::FONT_HERSHEY_SIMPLEX,
               cv::Scalar(20, 20, 20), 1.0);
  }
  if (design != 1) {
    // Frosted band.
    cv::Mat band = img.rowRange(int(1.05 * ppm), int(1.2 * ppm));
    cv::Mat white(band.size(), CV_8UC3, cv::Scalar(235, 235, 235));
    cv::addWeighted(white, 0.6, band, 0.4, 0, band);
  }
  return img;
}

cv::Mat GenExitDoor(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;  // 1.2 x 2.5 m
  const double ppm = s.px_per_m;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(150, 155, 150));
  AddNoise(img, Noise(W, H, r, 20, 3, false), 8);
  const int top = int(0.35 * ppm);
  cv::rectangle(img, cv::Rect(0, 0, W, top), cv::Scalar(60, 150, 30), -1);
  PutTextFit(img, "EXIT", cv::Rect(W / 3, 4, W / 2, top - 8), cv::FONT_HERSHEY_DUPLEX,
             cv::Scalar(250, 250, 250), 1.8);
  // Running figure (stick man) and arrow.
  const cv::Point c(W / 6, top / 2);
  cv::circle(img, cv::Point(c.x, c.y - top / 4), std::max(2, top / 10), cv::Scalar(250, 250, 250),
             -1);
  cv::line(img, cv::Point(c.x, c.y - top / 6), cv::Point(c.x - top / 8, c.y + top / 6),
           cv::Scalar(250, 250, 250), 3);
  cv::line(img, cv::Point(c.x - top / 8, c.y + top / 6), cv::Point(c.x + top / 8, c.y + top / 3),
           cv::Scalar(250, 250, 250), 3);
  cv::rectangle(img,
                cv::Rect(int(0.05 * ppm), top + int(0.05 * ppm), W - int(0.1 * ppm),
                         H - top - int(0.1 * ppm)),
                cv::Scalar(90, 95, 90), 3);
  cv::rectangle(img,
                cv::Rect(int(0.12 * ppm), int(1.05 * ppm), W - int(0.24 * ppm), int(0.07 * ppm)),
                cv::Scalar(40, 40, 200), -1);
  cv::rectangle(img, cv::Rect(W / 3, int(1.5 * ppm), W / 3, int(0.2 * ppm)),
                cv::Scalar(245, 245, 245), -1);
  PutTextFit(img, "FIRE EXIT", cv::Rect(W / 3 + 2, int(1.5 * ppm) + 2, W / 3 - 4, int(0.09 * ppm)),
             cv::FONT_HERSHEY_SIMPLEX, cv::Scalar(30, 30, 30), 1.0);
  PutTextFit(img, "KEEP CLEAR", cv::Rect(W / 3 + 2, int(1.6 * ppm), W / 3 - 4, int(0.08 * ppm)),
             cv::FONT_HERSHEY_SIMPLEX, cv::Scalar(30, 30, 30), 1.0);
  return img;
}

cv::Mat GenFascia(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double ppm = s.px_per_m;
  const cv::Scalar base = r.Chance(0.6) ? Neutral(r) : Scale(Vivid(r), 0.7);
  cv::Mat img(H, W, CV_8UC3, base);
  AddNoise(img, Noise(W, H, r, 0.6 * ppm, 3, false, 0.05), 16);
  AddNoise(img, Noise(W, H, r, 3.0, 1, false), 5);
  const double panel = r.Uniform(0.9, 1.5) * ppm;
  for (double x = r.Uniform(0, panel); x < W; x += panel) {
    cv::line(img, cv::Point(int(x), 0), cv::Point(int(x), H), Scale(base, 0.6), 1);
    for (int k = 0; k < 2; ++k) {
      cv::circle(img, cv::Point(int(x) + 5, k ? H - 6 : 6), 2, Scale(base, 0.5), -1, cv::LINE_AA);
    }
  }
  // Spotlights washing the band from below.
  const int lamps = std::max(1, int(W / (r.Uniform(1.2, 2.0) * ppm)));
  for (int k = 0; k < lamps; ++k) {
    const cv::Point c(int((k + 0.5) * W / lamps), H - 2);
    for (int ring = 6; ring >= 1; --ring) {
      cv::Mat overlay = img.clone();
      cv::ellipse(overlay, c, cv::Size(int(ring * 0.07 * ppm), int(ring * 0.1 * ppm)), 0, 180, 360,
                  cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
      cv::addWeighted(overlay, 0.05, img, 0.95, 0, img);
    }
    cv::rectangle(img, cv::Rect(c.x - 6, H - 8, 12, 8), cv::Scalar(40, 40, 40), -1);
  }
  return img;
}

cv::Mat GenSign(const TextureSpec& s, Rng& r, bool blade) {
  const int W = s.width, H = s.height;
  const int category = s.style % kNumCategories;
  // Category hue keeps a chain recognisable; the seed varies the rest.
  cv::Scalar bg;
  if (r.Chance(0.35)) {
    bg = Dark(r);
  } else {
    const double hue = 36.0 * category;
    bg = HsvR(r, hue - 20, hue + 20, 0.3, 1.0, 0.35, 1.0);
  }
  cv::Mat img(H, W, CV_8UC3, bg);
  const int style = r.Int(5);
  if (style == 1) {
    const cv::Scalar dim = Scale(bg, r.Uniform(0.4, 0.7));
    FillGradient(img, bg, dim, r.Chance(0.5));
  } else if (style == 2) {
    const cv::Scalar sc = Scale(bg, r.Uniform(0.7, 0.9));
    const int step = r.Int(8, 20);
    for (int x = -H; x < W; x += step)
      cv::line(img, cv::Point(x, H), cv::Point(x + H, 0), sc, step / 3, cv::LINE_AA);
  } else if (style == 3) {
    const cv::Scalar dc = Scale(bg, r.Uniform(1.15, 1.4));
    const int step = r.Int(10, 18);
    for (int y = step / 2; y < H; y += step)
      for (int x = (y / step % 2) * step / 2; x < W; x += step)
        cv::circle(img, cv::Point(x, y), step / 5, dc, -1);
  } else if (style == 4) {
    cv::rectangle(img, cv::Rect(0, 0, W / 4, H), Vivid(r), -1);
  }
  AddNoise(img, Noise(W, H, r, 30, 3, false), 8);
  const cv::Scalar ink = Contrast(bg, r);
  const cv::Scalar edge = Scale(bg, 0.5);
  const int border = r.Int(3, 8);
  cv::rectangle(img, cv::Rect(0, 0, W, H), Luma(bg) > 128 ? edge : Scale(bg, 1.6), border);
  int x0 = border + 4;
  if (r.Chance(blade ? 0.5 : 0.7)) {
    const int side = H - 2 * border - 8;
    Logo(img, cv::Rect(x0, border + 4, side, side), s.text, r);
    x0 += side + 8;
  }
  const cv::Scalar outline = Contrast(ink, r);
  const bool with_outline = r.Chance(0.25);
  const bool tagline = !s.text2.empty() && H > 30;
  const int text_h = tagline ? int(H * 0.55) : int(H * 0.72);
  const cv::Rect name_box(x0, border + 2, W - x0 - border - 4, text_h);
  const int name_font = RandomFont(r);
  PutTextFit(img, s.text, name_box, name_font, ink, r.Uniform(1.2, 3.0), 0,
             with_outline ? &outline : nullptr);
  if (tagline) {
    PutTextFit(
        img, s.text2,
        cv::Rect(x0 + 4, border + text_h + 2, W - x0 - border - 12, H - text_h - 2 * border - 4),
        PlainFont(r), ink, 1.0);
  }
  return img;
}

cv::Mat GenPillar(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double ppm = s.px_per_m;
  static const double kHue[] = {35, 20, 210, 0};
  const int v = s.style % 4;
  const cv::Scalar base = Hsv(kHue[v], v == 3 ? 0.0 : 0.12, v == 2 ? 0.35 : 0.85);
  cv::Mat img(H, W, CV_8UC3, base);
  const cv::Mat n = Noise(W, H, r, 0.3 * ppm, 4, true);
  const cv::Mat vn = Noise(W, H, r, 0.5 * ppm, 3, true);
  for (int y = 0; y < H; ++y) {
    cv::Vec3b* p = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < W; ++x) {
      const double vein =
          std::pow(std::fabs(std::sin(8.0 * vn.at<float>(y, x) + 2 * kPi * x / W)), 0.2);
      const double k = (1.0 + 0.12 * n.at<float>(y, x)) * (0.65 + 0.35 * vein);
      for (int c = 0; c < 3; ++c) p[x][c] = cv::saturate_cast<uchar>(base[c] * k);
    }
  }
  // Panel joints every metre and a plinth.
  for (double y = ppm; y < H; y += ppm)
    cv::line(img, cv::Point(0, int(y)), cv::Point(W, int(y)), Scale(base, 0.55), 1);
  cv::rectangle(img, cv::Rect(0, H - int(0.12 * ppm), W, int(0.12 * ppm)), Scale(base, 0.35), -1);
  return img;
}

cv::Mat GenPoster(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const cv::Scalar a = Vivid(r), b = AnyColour(r);
  cv::Mat img(H, W, CV_8UC3);
  FillGradient(img, a, b, r.Chance(0.5));
  const int pattern = r.Int(7);
  const cv::Point c = RandPoint(r, W, H);
  if (pattern == 0) {
    for (int rad = std::max(W, H); rad > 4; rad -= r.Int(6, 20)) {
      const cv::Scalar ring = r.Chance(0.5) ? Vivid(r) : Pastel(r);
      cv::circle(img, c, rad, ring, r.Int(2, 8), cv::LINE_AA);
    }
  } else if (pattern == 1) {
    const int rays = r.Int(8, 24);
    for (int k = 0; k < rays; k += 2) {
      const double a0 = 2 * kPi * k / rays, a1 = 2 * kPi * (k + 1) / rays;
      const double R = 2.0 * std::max(W, H);
      std::vector<cv::Point> tri = {c,
                                    {int(c.x + R * std::cos(a0)), int(c.y + R * std::sin(a0))},
                                    {int(c.x + R * std::cos(a1)), int(c.y + R * std::sin(a1))}};
      std::vector<std::vector<cv::Point>> polys{tri};
      cv::fillPoly(img, polys, Vivid(r), cv::LINE_AA);
    }
  } else if (pattern == 2) {
    const int step = r.Int(6, 18);
    for (int x = -H; x < W + H; x += step)
      cv::line(img, cv::Point(x, 0), cv::Point(x + H / 2, H), AnyColour(r), step / 2, cv::LINE_AA);
  } else if (pattern == 3) {
    for (int k = r.Int(6, 16); k > 0; --k) {
      std::vector<cv::Point> poly;
      const cv::Point pc = RandPoint(r, W, H);
      const int sides = r.Int(3, 6);
      const double rad = r.Uniform(0.08, 0.35) * std::min(W, H);
      for (int i = 0; i < sides; ++i) {
        const double ang = 2 * kPi * i / sides + r.Uniform(-0.3, 0.3);
        poly.emplace_back(int(pc.x + rad * std::cos(ang)), int(pc.y + rad * std::sin(ang)));
      }
      std::vector<std::vector<cv::Point>> polys{poly};
      cv::fillPoly(img, polys, AnyColour(r), cv::LINE_AA);
    }
  } else if (pattern == 4) {
    const cv::Mat n = Noise(W, H, r, 0.25 * std::min(W, H), 3, false);
    const cv::Scalar c1 = Vivid(r), c2 = Dark(r);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const float v = n.at<float>(y, x);
        if (v > 0.15f)
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(c1[0]), uchar(c1[1]), uchar(c1[2]));
        else if (v < -0.2f)
          img.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(c2[0]), uchar(c2[1]), uchar(c2[2]));
      }
  } else if (pattern == 5) {
    for (int k = r.Int(10, 30); k > 0; --k) {
      cv::Mat overlay = img.clone();
      const cv::Point bc = RandPoint(r, W, H);
      const int brad = int(r.Uniform(0.03, 0.2) * std::min(W, H));
      cv::circle(overlay, bc, brad, Pastel(r), -1, cv::LINE_AA);
      cv::addWeighted(overlay, 0.5, img, 0.5, 0, img);
    }
  } else {
    const int step = r.Int(8, 24);
    const cv::Scalar c1 = AnyColour(r);
    for (int y = 0; y < H; y += step)
      for (int x = ((y / step) % 2) * step; x < W; x += 2 * step)
        cv::rectangle(img, cv::Rect(x, y, step, step), c1, -1);
  }
  AddNoise(img, Noise(W, H, r, 6, 2, false), 6);
  // Text: headline band, small print, price badge, code.
  const bool band_top = r.Chance(0.5);
  const int band_h = int(H * r.Uniform(0.14, 0.24));
  const cv::Rect band(0, band_top ? int(H * 0.04) : H - band_h - int(H * 0.04), W, band_h);
  const cv::Scalar band_c = r.Chance(0.5) ? cv::Scalar(250, 250, 250) : Dark(r);
  if (r.Chance(0.7)) cv::rectangle(img, band, band_c, -1);
  const std::string headline = s.text.empty() ? RandomWords(r, 2) : s.text;
  const int headline_font = RandomFont(r);
  const cv::Scalar headline_ink = Contrast(band_c, r);
  PutTextFit(img, headline, cv::Rect(band.x + W / 20, band.y + 2, W - W / 10, band.height - 4),
             headline_font, headline_ink, r.Uniform(1.2, 2.5));
  const int lines = r.Int(2, 4);
  const int ly0 = band_top ? band.y + band.height + H / 20 : int(H * 0.55);
  for (int l = 0; l < lines; ++l) {
    const std::string line = RandomWords(r, r.Int(2, 4));
    PutTextFit(img, line, cv::Rect(W / 12, ly0 + l * H / 22, W * 5 / 6, H / 26), PlainFont(r),
               cv::Scalar(250, 250, 250), 1.0, -1, nullptr);
  }
  if (r.Chance(0.6)) {
    const int rad = int(std::min(W, H) * r.Uniform(0.1, 0.16));
    const cv::Point pc(W - rad - 6, band_top ? H - rad - 8 : rad + 8);
    cv::circle(img, pc, rad, cv::Scalar(30, 30, 230), -1, cv::LINE_AA);
    PutTextFit(img, RandomPrice(r),
               cv::Rect(pc.x - rad * 3 / 4, pc.y - rad / 3, rad * 3 / 2, rad * 2 / 3),
               cv::FONT_HERSHEY_DUPLEX, cv::Scalar(255, 255, 255), 1.2);
  }
  if (r.Chance(0.4)) {
    const int q = int(std::min(W, H) * 0.2);
    CodeBlock(img, cv::Rect(6, band_top ? H - q - 6 : 6 + band_h / 4, q, q), r);
  }
  cv::rectangle(img, cv::Rect(0, 0, W, H), cv::Scalar(60, 60, 60), std::max(2, W / 60));
  return img;
}

cv::Mat GenMural(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double ppm = s.px_per_m;
  cv::Mat img(H, W, CV_8UC3);
  const cv::Scalar ga = Pastel(r);
  const cv::Scalar gb = Neutral(r);
  FillGradient(img, ga, gb, r.Chance(0.5));
  AddNoise(img, Noise(W, H, r, 0.5 * ppm, 4, false), 12);
  for (int k = r.Int(5, 10); k > 0; --k) {
    const cv::Point c = RandPoint(r, W, H);
    const int rad = int(r.Uniform(0.2, 1.2) * ppm);
    const cv::Scalar col = Vivid(r);
    switch (r.Int(3)) {
      case 0:
        cv::circle(img, c, rad, col, r.Chance(0.5) ? -1 : 6, cv::LINE_AA);
        break;
      case 1:
        RegularPolygon(img, c, rad, 3, r.Uniform(0, kPi), col);
        break;
      default:
        for (int i = 0; i < 5; ++i)
          cv::line(img, cv::Point(c.x - rad, c.y + i * 12),
                   cv::Point(c.x + rad, c.y + i * 12 - rad / 2), col, 5, cv::LINE_AA);
    }
  }
  PutTextFit(img, "GALLERIA " + s.text,
             cv::Rect(W / 10, int(0.25 * ppm), 8 * W / 10, int(0.55 * ppm)),
             cv::FONT_HERSHEY_TRIPLEX, Dark(r), 2.0);
  // Directory board.
  const cv::Rect board(int(W * 0.62), int(0.95 * ppm), int(W * 0.3), int(1.5 * ppm));
  cv::rectangle(img, board, cv::Scalar(40, 40, 40), -1);
  const int rows = 8, cols = 3;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const cv::Rect cell(board.x + 6 + j * (board.width - 12) / cols,
                          board.y + 6 + i * (board.height - 12) / rows,
                          (board.width - 12) / cols - 4, (board.height - 12) / rows - 4);
      const cv::Scalar cc = Vivid(r);
      cv::rectangle(img, cv::Rect(cell.x, cell.y, cell.height, cell.height), cc, -1);
      PutTextFit(
          img, RandomStoreName(r),
          cv::Rect(cell.x + cell.height + 3, cell.y, cell.width - cell.height - 3, cell.height),
          cv::FONT_HERSHEY_PLAIN, cv::Scalar(240, 240, 240), 1.0, -1);
    }
  static const char* kDirections[] = {"FOOD COURT", "TOILETS", "CINEMA",
                                      "PARKING",    "INFO",    "LIFTS"};
  for (int k = 0; k < 3; ++k) {
    const cv::Rect sign(int(W * 0.08), int((1.0 + 0.4 * k) * ppm), int(W * 0.3), int(0.3 * ppm));
    cv::rectangle(img, sign, cv::Scalar(90, 60, 20), -1);
    PutTextFit(img, kDirections[r.Int(6)],
               cv::Rect(sign.x + 6, sign.y + 4, sign.width * 3 / 4, sign.height - 8),
               cv::FONT_HERSHEY_SIMPLEX, cv::Scalar(250, 250, 250), 1.2, -1);
    const int ax = sign.x + sign.width - 30, ay = sign.y + sign.height / 2;
    cv::arrowedLine(img, cv::Point(ax - 10, ay), cv::Point(ax + 20, ay), cv::Scalar(250, 250, 250),
                    3, cv::LINE_AA, 0, 0.4);
  }
  PutTextFit(img, "LEVEL " + std::to_string(s.style + 1),
             cv::Rect(int(W * 0.4), int(2.7 * ppm), int(W * 0.2), int(0.25 * ppm)),
             cv::FONT_HERSHEY_DUPLEX, cv::Scalar(30, 30, 30), 1.5);
  return img;
}

cv::Mat GenRailing(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;  // 1.2 x 1.05 m, BGRA
  const double ppm = s.px_per_m;
  cv::Mat img(H, W, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  const cv::Scalar steel(200, 200, 205, 255), dark(110, 110, 115, 255);
  const int rail = std::max(3, int(0.06 * ppm));
  for (int y = 0; y < rail; ++y) {
    const double k = 0.75 + 0.35 * std::sin(kPi * y / rail);
    img.row(y).setTo(cv::Scalar(std::min(255.0, steel[0] * k), std::min(255.0, steel[1] * k),
                                std::min(255.0, steel[2] * k), 255));
  }
  const int low = H - int(0.12 * ppm);
  cv::rectangle(img, cv::Rect(0, low, W, std::max(2, int(0.03 * ppm))), dark, -1);
  const int post = std::max(3, int(0.05 * ppm));
  cv::rectangle(img, cv::Rect(0, 0, post, H), dark, -1);
  const int bw = std::max(2, int(0.02 * ppm));
  const double step = 0.12 * ppm;
  for (double x = post + step / 2; x < W - bw; x += step)
    cv::rectangle(img, cv::Rect(int(x), rail, bw, H - rail), steel, -1);
  (void)r;
  return img;
}

cv::Mat GenSlab(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const cv::Scalar base = Neutral(r);
  cv::Mat img(H, W, CV_8UC3, base);
  AddNoise(img, Noise(W, H, r, 12, 3, true), 18);
  cv::rectangle(img, cv::Rect(0, 0, W, std::max(2, H / 12)), cv::Scalar(190, 190, 195), -1);
  cv::rectangle(img, cv::Rect(0, H - std::max(2, H / 12), W, std::max(2, H / 12)),
                cv::Scalar(120, 120, 125), -1);
  return img;
}

cv::Mat GenWall(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const cv::Scalar base = Hsv(double(s.style % 360), 0.12 + 0.1 * ((s.style / 360) % 3), 0.75);
  cv::Mat img(H, W, CV_8UC3, base);
  AddNoise(img, Noise(W, H, r, std::max(6.0, 0.5 * s.px_per_m), 4, s.wrap), 14);
  AddNoise(img, Noise(W, H, r, 2.0, 1, s.wrap), 4);
  return img;
}

cv::Mat GenPerson(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;  // canvas 0.6 x 1.8 m, BGRA
  const double ppm = s.px_per_m;
  cv::Mat img(H, W, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  auto P = [&](double x, double y) { return cv::Point(int(W / 2 + x * ppm), int(y * ppm)); };
  auto Col = [](const cv::Scalar& c) { return cv::Scalar(c[0], c[1], c[2], 255); };
  const cv::Scalar skin = Col(HsvR(r, 15, 35, 0.25, 0.6, 0.35, 0.95));
  const cv::Scalar hair = Col(Dark(r));
  const cv::Scalar top = Col(AnyColour(r)), legs = Col(r.Chance(0.6) ? Dark(r) : AnyColour(r));
  const double shoulder = r.Uniform(0.19, 0.24);
  // Legs, torso, arms, head.
  std::vector<std::vector<cv::Point>> leg = {
      {P(-0.15, 0.95), P(-0.01, 0.95), P(-0.03, 1.79), P(-0.13, 1.79)},
      {P(0.01, 0.95), P(0.15, 0.95), P(0.13, 1.79), P(0.03, 1.79)}};
  cv::fillPoly(img, leg, legs, cv::LINE_8);
  std::vector<std::vector<cv::Point>> torso = {
      {P(-shoulder, 0.33), P(shoulder, 0.33), P(0.17, 1.0), P(-0.17, 1.0)}};
  cv::fillPoly(img, torso, top, cv::LINE_8);
  std::vector<std::vector<cv::Point>> arms = {
      {P(-shoulder, 0.34), P(-shoulder + 0.07, 0.36), P(-shoulder + 0.02, 0.95),
       P(-shoulder - 0.06, 0.93)},
      {P(shoulder - 0.07, 0.36), P(shoulder, 0.34), P(shoulder + 0.06, 0.93),
       P(shoulder - 0.02, 0.95)}};
  cv::fillPoly(img, arms, top, cv::LINE_8);
  cv::rectangle(img, cv::Rect(P(-0.04, 0.25), P(0.04, 0.34)), skin, -1);
  cv::ellipse(img, P(0, 0.16), cv::Size(int(0.09 * ppm), int(0.115 * ppm)), 0, 0, 360, skin, -1,
              cv::LINE_8);
  cv::ellipse(img, P(0, 0.13), cv::Size(int(0.095 * ppm), int(0.09 * ppm)), 0, 180, 360, hair, -1,
              cv::LINE_8);
  // Clothing pattern / print.
  const int pattern = r.Int(3);
  const cv::Scalar pc = Col(Contrast(top, r));
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  cv::fillPoly(mask, torso, cv::Scalar(255), cv::LINE_8);
  cv::Mat print = img.clone();
  if (pattern == 0) {
    for (double y = 0.38; y < 1.0; y += 0.06)
      cv::line(print, P(-0.3, y), P(0.3, y), pc, std::max(1, int(0.02 * ppm)));
  } else if (pattern == 1) {
    const std::string word = RandomWords(r, 1);
    PutTextFit(print, word, cv::Rect(P(-0.14, 0.5), P(0.14, 0.65)), RandomFont(r), pc, 1.5);
  }
  print.copyTo(img, mask);
  cv::rectangle(img, cv::Rect(P(-0.14, 1.76), P(0.14, 1.8)), Col(cv::Scalar(30, 30, 30)), -1);
  return img;
}

// Horizontal slats `style` mm high (default 80) with a soft shadow in each
// groove and a faint brushed grain: the only structure is one-dimensional, so
// SIFT's edge test rejects nearly all of it.
cv::Mat GenShutter(const TextureSpec& s, Rng& r) {
  const int W = s.width, H = s.height;
  const double slat = std::max(2.0, (s.style > 0 ? s.style : 80) * 1e-3 * s.px_per_m);
  const double grey = r.Uniform(0.62, 0.78) * 255;
  cv::Mat img(H, W, CV_8UC3);
  for (int y = 0; y < H; ++y) {
    const double f = std::fmod(y + 0.5, slat) / slat;  // 0 at the top of a slat
    const double shade = 1.0 - 0.06 * std::exp(-f * 12.0) - 0.03 * f;
    cv::Vec3b* p = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < W; ++x)
      p[x] = cv::Vec3b(cv::saturate_cast<uchar>(grey * shade * 1.02),
                       cv::saturate_cast<uchar>(grey * shade),
                       cv::saturate_cast<uchar>(grey * shade * 0.97));
  }
  AddNoise(img, Noise(W, H, r, std::max(4.0, 0.3 * s.px_per_m), 2, s.wrap, 0.1), 3);
  return img;
}

cv::Mat GenUvDebug(const TextureSpec& s) {
  cv::Mat img(s.height, s.width, CV_8UC3);
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x)
      img.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(255.0 * (x + 0.5) / s.width),
                    cv::saturate_cast<uchar>(255.0 * (y + 0.5) / s.height), uchar(s.style & 255));
  return img;
}

}  // namespace

cv::Mat GenerateTexture(const TextureSpec& spec) {
  Rng r(Mix(spec.seed, uint64_t(spec.kind) + 77));
  switch (spec.kind) {
    case TextureKind::kFloor:
      return GenFloor(spec, r);
    case TextureKind::kCeiling:
      return GenCeiling(spec, r);
    case TextureKind::kSkylight:
      return GenSkylight(spec, r);
    case TextureKind::kWindow:
      return GenWindow(spec, r);
    case TextureKind::kDoor:
      return GenDoor(spec, r);
    case TextureKind::kExitDoor:
      return GenExitDoor(spec, r);
    case TextureKind::kFascia:
      return GenFascia(spec, r);
    case TextureKind::kSign:
      return GenSign(spec, r, false);
    case TextureKind::kBlade:
      return GenSign(spec, r, true);
    case TextureKind::kPillar:
      return GenPillar(spec, r);
    case TextureKind::kPoster:
      return GenPoster(spec, r);
    case TextureKind::kMural:
      return GenMural(spec, r);
    case TextureKind::kRailing:
      return GenRailing(spec, r);
    case TextureKind::kSlab:
      return GenSlab(spec, r);
    case TextureKind::kWall:
      return GenWall(spec, r);
    case TextureKind::kPerson:
      return GenPerson(spec, r);
    case TextureKind::kUvDebug:
      return GenUvDebug(spec);
    case TextureKind::kShutter:
      return GenShutter(spec, r);
  }
  return cv::Mat(spec.height, spec.width, CV_8UC3, cv::Scalar(128, 128, 128));
}

std::shared_ptr<Texture> BuildTexture(const TextureSpec& spec) {
  auto tex = std::make_shared<Texture>();
  cv::Mat level = GenerateTexture(spec);
  tex->alpha = level.channels() == 4;
  tex->wrap = spec.wrap;
  tex->levels.push_back(level);
  while (level.cols > 2 && level.rows > 2 && tex->levels.size() < 14) {
    // Box-filtered halving: level l's texel j covers level-0 texels [j, j + 1) * W0 / Wl,
    // which is how the renderer addresses the levels (pyrDown would shift them by
    // half a texel per level).
    cv::Mat next;
    cv::resize(level, next, cv::Size((level.cols + 1) / 2, (level.rows + 1) / 2), 0, 0,
               cv::INTER_AREA);
    tex->levels.push_back(next);
    level = next;
  }
  for (const cv::Mat& m : tex->levels) tex->bytes += m.total() * m.elemSize();
  return tex;
}

std::shared_ptr<const Texture> TextureCache::Get(const TextureSpec& spec) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = map_.find(spec.key);
    if (it != map_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      return it->second.texture;
    }
  }
  std::shared_ptr<const Texture> tex = BuildTexture(spec);
  std::lock_guard<std::mutex> lock(mu_);
  auto it = map_.find(spec.key);
  if (it != map_.end()) return it->second.texture;  // another thread made it first
  lru_.push_front(spec.key);
  map_[spec.key] = Entry{tex, lru_.begin()};
  bytes_ += tex->bytes;
  ++generated_;
  while (bytes_ > budget_ && lru_.size() > 1) {
    const uint64_t victim = lru_.back();
    lru_.pop_back();
    auto v = map_.find(victim);
    bytes_ -= v->second.texture->bytes;
    map_.erase(v);
  }
  return tex;
}

size_t TextureCache::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return bytes_;
}

size_t TextureCache::generated() const {
  std::lock_guard<std::mutex> lock(mu_);
  return generated_;
}

std::string RandomStoreName(Rng& rng) {
  static const std::vector<std::string> kFirst = {
      "Nova",   "Urban", "Golden", "Blue",   "Silver",  "Happy",   "Royal", "Green",
      "Bright", "Lucky", "Sunny",  "Velvet", "Crystal", "Coral",   "Maple", "Cedar",
      "Iron",   "Polar", "Metro",  "Pixel",  "Lotus",   "Amber",   "Ruby",  "Echo",
      "Zen",    "Atlas", "Orbit",  "Bloom",  "Nordic",  "Vintage", "Oak",   "Luna",
      "Solar",  "Jade",  "Fresh",  "Little", "Grand",   "Wild",    "Red",   "Star"};
  static const std::vector<std::string> kSecond = {
      "Bean",   "Books",    "Shoes",   "Threads", "Tech",    "Optics",  "Bakery",  "Jewels",
      "Sports", "Toys",     "Gadgets", "Style",   "Beauty",  "Garden",  "Kitchen", "Music",
      "Denim",  "Pharmacy", "Phones",  "Travel",  "Pets",    "Sushi",   "Burger",  "Tea",
      "Games",  "Home",     "Watches", "Kids",    "Outdoor", "Florist", "Pizza",   "Noodle",
      "Cinema", "Bags",     "Hats",    "Socks",   "Paper",   "Candy",   "Wine",    "Bikes"};
  static const std::vector<std::string> kSuffix = {
      "",      "",        "",       "& Co",   "Store", "Shop",  "Market", "Studio",
      "House", "Express", "Outlet", "Corner", "Lab",   "World", "Plus",   "24"};
  std::string name = rng.Pick(kFirst);
  name += " " + rng.Pick(kSecond);
  const std::string& suffix = rng.Pick(kSuffix);
  if (!suffix.empty()) name += " " + suffix;
  if (rng.Chance(0.4)) {
    for (char& c : name) c = char(std::toupper(static_cast<unsigned char>(c)));
  }
  return name;
}

std::string CategoryTagline(int category, Rng& rng) {
  static const std::vector<std::vector<std::string>> kTag = {
      {"FASHION", "WOMEN MEN KIDS", "NEW COLLECTION"},
      {"ELECTRONICS", "COMPUTERS & TV", "TECH STORE"},
      {"COFFEE & TEA", "BAKERY CAFE", "FRESH DAILY"},
      {"BOOKS & MORE", "BOOKSHOP", "READ MORE"},
      {"SHOES & BAGS", "FOOTWEAR", "WALK IN STYLE"},
      {"TOYS & GAMES", "PLAY MORE", "KIDS WORLD"},
      {"JEWELLERY", "FINE WATCHES", "GOLD & SILVER"},
      {"SPORTS", "RUN TRAIN PLAY", "OUTDOOR GEAR"},
      {"PHARMACY", "HEALTH & BEAUTY", "OPEN 7 DAYS"},
      {"MOBILE", "PHONES & REPAIR", "5G READY"}};
  return rng.Pick(kTag[size_t(category % kNumCategories)]);
}

}  // namespace sim
}  // namespace vloc
