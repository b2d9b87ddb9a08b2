// The V4L2 backend: what needs no device (format tables, buffer conversion,
// enumeration and the error paths) always; capture only where a /dev/video*
// capture device exists.
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "platform/v4l2/v4l2_source.h"

namespace vloc {
namespace {

using platform::Status;

namespace fs = std::filesystem;
using platform::V4l2Conversion;

TEST(V4l2Formats, FourccText) {
  EXPECT_EQ(platform::FourccToString(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(platform::FourccToString(V4L2_PIX_FMT_MJPEG), "MJPG");
  EXPECT_EQ(platform::FourccToString(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(platform::FourccFromString("NV12"), uint32_t(V4L2_PIX_FMT_NV12));
  EXPECT_EQ(platform::FourccFromString("Y16"), v4l2_fourcc('Y', '1', '6', ' '));
  EXPECT_EQ(platform::FourccToString(v4l2_fourcc('Y', '1', '6', ' ')), "Y16");
  EXPECT_EQ(platform::FourccFromString(""), 0u);
  EXPECT_EQ(platform::FourccFromString("TOOLONG"), 0u);
}

TEST(V4l2Formats, MappingTable) {
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_GREY).conversion, V4l2Conversion::kWrap);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_GREY).format, VLOC_PIXEL_GRAY8);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_NV12).format, VLOC_PIXEL_NV12);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_YUYV).format, VLOC_PIXEL_YUYV);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_MJPEG).conversion, V4l2Conversion::kDecodeJpeg);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_JPEG).conversion, V4l2Conversion::kDecodeJpeg);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_UYVY).conversion, V4l2Conversion::kUnsupported);
  EXPECT_EQ(platform::MapV4l2Format(V4L2_PIX_FMT_SRGGB10).conversion, V4l2Conversion::kUnsupported);
  // Default preference: least work per frame first.
  const auto& t = platform::V4l2FormatTable();
  ASSERT_GE(t.size(), 4u);
  EXPECT_EQ(t[0].fourcc, uint32_t(V4L2_PIX_FMT_GREY));
  EXPECT_EQ(t[1].fourcc, uint32_t(V4L2_PIX_FMT_NV12));
  EXPECT_EQ(t[2].fourcc, uint32_t(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(t[3].fourcc, uint32_t(V4L2_PIX_FMT_MJPEG));
}

TEST(V4l2Formats, NegotiationPicksThePreferredOfferedFormat) {
  // A typical UVC webcam: MJPEG and YUYV.
  const std::vector<uint32_t> uvc = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
  EXPECT_EQ(platform::ChooseV4l2Format(uvc, {}), uint32_t(V4L2_PIX_FMT_YUYV));
  EXPECT_EQ(platform::ChooseV4l2Format(uvc, {V4L2_PIX_FMT_MJPEG}), uint32_t(V4L2_PIX_FMT_MJPEG));
  // A preference for something unsupported is skipped.
  EXPECT_EQ(platform::ChooseV4l2Format(uvc, {V4L2_PIX_FMT_UYVY, V4L2_PIX_FMT_MJPEG}),
            uint32_t(V4L2_PIX_FMT_MJPEG));
  EXPECT_EQ(platform::ChooseV4l2Format({V4L2_PIX_FMT_SRGGB10, V4L2_PIX_FMT_UYVY}, {}), 0u);
  EXPECT_EQ(platform::ChooseV4l2Format({}, {}), 0u);
}

TEST(V4l2Buffers, WrapsGreyNv12AndYuyvWithoutACopy) {
  const uint32_t w = 8, h = 4, bpl = 16;  // padded rows
  std::vector<uint8_t> buf(bpl * h * 2, 7);
  cv::Mat decoded;
  vloc_image im{};
  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_GREY, buf.data(), bpl * h, w, h, bpl, false,
                                          &decoded, &im).ok());
  EXPECT_EQ(im.data, buf.data());  // the mmap'ed buffer itself
  EXPECT_EQ(im.format, VLOC_PIXEL_GRAY8);
  EXPECT_EQ(im.stride, bpl);
  EXPECT_EQ(im.struct_size, sizeof(im));
  EXPECT_TRUE(decoded.empty());

  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_NV12, buf.data(), bpl * h * 3 / 2, w, h, bpl,
                                          false, &decoded, &im).ok());
  EXPECT_EQ(im.format, VLOC_PIXEL_NV12);
  EXPECT_EQ(im.data, buf.data());
  EXPECT_EQ(im.uv_data, buf.data() + bpl * h);
  EXPECT_EQ(im.uv_stride, bpl);

  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_YUYV, buf.data(), bpl * h, w, h, bpl, false,
                                          &decoded, &im).ok());
  EXPECT_EQ(im.format, VLOC_PIXEL_YUYV);
  EXPECT_EQ(im.data, buf.data());
  // bytesperline 0: tightly packed.
  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_YUYV, buf.data(), 2 * w * h, w, h, 0, false,
                                          &decoded, &im).ok());
  EXPECT_EQ(im.stride, 2 * w);
}

