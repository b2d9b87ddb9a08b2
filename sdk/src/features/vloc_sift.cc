#include "features/vloc_sift.h"

#include <opencv2/core/hal/hal.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <thread>

namespace vloc {
namespace {

constexpr int kLayers = 3;             // scales per octave (Lowe's s)
constexpr int kGaussPerOctave = kLayers + 3;
constexpr int kDogPerOctave = kLayers + 2;
constexpr int kBorder = 5;             // no extremum this close to an edge
constexpr float kInitSigma = 0.5f;     // blur assumed in the working image
constexpr int kMaxRefineSteps = 5;
constexpr int kOriBins = 36;
constexpr float kOriRadius = 4.5f;     // x sigma: window of the orientation histogram
constexpr float kOriSigma = 1.5f;      // x sigma: its Gaussian weight
constexpr float kOriPeakRatio = 0.8f;
constexpr int kDescWidth = 4;          // 4 x 4 cells
constexpr int kDescBins = 8;           // of 8 orientations
constexpr int kDescDim = kDescWidth * kDescWidth * kDescBins;
constexpr float kDescCellScale = 3.f;  // a cell is 3 sigma wide
constexpr float kDescClip = 0.2f;
constexpr float kDescScale = 512.f;

// Intensities stay in [0, 255]; derivatives are scaled to [0, 1] units.
constexpr float kImgScale = 1.f / 255.f;

// What an octave keeps for orientations and descriptors, until the keypoints
// are selected: the gradients of its Gaussian layers 1..kLayers.
// A rows x cols CV_32F view on `store`, which grows and never shrinks: a
// smaller image (the localizer's oblique retry, query_features.h) reuses the
// buffers a full frame allocated, and the next full frame finds them in place
// instead of faulting in new pages.
cv::Mat GrowingView(cv::Mat* store, int rows, int cols) {
  const size_t need = size_t(rows) * size_t(cols);
  if (store->empty() || store->total() < need) store->create(1, int(need), CV_32F);
  return cv::Mat(rows, cols, CV_32F, store->data);
}

struct Octave {
  float unit = 1;     // its pixel in working pixels
  float sigma = 1.6f; // blur of its layer 0, in its pixels
  cv::Mat mag[kLayers + 1], ang[kLayers + 1];  // [1..kLayers], views on the stores
  cv::Mat mag_store[kLayers + 1], ang_store[kLayers + 1];
};

// The octave being scanned: its kGaussPerOctave Gaussian layers, views on
// buffers shared by all octaves. Its difference-of-Gaussian layer i is
// g[i + 1] - g[i], computed where it is read instead of stored: the same IEEE
// subtraction cv::subtract does, so every value is bit-identical to a stored
// layer's, and the octave needs six planes instead of five DoG planes beside
// the Gaussian ones.
struct ScaleSpace {
  cv::Mat g[kGaussPerOctave];
  float Dog(int i, int r, int c) const { return g[i + 1].ptr<float>(r)[c] - g[i].ptr<float>(r)[c]; }
  int rows() const { return g[0].rows; }
  int cols() const { return g[0].cols; }
};

// A refined extremum, before orientation.
struct Candidate {
  float x, y;        // octave pixels, sub-pixel
  int octave, layer; // layer in [1, kLayers]
  int r, c;          // the integer sample it settled on
  float sub_layer;   // in [-0.5, 0.5]
  float size;        // diameter in working pixels
  float response;    // |contrast|
  float seed;        // |DoG| at the sample the scan started from (the pre-threshold's test)
};

// Per-octave Gaussian blur increments: layer i has total blur sigma * k^i.
void LayerSigmas(double sigma, double* inc) {
  const double k = std::pow(2.0, 1.0 / kLayers);
  inc[0] = sigma;
  for (int i = 1; i < kGaussPerOctave; ++i) {
    const double prev = std::pow(k, double(i - 1)) * sigma, total = prev * k;
    inc[i] = std::sqrt(total * total - prev * prev);
  }
}

void ComputeGradients(const cv::Mat& img, cv::Mat* mag, cv::Mat* ang, std::vector<float>* tmp);

// Blurs the octave's layers `first`..5, each from the one before (layers
// below `first` are already there), and computes the gradients of layers
// 1..kLayers.
void BuildOctave(const double* inc, int first, ScaleSpace* s, Octave* o, std::vector<float>* tmp) {
  for (int i = 1; i < kGaussPerOctave; ++i) {
    if (i >= first) {
      cv::GaussianBlur(s->g[i - 1], s->g[i], cv::Size(), inc[i], inc[i], cv::BORDER_REFLECT_101);
    }
    if (i <= kLayers) {
      o->mag[i] = GrowingView(&o->mag_store[i], s->g[i].rows, s->g[i].cols);
      o->ang[i] = GrowingView(&o->ang_store[i], s->g[i].rows, s->g[i].cols);
      ComputeGradients(s->g[i], &o->mag[i], &o->ang[i], tmp);  // fills the views in place
    }
  }
}

// Whether the 3x3 determinant system H x = b solves; x = 0 when H is singular
// (the sample is then taken as converged, as an LU solver returning 0 would).
void Solve3(const float H[3][3], const float b[3], float x[3]) {
  const double a = H[0][0], bb = H[0][1], c = H[0][2], d = H[1][0], e = H[1][1], f = H[1][2],
               g = H[2][0], h = H[2][1], i = H[2][2];
  const double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const double det = a * A + bb * B + c * C;
  if (std::fabs(det) < 1e-30) {
    x[0] = x[1] = x[2] = 0;
    return;
  }
  const double D = -(bb * i - c * h), E = a * i - c * g, F = -(a * h - bb * g);
  const double G = bb * f - c * e, Hh = -(a * f - c * d), I = a * e - bb * d;
  x[0] = float((A * b[0] + D * b[1] + G * b[2]) / det);
  x[1] = float((B * b[0] + E * b[1] + Hh * b[2]) / det);
  x[2] = float((C * b[0] + F * b[1] + I * b[2]) / det);
}

// The DoG samples a refinement step reads around (layer, r, c): d[l][i][j] is
// layer layer - 1 + l at row r - 1 + i, column c - 1 + j; of the layers above
// and below only the centre and its four neighbours (the corners are unused).
void DogCube(const ScaleSpace& s, int layer, int r, int c, float d[3][3][3]) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) d[1][i][j] = s.Dog(layer, r - 1 + i, c - 1 + j);
  }
  for (int l = 0; l < 3; l += 2) {
    d[l][1][1] = s.Dog(layer - 1 + l, r, c);
    d[l][1][0] = s.Dog(layer - 1 + l, r, c - 1);
    d[l][1][2] = s.Dog(layer - 1 + l, r, c + 1);
    d[l][0][1] = s.Dog(layer - 1 + l, r - 1, c);
    d[l][2][1] = s.Dog(layer - 1 + l, r + 1, c);
  }
}

