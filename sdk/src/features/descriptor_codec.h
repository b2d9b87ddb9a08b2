// SIFT descriptors as the map stores them: RootSIFT (Arandjelovic & Zisserman,
// CVPR 2012), reduced by PCA to D dimensions and quantised to int8 with one
// global scale, so squared L2 distances between codes approximate those between
// RootSIFT vectors. D = 32 keeps a 1,000-feature image near 32 KB of descriptors
// (against 128 KB for raw SIFT bytes) and makes kd-trees far more effective than
// in 128 dimensions (PCA-SIFT, Ke & Sukthankar, CVPR 2004).
#ifndef VLOC_FEATURES_DESCRIPTOR_CODEC_H_
#define VLOC_FEATURES_DESCRIPTOR_CODEC_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace vloc {

constexpr uint32_t kSiftDim = 128;

// Non-owning: points into a map file or into a DescriptorCodecData.
struct DescriptorCodecView {
  uint32_t input_dim = kSiftDim;
  uint32_t output_dim = 0;
  float scale = 1;
  const float* mean = nullptr;   // input_dim
  const float* basis = nullptr;  // output_dim x input_dim, row-major
};

struct DescriptorCodecData {
  uint32_t input_dim = kSiftDim;
  uint32_t output_dim = 0;
  float scale = 1;
  std::vector<float> mean;
  std::vector<float> basis;
  DescriptorCodecView view() const {
    return {input_dim, output_dim, scale, mean.data(), basis.data()};
  }
};

// RootSIFT in place: L1-normalise, then element-wise square root (unit L2 norm).
void RootSift(float* descriptor, uint32_t dim);

// Fits the PCA (mean and the top `output_dim` principal directions) on `num`
// raw SIFT descriptors (row-major float, as OpenCV returns them), and a scale
// that maps the 99.9th percentile of |code| to 127. Deterministic.
DescriptorCodecData FitDescriptorCodec(const float* sift, size_t num, uint32_t output_dim);
// The same with the rows fetched one at a time, in ascending order in each of
// two passes: `row(i, out)` writes raw SIFT row i (128 floats) to `out`. The
// map builder samples its keypoints through this without copying them.
DescriptorCodecData FitDescriptorCodec(size_t num, uint32_t output_dim,
                                       const std::function<void(size_t, float*)>& row);

// Encodes `num` raw SIFT descriptors into `out` (num x output_dim int8).
void EncodeDescriptors(const DescriptorCodecView& codec, const float* sift, size_t num,
                       int8_t* out);

}  // namespace vloc

#endif  // VLOC_FEATURES_DESCRIPTOR_CODEC_H_
