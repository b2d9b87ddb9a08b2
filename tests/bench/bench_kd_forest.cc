// Benchmark of the vloc kd-forest against OpenCV's FLANN kd-trees on real descriptors.
//
// Descriptors are OpenCV SIFT (2000 per image, images scaled to 1024 px at most),
// converted to the map's int8 codes (RootSIFT + PCA to --dim, descriptor_codec.h). Every
// --query-every'th image is a query image, the others the database. For each method and
// check budget it prints recall@1 (the share of query descriptors whose returned nearest
// neighbour is at the exact nearest distance, from LinearSearch) and the time per query
// descriptor (k = --k neighbours), the median over --repeats runs over all queries.
// Single-threaded throughout.
//
//   bench_kd_forest --images DIR [--max-images 50] [--dim 32] [--trees 1,4,8]
//                   [--leaf-size 8] [--checks 16,32,64,128,256,512] [--k 2]
//                   [--max-queries 5000] [--query-every 5] [--repeats 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "features/descriptor_codec.h"
#include "index/kd_forest.h"
#include "mapping/kd_forest_builder.h"
#include "mapping/photo.h"
#include "tool_main.h"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string images;
  int max_images = 50;
  uint32_t dim = 32;
  std::vector<int> trees{1, 4, 8};
  std::vector<int> leaf_sizes{8};
  std::vector<int> checks{16, 32, 64, 128, 256, 512};
  int k = 2;
  int max_queries = 5000;
  int query_every = 5;
  int repeats = 5;
};


double NowUs() {
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<fs::path> FindImages(const std::string& dir, int max_images) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".jpg" || ext == ".jpeg" || ext == ".png") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  if (max_images > 0 && out.size() > size_t(max_images)) out.resize(size_t(max_images));
  return out;
}

