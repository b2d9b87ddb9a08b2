// The libcamera backend: the format table and the error paths always; capture
// only where libcamera lists a camera.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "platform/libcamera/libcamera_source.h"

namespace vloc {
namespace {

using platform::Status;

TEST(LibcameraFormats, MappingFollowsDrmByteOrder) {
  vloc_pixel_format f;
  bool decode = true;
  ASSERT_TRUE(platform::MapLibcameraFormat("R8", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_GRAY8);
  EXPECT_FALSE(decode);
  ASSERT_TRUE(platform::MapLibcameraFormat("NV12", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_NV12);
  ASSERT_TRUE(platform::MapLibcameraFormat("YUYV", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_YUYV);
  // libcamera's RGB888 is DRM_FORMAT_RGB888: B, G, R bytes in memory.
  ASSERT_TRUE(platform::MapLibcameraFormat("RGB888", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_BGR8);
  ASSERT_TRUE(platform::MapLibcameraFormat("BGR888", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_RGB8);
  ASSERT_TRUE(platform::MapLibcameraFormat("XBGR8888", &f, &decode));
  EXPECT_EQ(f, VLOC_PIXEL_RGBA8);
  ASSERT_TRUE(platform::MapLibcameraFormat("MJPEG", &f, &decode));
  EXPECT_TRUE(decode);
  EXPECT_FALSE(platform::MapLibcameraFormat("SRGGB10_CSI2P", &f, &decode));
  EXPECT_FALSE(platform::MapLibcameraFormat("XRGB8888", &f, &decode));  // B, G, R, X: no vloc format
}

TEST(LibcameraCameras, ListingWorksWithOrWithoutCameras) {
  std::vector<platform::LibcameraCameraInfo> cams;
  const Status st = platform::ListLibcameraCameras(&cams);
  ASSERT_TRUE(st.ok()) << st.message;
  for (const auto& c : cams) EXPECT_FALSE(c.id.empty());
  // A second listing reuses the one CameraManager libcamera allows per process.
  std::vector<platform::LibcameraCameraInfo> again;
  ASSERT_TRUE(platform::ListLibcameraCameras(&again).ok());
  EXPECT_EQ(again.size(), cams.size());
}

TEST(LibcameraCameras, ErrorPaths) {
  std::vector<platform::LibcameraCameraInfo> cams;
  ASSERT_TRUE(platform::ListLibcameraCameras(&cams).ok());
  platform::LibcameraOptions o;
  o.camera_id = "/base/no/such/camera@0";
  platform::LibcameraSource src(o);
  const Status st = src.Open();
  EXPECT_EQ(st.code, VLOC_ERROR_IO);
  if (cams.empty()) {
    EXPECT_NE(st.message.find("finds no camera"), std::string::npos) << st.message;
  } else {
    EXPECT_NE(st.message.find("no libcamera camera"), std::string::npos) << st.message;
  }
  EXPECT_EQ(src.Start().code, VLOC_ERROR_INVALID_ARGUMENT);
  platform::Frame f;
  platform::NextResult r;
  EXPECT_EQ(src.Next(&f, 0, &r).code, VLOC_ERROR_INVALID_ARGUMENT);
  src.Stop();
}

TEST(LibcameraCapture, StreamsFramesFromTheFirstCamera) {
  std::vector<platform::LibcameraCameraInfo> cams;
  ASSERT_TRUE(platform::ListLibcameraCameras(&cams).ok());
  if (cams.empty()) GTEST_SKIP() << "libcamera's CameraManager lists no camera on this machine";
  platform::LibcameraOptions o;
  o.width = 640;
  o.height = 480;
  platform::LibcameraSource src(o);
  Status st = src.Open();
  if (st.code == VLOC_ERROR_UNSUPPORTED) GTEST_SKIP() << st.message;
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_TRUE(src.Start().ok());
  int frames = 0;
  int64_t last = -1;
  for (int i = 0; i < 50 && frames < 3; ++i) {
    platform::Frame f;
    platform::NextResult r;
    st = src.Next(&f, 2000, &r);
    ASSERT_TRUE(st.ok()) << st.message;
    if (r != platform::NextResult::kFrame) continue;
    ++frames;
    EXPECT_GT(f.image.width, 0u);
    EXPECT_GT(f.timestamp_ns, last);
    last = f.timestamp_ns;
  }
  EXPECT_EQ(frames, 3);
  src.Stop();
}

}  // namespace
}  // namespace vloc
