// localize_server's request parsing (samples/localize_server/request.h) without
// sockets: httplib::Request built by hand as httplib would fill it.
#include <gtest/gtest.h>

#include <string>

#include "request.h"

namespace vloc_server {
namespace {

// The smallest PNG prefix HeaderSize reads: signature and IHDR with w x h.
std::string PngHeader(uint32_t w, uint32_t h) {
  std::string png("\x89PNG\r\n\x1A\n", 8);
  png += std::string("\x00\x00\x00\x0DIHDR", 8);
  for (uint32_t v : {w, h}) {
    for (int s = 24; s >= 0; s -= 8) png += char((v >> s) & 0xFF);
  }
  png += std::string("\x08\x02\x00\x00\x00", 5);
  png += std::string(4, '\0');
  return png;
}

// A JPEG prefix: SOI, an APP0 segment, then SOF0 with h x w.
std::string JpegHeader(uint32_t w, uint32_t h) {
  std::string j("\xFF\xD8\xFF\xE0\x00\x04zz", 8);
  j += std::string("\xFF\xC0\x00\x11\x08", 5);
  j += char(h >> 8);
  j += char(h & 0xFF);
  j += char(w >> 8);
  j += char(w & 0xFF);
  j += std::string(12, '\0');
  return j;
}

httplib::Request Raw(const std::string& body, const httplib::Params& params) {
  httplib::Request req;
  req.method = "POST";
  req.path = "/localize";
  req.body = body;
  req.params = params;
  req.set_header("Content-Type", "image/png");
  return req;
}

const httplib::Params kIntrinsics = {{"fx", "300"}, {"fy", "310"}, {"cx", "159.5"}, {"cy", "119.5"}};

httplib::Params With(httplib::Params p, const std::string& k, const std::string& v) {
  p.erase(k);
  p.emplace(k, v);
  return p;
}

// Expects a refusal with `code` whose message contains `text`.
void ExpectRefused(const httplib::Request& req, int code, const std::string& text) {
  LocalizeRequest q;
  RequestError e;
  ASSERT_FALSE(ParseLocalizeRequest(req, Limits{}, &q, &e));
  EXPECT_EQ(e.http_status, code) << e.message;
  EXPECT_NE(e.message.find(text), std::string::npos) << e.message;
}

TEST(ServerRequest, ARawPngWithIntrinsics) {
  const std::string png = PngHeader(320, 240);
  const httplib::Request req = Raw(png, kIntrinsics);
  LocalizeRequest q;
  RequestError e;
  ASSERT_TRUE(ParseLocalizeRequest(req, Limits{}, &q, &e)) << e.message;
  EXPECT_EQ(q.kind, ImageKind::kPng);
  EXPECT_EQ(q.width, 320u);
  EXPECT_EQ(q.height, 240u);
  EXPECT_EQ(q.image.size(), png.size());
  EXPECT_EQ(q.image.data(), req.body.data());  // borrowed, not copied
  EXPECT_EQ(q.camera.fx, 300);
  EXPECT_EQ(q.camera.fy, 310);
  EXPECT_EQ(q.camera.cx, 159.5);
  EXPECT_EQ(q.camera.cy, 119.5);
  EXPECT_EQ(q.camera.has_distortion, 0u);
  EXPECT_FALSE(q.has_gravity);
}

TEST(ServerRequest, DistortionAndGravity) {
  httplib::Params p = With(With(kIntrinsics, "k1", "-0.1"), "gravity", "0.1,-9.8,0.2");
  LocalizeRequest q;
  RequestError e;
  ASSERT_TRUE(ParseLocalizeRequest(Raw(JpegHeader(640, 480), p), Limits{}, &q, &e)) << e.message;
  EXPECT_EQ(q.kind, ImageKind::kJpeg);
  EXPECT_EQ(q.width, 640u);
  EXPECT_EQ(q.height, 480u);
  EXPECT_EQ(q.camera.has_distortion, 1u);
  EXPECT_EQ(q.camera.k1, -0.1);
  ASSERT_TRUE(q.has_gravity);
  EXPECT_EQ(q.gravity.kind, VLOC_GRAVITY_ACCELEROMETER);
  EXPECT_EQ(q.gravity.v[1], -9.8);
  p = With(p, "gravity_kind", "direction");
  ASSERT_TRUE(ParseLocalizeRequest(Raw(JpegHeader(640, 480), p), Limits{}, &q, &e)) << e.message;
  EXPECT_EQ(q.gravity.kind, VLOC_GRAVITY_DIRECTION);
}

// map=N and map_only: the hint for a server on several maps, checked against
// the number of maps served.
TEST(ServerRequest, MapHintNamesOneOfTheMapsServed) {
  Limits three;
  three.num_maps = 3;
  LocalizeRequest q;
  RequestError e;
  const std::string png = PngHeader(320, 240);
  ASSERT_TRUE(ParseLocalizeRequest(Raw(png, kIntrinsics), three, &q, &e)) << e.message;
  EXPECT_FALSE(q.has_map_hint);
  ASSERT_TRUE(ParseLocalizeRequest(Raw(png, With(kIntrinsics, "map", "2")), three, &q, &e))
      << e.message;
  ASSERT_TRUE(q.has_map_hint);
  EXPECT_EQ(q.map_hint.struct_size, sizeof(vloc_map_hint));
  EXPECT_EQ(q.map_hint.map_index, 2u);
  EXPECT_EQ(q.map_hint.only, 0u);
  ASSERT_TRUE(ParseLocalizeRequest(
      Raw(png, With(With(kIntrinsics, "map", "1"), "map_only", "1")), three, &q, &e))
      << e.message;
  EXPECT_EQ(q.map_hint.map_index, 1u);
  EXPECT_EQ(q.map_hint.only, 1u);
  for (const char* bad : {"3", "-1", "1.5", "x", "4294967296"}) {
    ASSERT_FALSE(ParseLocalizeRequest(Raw(png, With(kIntrinsics, "map", bad)), three, &q, &e))
        << bad;
    EXPECT_EQ(e.http_status, 400);
    EXPECT_NE(e.message.find("map"), std::string::npos) << e.message;
  }
  ASSERT_FALSE(ParseLocalizeRequest(Raw(png, With(kIntrinsics, "map", "3")), three, &q, &e));
  EXPECT_NE(e.message.find("0 to 2"), std::string::npos) << e.message;
  ExpectRefused(Raw(png, With(kIntrinsics, "map_only", "1")), 400, "map_only needs map=N");
  ExpectRefused(Raw(png, With(With(kIntrinsics, "map", "0"), "map_only", "yes")), 400,
                "map_only must be 0 or 1");
  ExpectRefused(Raw(png, With(kIntrinsics, "map", "1")), 400, "0 to 0");  // one map served
}

TEST(ServerRequest, BadParametersSayWhatToSend) {
  const std::string png = PngHeader(320, 240);
  httplib::Params p = kIntrinsics;
  p.erase("cy");
  ExpectRefused(Raw(png, p), 400, "missing cy: give the intrinsics");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", "abc")), 400, "fx must be a number, not 'abc'");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", "300x")), 400, "fx must be a number");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", std::string("300\0x", 5))), 400, "fx must be a number, not '300?x'");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", "")), 400, "fx must be a number");
  ExpectRefused(Raw(png, With(kIntrinsics, "fy", "nan")), 400, "fy must be a number");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", "1e400")), 400, "fx must be a number");
  ExpectRefused(Raw(png, With(kIntrinsics, "fx", "-1")), 400, "must be positive");
  ExpectRefused(Raw(png, With(kIntrinsics, "p2", "x")), 400, "p2 must be a number");
  for (const char* g : {"1,2", "1,2,3,4", "1,,3", "0,0,0", "1,2,inf", "a,b,c", ",1,2", "1,2,3 "}) {
    ExpectRefused(Raw(png, With(kIntrinsics, "gravity", g)), 400, "gravity must be x,y,z");
  }
  ExpectRefused(Raw(png, With(With(kIntrinsics, "gravity", "0,-9.8,0"), "gravity_kind", "up")), 400,
                "gravity_kind must be accelerometer or direction");
  // A quoted value stays printable and short.
  LocalizeRequest q;
  RequestError e;
  ASSERT_FALSE(ParseLocalizeRequest(Raw(png, With(kIntrinsics, "fx", std::string(500, '\xC3'))), Limits{}, &q, &e));
  EXPECT_LT(e.message.size(), 120u) << e.message;
  EXPECT_EQ(e.message.find('\xC3'), std::string::npos);
}

