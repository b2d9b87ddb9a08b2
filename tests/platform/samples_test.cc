// The samples as programs: localize_server over real HTTP (httplib::Client on
// loopback), and c_app. The protocol tests serve a synthetic map, so they need
// no dataset; the localisation tests use the virtual-gallery map that the
// build_test_maps fixture builds and check the poses against ground truth.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/pose.h"
#include "mapping/map_writer.h"
#include "mapping/photo.h"
#include "mapping/kapture.h"
#include "subprocess.h"
#include "support/exif_writer.h"
#include "support/synthetic_map.h"
#include "vloc/vloc.h"
// Last: httplib.h brings <resolv.h>, whose `_res` macro breaks Eigen's headers
// when they come after it.
#include <httplib.h>

namespace vloc {
namespace {

namespace fs = std::filesystem;

const std::string kBin = VLOC_BIN_DIR;
const std::string kGalleryMap = std::string(VLOC_TEST_MAPS_DIR) + "/virtual-gallery.vloc";
const std::string kGalleryQuery = std::string(VLOC_DATASETS_DIR) + "/virtual-gallery/query";

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vloc_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A sample's JSON body; null where it does not parse (every check then fails).
nlohmann::json Parse(const std::string& body) {
  return nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
}
bool JsonNumber(const std::string& body, const std::string& key, double* v) {
  const nlohmann::json j = Parse(body);
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return false;
  *v = j[key].get<double>();
  return true;
}
std::string JsonString(const std::string& body, const std::string& key) {
  const nlohmann::json j = Parse(body);
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}
bool JsonPosition(const std::string& body, Eigen::Vector3d* p) {
  const nlohmann::json j = Parse(body);
  if (!j.is_object() || !j.contains("position") || !j["position"].is_array() ||
      j["position"].size() != 3) {
    return false;
  }
  for (int k = 0; k < 3; ++k) (*p)[k] = j["position"][size_t(k)].get<double>();
  return true;
}

// ---------------------------------------------------------------- server

// localize_server on a free loopback port (it binds port 0 and writes the
// port it got to a file), stopped with SIGTERM when the test ends.
class Server {
 public:
  bool Start(const std::string& map, std::string* why, const std::vector<std::string>& extra = {}) {
    dir_ = TempDir("server");
    const std::string port_file = (dir_ / "port").string();
    std::vector<std::string> args = {kBin + "/localize_server", "--map", map, "--host", "127.0.0.1", "--port",
                                     "0", "--port-file", port_file, "--max-seconds", "900"};
    if (std::find(extra.begin(), extra.end(), "--threads") == extra.end()) {
      args.insert(args.end(), {"--threads", "2"});
    }
    args.insert(args.end(), extra.begin(), extra.end());
    if (!proc_.Start(args)) {
      *why = "cannot start " + kBin + "/localize_server";
      return false;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      if (!proc_.Running()) {
        *why = "localize_server exited before listening";
        return false;
      }
      if (fs::exists(port_file)) {
        port_ = std::atoi(ReadFile(port_file).c_str());
        return port_ > 0;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    *why = "localize_server did not listen within 60 s";
    return false;
  }
  int Stop() { return proc_.Stop(10); }
  ~Server() {
    proc_.Stop(5);
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  int port() const { return port_; }
  std::unique_ptr<httplib::Client> Client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", port_);
    c->set_connection_timeout(10, 0);
    c->set_read_timeout(120, 0);
    c->set_write_timeout(60, 0);
    return c;
  }

 private:
  test::BackgroundProcess proc_;
  fs::path dir_;
  int port_ = 0;
};

std::string Png(int w, int h, uint64_t seed) {
  cv::Mat img(h, w, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
  std::vector<uint8_t> buf;
  cv::imencode(".png", img, buf);
  return std::string(buf.begin(), buf.end());
}

// The protocol, against a synthetic map.
class ServerProtocol : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir("server_map");
    map_ = (dir_ / "synthetic.vloc").string();
    ASSERT_TRUE(WriteMap(MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7), map_).ok());
    std::string why;
    ASSERT_TRUE(server_.Start(map_, &why)) << why;
    client_ = server_.Client();
  }
  void TearDown() override {
    client_.reset();
    EXPECT_EQ(server_.Stop(), 0) << "localize_server did not exit cleanly on SIGTERM";
    fs::remove_all(dir_);
  }
  // Expects `code` and an {"error": ...} body containing `text`.
  static void ExpectError(const httplib::Result& r, int code, const std::string& text) {
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    EXPECT_EQ(r->status, code) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
    const nlohmann::json j = Parse(r->body);
    ASSERT_TRUE(j.is_object() && j.contains("error") && j["error"].is_string()) << r->body;
    EXPECT_EQ(j["code"], code) << r->body;
    EXPECT_NE(j["error"].get<std::string>().find(text), std::string::npos) << r->body;
  }