TEST(V4l2Buffers, RejectsShortOddAndUnsupportedBuffers) {
  std::vector<uint8_t> buf(1000, 0);
  cv::Mat decoded;
  vloc_image im{};
  Status st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_YUYV, buf.data(), 100, 16, 8, 32, false,
                                          &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("short frame"), std::string::npos) << st.message;
  st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_NV12, buf.data(), 16 * 8, 16, 8, 16, false, &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);  // no room for the UV plane
  st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_YUYV, buf.data(), 1000, 15, 8, 30, false, &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_UNSUPPORTED);
  st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_YUYV, buf.data(), 1000, 16, 8, 8, false, &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_INVALID_ARGUMENT);  // stride shorter than a row
  st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_UYVY, buf.data(), 1000, 16, 8, 32, false, &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_UNSUPPORTED);
  EXPECT_NE(st.message.find("UYVY"), std::string::npos) << st.message;
}

TEST(V4l2Buffers, DecodesMjpeg) {
  cv::Mat img(48, 64, CV_8UC3, cv::Scalar(30, 120, 200));
  std::vector<uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", img, jpg));
  jpg.resize(jpg.size() + 100, 0);  // drivers hand out the whole buffer
  cv::Mat decoded;
  vloc_image im{};
  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_MJPEG, jpg.data(), jpg.size(), 64, 48, 0,
                                          false, &decoded, &im).ok());
  EXPECT_EQ(im.format, VLOC_PIXEL_BGR8);
  EXPECT_EQ(im.width, 64u);
  EXPECT_EQ(im.height, 48u);
  EXPECT_EQ(im.data, decoded.data);
  EXPECT_NEAR(im.data[0], 30, 3);
  EXPECT_NEAR(im.data[2], 200, 3);
  ASSERT_TRUE(platform::ConvertV4l2Buffer(V4L2_PIX_FMT_MJPEG, jpg.data(), jpg.size(), 64, 48, 0,
                                          true, &decoded, &im).ok());
  EXPECT_EQ(im.format, VLOC_PIXEL_GRAY8);
  std::vector<uint8_t> junk(500, 0x55);
  Status st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_MJPEG, junk.data(), junk.size(), 64, 48, 0,
                                          false, &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  junk[0] = 0xFF;
  junk[1] = 0xD8;  // a JPEG start, then garbage
  st = platform::ConvertV4l2Buffer(V4L2_PIX_FMT_MJPEG, junk.data(), junk.size(), 64, 48, 0, false,
                                   &decoded, &im);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("decode"), std::string::npos) << st.message;
}

