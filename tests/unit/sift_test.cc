// vloc's SIFT (features/vloc_sift): scale and position of known blobs, Lowe's
// descriptor against OpenCV's on the same keypoints, rotation invariance,
// determinism, the feature cap, threads and tiny inputs.
#include "features/image_convert.h"
#include "features/sift.h"
#include "features/vloc_sift.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

namespace vloc {
namespace {

// Dark Gaussian blobs of radius-like sigma `s` on a light textured ground.
cv::Mat Blobs(int w, int h, const std::vector<cv::Point3f>& blobs) {
  cv::Mat f(h, w, CV_32F, cv::Scalar(200));
  for (const cv::Point3f& b : blobs) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y);
        f.at<float>(y, x) -= 150.f * std::exp(-d2 / (2 * b.z * b.z));
      }
    }
  }
  cv::Mat u;
  f.convertTo(u, CV_8U);
  return u;
}

// A reproducible, textured test image: smoothed noise plus a few shapes.
cv::Mat Texture(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat noise(h / 4, w / 4, CV_8U);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<uint8_t>(y, x) = uint8_t(u(rng));
  }
  cv::Mat img;
  cv::resize(noise, img, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
  for (int i = 0; i < 12; ++i) {
    cv::circle(img, cv::Point(u(rng) * w / 256, u(rng) * h / 256), 4 + u(rng) % 20,
               cv::Scalar(u(rng)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(), 1.0);
  return img;
}

TEST(VlocSift, FindsBlobsAtTheirPositionAndScale) {
  const std::vector<cv::Point3f> blobs = {{60, 60, 3}, {180, 70, 6}, {100, 170, 10}};
  const cv::Mat img = Blobs(256, 256, blobs);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  VlocSift(img, VlocSiftParams(), nullptr, &kps, &desc);
  for (const cv::Point3f& b : blobs) {
    const cv::KeyPoint* best = nullptr;
    for (const cv::KeyPoint& k : kps) {
      if (!best || cv::norm(k.pt - cv::Point2f(b.x, b.y)) < cv::norm(best->pt - cv::Point2f(b.x, b.y))) {
        best = &k;
      }
    }
    ASSERT_NE(best, nullptr);
    EXPECT_LT(cv::norm(best->pt - cv::Point2f(b.x, b.y)), 0.5) << "blob sigma " << b.z;
    // A Gaussian blob of sigma s peaks in the scale-normalised DoG at about
    // sigma = s; the keypoint size is the diameter 2 sigma.
    EXPECT_NEAR(best->size / 2, b.z, 0.25 * b.z) << "blob sigma " << b.z;
  }
}

// The fine octave (blur 0.8 to 1.6 px at the working size) finds blobs too
// small for the first octave, at their position and scale; the larger blobs
// are found as before, and every keypoint's descriptor is described in the
// octave it came from (the tiny-image and flat cases hold too).
TEST(VlocSift, FineOctaveFindsSmallBlobsAndKeepsTheLargeOnes) {
  const std::vector<cv::Point3f> small = {{40, 40, 1.2f}, {90, 50, 1.3f}, {60, 120, 1.4f}};
  const std::vector<cv::Point3f> large = {{180, 70, 6}, {160, 190, 10}};
  std::vector<cv::Point3f> all = small;
  all.insert(all.end(), large.begin(), large.end());
  const cv::Mat img = Blobs(256, 256, all);
  VlocSiftParams fine;
  fine.fine_octave = true;
  std::vector<cv::KeyPoint> plain_kps, fine_kps;
  cv::Mat plain_desc, fine_desc;
  VlocSift(img, VlocSiftParams(), nullptr, &plain_kps, &plain_desc);
  VlocSift(img, fine, nullptr, &fine_kps, &fine_desc);
  ASSERT_EQ(fine_desc.rows, int(fine_kps.size()));
  auto nearest = [](const std::vector<cv::KeyPoint>& kps, const cv::Point3f& b) {
    const cv::KeyPoint* best = nullptr;
    for (const cv::KeyPoint& k : kps) {
      if (!best || cv::norm(k.pt - cv::Point2f(b.x, b.y)) < cv::norm(best->pt - cv::Point2f(b.x, b.y))) {
        best = &k;
      }
    }
    return best;
  };
  for (const cv::Point3f& b : small) {
    const cv::KeyPoint* f = nearest(fine_kps, b);
    ASSERT_NE(f, nullptr);
    EXPECT_LT(cv::norm(f->pt - cv::Point2f(b.x, b.y)), 0.5) << "blob sigma " << b.z;
    EXPECT_NEAR(f->size / 2, b.z, 0.25 * b.z) << "blob sigma " << b.z;
    // Without the fine octave the smallest scale is 1.6 px: no keypoint of
    // this blob's size is there.
    const cv::KeyPoint* p = nearest(plain_kps, b);
    EXPECT_TRUE(p == nullptr || cv::norm(p->pt - cv::Point2f(b.x, b.y)) > 0.5 || p->size / 2 > 1.5)
        << "blob sigma " << b.z;
  }
  for (const cv::Point3f& b : large) {
    const cv::KeyPoint* f = nearest(fine_kps, b);
    ASSERT_NE(f, nullptr);
    EXPECT_LT(cv::norm(f->pt - cv::Point2f(b.x, b.y)), 0.5) << "blob sigma " << b.z;
    EXPECT_NEAR(f->size / 2, b.z, 0.25 * b.z) << "blob sigma " << b.z;
  }
  // The coarser octaves are the same scale space as without the fine one
  // (their first layer is reached by other blurs, so equal to rounding): the
  // large blobs' keypoints and descriptors agree with the plain run's.
  for (const cv::Point3f& b : large) {
    const cv::KeyPoint* f = nearest(fine_kps, b);
    const cv::KeyPoint* p = nearest(plain_kps, b);
    ASSERT_NE(p, nullptr);
    EXPECT_LT(cv::norm(f->pt - p->pt), 0.05) << "blob sigma " << b.z;
    EXPECT_NEAR(f->size, p->size, 0.01 * p->size) << "blob sigma " << b.z;
    const cv::Mat df = fine_desc.row(int(f - fine_kps.data())), dp = plain_desc.row(int(p - plain_kps.data()));
    EXPECT_LT(cv::norm(df, dp, cv::NORM_L2), 0.05 * cv::norm(dp, cv::NORM_L2)) << "blob sigma " << b.z;
  }
}

TEST(VlocSift, DescriptorEqualsOpenCvsOnTheSameKeypoints) {
  // With keypoints of octave >= 0, cv::SIFT::compute builds no doubled octave,
  // so its descriptors are Lowe's on the same pyramid as ours.
  const cv::Mat img = Texture(480, 360, 7);
  std::vector<cv::KeyPoint> kps;
  cv::Mat ours;
  VlocSift(img, VlocSiftParams(), nullptr, &kps, &ours);
  ASSERT_GT(kps.size(), 50u);
  std::vector<cv::KeyPoint> theirs_kps = kps;
  cv::Mat theirs;
  cv::SIFT::create()->compute(img, theirs_kps, theirs);
  ASSERT_EQ(theirs_kps.size(), kps.size());
  double diff = 0, norm = 0;
  for (int i = 0; i < ours.rows; ++i) {
    diff += cv::norm(ours.row(i), theirs.row(i));
    norm += cv::norm(theirs.row(i));
  }
  EXPECT_LT(diff / norm, 0.01);
  EXPECT_NEAR(norm / ours.rows, 512, 5);
}

TEST(VlocSift, RotationByNinetyDegreesKeepsKeypointsAndDescriptors) {
  const cv::Mat img = Texture(400, 400, 11);
  cv::Mat rot;
  cv::rotate(img, rot, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (H - 1 - y, x)
  std::vector<cv::KeyPoint> a, b;
  cv::Mat da, db;
  VlocSift(img, VlocSiftParams(), nullptr, &a, &da);
  VlocSift(rot, VlocSiftParams(), nullptr, &b, &db);
  ASSERT_GT(a.size(), 50u);
  int repeated = 0, matched = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const cv::Point2f expect(float(img.rows - 1) - a[i].pt.y, a[i].pt.x);
    int near = -1;
    double best = 1e9;
    for (size_t j = 0; j < b.size(); ++j) {
      const double d = cv::norm(b[j].pt - expect);
      if (d < 1.5 && std::fabs(b[j].size - a[i].size) < 0.3 * a[i].size && d < best) {
        best = d;
        near = int(j);
      }
    }
    if (near < 0) continue;
    ++repeated;
    int nn = -1;
    double nd = 1e18;
    for (int j = 0; j < db.rows; ++j) {
      const double d = cv::norm(da.row(int(i)), db.row(j));
      if (d < nd) {
        nd = d;
        nn = j;
      }
    }
    // Several keypoints share a position with different orientations: any of
    // them at the expected place counts.
    if (nn >= 0 && cv::norm(b[size_t(nn)].pt - expect) < 1.5) ++matched;
  }
  EXPECT_GT(repeated, int(0.7 * double(a.size())));
  EXPECT_GT(matched, int(0.8 * repeated));
}

TEST(VlocSift, DeterministicCappedStrongestFirstAndThreadSafe) {
  const cv::Mat img = Texture(640, 480, 3);
  VlocSiftParams p;
  p.max_features = 0;
  std::vector<cv::KeyPoint> all;
  cv::Mat dall;
  VlocSift(img, p, nullptr, &all, &dall);
  ASSERT_GT(all.size(), 200u);
  for (size_t i = 1; i < all.size(); ++i) ASSERT_GE(all[i - 1].response, all[i].response);

  p.max_features = 100;
  SiftScratchPtr scratch = MakeSiftScratch();
  std::vector<cv::KeyPoint> top;
  cv::Mat dtop;
  // A smaller image first: the scratch must adapt to the size of each call.
  VlocSift(Texture(200, 150, 5), p, scratch.get(), &top, &dtop);
  VlocSift(img, p, scratch.get(), &top, &dtop);
  ASSERT_EQ(top.size(), 100u);
  for (size_t i = 0; i < top.size(); ++i) {
    EXPECT_EQ(top[i].pt, all[i].pt);
    EXPECT_EQ(top[i].angle, all[i].angle);
    EXPECT_EQ(cv::norm(dtop.row(int(i)), dall.row(int(i))), 0);
  }
  p.max_features = 0;
  p.threads = 3;
  std::vector<cv::KeyPoint> threaded;
  cv::Mat dthr;
  VlocSift(img, p, scratch.get(), &threaded, &dthr);
  ASSERT_EQ(threaded.size(), all.size());
  EXPECT_EQ(cv::norm(dthr, dall, cv::NORM_INF), 0);
}

TEST(VlocSift, ReselectAtALowerThresholdEqualsAFreshExtraction) {
  // A low-contrast image, so the threshold decides how many features there are.
  cv::Mat img = Texture(480, 360, 21);
  img.convertTo(img, CV_8U, 0.15, 100);
  SiftScratchPtr scratch = MakeSiftScratch();
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  VlocSiftParams p;
  p.max_features = 400;
  EXPECT_FALSE(VlocSiftReselect(p, scratch.get(), &kps, &desc));  // no call yet
  p.scan_contrast_threshold = 0.01;
  VlocSift(img, p, scratch.get(), &kps, &desc);
  const size_t at_default = kps.size();
  for (double t : {0.02, 0.01, 0.03}) {
    VlocSiftParams q = p;
    q.contrast_threshold = t;
    ASSERT_TRUE(VlocSiftReselect(q, scratch.get(), &kps, &desc)) << t;
    std::vector<cv::KeyPoint> fresh;
    cv::Mat fresh_desc;
    q.scan_contrast_threshold = 0;
    VlocSift(img, q, nullptr, &fresh, &fresh_desc);
    ASSERT_EQ(kps.size(), fresh.size()) << t;
    for (size_t i = 0; i < kps.size(); ++i) {
      ASSERT_EQ(kps[i].pt, fresh[i].pt) << t;
      ASSERT_EQ(kps[i].angle, fresh[i].angle) << t;
    }
    EXPECT_EQ(cv::norm(desc, fresh_desc, cv::NORM_INF), 0) << t;
    if (t == 0.01) EXPECT_GT(kps.size(), at_default);
  }
  VlocSiftParams below = p;
  below.contrast_threshold = 0.005;  // under the scan threshold: refused
  EXPECT_FALSE(VlocSiftReselect(below, scratch.get(), &kps, &desc));
}

TEST(VlocSift, TinyAndFlatImagesGiveNoFeatures) {
  for (bool fine : {false, true}) {
    VlocSiftParams p;
    p.fine_octave = fine;
    for (const cv::Size& s : {cv::Size(1, 1), cv::Size(8, 8), cv::Size(1000, 3), cv::Size(3, 1000),
                              cv::Size(16, 16), cv::Size(24, 24)}) {
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      VlocSift(Texture(std::max(s.width, 4), std::max(s.height, 4), 1)(cv::Rect(0, 0, s.width, s.height)),
               p, nullptr, &kps, &desc);
      EXPECT_EQ(desc.rows, int(kps.size())) << fine;
      EXPECT_EQ(desc.cols, 128) << fine;
    }
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    VlocSift(cv::Mat(240, 320, CV_8U, cv::Scalar(90)), p, nullptr, &kps, &desc);
    EXPECT_TRUE(kps.empty()) << fine;
  }
}

TEST(ExtractSift, ReportsOriginalPixelsForBothImplementations) {
  const cv::Mat img = Texture(1280, 960, 9);
  for (SiftImpl impl : {SiftImpl::kVloc, SiftImpl::kOpenCv}) {
    SiftOptions o;
    o.max_image_size = 640;
    o.impl = impl;
    SiftFeatures f;
    ExtractSift(img, o, &f);
    EXPECT_DOUBLE_EQ(f.scale, 0.5);
    ASSERT_GT(f.keypoints.size(), 20u);
    EXPECT_LE(f.keypoints.size(), 1500u);
    EXPECT_EQ(f.descriptors.rows, int(f.keypoints.size()));
    for (const cv::KeyPoint& k : f.keypoints) {
      ASSERT_GE(k.pt.x, -0.5f);
      ASSERT_LT(k.pt.x, 1280.f);
      ASSERT_LT(k.pt.y, 960.f);
    }
  }
}

}  // namespace
}  // namespace vloc