// Sub-pixel, sub-scale refinement of a DoG extremum (Brown & Lowe), then the
// contrast and edge tests. Fills `out` and returns true when the point stays.
bool Refine(const ScaleSpace& s, int octave, const Octave& geo, int layer, int r, int c,
            double contrast_threshold, const VlocSiftParams& p, Candidate* out) {
  const float seed = std::fabs(s.Dog(layer, r, c));
  const float ds = kImgScale * 0.5f, s2 = kImgScale, cs = kImgScale * 0.25f;
  const int rows = s.rows(), cols = s.cols();
  float xi = 0, xr = 0, xc = 0, dD[3] = {0, 0, 0};
  float d[3][3][3] = {};  // the samples around the current (layer, r, c)
  float dxx = 0, dyy = 0, dxy = 0;  // the spatial Hessian there, for the edge test
  int step = 0;
  for (; step < kMaxRefineSteps; ++step) {
    DogCube(s, layer, r, c, d);
    const float(&m)[3][3] = d[1];
    const float(&pv)[3][3] = d[0];
    const float(&nx)[3][3] = d[2];
    dD[0] = (m[1][2] - m[1][0]) * ds;
    dD[1] = (m[2][1] - m[0][1]) * ds;
    dD[2] = (nx[1][1] - pv[1][1]) * ds;
    const float v2 = m[1][1] * 2;
    dxx = (m[1][2] + m[1][0] - v2) * s2;
    dyy = (m[2][1] + m[0][1] - v2) * s2;
    const float dss = (nx[1][1] + pv[1][1] - v2) * s2;
    dxy = (m[2][2] - m[2][0] - m[0][2] + m[0][0]) * cs;
    const float dxs = (nx[1][2] - nx[1][0] - pv[1][2] + pv[1][0]) * cs;
    const float dys = (nx[2][1] - nx[0][1] - pv[2][1] + pv[0][1]) * cs;
    const float H[3][3] = {{dxx, dxy, dxs}, {dxy, dyy, dys}, {dxs, dys, dss}};
    float X[3];
    Solve3(H, dD, X);
    xc = -X[0], xr = -X[1], xi = -X[2];
    if (std::fabs(xi) < 0.5f && std::fabs(xr) < 0.5f && std::fabs(xc) < 0.5f) break;
    if (!(std::fabs(xi) < 1e6f && std::fabs(xr) < 1e6f && std::fabs(xc) < 1e6f)) return false;
    c += int(std::lround(xc));
    r += int(std::lround(xr));
    layer += int(std::lround(xi));
    if (layer < 1 || layer > kLayers || c < kBorder || c >= cols - kBorder || r < kBorder ||
        r >= rows - kBorder) {
      return false;
    }
  }
  if (step >= kMaxRefineSteps) return false;

  // d, dD and the Hessian are still those of the sample it converged on.
  const float t = dD[0] * xc + dD[1] * xr + dD[2] * xi;
  const float contrast = d[1][1][1] * kImgScale + t * 0.5f;
  if (std::fabs(contrast) * kLayers < float(contrast_threshold)) return false;

  // Lowe's edge test on the 2x2 Hessian: tr^2 / det < (r + 1)^2 / r.
  const float tr = dxx + dyy, det = dxx * dyy - dxy * dxy;
  const float e = float(p.edge_threshold);
  if (det <= 0 || tr * tr * e >= (e + 1) * (e + 1) * det) return false;

  const float unit = geo.unit;
  out->x = (float(c) + xc);
  out->y = (float(r) + xr);
  out->octave = octave;
  out->layer = layer;
  out->r = r;
  out->c = c;
  out->sub_layer = xi;
  out->size = geo.sigma * std::pow(2.f, (float(layer) + xi) / kLayers) * unit * 2.f;
  out->response = std::fabs(contrast);
  out->seed = seed;
  return true;
}