TEST(V4l2Devices, EnumerationSkipsWhatIsNotACaptureDevice) {
  EXPECT_TRUE(platform::EnumerateV4l2Devices("/nonexistent/vloc").empty());
  const fs::path dir = fs::temp_directory_path() / ("vloc_v4l2_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "video0") << "a regular file";
  std::ofstream(dir / "video1") << "";
  std::ofstream(dir / "videoX") << "";
  fs::create_symlink("/dev/null", dir / "video2");
  EXPECT_TRUE(platform::EnumerateV4l2Devices(dir.string()).empty());
  fs::remove_all(dir);
}

TEST(V4l2Devices, ErrorPaths) {
  platform::V4l2DeviceInfo info;
  Status st = platform::QueryV4l2Device("/dev/null", &info);
  EXPECT_EQ(st.code, VLOC_ERROR_UNSUPPORTED);
  EXPECT_NE(st.message.find("/dev/null is not a V4L2 device (VIDIOC_QUERYCAP"), std::string::npos)
      << st.message;
  st = platform::QueryV4l2Device("/dev/video-vloc-missing", &info);
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  EXPECT_NE(st.message.find("cannot open /dev/video-vloc-missing"), std::string::npos) << st.message;

  platform::V4l2Options o;
  o.device = "/dev/video-vloc-missing";
  platform::V4l2Source missing(o);
  EXPECT_EQ(missing.Open().code, VLOC_ERROR_IO);
  EXPECT_EQ(missing.Start().code, VLOC_ERROR_INVALID_ARGUMENT);
  platform::Frame f;
  platform::NextResult r;
  EXPECT_EQ(missing.Next(&f, 0, &r).code, VLOC_ERROR_INVALID_ARGUMENT);
  missing.Stop();  // harmless
  platform::V4l2ControlInfo ci;
  EXPECT_EQ(missing.QueryControl(V4L2_CID_GAIN, &ci).code, VLOC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(missing.SetGain(1).code, VLOC_ERROR_INVALID_ARGUMENT);

  o.device = "/dev/null";
  platform::V4l2Source null_device(o);
  st = null_device.Open();
  EXPECT_EQ(st.code, VLOC_ERROR_UNSUPPORTED);
  EXPECT_NE(st.message.find("not a V4L2 device"), std::string::npos) << st.message;
  EXPECT_NE(null_device.Describe().find("/dev/null"), std::string::npos);
}

// Needs a camera: streams a few frames from the first capture device.
TEST(V4l2Capture, StreamsFramesFromTheFirstDevice) {
  const std::vector<platform::V4l2DeviceInfo> devices = platform::EnumerateV4l2Devices();
  if (devices.empty()) GTEST_SKIP() << "no V4L2 capture device (/dev/video*) on this machine";
  platform::V4l2Options o;
  o.device = devices[0].path;
  o.width = 640;
  o.height = 480;
  platform::V4l2Source src(o);
  Status st = src.Open();
  if (st.code == VLOC_ERROR_UNSUPPORTED) GTEST_SKIP() << st.message;
  ASSERT_TRUE(st.ok()) << st.message;
  platform::V4l2ControlInfo ci;
  if (src.QueryControl(V4L2_CID_EXPOSURE_AUTO, &ci).ok()) {
    int32_t v = -1;
    EXPECT_TRUE(src.GetControl(V4L2_CID_EXPOSURE_AUTO, &v).ok());
    EXPECT_GE(v, ci.minimum);
    EXPECT_LE(v, ci.maximum);
  }
  ASSERT_TRUE(src.Start().ok());
  int64_t last = -1;
  int frames = 0;
  for (int i = 0; i < 50 && frames < 3; ++i) {
    platform::Frame f;
    platform::NextResult r;
    st = src.Next(&f, 2000, &r);
    ASSERT_TRUE(st.ok()) << st.message;
    if (r != platform::NextResult::kFrame) continue;
    ++frames;
    EXPECT_EQ(f.image.width, src.width());
    EXPECT_GT(f.timestamp_ns, last);
    last = f.timestamp_ns;
  }
  EXPECT_EQ(frames, 3);
  src.Stop();
}

}  // namespace
}  // namespace vloc