namespace vloc {
namespace {

// The embedded build converts colour through OpenCV's HAL entry point instead
// of cv::cvtColor (which links every colour space): the grey pixels must be
// cvtColor's, to the bit, for each format the C API takes, strided rows too.
TEST(ImageToGray, ColourFormatsMatchCvtColorBitForBit) {
  cv::RNG rng(7);
  const int w = 203, h = 61;
  struct Case {
    PixelFormat format;
    int channels;
    int code;
  } cases[] = {{PixelFormat::kRgb8, 3, cv::COLOR_RGB2GRAY},
               {PixelFormat::kBgr8, 3, cv::COLOR_BGR2GRAY},
               {PixelFormat::kRgba8, 4, cv::COLOR_RGBA2GRAY},
               {PixelFormat::kYuyv, 2, cv::COLOR_YUV2GRAY_YUYV}};
  for (const Case& c : cases) {
    const int width = c.format == PixelFormat::kYuyv ? w + 1 : w;  // YUYV needs an even width
    cv::Mat padded(h, width * c.channels + 13, CV_8UC1);
    rng.fill(padded, cv::RNG::UNIFORM, 0, 256);
    cv::Mat pixels(h, width, CV_8UC(c.channels), padded.data, padded.step);
    ImageView im;
    im.format = c.format;
    im.width = uint32_t(width);
    im.height = uint32_t(h);
    im.stride = uint32_t(padded.step);
    im.data = padded.data;
    cv::Mat grey, expected;
    ASSERT_TRUE(ImageToGray(im, &grey).ok());
    cv::cvtColor(pixels, expected, c.code);
    ASSERT_EQ(grey.type(), CV_8UC1);
    EXPECT_EQ(cv::norm(grey, expected, cv::NORM_INF), 0.0) << "format " << int(c.format);
    // A second call into the same Mat, as the localizer's scratch does.
    ASSERT_TRUE(ImageToGray(im, &grey).ok());
    EXPECT_EQ(cv::norm(grey, expected, cv::NORM_INF), 0.0);
  }
  // A Mat that borrowed a caller's pixels (GRAY8 is wrapped, not copied) is
  // never written into by a later colour conversion.
  cv::Mat lent(h, w, CV_8UC1, cv::Scalar(9));
  ImageView g;
  g.format = PixelFormat::kGray8;
  g.width = uint32_t(w);
  g.height = uint32_t(h);
  g.data = lent.data;
  cv::Mat grey;
  ASSERT_TRUE(ImageToGray(g, &grey).ok());
  ASSERT_EQ(grey.data, lent.data);
  cv::Mat rgb(h, w, CV_8UC3, cv::Scalar(200, 100, 50));
  ImageView c;
  c.format = PixelFormat::kRgb8;
  c.width = uint32_t(w);
  c.height = uint32_t(h);
  c.data = rgb.data;
  ASSERT_TRUE(ImageToGray(c, &grey).ok());
  EXPECT_NE(grey.data, lent.data);
  EXPECT_EQ(cv::countNonZero(lent != 9), 0);
}

}  // namespace
}  // namespace vloc

