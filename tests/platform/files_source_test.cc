// The platform core (capture.h) and the files backend: image folders, kapture
// query folders (the real virtual-gallery one), video files.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "platform/files/files_source.h"
#include "vloc/platform.hpp"

namespace vloc {
namespace {

using platform::Status;

namespace fs = std::filesystem;
using platform::FilesOptions;
using platform::FilesSource;
using platform::Frame;
using platform::NextResult;

const std::string kQuery = std::string(VLOC_DATASETS_DIR) + "/virtual-gallery/query";

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vloc_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Reads every frame; copies what each frame says (the pixels die at the next Next).
struct Read {
  std::vector<int64_t> timestamps;
  std::vector<std::string> names;
  std::vector<vloc_image> images;
  std::vector<vloc_camera> cameras;
  std::vector<bool> has_camera;
  std::vector<cv::Scalar> means;
};
Read ReadAll(platform::FrameSource* src) {
  Read r;
  for (int guard = 0; guard < 1000; ++guard) {
    Frame f;
    NextResult res;
    const Status st = src->Next(&f, 1000, &res);
    EXPECT_TRUE(st.ok()) << st.message;
    if (!st.ok() || res == NextResult::kEndOfStream) break;
    if (res != NextResult::kFrame) continue;
    r.timestamps.push_back(f.timestamp_ns);
    r.names.push_back(f.name);
    r.images.push_back(f.image);
    r.cameras.push_back(f.camera);
    r.has_camera.push_back(f.has_camera);
    const int type = f.image.format == VLOC_PIXEL_GRAY8 ? CV_8UC1 : CV_8UC3;
    r.means.push_back(cv::mean(cv::Mat(int(f.image.height), int(f.image.width), type,
                                       const_cast<uint8_t*>(f.image.data), f.image.stride)));
  }
  return r;
}

// ------------------------------------------------------------------ core

TEST(PlatformCore, PixelFormatNamesAndSizes) {
  EXPECT_STREQ(platform::PixelFormatName(VLOC_PIXEL_NV12), "NV12");
  EXPECT_STREQ(platform::PixelFormatName(VLOC_PIXEL_YUYV), "YUYV");
  EXPECT_STREQ(platform::PixelFormatName(vloc_pixel_format(99)), "unknown");
  EXPECT_EQ(platform::BytesPerPixel(VLOC_PIXEL_GRAY8), 1u);
  EXPECT_EQ(platform::BytesPerPixel(VLOC_PIXEL_YUYV), 2u);
  EXPECT_EQ(platform::BytesPerPixel(VLOC_PIXEL_BGR8), 3u);
  EXPECT_EQ(platform::BytesPerPixel(VLOC_PIXEL_RGBA8), 4u);
  EXPECT_EQ(platform::BytesPerPixel(vloc_pixel_format(99)), 0u);
}

TEST(PlatformCore, ParsesIntrinsics) {
  vloc_camera c{};
  ASSERT_TRUE(platform::ParseIntrinsics("1000,1001.5,640,360", &c).ok());
  EXPECT_EQ(c.struct_size, sizeof(c));
  EXPECT_DOUBLE_EQ(c.fx, 1000);
  EXPECT_DOUBLE_EQ(c.fy, 1001.5);
  EXPECT_DOUBLE_EQ(c.cx, 640);
  EXPECT_DOUBLE_EQ(c.cy, 360);
  EXPECT_EQ(c.has_distortion, 0u);
  ASSERT_TRUE(platform::ParseIntrinsics("500,500,320,240,-0.1,0.01,0.001,-0.002", &c).ok());
  EXPECT_EQ(c.has_distortion, 1u);
  EXPECT_DOUBLE_EQ(c.k1, -0.1);
  EXPECT_DOUBLE_EQ(c.p2, -0.002);
  for (const char* bad : {"", "1,2,3", "1,2,3,4,5", "a,b,c,d", "0,500,320,240", "500,500,320,240,",
                          "500,-1,320,240", "500,500,320,240x"}) {
    const Status st = platform::ParseIntrinsics(bad, &c);
    EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT) << bad;
    EXPECT_NE(st.message.find("fx,fy,cx,cy"), std::string::npos) << st.message;
  }
}

TEST(PlatformCore, ScalesIntrinsicsWithPixelCentres) {
  const vloc_camera c = platform::MakeCamera(1000, 1000, 959.5, 539.5);
  const vloc_camera s = platform::ScaleCamera(c, 1920, 1080, 960, 540);
  EXPECT_DOUBLE_EQ(s.fx, 500);
  EXPECT_DOUBLE_EQ(s.cx, 479.5);  // the centre of a 960-wide image
  EXPECT_DOUBLE_EQ(s.cy, 269.5);
  const vloc_camera same = platform::ScaleCamera(c, 0, 0, 960, 540);
  EXPECT_DOUBLE_EQ(same.fx, 1000);
}

TEST(PlatformCore, ImageBufferCopiesNv12WithPaddingAndASeparateUvPlane) {
  const uint32_t w = 6, h = 4, stride = 8, uv_stride = 10;
  std::vector<uint8_t> y(stride * h, 0xEE), uv(uv_stride * h / 2, 0xEE);
  for (uint32_t r = 0; r < h; ++r)
    for (uint32_t c = 0; c < w; ++c) y[r * stride + c] = uint8_t(10 * r + c);
  for (uint32_t r = 0; r < h / 2; ++r)
    for (uint32_t c = 0; c < w; ++c) uv[r * uv_stride + c] = uint8_t(100 + 10 * r + c);
  vloc_image im{};
  im.struct_size = sizeof(im);
  im.format = VLOC_PIXEL_NV12;
  im.width = w;
  im.height = h;
  im.stride = stride;
  im.data = y.data();
  im.uv_data = uv.data();
  im.uv_stride = uv_stride;
  platform::ImageBuffer buf;
  ASSERT_TRUE(buf.CopyFrom(im).ok());
  const vloc_image& v = buf.view();
  EXPECT_EQ(v.stride, w);
  EXPECT_EQ(v.uv_stride, w);
  EXPECT_NE(v.data, y.data());
  for (uint32_t r = 0; r < h; ++r)
    for (uint32_t c = 0; c < w; ++c) EXPECT_EQ(v.data[r * w + c], 10 * r + c);
  for (uint32_t r = 0; r < h / 2; ++r)
    for (uint32_t c = 0; c < w; ++c) EXPECT_EQ(v.uv_data[r * w + c], 100 + 10 * r + c);
  // Overwriting the source leaves the copy alone.
  std::fill(y.begin(), y.end(), 0);
  EXPECT_EQ(v.data[w + 1], 11);

  vloc_image bad = im;
  bad.stride = 3;
  EXPECT_EQ(buf.CopyFrom(bad).code, VLOC_ERROR_INVALID_ARGUMENT);
  bad = im;
  bad.format = vloc_pixel_format(42);
  EXPECT_EQ(buf.CopyFrom(bad).code, VLOC_ERROR_INVALID_ARGUMENT);
}

// --------------------------------------------------------------- folders

TEST(FilesSource, ReadsAnImageFolderInSortedOrderWithSyntheticTimestamps) {
  const fs::path dir = TempDir("folder");
  // Written out of order, with one file that is not an image.
  const std::vector<std::pair<std::string, int>> files = {{"b.png", 80}, {"a.png", 40}, {"c.PNG", 120}};
  for (const auto& f : files) {
    ASSERT_TRUE(cv::imwrite((dir / f.first).string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar(f.second, f.second, f.second))));
  }
  std::ofstream(dir / "notes.txt") << "not an image\n";
  cv::imwrite((dir / "d_gray.png").string(), cv::Mat(24, 32, CV_8UC1, cv::Scalar(200)));
  EXPECT_EQ(platform::ListImageFiles(dir.string()),
            (std::vector<std::string>{"a.png", "b.png", "c.PNG", "d_gray.png"}));

