#include "features/descriptor_codec.h"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace vloc {

void RootSift(float* d, uint32_t dim) {
  double l1 = 0;
  for (uint32_t i = 0; i < dim; ++i) l1 += std::fabs(d[i]);
  if (l1 <= 0) return;
  const float inv = float(1.0 / l1);
  for (uint32_t i = 0; i < dim; ++i) d[i] = std::sqrt(std::fabs(d[i]) * inv);
}

DescriptorCodecData FitDescriptorCodec(const float* sift, size_t num, uint32_t output_dim) {
  return FitDescriptorCodec(num, output_dim, [sift](size_t i, float* out) {
    std::copy(sift + i * kSiftDim, sift + (i + 1) * kSiftDim, out);
  });
}

DescriptorCodecData FitDescriptorCodec(size_t num, uint32_t output_dim,
                                       const std::function<void(size_t, float*)>& fetch) {
  const uint32_t in = kSiftDim;
  DescriptorCodecData codec;
  codec.input_dim = in;
  codec.output_dim = output_dim;
  // At most ~200k samples, evenly strided: the covariance of SIFT settles long before.
  const size_t stride = std::max<size_t>(1, num / 200000);
  std::vector<float> row(in);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(in);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(in, in);
  size_t n = 0;
  for (size_t i = 0; i < num; i += stride, ++n) {
    fetch(i, row.data());
    RootSift(row.data(), in);
    Eigen::VectorXd v = Eigen::Map<Eigen::VectorXf>(row.data(), in).cast<double>();
    mean += v;
    cov.selfadjointView<Eigen::Lower>().rankUpdate(v);
  }
  if (n == 0) n = 1;
  mean /= double(n);
  cov = cov.selfadjointView<Eigen::Lower>();
  cov = cov / double(n) - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  codec.mean.assign(in, 0.f);
  for (uint32_t j = 0; j < in; ++j) codec.mean[j] = float(mean[j]);
  codec.basis.assign(size_t(output_dim) * in, 0.f);
  for (uint32_t r = 0; r < output_dim && r < in; ++r) {
    // Eigenvalues ascend: take from the end. Fix the sign so the largest entry is positive.
    Eigen::VectorXd e = eig.eigenvectors().col(in - 1 - r);
    Eigen::Index imax;
    e.cwiseAbs().maxCoeff(&imax);
    if (e[imax] < 0) e = -e;
    for (uint32_t j = 0; j < in; ++j) codec.basis[size_t(r) * in + j] = float(e[j]);
  }
  // Scale: 99.9th percentile of |projection| over the samples -> 127.
  codec.scale = 1.0f;
  std::vector<float> mags;
  std::vector<float> proj(output_dim);
  for (size_t i = 0; i < num; i += stride * 4) {
    fetch(i, row.data());
    RootSift(row.data(), in);
    for (uint32_t r = 0; r < output_dim; ++r) {
      double s = 0;
      for (uint32_t j = 0; j < in; ++j) s += codec.basis[size_t(r) * in + j] * (row[j] - codec.mean[j]);
      mags.push_back(float(std::fabs(s)));
    }
  }
  if (!mags.empty()) {
    const size_t k = std::min(mags.size() - 1, size_t(0.999 * double(mags.size())));
    std::nth_element(mags.begin(), mags.begin() + k, mags.end());
    if (mags[k] > 0) codec.scale = 127.0f / mags[k];
  }
  return codec;
}

void EncodeDescriptors(const DescriptorCodecView& codec, const float* sift, size_t num,
                       int8_t* out) {
  const uint32_t in = codec.input_dim, d = codec.output_dim;
  Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> basis(
      codec.basis, d, in);
  Eigen::Map<const Eigen::VectorXf> mean(codec.mean, in);
  Eigen::VectorXf row(in), proj(d);
  for (size_t i = 0; i < num; ++i) {
    for (uint32_t j = 0; j < in; ++j) row[j] = sift[i * in + j];
    RootSift(row.data(), in);
    proj.noalias() = basis * (row - mean);
    for (uint32_t r = 0; r < d; ++r) {
      const float q = std::round(proj[r] * codec.scale);
      // NaN (a codec with a NaN, which only a damaged map carries) becomes 0:
      // clamp passes NaN through, and NaN to int8_t is undefined behaviour.
      out[i * d + r] = q == q ? static_cast<int8_t>(std::clamp(q, -127.0f, 127.0f)) : int8_t(0);
    }
  }
}

}  // namespace vloc