// Lowe's pre-threshold on a DoG sample, half the final one, on [0, 255]
// intensities.
float PreThreshold(double contrast_threshold) {
  return float(std::floor(0.5 * contrast_threshold / kLayers * 255.0));
}

inline float Max(float a, float b) { return a > b ? a : b; }
inline float Min(float a, float b) { return a < b ? a : b; }

// vmax[c] / vmin[c]: the extremes of column c over the three rows (r - 1, r,
// r + 1) of the three DoG layers in L[layer][row], for c in [c0, c1).
void ColumnExtremes(const float* const (&L)[3][3], int c0, int c1, float* __restrict vmax,
                    float* __restrict vmin) {
  const float* __restrict a0 = L[0][0];
  const float* __restrict a1 = L[0][1];
  const float* __restrict a2 = L[0][2];
  const float* __restrict b0 = L[1][0];
  const float* __restrict b1 = L[1][1];
  const float* __restrict b2 = L[1][2];
  const float* __restrict d0 = L[2][0];
  const float* __restrict d1 = L[2][1];
  const float* __restrict d2 = L[2][2];
  for (int c = c0; c < c1; ++c) {
    vmax[c] = Max(Max(Max(Max(a0[c], a1[c]), Max(a2[c], b0[c])), Max(Max(b1[c], b2[c]), Max(d0[c], d1[c]))), d2[c]);
    vmin[c] = Min(Min(Min(Min(a0[c], a1[c]), Min(a2[c], b0[c])), Min(Min(b1[c], b2[c]), Min(d0[c], d1[c]))), d2[c]);
  }
}

// Row r of DoG layer i: g[i + 1] - g[i].
void DogRow(const ScaleSpace& s, int i, int r, float* __restrict out) {
  const float* __restrict hi = s.g[i + 1].ptr<float>(r);
  const float* __restrict lo = s.g[i].ptr<float>(r);
  const int cols = s.cols();
  for (int c = 0; c < cols; ++c) out[c] = hi[c] - lo[c];
}

// Scans DoG layers 1..kLayers of an octave for samples above the pre-threshold
// that are the maximum (or minimum) of their 3x3x3 neighbourhood, refines them
// and appends the survivors. One sweep down the rows holds three rows of each
// DoG layer (each row computed once), and the neighbourhood extremes are
// computed a row at a time with branch-free loops the compiler vectorises.
void FindExtrema(const ScaleSpace& s, int octave, const Octave& geo, double contrast_threshold,
                 const VlocSiftParams& p, std::vector<float>* scratch, std::vector<Candidate>* out) {
  const float pre_threshold = PreThreshold(contrast_threshold);
  const int rows = s.rows(), cols = s.cols();
  if (rows <= 2 * kBorder || cols <= 2 * kBorder) return;
  scratch->resize(size_t(cols) * (4 + 3 * kDogPerOctave));
  float* vmax = scratch->data();
  float* vmin = vmax + cols;
  int32_t* flag = reinterpret_cast<int32_t*>(vmin + cols);  // 2 * cols floats of room
  float* ring = vmax + 4 * cols;  // DoG layer i, row y: ring + (i * 3 + y % 3) * cols
  auto dog_row = [&](int i, int y) { return ring + size_t(i * 3 + y % 3) * size_t(cols); };
  for (int i = 0; i < kDogPerOctave; ++i) {
    DogRow(s, i, kBorder - 1, dog_row(i, kBorder - 1));
    DogRow(s, i, kBorder, dog_row(i, kBorder));
  }
  const int c0 = kBorder - 1, c1 = cols - kBorder + 1;  // vmax/vmin span, one wider each side
  for (int r = kBorder; r < rows - kBorder; ++r) {
    for (int i = 0; i < kDogPerOctave; ++i) DogRow(s, i, r + 1, dog_row(i, r + 1));
    for (int layer = 1; layer <= kLayers; ++layer) {
      // Column extremes over the 3 layers x 3 rows, then over 3 columns: plain
      // loops on restrict pointers, which the compiler vectorises.
      const float* const L[3][3] = {
          {dog_row(layer - 1, r - 1), dog_row(layer - 1, r), dog_row(layer - 1, r + 1)},
          {dog_row(layer, r - 1), dog_row(layer, r), dog_row(layer, r + 1)},
          {dog_row(layer + 1, r - 1), dog_row(layer + 1, r), dog_row(layer + 1, r + 1)}};
      ColumnExtremes(L, c0, c1, vmax, vmin);
      const float* __restrict v = L[1][1];
      int32_t any = 0;
      for (int c = kBorder; c < cols - kBorder; ++c) {
        const float hi = Max(Max(vmax[c - 1], vmax[c]), vmax[c + 1]);
        const float lo = Min(Min(vmin[c - 1], vmin[c]), vmin[c + 1]);
        const float x = v[c];
        const int32_t is = (int32_t(x > pre_threshold) & int32_t(x >= hi)) |
                           (int32_t(x < -pre_threshold) & int32_t(x <= lo));
        flag[c] = is;
        any |= is;
      }
      if (!any) continue;
      for (int c = kBorder; c < cols - kBorder; ++c) {
        if (!flag[c]) continue;
        Candidate cand;
        if (Refine(s, octave, geo, layer, r, c, contrast_threshold, p, &cand)) out->push_back(cand);
      }
    }
  }
}