  FilesOptions o;
  o.path = dir.string();
  o.frame_period_ns = 50000000;  // 20 fps
  FilesSource src(o);
  ASSERT_TRUE(src.Open().ok());
  EXPECT_EQ(src.kind(), FilesOptions::Kind::kImageFolder);
  EXPECT_EQ(src.frame_count(), 4);
  EXPECT_FALSE(src.live());
  ASSERT_TRUE(src.Start().ok());
  const Read r = ReadAll(&src);
  ASSERT_EQ(r.names.size(), 4u);
  EXPECT_EQ(r.names[0], "a.png");
  EXPECT_EQ(r.names[2], "c.PNG");
  EXPECT_EQ(r.timestamps, (std::vector<int64_t>{0, 50000000, 100000000, 150000000}));
  EXPECT_NEAR(r.means[0][0], 40, 0.5);
  EXPECT_NEAR(r.means[1][0], 80, 0.5);
  EXPECT_NEAR(r.means[2][0], 120, 0.5);
  EXPECT_EQ(r.images[0].format, VLOC_PIXEL_BGR8);
  EXPECT_EQ(r.images[3].format, VLOC_PIXEL_GRAY8);  // a single-channel file stays grey
  EXPECT_EQ(r.images[0].width, 32u);
  EXPECT_EQ(r.images[0].height, 24u);
  EXPECT_FALSE(r.has_camera[0]);
  fs::remove_all(dir);
}