// SIFT descriptors (rows of 128 floats) of one image scaled to 1024 px at most.
cv::Mat ExtractSift(const fs::path& path, cv::SIFT& sift) {
  cv::Mat img = vloc::ReadImagePixels(path.string(), /*gray=*/true);
  if (img.empty()) return {};
  const int side = std::max(img.cols, img.rows);
  if (side > 1024) {
    const double s = 1024.0 / side;
    cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  sift.detectAndCompute(img, cv::noArray(), kps, desc);
  return desc;
}

struct Row {
  std::string method;
  int trees, leaf, checks;
  double recall, us;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("vloc's kd-forest, searched in place, against OpenCV's FLANN randomised kd-trees "
               "on the same descriptors: recall of the exact k-NN and microseconds per query.",
               "bench_kd_forest");
  vloc::tools::ConfigureApp(&app);
  Args args;
  app.add_option("--images", args.images, "Folder of images (searched recursively)")->required();
  app.add_option("--max-images", args.max_images)->check(CLI::Range(1, 1000000));
  app.add_option("--dim", args.dim, "Descriptor dimension (PCA of RootSIFT)")
      ->check(CLI::Range(1u, uint32_t(vloc::kSiftDim)));
  app.add_option("--trees", args.trees)->delimiter(',')->check(CLI::Range(1, 64));
  app.add_option("--leaf-size", args.leaf_sizes)->delimiter(',')->check(CLI::Range(1, 65535));
  app.add_option("--checks", args.checks)->delimiter(',')->check(CLI::Range(1, 1 << 24));
  app.add_option("--k", args.k)->check(CLI::Range(1, 1024));
  app.add_option("--max-queries", args.max_queries)->check(CLI::NonNegativeNumber);
  app.add_option("--query-every", args.query_every, "Every Nth image is a query")->check(CLI::Range(2, 1000));
  app.add_option("--repeats", args.repeats)->check(CLI::Range(1, 1000));
  return vloc::tools::RunMain(&app, argc, argv, [&]() -> int {
  cv::setNumThreads(1);

  // Descriptors.
  const auto files = FindImages(args.images, args.max_images);
  if (files.size() < size_t(args.query_every)) {
    std::fprintf(stderr, "need at least %d images under %s, found %zu\n", args.query_every,
                 args.images.c_str(), files.size());
    return 1;
  }
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(2000);
  cv::Mat db_sift, query_sift;
  const double t_extract = NowUs();
  size_t db_images = 0, query_images = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    const cv::Mat d = ExtractSift(files[i], *sift);
    if (d.empty()) continue;
    const bool is_query = i % size_t(args.query_every) == size_t(args.query_every - 1);
    (is_query ? query_sift : db_sift).push_back(d);
    ++(is_query ? query_images : db_images);
  }
  if (db_sift.empty() || query_sift.empty()) {
    std::fprintf(stderr, "no descriptors extracted\n");
    return 1;
  }
  const vloc::DescriptorCodecData codec =
      vloc::FitDescriptorCodec(db_sift.ptr<float>(), size_t(db_sift.rows), args.dim);
  const uint32_t dim = args.dim;
  std::vector<int8_t> db(size_t(db_sift.rows) * dim);
  vloc::EncodeDescriptors(codec.view(), db_sift.ptr<float>(), size_t(db_sift.rows), db.data());
  // Queries: evenly strided subset of the query images' descriptors.
  const size_t all_q = size_t(query_sift.rows);
  const size_t nq = args.max_queries > 0 ? std::min(all_q, size_t(args.max_queries)) : all_q;
  std::vector<int8_t> queries(nq * dim);
  {
    std::vector<int8_t> all(all_q * dim);
    vloc::EncodeDescriptors(codec.view(), query_sift.ptr<float>(), all_q, all.data());
    for (size_t i = 0; i < nq; ++i) {
      const size_t src = i * all_q / nq;
      std::copy(all.begin() + src * dim, all.begin() + (src + 1) * dim, queries.begin() + i * dim);
    }
  }
  const vloc::DescriptorSet points{db.data(), db.size() / dim, dim};
  std::printf("images: %zu database (%zu descriptors), %zu query (%zu descriptors, %zu used); "
              "D=%u, k=%d; SIFT+codec %.1f s\n",
              db_images, points.num_points, query_images, all_q, nq, dim, args.k,
              (NowUs() - t_extract) * 1e-6);

  // Exact nearest distances.
  std::vector<int32_t> exact(nq);
  std::vector<double> lin_runs;
  {
    std::vector<vloc::Neighbour> r;
    for (int rep = 0; rep < std::min(args.repeats, 3); ++rep) {
      const double t0 = NowUs();
      for (size_t q = 0; q < nq; ++q) {
        vloc::LinearSearch(points, queries.data() + q * dim, uint32_t(args.k), &r);
        exact[q] = r[0].distance2;
      }
      lin_runs.push_back((NowUs() - t0) / double(nq));
    }
  }

  std::vector<Row> rows;
  std::vector<std::string> builds;
  cv::Mat db_f;
  cv::Mat(int(points.num_points), int(dim), CV_8S, db.data()).convertTo(db_f, CV_32F);
  cv::Mat q_f;
  cv::Mat(int(nq), int(dim), CV_8S, queries.data()).convertTo(q_f, CV_32F);
  char buf[256];
  volatile int64_t sink = 0;

  for (const int trees : args.trees) {
    // vloc kd-forest.
    for (const int leaf : args.leaf_sizes) {
      vloc::KdForestBuildOptions bo;
      bo.num_trees = uint32_t(trees);
      bo.leaf_size = uint32_t(leaf);
      std::vector<double> build_ms;
      vloc::KdForestData forest;
      for (int rep = 0; rep < 3; ++rep) {
        const double t0 = NowUs();
        forest = vloc::BuildKdForest(points, bo);
        build_ms.push_back((NowUs() - t0) * 1e-3);
      }
      std::snprintf(buf, sizeof buf, "build vloc kd-forest T=%d leaf=%d: %.1f ms (%zu nodes)",
                    trees, leaf, Median(build_ms), forest.nodes.size());
      builds.push_back(buf);
      vloc::KdSearcher searcher(vloc::ViewOf(forest, points));
      std::vector<vloc::Neighbour> r;
      for (const int checks : args.checks) {
        const vloc::KdSearchOptions so{uint32_t(args.k), uint32_t(checks)};
        size_t hits = 0;
        for (size_t q = 0; q < nq; ++q) {  // recall, and warm-up
          searcher.Search(queries.data() + q * dim, so, &r);
          if (!r.empty() && r[0].distance2 == exact[q]) ++hits;
        }
        std::vector<double> runs;
        for (int rep = 0; rep < args.repeats; ++rep) {
          const double t0 = NowUs();
          int64_t s = 0;
          for (size_t q = 0; q < nq; ++q) {
            searcher.Search(queries.data() + q * dim, so, &r);
            s += r.empty() ? 0 : r[0].index;
          }
          runs.push_back((NowUs() - t0) / double(nq));
          sink = sink + s;
        }
        rows.push_back({"vloc kd-forest", trees, leaf, checks, double(hits) / double(nq),
                        Median(runs)});
      }
    }
    // OpenCV FLANN randomised kd-trees on the same codes as float32, L2.
    {
      std::vector<double> build_ms;
      cv::Ptr<cv::flann::Index> index;
      for (int rep = 0; rep < 3; ++rep) {
        const double t0 = NowUs();
        index = cv::makePtr<cv::flann::Index>(db_f, cv::flann::KDTreeIndexParams(trees),
                                              cvflann::FLANN_DIST_L2);
        build_ms.push_back((NowUs() - t0) * 1e-3);
      }
      std::snprintf(buf, sizeof buf, "build opencv flann KDTreeIndexParams(%d): %.1f ms", trees,
                    Median(build_ms));
      builds.push_back(buf);
      cv::Mat idx, dist;
      for (const int checks : args.checks) {
        const cv::flann::SearchParams sp(checks);
        index->knnSearch(q_f, idx, dist, args.k, sp);  // recall, and warm-up
        size_t hits = 0;
        for (size_t q = 0; q < nq; ++q) {
          if (std::lround(dist.at<float>(int(q), 0)) == exact[q]) ++hits;
        }
        std::vector<double> runs;
        for (int rep = 0; rep < args.repeats; ++rep) {
          const double t0 = NowUs();
          index->knnSearch(q_f, idx, dist, args.k, sp);
          runs.push_back((NowUs() - t0) / double(nq));
          sink = sink + idx.at<int>(0, 0);
        }
        rows.push_back({"opencv flann kdtree", trees, 1, checks, double(hits) / double(nq),
                        Median(runs)});
      }
    }
  }

  std::printf("\n%-22s %5s %5s %10s %9s %12s\n", "method", "trees", "leaf", "max_checks",
              "recall@1", "us/query");
  for (const Row& r : rows) {
    std::printf("%-22s %5d %5d %10d %9.3f %12.2f\n", r.method.c_str(), r.trees, r.leaf,
                r.checks, r.recall, r.us);
  }
  std::printf("%-22s %5s %5s %10s %9.3f %12.2f\n", "vloc linear scan", "-", "-", "all", 1.0,
              Median(lin_runs));
  std::printf("\n");
  for (const auto& b : builds) std::printf("%s\n", b.c_str());
  std::printf("(us/query: median over %d runs of the mean time per query descriptor; "
              "opencv leaf=1 is FLANN's single-point leaves)\n",
              args.repeats);
  return 0;
  });
}