// Gradient magnitude and angle (degrees in [0, 360), y up as in OpenCV) of a
// Gaussian layer, computed once for every keypoint that reads it. The outermost
// rows and columns get magnitude 0, so windows that reach them add nothing.
void ComputeGradients(const cv::Mat& img, cv::Mat* mag, cv::Mat* ang, std::vector<float>* tmp) {
  const int rows = img.rows, cols = img.cols;
  mag->create(rows, cols, CV_32F);
  ang->create(rows, cols, CV_32F);
  mag->row(0).setTo(0);
  ang->row(0).setTo(0);
  if (rows > 1) {
    mag->row(rows - 1).setTo(0);
    ang->row(rows - 1).setTo(0);
  }
  if (cols < 3) {
    mag->setTo(0);
    ang->setTo(0);
    return;
  }
  tmp->resize(size_t(cols) * 2);
  float* __restrict dx = tmp->data();
  float* __restrict dy = dx + cols;
  for (int r = 1; r < rows - 1; ++r) {
    const float* __restrict row = img.ptr<float>(r);
    const float* __restrict up = img.ptr<float>(r - 1);
    const float* __restrict dn = img.ptr<float>(r + 1);
    dx[0] = dy[0] = dx[cols - 1] = dy[cols - 1] = 0;
    for (int c = 1; c < cols - 1; ++c) {
      dx[c] = row[c + 1] - row[c - 1];
      dy[c] = up[c] - dn[c];
    }
    cv::hal::magnitude32f(dx, dy, mag->ptr<float>(r), cols);
    cv::hal::fastAtan32f(dy, dx, ang->ptr<float>(r), cols, true);
  }
}

// exp(-k^2 / (2 sigma^2)) for k in [0, radius]: Gaussian window weights are
// separable, w(i, j) = g[|i|] * g[|j|], and rotation-invariant.
void GaussianTaps(int radius, float sigma, float* g) {
  const double s = -1.0 / (2.0 * double(sigma) * double(sigma));
  for (int k = 0; k <= radius; ++k) g[k] = float(std::exp(double(k) * k * s));
}

// The dominant orientations at a candidate (degrees, OpenCV's convention:
// 360 - the gradient angle in image coordinates with y down).
int Orientations(const cv::Mat& mag, const cv::Mat& ang, float unit, const Candidate& k,
                 std::vector<float>* buf, float* angles) {
  const float scl = k.size * 0.5f / unit;
  const int radius = int(std::lround(kOriRadius * scl));
  buf->resize(size_t(radius) + 1);
  float* g = buf->data();
  GaussianTaps(radius, kOriSigma * scl, g);
  float raw[kOriBins + 4] = {0};
  float* hist = raw + 2;
  const int j0 = std::max(-radius, 1 - k.c), j1 = std::min(radius, mag.cols - 2 - k.c);
  for (int i = -radius; i <= radius; ++i) {
    const int y = k.r + i;
    if (y <= 0 || y >= mag.rows - 1) continue;
    const float* M = mag.ptr<float>(y) + k.c;
    const float* A = ang.ptr<float>(y) + k.c;
    const float gi = g[std::abs(i)];
    for (int j = j0; j <= j1; ++j) {
      int bin = int(A[j] * (kOriBins / 360.f) + 0.5f);
      bin = bin >= kOriBins ? bin - kOriBins : bin;
      hist[bin] += gi * g[std::abs(j)] * M[j];
    }
  }
  hist[-1] = hist[kOriBins - 1];
  hist[-2] = hist[kOriBins - 2];
  hist[kOriBins] = hist[0];
  hist[kOriBins + 1] = hist[1];
  float smooth[kOriBins];
  float top = 0;
  for (int i = 0; i < kOriBins; ++i) {
    smooth[i] = (hist[i - 2] + hist[i + 2]) * (1.f / 16.f) + (hist[i - 1] + hist[i + 1]) * (4.f / 16.f) +
                hist[i] * (6.f / 16.f);
    top = std::max(top, smooth[i]);
  }
  const float thr = top * kOriPeakRatio;
  int count = 0;
  for (int j = 0; j < kOriBins; ++j) {
    const int l = j > 0 ? j - 1 : kOriBins - 1, rr = j < kOriBins - 1 ? j + 1 : 0;
    if (smooth[j] > smooth[l] && smooth[j] > smooth[rr] && smooth[j] >= thr) {
      float bin = float(j) + 0.5f * (smooth[l] - smooth[rr]) / (smooth[l] - 2 * smooth[j] + smooth[rr]);
      bin = bin < 0 ? kOriBins + bin : bin >= kOriBins ? bin - kOriBins : bin;
      float angle = 360.f - (360.f / kOriBins) * bin;
      if (std::fabs(angle - 360.f) < FLT_EPSILON) angle = 0.f;
      angles[count++] = angle;
    }
  }
  return count;
}