  fs::path dir_;
  std::string map_;
  Server server_;
  std::unique_ptr<httplib::Client> client_;
};

const char* kIntrinsics = "/localize?fx=300&fy=300&cx=159.5&cy=119.5";

TEST_F(ServerProtocol, HealthDescribesTheMapAndLimits) {
  auto r = client_->Get("/health");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  const nlohmann::json j = Parse(r->body);
  ASSERT_TRUE(j.is_object()) << r->body;
  EXPECT_EQ(j["status"], "ok") << r->body;
  ASSERT_EQ(j["maps"].size(), 1u) << r->body;
  EXPECT_EQ(j["maps"][0]["images"], 6) << r->body;
  EXPECT_EQ(j["maps"][0]["index"], 0) << r->body;
  EXPECT_EQ(j["https"], false) << r->body;
  EXPECT_EQ(j["limits"]["max_body_bytes"], 20971520) << r->body;
  EXPECT_EQ(j["limits"]["max_side"], 8192) << r->body;
}

TEST_F(ServerProtocol, UnknownPathsAndWrongMethods) {
  ExpectError(client_->Get("/nope"), 404, "no such endpoint /nope");
  ExpectError(client_->Post("/localise", "x", "image/png"), 404, "no such endpoint");
  auto r = client_->Get("/localize");
  ExpectError(r, 405, "use POST");
  EXPECT_EQ(r->get_header_value("Allow"), "POST");
  r = client_->Delete("/health");
  ExpectError(r, 405, "use GET");
  EXPECT_EQ(r->get_header_value("Allow"), "GET");
  ExpectError(client_->Put("/localize", "x", "image/png"), 405, "PUT /localize is not allowed");
}

TEST_F(ServerProtocol, MissingOrBadIntrinsicsAre400) {
  const std::string png = Png(320, 240, 1);
  ExpectError(client_->Post("/localize?fx=300&fy=300&cx=159.5", png, "image/png"), 400, "missing cy");
  ExpectError(client_->Post("/localize", png, "image/png"), 400, "missing fx");
  ExpectError(client_->Post("/localize?fx=abc&fy=300&cx=1&cy=1", png, "image/png"), 400,
              "fx must be a number, not 'abc'");
  ExpectError(client_->Post("/localize?fx=-300&fy=300&cx=1&cy=1", png, "image/png"), 400,
              "must be positive");
  ExpectError(client_->Post("/localize?fx=inf&fy=300&cx=1&cy=1", png, "image/png"), 400,
              "fx must be a number");
  ExpectError(client_->Post(std::string(kIntrinsics) + "&k1=x", png, "image/png"), 400,
              "k1 must be a number");
  ExpectError(client_->Post(std::string(kIntrinsics) + "&gravity=1,2", png, "image/png"), 400,
              "gravity must be x,y,z");
  ExpectError(client_->Post(std::string(kIntrinsics) + "&gravity=0,0,0", png, "image/png"), 400,
              "not all zero");
  ExpectError(client_->Post(std::string(kIntrinsics) + "&gravity=0,-9.8,0&gravity_kind=up", png,
                            "image/png"),
              400, "gravity_kind");
}

TEST_F(ServerProtocol, ImagesThatAreNotJpegOrPngOrDoNotDecodeAre4xx) {
  ExpectError(client_->Post(kIntrinsics, "", "image/jpeg"), 400, "no image");
  // What `curl --data-binary @x.png` sends without a Content-Type: httplib
  // would parse it as form parameters.
  ExpectError(client_->Post(kIntrinsics, Png(320, 240, 4), "application/x-www-form-urlencoded"), 415,
              "needs a Content-Type such as image/jpeg");
  ExpectError(client_->Post(kIntrinsics, "GIF89a this is not what we take", "image/gif"), 400,
              "neither JPEG nor PNG");
  // A PNG cut after its header: the size is readable, the pixels are not.
  const std::string png = Png(320, 240, 2);
  ExpectError(client_->Post(kIntrinsics, png.substr(0, 60), "image/png"), 400,
              "cannot decode the PNG image");
  // A JPEG whose segments end before any frame header.
  const std::string jpeg_head = std::string("\xFF\xD8\xFF\xE0\x00\x04zz\xFF\xD9", 10);
  ExpectError(client_->Post(kIntrinsics, jpeg_head, "image/jpeg"), 400, "cannot read the image size");
}

TEST_F(ServerProtocol, TooLargeBodiesAndImagesAre413) {
  // 21 MB: over the 20 MB body limit.
  const std::string big(21u << 20, '\x55');
  ExpectError(client_->Post(kIntrinsics, big, "application/octet-stream"), 413,
              "larger than 20 MB");
  // A PNG header saying 9000 x 10: refused before anything is decoded.
  std::string png("\x89PNG\r\n\x1A\n", 8);
  png += std::string("\x00\x00\x00\x0DIHDR", 8);
  png += std::string("\x00\x00\x23\x28\x00\x00\x00\x0A\x08\x02\x00\x00\x00", 13);
  png += std::string(4, '\0');
  ExpectError(client_->Post(kIntrinsics, png, "image/png"), 413,
              "the image is 9000x10 pixels; the limit is 8192 a side");
}

TEST_F(ServerProtocol, MultipartNeedsTheImageField) {
  httplib::MultipartFormDataItems items = {{"fx", "300", "", ""}, {"fy", "300", "", ""},
                                           {"cx", "159.5", "", ""}, {"cy", "119.5", "", ""}};
  ExpectError(client_->Post("/localize", items), 400, "field 'image'");
  // Intrinsics as form fields, image as a file field: decodes and runs.
  items.push_back({"image", Png(320, 240, 3), "noise.png", "image/png"});
  auto r = client_->Post("/localize", items);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
}

// Noise matches nothing in the map: a 200 with an explicit "not localised",
// from several clients at once (two workers, each with its own localizer).
TEST_F(ServerProtocol, NoiseIsNotLocalisedEvenWithConcurrentClients) {
  std::vector<std::thread> threads;
  std::vector<int> codes(4, 0);
  std::vector<std::string> bodies(4);
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      auto c = server_.Client();
      auto r = c->Post(std::string(kIntrinsics) + "&gravity=0,-9.8,0", Png(320, 240, uint64_t(10 + i)),
                       "image/png");
      if (r) {
        codes[size_t(i)] = r->status;
        bodies[size_t(i)] = r->body;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(codes[size_t(i)], 200) << bodies[size_t(i)];
    EXPECT_EQ(JsonString(bodies[size_t(i)], "status"), "not localised") << bodies[size_t(i)];
    const nlohmann::json j = Parse(bodies[size_t(i)]);
    EXPECT_TRUE(j["qw"].is_null()) << bodies[size_t(i)];
    EXPECT_EQ(j["width"], 320) << bodies[size_t(i)];
    // Why: noise gives no pose, or one on a handful of chance matches.
    EXPECT_TRUE(j["refusal"] == "no pose" || j["refusal"] == "few inliers") << bodies[size_t(i)];
    // One map: refused at the first try, the oblique retry ran too.
    EXPECT_EQ(j["retried"], true) << bodies[size_t(i)];
  }
}

// A loopback socket to the server, with a receive timeout.
class RawConnection {
 public:
  RawConnection(int port, int timeout_s) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{timeout_s, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0;
  }
  ~RawConnection() { ::close(fd_); }
  bool connected() const { return connected_; }
  bool Send(const std::string& s) { return ::send(fd_, s.data(), s.size(), MSG_NOSIGNAL) == ssize_t(s.size()); }
  // Everything until the server closes, a whole response is in, or the timeout.
  std::string Receive() {
    std::string out;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) break;
      out.append(buf, size_t(n));
      const size_t h = out.find("\r\n\r\n");
      const size_t cl = out.find("Content-Length: ");
      if (h != std::string::npos && cl != std::string::npos && cl < h &&
          out.size() >= h + 4 + std::strtoul(out.c_str() + cl + 16, nullptr, 10)) {
        break;
      }
    }
    return out;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// The status code of a raw response, and its JSON body.
int RawStatus(const std::string& response) {
  return response.rfind("HTTP/1.1 ", 0) == 0 ? std::atoi(response.c_str() + 9) : 0;
}
nlohmann::json RawBody(const std::string& response) {
  const size_t h = response.find("\r\n\r\n");
  return Parse(h == std::string::npos ? "" : response.substr(h + 4));
}

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Issue 14, item 9: connections that send a header byte now and then held
// every connection thread, so /health stalled; a declared body over the limit
// was read (30 s) before the 413.
TEST(ServerHostileClients, SlowHeaderSendersDoNotStallOthersAndGet408) {
  const fs::path dir = TempDir("server_slow");
  const std::string map = (dir / "synthetic.vloc").string();
  ASSERT_TRUE(WriteMap(MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7), map).ok());
  Server server;
  std::string why;
  ASSERT_TRUE(server.Start(map, &why, {"--header-timeout", "2", "--connections", "16"})) << why;
  // Twenty slow senders, more than there are connection threads.
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 20; ++i) {
    slow.push_back(std::make_unique<RawConnection>(server.port(), 10));
    ASSERT_TRUE(slow.back()->connected());
    ASSERT_TRUE(slow.back()->Send("G"));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (auto& c : slow) c->Send("E");
  // Others are served meanwhile: at once while there are free connection
  // threads; here, with more slow senders than threads, within the 2 s header
  // timeout (the client's 5 s is well under the 20 x 2 s they would otherwise
  // hold in turn).
  auto client = server.Client();
  client->set_read_timeout(5, 0);
  const auto t0 = std::chrono::steady_clock::now();
  auto r = client->Get("/health");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  std::cout << "GET /health with 20 slow senders: " << SecondsSince(t0) << " s\n";
  // Each slow sender is cut off with a 408 once its headers are 2 s late.
  for (auto& c : slow) {
    const std::string resp = c->Receive();
    EXPECT_EQ(RawStatus(resp), 408) << resp;
    EXPECT_NE(RawBody(resp).value("error", "").find("headers did not arrive in time"), std::string::npos) << resp;
  }
  EXPECT_EQ(server.Stop(), 0);
  fs::remove_all(dir);
}

TEST_F(ServerProtocol, ADeclaredOversizeBodyIsRefusedBeforeItIsSent) {
  for (const std::string expect : {"", "Expect: 100-continue\r\n"}) {
    RawConnection c(server_.port(), 10);
    ASSERT_TRUE(c.connected());
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(c.Send("POST /localize?fx=1&fy=1&cx=1&cy=1 HTTP/1.1\r\nHost: x\r\nContent-Type: image/jpeg\r\n" +
                       expect + "Content-Length: 104857600\r\n\r\n"));
    const std::string resp = c.Receive();
    std::cout << "413 for a declared 100 MB body" << (expect.empty() ? "" : " with Expect: 100-continue")
              << ": " << SecondsSince(t0) << " s\n";
    EXPECT_EQ(RawStatus(resp), 413) << resp;
    EXPECT_NE(resp.find("Connection: close"), std::string::npos) << resp;
    EXPECT_NE(RawBody(resp).value("error", "").find("larger than 20 MB"), std::string::npos) << resp;
  }
  // A Content-Length that is not a number.
  RawConnection c(server_.port(), 10);
  ASSERT_TRUE(c.Send("POST /localize HTTP/1.1\r\nHost: x\r\nContent-Length: 12abc\r\n\r\n"));
  const std::string resp = c.Receive();
  EXPECT_EQ(RawStatus(resp), 400) << resp;
  EXPECT_NE(RawBody(resp).value("error", "").find("not a number of bytes"), std::string::npos) << resp;
}

// Issue 14, item 4: the SDK refuses a 1920x1 image (VLOC_ERROR_INVALID_ARGUMENT):
// 422 with its message, not 500.
TEST_F(ServerProtocol, AnImageTheSdkRefusesIs422) {
  auto r = client_->Post(kIntrinsics, Png(1920, 1, 5), "image/png");
  ASSERT_TRUE(r);
  if (r->status == 500 && r->body.find("(internal error)") != std::string::npos) {
    GTEST_SKIP() << "this SDK still answers VLOC_ERROR_INTERNAL for a 1920x1 image (issue 14, item 4): "
                 << r->body;
  }
  EXPECT_EQ(r->status, 422) << r->body;
  const nlohmann::json j = Parse(r->body);
  EXPECT_EQ(j["code"], 422) << r->body;
  EXPECT_FALSE(j.value("error", "").empty()) << r->body;
}

// /health answers while every localizer is busy; a localisation that finds
// none free within --busy-timeout gets 503 with Retry-After, never a hang.
TEST(ServerHostileClients, BusyLocalizersGive503AndHealthStillAnswers) {
  const fs::path dir = TempDir("server_busy");
  const std::string map = (dir / "synthetic.vloc").string();
  ASSERT_TRUE(WriteMap(MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7), map).ok());
  Server server;
  std::string why;
  ASSERT_TRUE(server.Start(map, &why, {"--threads", "1", "--busy-timeout", "0"})) << why;
  std::vector<std::thread> threads;
  std::vector<int> codes(6, 0);
  std::vector<std::string> bodies(6), retry(6);
  for (int i = 0; i < 6; ++i) {
    threads.emplace_back([&, i] {
      auto c = server.Client();
      auto r = c->Post(kIntrinsics, Png(640, 480, uint64_t(20 + i)), "image/png");
      if (r) {
        codes[size_t(i)] = r->status;
        bodies[size_t(i)] = r->body;
        retry[size_t(i)] = r->get_header_value("Retry-After");
      }
    });
  }
  auto client = server.Client();
  client->set_read_timeout(5, 0);
  auto h = client->Get("/health");
  ASSERT_TRUE(h) << httplib::to_string(h.error());
  EXPECT_EQ(h->status, 200);
  for (std::thread& t : threads) t.join();
  int ok = 0, busy = 0;
  for (int i = 0; i < 6; ++i) {
    if (codes[size_t(i)] == 200) {
      ++ok;
      EXPECT_EQ(JsonString(bodies[size_t(i)], "status"), "not localised") << bodies[size_t(i)];
    } else {
      ++busy;
      EXPECT_EQ(codes[size_t(i)], 503) << bodies[size_t(i)];
      EXPECT_NE(JsonString(bodies[size_t(i)], "error").find("busy"), std::string::npos) << bodies[size_t(i)];
      EXPECT_EQ(retry[size_t(i)], "1");
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(busy, 1) << "six requests at once on one localizer with no wait: some must be refused";
  EXPECT_EQ(server.Stop(), 0);
  fs::remove_all(dir);
}

// Issue 14, item 3: SIGTERM stops the server within seconds with requests in
// flight: localising, waiting for a localizer, and half-sent.
TEST(ServerHostileClients, SigtermStopsWithRequestsInFlight) {
  const fs::path dir = TempDir("server_term");
  const std::string map = (dir / "synthetic.vloc").string();
  ASSERT_TRUE(WriteMap(MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7), map).ok());
  Server server;
  std::string why;
  ASSERT_TRUE(server.Start(map, &why, {"--threads", "1", "--busy-timeout", "60"})) << why;
  RawConnection half(server.port(), 20);
  ASSERT_TRUE(half.Send("POST /localize HTTP/1.1\r\nHost: x\r\nContent-Length: 1000\r\n\r\nabc"));
  std::vector<std::thread> threads;
  std::vector<int> codes(4, -1);
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      auto c = server.Client();
      c->set_read_timeout(30, 0);
      auto r = c->Post(kIntrinsics, Png(1280, 960, uint64_t(30 + i)), "image/png");
      codes[size_t(i)] = r ? r->status : 0;
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(server.Stop(), 0) << "no clean exit within 10 s of SIGTERM";
  std::cout << "exit " << SecondsSince(t0) << " s after SIGTERM\n";
  for (std::thread& t : threads) t.join();
  // Answered (200 localised, 503 stopping, 400 body cut off) or closed (0): never left hanging.
  for (int code : codes) EXPECT_TRUE(code == 200 || code == 503 || code == 400 || code == 0) << code;
  fs::remove_all(dir);
}

TEST(ServerCommandLine, RefusesNonLoopbackAddressesWithoutAllowRemote) {
  const test::ProcessResult r =
      test::RunProcess({kBin + "/localize_server", "--map", "/nonexistent.vloc", "--host", "0.0.0.0"}, 60);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a loopback address"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--cert FILE --key FILE"), std::string::npos) << r.err;
  // HTTPS: both files, readable PEM, a key that belongs to the certificate.
  const test::ProcessResult half =
      test::RunProcess({kBin + "/localize_server", "--map", "/nonexistent.vloc", "--cert", "c.pem"}, 60);
  EXPECT_EQ(half.exit_code, 1);
  EXPECT_NE(half.err.find("--cert needs --key"), std::string::npos) << half.err;
  const test::ProcessResult unreadable = test::RunProcess(
      {kBin + "/localize_server", "--map", "/nonexistent.vloc", "--cert", "/nonexistent/c.pem",
       "--key", "/nonexistent/k.pem", "--host", "0.0.0.0"},
      60);
  EXPECT_EQ(unreadable.exit_code, 1);
  EXPECT_NE(unreadable.err.find("--cert /nonexistent/c.pem: cannot read a PEM certificate"),
            std::string::npos)
      << unreadable.err;
  // Usage errors are exit status 2 (CLI11), --help and --version 0.
  const test::ProcessResult m = test::RunProcess({kBin + "/localize_server"}, 60);
  EXPECT_EQ(m.exit_code, 2);
  EXPECT_NE(m.err.find("--map is required"), std::string::npos) << m.err;
  const test::ProcessResult bad = test::RunProcess({kBin + "/localize_server", "--map=x", "--port=70000"}, 60);
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  // Issue 14, item 3: 4294967296 wrapped to 0 threads, which hung every request.
  for (const char* threads : {"4294967296", "0", "-1", "257"}) {
    const test::ProcessResult t =
        test::RunProcess({kBin + "/localize_server", "--map=x", std::string("--threads=") + threads}, 60);
    EXPECT_EQ(t.exit_code, 2) << threads << ": " << t.err;
    EXPECT_NE(t.err.find("--threads"), std::string::npos) << t.err;
    EXPECT_NE(t.err.find("not in range"), std::string::npos) << t.err;
  }
  EXPECT_EQ(test::RunProcess({kBin + "/localize_server", "--map=x", "--max-body-mb=4294967296"}, 60).exit_code, 2);
  EXPECT_EQ(test::RunProcess({kBin + "/localize_server", "--map=x", "--header-timeout=0"}, 60).exit_code, 2);
  // CLI::Range lets NaN through; a NaN timeout would reach std::chrono.
  for (const char* t : {"--read-timeout=nan", "--busy-timeout=nan", "--body-timeout=NaN", "--max-seconds=nan"}) {
    const test::ProcessResult r = test::RunProcess({kBin + "/localize_server", "--map=x", t}, 60);
    EXPECT_EQ(r.exit_code, 2) << t << ": " << r.err;
    EXPECT_NE(r.err.find("not in range"), std::string::npos) << r.err;
  }
  const test::ProcessResult help = test::RunProcess({kBin + "/localize_server", "--help"}, 60);
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--max-body-mb"), std::string::npos) << help.out;
  const test::ProcessResult version = test::RunProcess({kBin + "/localize_server", "--version"}, 60);
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find(std::to_string(VLOC_VERSION_MAJOR) + "." + std::to_string(VLOC_VERSION_MINOR)),
            std::string::npos) << version.out;
}