TEST(ServerRequest, ImagesThatAreNotJpegOrPngOrTooLarge) {
  ExpectRefused(Raw("", kIntrinsics), 400, "no image");
  ExpectRefused(Raw("GIF89a", kIntrinsics), 400, "neither JPEG nor PNG");
  ExpectRefused(Raw(PngHeader(320, 240).substr(0, 20), kIntrinsics), 400, "cannot read the image size from its PNG");
  ExpectRefused(Raw(std::string("\xFF\xD8\xFF\xE0\x00\x04zz\xFF\xD9", 10), kIntrinsics), 400,
                "cannot read the image size from its JPEG");
  ExpectRefused(Raw(PngHeader(0, 240), kIntrinsics), 400, "cannot read the image size");
  ExpectRefused(Raw(PngHeader(9000, 10), kIntrinsics), 413, "the image is 9000x10 pixels; the limit is 8192");
  ExpectRefused(Raw(JpegHeader(100, 65535), kIntrinsics), 413, "100x65535");
  // A degenerate but nonzero size passes here: the SDK decides (422 from it).
  LocalizeRequest q;
  RequestError e;
  EXPECT_TRUE(ParseLocalizeRequest(Raw(JpegHeader(1920, 1), kIntrinsics), Limits{}, &q, &e)) << e.message;
}