// Narrows [*lo, *hi] to the integers j with |j * u + b| < d/2 + 1 (the span
// that maps into the descriptor grid), plus one of margin on each side.
void ClipToBand(float u, float b, int* lo, int* hi) {
  const float half = kDescWidth * 0.5f + 1.f;
  if (std::fabs(u) < 1e-12f) {
    if (!(std::fabs(b) < half)) *hi = *lo - 1;
    return;
  }
  float a = (-half - b) / u, c = (half - b) / u;
  if (a > c) std::swap(a, c);
  // Bounded to just beyond [*lo, *hi] before the int conversion (a tiny u
  // gives values beyond int's range, undefined behaviour to convert); the
  // result is the same, and NaN narrows to nothing.
  if (!(a == a) || !(c == c)) {
    *hi = *lo - 1;
    return;
  }
  a = std::min(std::max(a, float(*lo) - 2.f), float(*hi) + 2.f);
  c = std::min(std::max(c, float(*lo) - 2.f), float(*hi) + 2.f);
  *lo = std::max(*lo, int(std::floor(a)) - 1);
  *hi = std::min(*hi, int(std::ceil(c)) + 1);
}

// Lowe's 4x4x8 descriptor of a keypoint, from its Gaussian layer's gradients.
void Describe(const cv::Mat& mag, const cv::Mat& ang, float octave_unit, const cv::KeyPoint& kpt,
              std::vector<float>* buf, float* dst) {
  const float unit = 1.f / octave_unit;
  const int ix = int(std::lround(kpt.pt.x * unit)), iy = int(std::lround(kpt.pt.y * unit));
  const float scl = kpt.size * unit * 0.5f;
  float ori = 360.f - kpt.angle;
  if (std::fabs(ori - 360.f) < FLT_EPSILON) ori = 0.f;
  const float rad = ori * float(CV_PI / 180.0);
  const float bins_per_deg = kDescBins / 360.f;
  const float hist_width = kDescCellScale * scl;
  int radius = int(std::lround(hist_width * 1.4142135623730951f * (kDescWidth + 1) * 0.5f));
  radius = std::min(radius, int(std::sqrt(double(mag.cols) * mag.cols + double(mag.rows) * mag.rows)));
  const float cos_t = std::cos(rad) / hist_width, sin_t = std::sin(rad) / hist_width;
  // The weight exp(-(c_rot^2 + r_rot^2) / (2 (d/2)^2)) with c_rot^2 + r_rot^2 =
  // (i^2 + j^2) / hist_width^2: separable taps of sigma = hist_width * d / 2,
  // stored for j in [-radius, radius].
  const int span = 2 * radius + 1;
  buf->resize(size_t(span) * 8);
  float* g = buf->data();  // g[radius + j]
  GaussianTaps(radius, hist_width * kDescWidth * 0.5f, g + radius);
  for (int k = 1; k <= radius; ++k) g[radius - k] = g[radius + k];
  // One row at a time: first the bins and weights of every column (loops the
  // compiler vectorises), then the scatter into the histogram.
  float* __restrict RB = g + span;
  float* __restrict CB = RB + span;
  float* __restrict OB = CB + span;
  float* __restrict MW = OB + span;
  int32_t* __restrict IR = reinterpret_cast<int32_t*>(MW + span);
  int32_t* __restrict IC = IR + span;
  int32_t* __restrict IO = IC + span;

  // Two histograms, for even and odd columns: neighbouring pixels fall in the
  // same bins, and one histogram would chain every add through memory.
  constexpr int kH = (kDescWidth + 2) * (kDescWidth + 2) * (kDescBins + 2);
  float hists[2][kH] = {{0}};
  const int j0 = std::max(-radius, 1 - ix), j1 = std::min(radius, mag.cols - 2 - ix);
  for (int i = -radius; i <= radius; ++i) {
    const int r = iy + i;
    if (r <= 0 || r >= mag.rows - 1) continue;
    // Only the columns whose rotated coordinates can fall in the 4x4 grid
    // (one column of margin on each side; the test below is exact).
    int lo = j0, hi = j1;
    ClipToBand(sin_t, float(i) * cos_t, &lo, &hi);
    ClipToBand(cos_t, -float(i) * sin_t, &lo, &hi);
    if (lo > hi) continue;
    const float* __restrict M = mag.ptr<float>(r) + ix + lo;
    const float* __restrict A = ang.ptr<float>(r) + ix + lo;
    const float* __restrict G = g + radius + lo;
    const float gi = g[radius + i];
    const int n = hi - lo + 1;
    const float fi = float(i);
    // c_rot + d/2 - 1/2 = j cos - i sin + 3/2, r_rot + ... = j sin + i cos + 3/2.
    const float c_base = -fi * sin_t + (kDescWidth / 2 - 0.5f);
    const float r_base = fi * cos_t + (kDescWidth / 2 - 0.5f);
    int k = 0;
#if CV_SIMD128
    {
      using namespace cv;
      const v_float32x4 vcos = v_setall_f32(cos_t), vsin = v_setall_f32(sin_t);
      const v_float32x4 vcb = v_setall_f32(c_base), vrb = v_setall_f32(r_base);
      const v_float32x4 vlo = v_setall_f32(-1.f), vhi = v_setall_f32(float(kDescWidth));
      const v_float32x4 vori = v_setall_f32(ori), vbpd = v_setall_f32(bins_per_deg), vgi = v_setall_f32(gi);
      const v_float32x4 four = v_setall_f32(4.f);
      const v_int32x4 vnb = v_setall_s32(kDescBins), vzero = v_setzero_s32();
      const float j0f = float(lo);
      v_float32x4 fj(j0f, j0f + 1, j0f + 2, j0f + 3);
      for (; k + 4 <= n; k += 4, fj += four) {
        const v_float32x4 cbin = v_fma(fj, vcos, vcb), rbin = v_fma(fj, vsin, vrb);
        const v_float32x4 in = (rbin > vlo) & (rbin < vhi) & (cbin > vlo) & (cbin < vhi);
        const v_float32x4 obin = (v_load(A + k) - vori) * vbpd;
        const v_int32x4 r0 = v_floor(rbin), c0 = v_floor(cbin), o0 = v_floor(obin);
        v_store(RB + k, rbin - v_cvt_f32(r0));
        v_store(CB + k, cbin - v_cvt_f32(c0));
        v_store(OB + k, obin - v_cvt_f32(o0));
        v_store(MW + k, (v_load(M + k) * vgi * v_load(G + k)) & in);
        const v_int32x4 in_i = v_reinterpret_as_s32(in);
        v_store(IR + k, r0 & in_i);
        v_store(IC + k, c0 & in_i);
        v_store(IO + k, o0 + (vnb & (o0 < vzero)));
      }
    }
#endif
    for (; k < n; ++k) {
      const float fj = float(lo + k);
      const float cbin = fj * cos_t + c_base, rbin = fj * sin_t + r_base;
      const bool in = rbin > -1 && rbin < kDescWidth && cbin > -1 && cbin < kDescWidth;
      const float obin = (A[k] - ori) * bins_per_deg;
      const int32_t r0 = int32_t(std::floor(rbin)), c0 = int32_t(std::floor(cbin));
      const int32_t o0 = int32_t(std::floor(obin));
      RB[k] = rbin - float(r0);
      CB[k] = cbin - float(c0);
      OB[k] = obin - float(o0);
      MW[k] = in ? M[k] * gi * G[k] : 0.f;
      IR[k] = in ? r0 : 0;
      IC[k] = in ? c0 : 0;
      IO[k] = o0 < 0 ? o0 + kDescBins : o0;
    }
    for (int k = 0; k < n; ++k) {
      const float m = MW[k];
      if (m == 0.f) continue;
      const float rbin = RB[k], cbin = CB[k], obin = OB[k];
      const float v_r1 = m * rbin, v_r0 = m - v_r1;
      const float v_rc11 = v_r1 * cbin, v_rc10 = v_r1 - v_rc11;
      const float v_rc01 = v_r0 * cbin, v_rc00 = v_r0 - v_rc01;
      const float v111 = v_rc11 * obin, v110 = v_rc11 - v111;
      const float v101 = v_rc10 * obin, v100 = v_rc10 - v101;
      const float v011 = v_rc01 * obin, v010 = v_rc01 - v011;
      const float v001 = v_rc00 * obin, v000 = v_rc00 - v001;
      float* h = hists[k & 1] + ((IR[k] + 1) * (kDescWidth + 2) + IC[k] + 1) * (kDescBins + 2) + IO[k];
      h[0] += v000;
      h[1] += v001;
      h[kDescBins + 2] += v010;
      h[kDescBins + 3] += v011;
      h[(kDescWidth + 2) * (kDescBins + 2)] += v100;
      h[(kDescWidth + 2) * (kDescBins + 2) + 1] += v101;
      h[(kDescWidth + 3) * (kDescBins + 2)] += v110;
      h[(kDescWidth + 3) * (kDescBins + 2) + 1] += v111;
    }
  }
  float* hist = hists[0];
  for (int k = 0; k < kH; ++k) hist[k] += hists[1][k];
  // Fold the circular orientation bins and keep the inner 4 x 4 cells.
  for (int i = 0; i < kDescWidth; ++i) {
    for (int j = 0; j < kDescWidth; ++j) {
      const int idx = ((i + 1) * (kDescWidth + 2) + (j + 1)) * (kDescBins + 2);
      hist[idx] += hist[idx + kDescBins];
      hist[idx + 1] += hist[idx + kDescBins + 1];
      for (int k = 0; k < kDescBins; ++k) dst[(i * kDescWidth + j) * kDescBins + k] = hist[idx + k];
    }
  }
  float nrm2 = 0;
  for (int k = 0; k < kDescDim; ++k) nrm2 += dst[k] * dst[k];
  const float clip = std::sqrt(nrm2) * kDescClip;
  nrm2 = 0;
  for (int k = 0; k < kDescDim; ++k) {
    dst[k] = std::min(dst[k], clip);
    nrm2 += dst[k] * dst[k];
  }
  const float s = kDescScale / std::max(std::sqrt(nrm2), FLT_EPSILON);
  for (int k = 0; k < kDescDim; ++k) dst[k] = float(cv::saturate_cast<uchar>(dst[k] * s));
}