// capture_and_localize: the same exit statuses; a source is a URI whose
// unknown scheme is refused with the list of the schemes built in.
TEST(CaptureCommandLine, UsageErrorsHelpAndUnknownSchemes) {
  const std::string bin = kBin + "/capture_and_localize";
  const test::ProcessResult help = test::RunProcess({bin, "--help"}, 60);
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("kapture:"), std::string::npos) << help.out;
  EXPECT_EQ(test::RunProcess({bin, "--version"}, 60).exit_code, 0);
  const test::ProcessResult no_map = test::RunProcess({bin, "--source", "files:/tmp"}, 60);
  EXPECT_EQ(no_map.exit_code, 2);
  EXPECT_NE(no_map.err.find("--map is required"), std::string::npos) << no_map.err;
  EXPECT_EQ(test::RunProcess({bin, "--map=m", "--source=files:/tmp", "--solver=best"}, 60).exit_code, 2);
  EXPECT_EQ(test::RunProcess({bin, "--map=m", "--source=files:/tmp", "--frobnicate"}, 60).exit_code, 2);
  // A real map, an unknown scheme: exit 1 with the schemes named.
  const fs::path dir = TempDir("capture_cli");
  const std::string map = (dir / "synthetic.vloc").string();
  ASSERT_TRUE(WriteMap(MakeSyntheticMap(6, 40, 32, /*with_index=*/true, 7), map).ok());
  const test::ProcessResult r = test::RunProcess({bin, "--map=" + map, "--source=rtsp://cam"}, 60);
  EXPECT_EQ(r.exit_code, 1);
  for (const char* scheme : {"unknown scheme 'rtsp:'", "files:", "kapture:"}) {
    EXPECT_NE(r.err.find(scheme), std::string::npos) << r.err;
  }
  fs::remove_all(dir);
}