TEST(FilesSource, GivenIntrinsicsAreScaledToEachImage) {
  const fs::path dir = TempDir("intrinsics");
  ASSERT_TRUE(cv::imwrite((dir / "half.png").string(), cv::Mat(360, 640, CV_8UC3, cv::Scalar(1, 2, 3))));
  FilesOptions o;
  o.path = dir.string();
  o.gray = true;
  o.has_camera = true;
  o.camera = platform::MakeCamera(1000, 1000, 639.5, 359.5);
  o.camera_width = 1280;
  o.camera_height = 720;
  FilesSource src(o);
  ASSERT_TRUE(src.Open().ok());
  ASSERT_TRUE(src.Start().ok());
  const Read r = ReadAll(&src);
  ASSERT_EQ(r.images.size(), 1u);
  EXPECT_EQ(r.images[0].format, VLOC_PIXEL_GRAY8);
  ASSERT_TRUE(r.has_camera[0]);
  EXPECT_DOUBLE_EQ(r.cameras[0].fx, 500);
  EXPECT_DOUBLE_EQ(r.cameras[0].cx, 319.5);
  fs::remove_all(dir);
}

// Another aspect ratio is never stretched to (issue 14): one axis scaled more
// than the other gives a confident wrong pose.
TEST(FilesSource, IntrinsicsForAnotherAspectRatioAreAnError) {
  const fs::path dir = TempDir("aspect");
  ASSERT_TRUE(cv::imwrite((dir / "portrait.png").string(), cv::Mat(1280, 720, CV_8UC3, cv::Scalar(1, 2, 3))));
  FilesOptions o;
  o.path = dir.string();
  o.has_camera = true;
  o.camera = platform::MakeCamera(1000, 1000, 639.5, 359.5);
  o.camera_width = 1280;
  o.camera_height = 720;
  FilesSource src(o);
  ASSERT_TRUE(src.Open().ok());
  ASSERT_TRUE(src.Start().ok());
  Frame f;
  NextResult res;
  const Status st = src.Next(&f, 1000, &res);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("is 720x1280 but its intrinsics are for 1280x720"), std::string::npos)
      << st.message;
  fs::remove_all(dir);
}

TEST(FilesSource, ErrorsSayWhatIsWrong) {
  {
    FilesSource src(FilesOptions{"/nonexistent/vloc/frames"});
    const Status st = src.Open();
    EXPECT_EQ(st.code, VLOC_ERROR_IO);
    EXPECT_NE(st.message.find("does not exist"), std::string::npos) << st.message;
  }
  {
    const fs::path dir = TempDir("empty");
    FilesSource src(FilesOptions{dir.string()});
    const Status st = src.Open();
    EXPECT_EQ(st.code, VLOC_ERROR_IO);
    EXPECT_NE(st.message.find("no images"), std::string::npos) << st.message;
    fs::remove_all(dir);
  }
  {
    const fs::path dir = TempDir("notvideo");
    std::ofstream(dir / "clip.mp4") << "this is not a video";
    FilesSource src(FilesOptions{(dir / "clip.mp4").string()});
    const Status st = src.Open();
    EXPECT_EQ(st.code, VLOC_ERROR_IO);
    EXPECT_NE(st.message.find("as a video"), std::string::npos) << st.message;
    fs::remove_all(dir);
  }
  {
    const fs::path dir = TempDir("broken");
    std::ofstream(dir / "broken.jpg") << "not a jpeg";
    FilesSource src(FilesOptions{dir.string()});
    ASSERT_TRUE(src.Open().ok());
    Frame f;
    NextResult r;
    EXPECT_EQ(src.Next(&f, 0, &r).code, VLOC_ERROR_INVALID_ARGUMENT);  // before Start
    ASSERT_TRUE(src.Start().ok());
    const Status st = src.Next(&f, 0, &r);
    EXPECT_EQ(st.code, VLOC_ERROR_IO);
    EXPECT_NE(st.message.find("broken.jpg"), std::string::npos) << st.message;
    fs::remove_all(dir);
  }
  FilesSource never_opened(FilesOptions{"x"});
  EXPECT_EQ(never_opened.Start().code, VLOC_ERROR_INVALID_ARGUMENT);
}