// Runs fn(begin, end) over [0, n) on `threads` threads (the caller's included).
template <typename Fn>
void ForRange(size_t n, uint32_t threads, Fn fn) {
  const size_t t = std::min<size_t>(std::max<uint32_t>(threads, 1), std::max<size_t>(n / 64, 1));
  if (t <= 1) {
    fn(size_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  const size_t chunk = (n + t - 1) / t;
  for (size_t i = 1; i < t; ++i) {
    const size_t b = i * chunk, e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(size_t(0), std::min(n, chunk));
  for (std::thread& th : pool) th.join();
}

}  // namespace

struct SiftScratch {
  std::vector<Octave> pyr;
  // The Gaussian layers of the octave being built and scanned, at octave 0's
  // size; every octave's layers are views on their front, so a stream of
  // same-sized frames never reallocates.
  cv::Mat gauss_store[kGaussPerOctave];
  std::vector<Candidate> cands;
  std::vector<float> scan, buf;
  std::vector<uint32_t> order;
  double scan_threshold = 0;   // candidates are kept down to it
  bool pyramid_valid = false;  // pyr and cands hold the last call's image
};

namespace {
void Select(const VlocSiftParams& p, SiftScratch* scratch, std::vector<cv::KeyPoint>* keypoints,
            cv::Mat* descriptors);
}  // namespace

void SiftScratchDeleter::operator()(SiftScratch* s) const { delete s; }

SiftScratchPtr MakeSiftScratch() { return SiftScratchPtr(new SiftScratch); }

void VlocSift(const cv::Mat& working, const VlocSiftParams& p, SiftScratch* scratch,
              std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors) {
  CV_Assert(working.type() == CV_8UC1);
  SiftScratchPtr own;
  if (scratch == nullptr) {
    own = MakeSiftScratch();
    scratch = own.get();
  }
  SiftScratch& S = *scratch;
  S.pyramid_valid = false;
  keypoints->clear();
  *descriptors = cv::Mat(0, kDescDim, CV_32F);
  const int min_side = std::min(working.cols, working.rows);
  // Octaves down to about 8 px on the shorter side, as OpenCV counts them.
  const int coarse_octaves = min_side > 0 ? int(std::lround(std::log2(double(min_side)) - 2)) : 0;
  if (coarse_octaves < 1) return;
  const int fine = p.fine_octave ? 1 : 0;
  const int num_octaves = coarse_octaves + fine;

  double inc[kGaussPerOctave], inc_fine[kGaussPerOctave];
  LayerSigmas(p.sigma, inc);
  LayerSigmas(p.sigma * 0.5, inc_fine);
  std::vector<Octave>& pyr = S.pyr;
  pyr.resize(size_t(num_octaves));
  for (cv::Mat& m : S.gauss_store) GrowingView(&m, working.rows, working.cols);
  auto view = [](const cv::Mat& store, int rows, int cols) { return cv::Mat(rows, cols, CV_32F, store.data); };
  // Candidates are kept down to the scan threshold; Select takes those that
  // pass p.contrast_threshold, and VlocSiftReselect others without a rescan.
  const double scan_threshold = p.scan_contrast_threshold > 0
                                    ? std::min(p.scan_contrast_threshold, p.contrast_threshold)
                                    : p.contrast_threshold;
  S.scan_threshold = scan_threshold;
  std::vector<Candidate>& cands = S.cands;
  cands.clear();
  ScaleSpace space;
  cv::Mat* g = space.g;
  int rows = working.rows, cols = working.cols;
  for (int o = 0; o < num_octaves; ++o) {
    Octave& oc = pyr[size_t(o)];
    const bool fine_here = fine && o == 0;
    const double octave_sigma = fine_here ? p.sigma * 0.5 : p.sigma;
    oc.sigma = float(octave_sigma);
    oc.unit = float(o <= fine ? 1 : 1 << (o - fine));
    if (o == 0) {
      // The working image, taken from its assumed blur to the octave's sigma.
      g[0] = view(S.gauss_store[0], rows, cols);
      cv::Mat f = view(S.gauss_store[1], rows, cols);
      working.convertTo(f, CV_32F);
      const double s = octave_sigma;  // in double: the float would change the blur's last bits
      const double s0 = std::sqrt(std::max(s * s - double(kInitSigma * kInitSigma), 0.01));
      cv::GaussianBlur(f, g[0], cv::Size(), s0, s0, cv::BORDER_REFLECT_101);
    } else if (fine && o == 1) {
      // After the fine octave, at the same size: its layers kLayers..5 are
      // this octave's 0..2 (blur sigma * k^i both), so only 3..5 are blurred.
      std::rotate(S.gauss_store, S.gauss_store + kLayers, S.gauss_store + kGaussPerOctave);
      g[0] = view(S.gauss_store[0], rows, cols);
    } else {
      // Every second pixel of the previous octave's layer kLayers (sigma 2x).
      if (cols < 4 || rows < 4) {
        pyr.resize(size_t(o));
        break;
      }
      const cv::Mat prev = view(S.gauss_store[kLayers], rows, cols);
      rows /= 2;
      cols /= 2;
      g[0] = view(S.gauss_store[0], rows, cols);  // the previous layer 0 is no longer needed
      cv::resize(prev, g[0], cv::Size(cols, rows), 0, 0, cv::INTER_NEAREST);
    }
    for (int i = 1; i < kGaussPerOctave; ++i) g[i] = view(S.gauss_store[i], rows, cols);
    const int first = fine && o == 1 ? kGaussPerOctave - kLayers : 1;
    BuildOctave(fine_here ? inc_fine : inc, first, &space, &oc, &S.buf);
    FindExtrema(space, o, oc, scan_threshold, p, &S.scan, &cands);
  }

  // Strongest first; ties by position so the order never depends on the scan.
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.octave != b.octave) return a.octave < b.octave;
    if (a.layer != b.layer) return a.layer < b.layer;
    if (a.r != b.r) return a.r < b.r;
    return a.c < b.c;
  });
  S.pyramid_valid = true;
  Select(p, &S, keypoints, descriptors);
}