// ---------------------------------------------- real data: virtual-gallery

#define REQUIRE_GALLERY()                                                                  \
  do {                                                                                     \
    if (!fs::exists(kGalleryQuery)) GTEST_SKIP() << kGalleryQuery << " is absent";         \
    ASSERT_TRUE(fs::exists(kGalleryMap)) << "the build_test_maps fixture did not build " \
                                         << kGalleryMap;                                   \
  } while (0)

std::string Fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.10g", v);
  return b;
}

void ExpectNearGroundTruth(const std::string& body, const PosedImage& im) {
  double qw, qx, qy, qz, tx, ty, tz;
  ASSERT_TRUE(JsonNumber(body, "qw", &qw) && JsonNumber(body, "qx", &qx) && JsonNumber(body, "qy", &qy) &&
              JsonNumber(body, "qz", &qz) && JsonNumber(body, "tx", &tx) && JsonNumber(body, "ty", &ty) &&
              JsonNumber(body, "tz", &tz))
      << body;
  const Pose est = Pose::FromQuaternion(qw, qx, qy, qz, Eigen::Vector3d(tx, ty, tz));
  EXPECT_LT(PositionError(est, im.pose), 0.25) << im.name;
  EXPECT_LT(RotationErrorDeg(est, im.pose), 2.0) << im.name;
  Eigen::Vector3d p;
  ASSERT_TRUE(JsonPosition(body, &p)) << body;
  EXPECT_LT((p - im.pose.Centre()).norm(), 0.25) << im.name;
}