// The fixed-point area resize against OpenCV's INTER_AREA: within one grey
// level everywhere, almost always equal, exact where no weight is fractional
// (a factor of 2), flat images stay flat, and it never reads out of bounds
// (ASan) on odd sizes, a one-pixel upscale or a 1-pixel-wide strip.
TEST(ResizeAreaExact, AgreesWithInterAreaToOneGreyLevel) {
  std::mt19937 rng(7);
  cv::Mat img(731, 1297, CV_8UC1);
  cv::randu(img, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.5);  // photo-like, not white noise
  const cv::Size sizes[] = {{1081, 609}, {960, 541}, {648, 365}, {333, 188}, {1297, 731}};
  for (const cv::Size& s : sizes) {
    cv::Mat a, b, d;
    cv::resize(img, a, s, 0, 0, cv::INTER_AREA);
    vloc::ResizeAreaExact(img, s, &b);
    ASSERT_EQ(b.size(), s);
    cv::absdiff(a, b, d);
    double maxd = 0;
    cv::minMaxLoc(d, nullptr, &maxd);
    EXPECT_LE(maxd, 1.0) << s;
    EXPECT_LT(cv::mean(d)[0], 0.05) << s;
  }
  cv::Mat even(720, 1280, CV_8UC1), a, b;
  cv::randu(even, 0, 256);
  cv::resize(even, a, cv::Size(640, 360), 0, 0, cv::INTER_AREA);
  vloc::ResizeAreaExact(even, cv::Size(640, 360), &b);
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  cv::Mat flat(500, 700, CV_8UC1, cv::Scalar(201));
  vloc::ResizeAreaExact(flat, cv::Size(417, 298), &b);
  EXPECT_EQ(cv::countNonZero(b != 201), 0);
  vloc::ResizeAreaExact(flat, cv::Size(701, 500), &b);  // a pixel of growth
  EXPECT_EQ(cv::countNonZero(b != 201), 0);
  cv::Mat strip(1, 999, CV_8UC1, cv::Scalar(9));
  vloc::ResizeAreaExact(strip, cv::Size(960, 1), &b);
  EXPECT_EQ(cv::countNonZero(b != 9), 0);
}