TEST(ServerRequest, MultipartTakesTheImageFieldAndFormParameters) {
  httplib::Request req;
  req.method = "POST";
  req.set_header("Content-Type", "multipart/form-data; boundary=xyz");
  req.files.emplace("fx", httplib::MultipartFormData{"fx", "300", "", ""});
  req.files.emplace("fy", httplib::MultipartFormData{"fy", "300", "", ""});
  req.files.emplace("cx", httplib::MultipartFormData{"cx", "10", "", ""});
  req.files.emplace("cy", httplib::MultipartFormData{"cy", "10", "", ""});
  ExpectRefused(req, 400, "field 'image'");
  req.files.emplace("image", httplib::MultipartFormData{"image", PngHeader(64, 48), "a.png", "image/png"});
  // A query parameter wins over a form field.
  req.params.emplace("cx", "31.5");
  LocalizeRequest q;
  RequestError e;
  ASSERT_TRUE(ParseLocalizeRequest(req, Limits{}, &q, &e)) << e.message;
  EXPECT_EQ(q.width, 64u);
  EXPECT_EQ(q.camera.cx, 31.5);
  EXPECT_EQ(q.camera.cy, 10);
  EXPECT_EQ(q.image.data(), req.files.find("image")->second.content.data());
}

TEST(ServerRequest, SdkStatusesMapToHttpCodes) {
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_OK), 200);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_NOT_LOCALISED), 200);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_ERROR_INVALID_ARGUMENT), 422);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_ERROR_UNSUPPORTED), 422);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_ERROR_OUT_OF_MEMORY), 503);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_ERROR_INTERNAL), 500);
  EXPECT_EQ(HttpStatusForVlocStatus(VLOC_ERROR_IO), 500);
  EXPECT_EQ(HttpStatusForVlocStatus(static_cast<vloc_status>(999)), 500);
}

}  // namespace
}  // namespace vloc_server