TEST(FilesSource, RealtimePacingHoldsAFrameUntilItIsDue) {
  const fs::path dir = TempDir("pacing");
  for (const char* n : {"0.png", "1.png"}) {
    ASSERT_TRUE(cv::imwrite((dir / n).string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9))));
  }
  FilesOptions o;
  o.path = dir.string();
  o.realtime = true;
  o.frame_period_ns = 10LL * 1000 * 1000 * 1000;  // ten seconds apart
  FilesSource src(o);
  ASSERT_TRUE(src.Open().ok());
  ASSERT_TRUE(src.Start().ok());
  Frame f;
  NextResult r;
  ASSERT_TRUE(src.Next(&f, 0, &r).ok());
  EXPECT_EQ(r, NextResult::kFrame);  // the first is due at once
  ASSERT_TRUE(src.Next(&f, 0, &r).ok());
  EXPECT_EQ(r, NextResult::kTimeout);  // the second, in ten seconds
  fs::remove_all(dir);
}

// --------------------------------------------------------------- kapture

TEST(FilesSource, ReadsTheVirtualGalleryQueryAsKapture) {
  if (!fs::exists(kQuery)) GTEST_SKIP() << kQuery << " is absent";
  for (const std::string& path : {kQuery, kQuery + "/sensors", fs::path(kQuery).parent_path().string()}) {
    FilesOptions o;
    o.path = path;
    FilesSource src(o);
    const Status st = src.Open();
    ASSERT_TRUE(st.ok()) << path << ": " << st.message;
    EXPECT_EQ(src.kind(), FilesOptions::Kind::kKapture) << path;
    ASSERT_TRUE(src.Start().ok());
    const Read r = ReadAll(&src);
    // Ground truth: records_camera.txt and sensors.txt of the dataset.
    ASSERT_EQ(r.names.size(), 4u) << path;
    EXPECT_EQ(r.timestamps, (std::vector<int64_t>{267, 446, 481, 491}));
    EXPECT_EQ(r.names[0], "testing/gallery_light1_occlusion1/frames/rgb/camera_0/rgb_00267.jpg");
    const double fx[4] = {1760.185, 879.8295, 1348.513, 1259.807};
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(r.has_camera[size_t(i)]);
      EXPECT_NEAR(r.cameras[size_t(i)].fx, fx[i], 1e-6);
      EXPECT_NEAR(r.cameras[size_t(i)].cx, 959.5, 1e-9);
      EXPECT_NEAR(r.cameras[size_t(i)].cy, 539.5, 1e-9);
      EXPECT_EQ(r.images[size_t(i)].width, 1920u);
      EXPECT_EQ(r.images[size_t(i)].height, 1080u);
      EXPECT_EQ(r.images[size_t(i)].format, VLOC_PIXEL_BGR8);
    }
  }
  // The time unit applies to every frame.
  FilesOptions o;
  o.path = kQuery;
  o.kapture_time_unit_ns = 1000;
  FilesSource src(o);
  ASSERT_TRUE(src.Open().ok());
  ASSERT_TRUE(src.Start().ok());
  EXPECT_EQ(ReadAll(&src).timestamps, (std::vector<int64_t>{267000, 446000, 481000, 491000}));
}

// --------------------------------------------------------------- by URI