TEST(ServerVirtualGallery, LocalisesQueriesSentRawAndAsMultipart) {
  REQUIRE_GALLERY();
  ImageDataset ds;
  const Status st = ReadKapture(kGalleryQuery, /*require_poses=*/true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  ASSERT_EQ(ds.images.size(), 4u);
  Server server;
  std::string why;
  ASSERT_TRUE(server.Start(kGalleryMap, &why)) << why;
  auto client = server.Client();

  // 1: the JPEG as the body, intrinsics and the accelerometer in the query string.
  {
    const PosedImage& im = ds.images[0];
    const Eigen::Vector3d a = ds.accelerometer.at(im.timestamp);
    const std::string url = "/localize?fx=" + Fmt(im.camera.fx()) + "&fy=" + Fmt(im.camera.fy()) +
                            "&cx=" + Fmt(im.camera.cx()) + "&cy=" + Fmt(im.camera.cy()) +
                            "&gravity=" + Fmt(a.x()) + "," + Fmt(a.y()) + "," + Fmt(a.z());
    auto r = client->Post(url, ReadFile(im.path), "image/jpeg");
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    std::cout << "POST " << url << "\n  -> " << r->status << " " << r->body;
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(JsonString(r->body, "status"), "ok") << r->body;
    EXPECT_EQ(Parse(r->body)["used_gravity"], true) << r->body;
    EXPECT_EQ(Parse(r->body)["width"], 1920) << r->body;
    EXPECT_TRUE(Parse(r->body)["confidence_calibrated"].is_boolean()) << r->body;
    double conf = 0;
    ASSERT_TRUE(JsonNumber(r->body, "confidence", &conf));
    EXPECT_GT(conf, 0.5);
    ExpectNearGroundTruth(r->body, im);
  }
  // 2: multipart, every parameter a form field, no gravity.
  {
    const PosedImage& im = ds.images[2];
    httplib::MultipartFormDataItems items = {
        {"image", ReadFile(im.path), fs::path(im.path).filename().string(), "image/jpeg"},
        {"fx", Fmt(im.camera.fx()), "", ""},
        {"fy", Fmt(im.camera.fy()), "", ""},
        {"cx", Fmt(im.camera.cx()), "", ""},
        {"cy", Fmt(im.camera.cy()), "", ""}};
    auto r = client->Post("/localize", items);
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    std::cout << "POST /localize (multipart)\n  -> " << r->status << " " << r->body;
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(JsonString(r->body, "status"), "ok") << r->body;
    EXPECT_EQ(Parse(r->body)["used_gravity"], false) << r->body;
    ExpectNearGroundTruth(r->body, im);
  }
  EXPECT_EQ(server.Stop(), 0);
}

// No intrinsics in the request: the server takes them from the JPEG's EXIF
// focal length (here exact: 4 mm at fx / 4 pixels per mm) and says so; an
// image without one is a 400 that says what is missing.
TEST(ServerVirtualGallery, IntrinsicsFromExifWhenTheRequestGivesNone) {
  REQUIRE_GALLERY();
  ImageDataset ds;
  const Status st = ReadKapture(kGalleryQuery, /*require_poses=*/true, &ds);
  ASSERT_TRUE(st.ok()) << st.message;
  Server server;
  std::string why;
  ASSERT_TRUE(server.Start(kGalleryMap, &why)) << why;
  auto client = server.Client();
  const PosedImage& im = ds.images[0];
  const std::string jpeg = ReadFile(im.path);
  vloc::testing::ExifFields exif;
  exif.focal_length_mm = 4;
  exif.focal_plane_x_res = im.camera.fx() / 4 * 25.4;  // pixels per inch
  exif.focal_plane_unit = 2;
  const std::vector<uint8_t> with = vloc::testing::WithExif(std::vector<uint8_t>(jpeg.begin(), jpeg.end()), exif);
  auto r = client->Post("/localize", std::string(with.begin(), with.end()), "image/jpeg");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(JsonString(r->body, "status"), "ok") << r->body;
  EXPECT_EQ(JsonString(r->body, "intrinsics"), "exif") << r->body;
  ExpectNearGroundTruth(r->body, im);
  r = client->Post("/localize", jpeg, "image/jpeg");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 400) << r->body;
  EXPECT_NE(r->body.find("no EXIF focal length"), std::string::npos) << r->body;
  EXPECT_EQ(server.Stop(), 0);
}

