// Test fixture helper: a dataset query image as a binary PGM (P5), which the C
// and C++ API tests read without an image codec. Exit 77 when it is absent.
// Usage: make_query_pgm IN.jpg OUT.pgm
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s IN OUT.pgm\n", argv[0]);
    return 2;
  }
  const cv::Mat gray = cv::imread(argv[1], cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  if (gray.empty()) {
    std::printf("SKIP: cannot read %s\n", argv[1]);
    return 77;
  }
  std::ofstream out(argv[2], std::ios::binary);
  out << "P5\n" << gray.cols << " " << gray.rows << "\n255\n";
  for (int y = 0; y < gray.rows; ++y) out.write(gray.ptr<char>(y), gray.cols);
  return out ? 0 : 1;
}