bool VlocSiftReselect(const VlocSiftParams& p, SiftScratch* scratch, std::vector<cv::KeyPoint>* keypoints,
                      cv::Mat* descriptors) {
  if (scratch == nullptr || !scratch->pyramid_valid || p.contrast_threshold < scratch->scan_threshold) {
    return false;
  }
  Select(p, scratch, keypoints, descriptors);
  return true;
}

namespace {

// The keypoints at p.contrast_threshold from the scan's candidates (sorted,
// strongest first): the same set a scan at that threshold finds, since a
// candidate's refinement does not depend on the threshold, only its two tests.
void Select(const VlocSiftParams& p, SiftScratch* scratch, std::vector<cv::KeyPoint>* keypoints,
            cv::Mat* descriptors) {
  SiftScratch& S = *scratch;
  const std::vector<Octave>& pyr = S.pyr;
  const float pre = PreThreshold(p.contrast_threshold);
  keypoints->clear();
  // Orientations of the strongest candidates only: each gives one or more
  // keypoints of its response, so the first that reach max_features are the
  // max_features strongest keypoints.
  const size_t cap = p.max_features > 0 ? p.max_features : SIZE_MAX;
  keypoints->reserve(std::min(cap, S.cands.size() * 2));
  {
    float angles[kOriBins];
    for (const Candidate& k : S.cands) {
      if (keypoints->size() >= cap) break;
      if (!(k.seed > pre) || k.response * kLayers < float(p.contrast_threshold)) continue;
      const Octave& oc = pyr[size_t(k.octave)];
      const int n = Orientations(oc.mag[k.layer], oc.ang[k.layer], oc.unit, k, &S.buf, angles);
      const float unit = oc.unit;
      const int sub = int(std::lround((k.sub_layer + 0.5f) * 255.f));
      for (int i = 0; i < n && keypoints->size() < cap; ++i) {
        cv::KeyPoint kp(k.x * unit, k.y * unit, k.size, angles[i], k.response,
                        k.octave + (k.layer << 8) + (sub << 16));
        keypoints->push_back(kp);
      }
    }
  }
  descriptors->create(int(keypoints->size()), kDescDim, CV_32F);
  // Described in scan order (layer, then row), so that neighbouring windows
  // share the rows in cache; the output keeps the strength order.
  std::vector<uint32_t>& order = S.order;
  order.resize(keypoints->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(i);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const cv::KeyPoint &ka = (*keypoints)[a], &kb = (*keypoints)[b];
    if ((ka.octave & 0xffff) != (kb.octave & 0xffff)) return (ka.octave & 0xffff) < (kb.octave & 0xffff);
    if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
    return a < b;
  });
  ForRange(keypoints->size(), p.threads, [&](size_t b, size_t e) {
    std::vector<float> local;
    std::vector<float>* buf = b == 0 ? &S.buf : &local;  // the caller's thread reuses its scratch
    for (size_t oi = b; oi < e; ++oi) {
      const size_t i = order[oi];
      const cv::KeyPoint& kp = (*keypoints)[i];
      const int octave = kp.octave & 255, layer = (kp.octave >> 8) & 255;
      const Octave& oc = pyr[size_t(octave)];
      Describe(oc.mag[layer], oc.ang[layer], oc.unit, kp, buf, descriptors->ptr<float>(int(i)));
    }
  });
}

}  // namespace
}  // namespace vloc