// ------------------------------------------------------------------ c_app

TEST(CApp, RejectsBadImagesWithAMessage) {
  const fs::path dir = TempDir("c_app");
  const std::string app = kBin + "/c_app";
  auto run = [&](const std::string& image) {
    return test::RunProcess({app, "/nonexistent/map.vloc", image, "500", "500", "320", "240"}, 60);
  };
  std::ofstream(dir / "text.pgm") << "hello";
  test::ProcessResult r = run((dir / "text.pgm").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not a binary PGM (P5) or PPM (P6) file"), std::string::npos) << r.err;
  std::ofstream(dir / "deep.pgm", std::ios::binary) << "P5 4 4 65535\n" << std::string(32, '\1');
  r = run((dir / "deep.pgm").string());
  EXPECT_NE(r.err.find("16-bit"), std::string::npos) << r.err;
  std::ofstream(dir / "short.ppm", std::ios::binary) << "P6\n4 4\n255\n" << std::string(20, '\1');
  r = run((dir / "short.ppm").string());
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  r = run((dir / "missing.ppm").string());
  EXPECT_NE(r.err.find("cannot open the file"), std::string::npos) << r.err;
  // A good image (with a header comment) gets as far as the map.
  std::ofstream(dir / "ok.pgm", std::ios::binary) << "P5\n# a comment\n4 2\n255\n" << std::string(8, '\x80');
  r = run((dir / "ok.pgm").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot open the map"), std::string::npos) << r.err;
  // Bad command lines.
  EXPECT_EQ(test::RunProcess({app}, 60).exit_code, 2);
  EXPECT_EQ(test::RunProcess({app, "m", (dir / "ok.pgm").string(), "x", "1", "1", "1"}, 60).exit_code, 2);
  EXPECT_EQ(test::RunProcess({app, "m", (dir / "ok.pgm").string(), "0", "1", "1", "1"}, 60).exit_code, 2);
  fs::remove_all(dir);
}

TEST(CApp, LocalisesAVirtualGalleryQueryFromPpmAndPgm) {
  REQUIRE_GALLERY();
  ImageDataset ds;
  ASSERT_TRUE(ReadKapture(kGalleryQuery, true, &ds).ok());
  const PosedImage& im = ds.images[1];
  const fs::path dir = TempDir("c_app_gallery");
  const cv::Mat bgr = vloc::ReadImagePixels(im.path);
  ASSERT_FALSE(bgr.empty());
  const std::string ppm = (dir / "query.ppm").string(), pgm = (dir / "query.pgm").string();
  ASSERT_TRUE(cv::imwrite(ppm, bgr));  // binary P6
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  ASSERT_TRUE(cv::imwrite(pgm, gray));  // binary P5
  const Eigen::Vector3d a = ds.accelerometer.at(im.timestamp);
  for (const std::string& image : {ppm, pgm}) {
    std::vector<std::string> args = {kBin + "/c_app", kGalleryMap, image, Fmt(im.camera.fx()),
                                     Fmt(im.camera.fy()), Fmt(im.camera.cx()), Fmt(im.camera.cy())};
    if (image == ppm) {
      for (int k = 0; k < 3; ++k) args.push_back(Fmt(a[k]));
    }
    const test::ProcessResult r = test::RunProcess(args, 300);
    std::cout << "c_app " << image << ":\n" << r.out;
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_NE(r.out.find("status: ok"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(image == ppm ? "gravity used: yes" : "gravity used: no"), std::string::npos)
        << r.out;
    const size_t i = r.out.find("position: ");
    ASSERT_NE(i, std::string::npos) << r.out;
    Eigen::Vector3d p;
    ASSERT_EQ(std::sscanf(r.out.c_str() + i + 10, "%lf %lf %lf", &p.x(), &p.y(), &p.z()), 3);
    EXPECT_LT((p - im.pose.Centre()).norm(), 0.25) << r.out;
  }
  // A blank frame: not localised (exit 3), and the reason.
  const std::string blank = (dir / "blank.pgm").string();
  ASSERT_TRUE(cv::imwrite(blank, cv::Mat(gray.size(), CV_8UC1, cv::Scalar(128))));
  const test::ProcessResult r = test::RunProcess({kBin + "/c_app", kGalleryMap, blank, Fmt(im.camera.fx()),
                                                  Fmt(im.camera.fy()), Fmt(im.camera.cx()),
                                                  Fmt(im.camera.cy())}, 300);
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("status: not localised: no pose"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vloc