TEST(PlatformRegistry, OpensFilesByUriAndNamesTheBuiltInSchemes) {
  const std::vector<std::string> schemes = platform::FrameSourceSchemes();
  for (const char* s : {"files", "kapture"}) {
    EXPECT_NE(std::find(schemes.begin(), schemes.end(), s), schemes.end()) << s;
  }
  EXPECT_TRUE(std::is_sorted(schemes.begin(), schemes.end()));
  std::unique_ptr<platform::FrameSource> src;
  platform::SourceOptions o;
  // An unknown scheme: the message lists every scheme this build has.
  Status st = platform::OpenFrameSource("rtsp://camera/stream", o, &src);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("unknown scheme 'rtsp:'"), std::string::npos) << st.message;
  for (const std::string& s : schemes) {
    EXPECT_NE(st.message.find(s + ":"), std::string::npos) << st.message;
  }
  EXPECT_EQ(src, nullptr);
  st = platform::OpenFrameSource("/just/a/path", o, &src);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(st.message.find("has no scheme"), std::string::npos) << st.message;

  // files: opens (Open() done) an image folder; kapture: refuses it.
  const fs::path dir = TempDir("uri");
  for (const char* n : {"0.png", "1.png"}) {
    ASSERT_TRUE(cv::imwrite((dir / n).string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(9))));
  }
  o.has_camera = true;
  o.camera = platform::MakeCamera(10, 10, 3.5, 3.5);
  st = platform::OpenFrameSource("files:" + dir.string(), o, &src);
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_NE(src->Describe().find("image folder"), std::string::npos) << src->Describe();
  ASSERT_TRUE(src->Start().ok());
  const Read r = ReadAll(src.get());
  ASSERT_EQ(r.names.size(), 2u);
  ASSERT_TRUE(r.has_camera[1]);
  EXPECT_DOUBLE_EQ(r.cameras[1].fx, 10);
  st = platform::OpenFrameSource("kapture:" + dir.string(), o, &src);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("not a kapture folder"), std::string::npos) << st.message;
  EXPECT_EQ(src, nullptr);
  fs::remove_all(dir);
}

TEST(PlatformRegistry, KaptureUriReadsTheVirtualGalleryWithItsTimeUnit) {
  if (!fs::exists(kQuery)) GTEST_SKIP() << kQuery << " is absent";
  platform::SourceOptions o;
  o.time_unit_ns = 1000000;  // milliseconds
  std::unique_ptr<platform::FrameSource> src;
  const Status st = platform::OpenFrameSource("kapture:" + kQuery, o, &src);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_TRUE(src->Start().ok());
  const Read r = ReadAll(src.get());
  // Ground truth: records_camera.txt and sensors.txt of the dataset.
  EXPECT_EQ(r.timestamps, (std::vector<int64_t>{267000000, 446000000, 481000000, 491000000}));
  ASSERT_EQ(r.cameras.size(), 4u);
  EXPECT_NEAR(r.cameras[0].fx, 1760.185, 1e-6);
}

// ----------------------------------------------------------------- video

TEST(FilesSource, PlaysAVideoFileWithItsTimestamps) {
  const fs::path dir = TempDir("video");
  const std::string path = (dir / "clip.avi").string();
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, cv::Size(64, 48));
    if (!w.isOpened()) GTEST_SKIP() << "OpenCV cannot write MJPEG AVI here";
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * i, 40 * i, 40 * i)));
  }
  FilesOptions o;
  o.path = path;
  FilesSource src(o);
  const Status st = src.Open();
  ASSERT_TRUE(st.ok()) << st.message;
  EXPECT_EQ(src.kind(), FilesOptions::Kind::kVideo);
  ASSERT_TRUE(src.Start().ok());
  const Read r = ReadAll(&src);
  ASSERT_EQ(r.timestamps.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    // 10 frames a second: frame i at i * 100 ms (to the microsecond).
    EXPECT_NEAR(double(r.timestamps[i]), double(i) * 1e8, 1e3) << i;
    EXPECT_NEAR(r.means[i][0], 40.0 * double(i), 3.0) << i;
    EXPECT_EQ(r.images[i].width, 64u);
    EXPECT_EQ(r.images[i].format, VLOC_PIXEL_BGR8);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vloc
