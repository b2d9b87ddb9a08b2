// vloc-eval --sequence on a synthetic walk whose every figure is worked out by
// hand below: 16 frames 0.5 m apart along x, with a 5 m jump (a kidnap) into
// frame 10, and an estimate with known errors. Runs the real binary.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
constexpr int kFrames = 16;

struct FrameSpec {
  const char* state;  // nullptr: the frame has no pose in --est
  const char* path;
  const char* fix;
  double offset[3];   // estimated centre minus true centre (m)
  double yaw_deg;     // rotation error, about the camera's y axis
  double total_ms;
};

// The estimate, frame by frame in timestamp order.
const FrameSpec kSpec[kFrames] = {
    {"relocalised", "global", "fused", {0, 0, 0}, 0, 100},        // 0
    {"tracking", "prior", "fused", {0.01, 0, 0}, 0, 21},          // 1
    {"tracking", "prior", "fused", {0.01, 0.02, 0}, 0, 22},       // 2
    {"tracking", "prior", "fused", {0.1, 0, 0}, 0, 23},           // 3  constant offset ...
    {"tracking", "prior", "fused", {0.1, 0, 0}, 3, 24},           // 4  ... and 3 deg
    {"tracking", "prior", "fused", {0.1, 0, 0}, 0, 25},           // 5
    {"tracking", "prior", "fused", {0.1, 0, 0}, 0, 26},           // 6
    {"lost", "prior+global", "none", {0, 0, 0}, 0, 90},           // 7  no pose
    {"tracking", "prior", "fused", {0, 0.8, 0}, 0, 28},           // 8  tracking, 0.8 m off
    {"tracking", "prior", "fused", {0, 0, 0.04}, 0, 29},          // 9
    {"predicted", "prior", "rejected", {-4.5, 0, 0}, 0, 50},      // 10 kidnap: 5 m jump
    {"predicted", "prior+global", "rejected", {-4.5, 0, 0}, 0, 60},  // 11
    {"relocalised", "global", "fused", {0, 0, 0.3}, 0, 120},      // 12 0.3 m: not yet
    {"relocalised", "global", "fused", {0, 0.03, 0}, 0, 80},      // 13 recovered
    {"tracking", "prior", "fused", {0, 0, 0}, 0, 34},             // 14
    {"tracking", "prior", "fused", {0, 0, 0}, 1, 35},             // 15
};

Eigen::Vector3d TrueCentre(int k) { return Eigen::Vector3d(0.5 * k + (k >= 10 ? 4.5 : 0), 0, 0); }
int64_t Timestamp(int k) { return 1000 + 100 * k; }
std::string Name(int k) { return "seq/f" + std::to_string(k) + ".jpg"; }

void Write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// World-to-camera pose line 'qw qx qy qz tx ty tz' for centre c and rotation R.
std::string PoseText(const Eigen::Matrix3d& R, const Eigen::Vector3d& c) {
  const Eigen::Quaterniond q(R);
  const Eigen::Vector3d t = -R * c;
  char b[256];
  std::snprintf(b, sizeof(b), "%.12f %.12f %.12f %.12f %.12f %.12f %.12f", q.w(), q.x(), q.y(),
                q.z(), t.x(), t.y(), t.z());
  return b;
}

class EvalSequence : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vloc_eval_sequence_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    split_ = dir_ / "query";
    fs::create_directories(split_ / "sensors" / "records_data" / "seq");
    std::string records = "# kapture format: 1.1\n", traj = records;
    Write(split_ / "sensors" / "sensors.txt",
          "# kapture format: 1.1\ncam, , camera, PINHOLE, 640, 480, 500, 500, 320, 240\n");
    // Records in reverse order: the report must order frames by timestamp.
    for (int k = kFrames - 1; k >= 0; --k) {
      records += std::to_string(Timestamp(k)) + ", cam, " + Name(k) + "\n";
      const Eigen::Vector3d t = -TrueCentre(k);
      traj += std::to_string(Timestamp(k)) + ", cam, 1, 0, 0, 0, " + std::to_string(t.x()) + ", " +
              std::to_string(t.y()) + ", " + std::to_string(t.z()) + "\n";
      Write(split_ / "sensors" / "records_data" / Name(k), "");
    }
    Write(split_ / "sensors" / "records_camera.txt", records);
    Write(split_ / "sensors" / "trajectories.txt", traj);
    std::string est, jsonl, frame_by_frame;
    for (int k = 0; k < kFrames; ++k) {
      const FrameSpec& s = kSpec[k];
      const bool posed = std::string(s.state) != "lost";
      if (posed) {
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(s.yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
        est += Name(k) + " " +
               PoseText(R, TrueCentre(k) + Eigen::Vector3d(s.offset[0], s.offset[1], s.offset[2])) + "\n";
      }
      nlohmann::ordered_json line = {{"image", Name(k)},
                                     {"timestamp", Timestamp(k)},
                                     {"status", posed ? "ok" : "not localised"},
                                     {"state", s.state},
                                     {"path", s.path},
                                     {"fix", s.fix},
                                     {"confidence", posed ? 0.9 : 0.1},
                                     {"times_ms", {{"extract", 1.0}, {"total", s.total_ms}}}};
      jsonl += line.dump() + "\n";
      for (const char* key : {"timestamp", "state", "path", "fix"}) line.erase(key);
      frame_by_frame += line.dump() + "\n";
    }
    Write(dir_ / "poses.txt", est);
    Write(dir_ / "run.jsonl", jsonl);
    Write(dir_ / "frame_by_frame.jsonl", frame_by_frame);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs vloc-eval with `args`; returns the exit code, fills stdout and stderr.
  int Eval(const std::string& args, std::string* out, std::string* err) {
    const std::string cmd = std::string(VLOC_BIN_DIR) + "/vloc-eval " + args + " >" +
                            (dir_ / "out.txt").string() + " 2>" + (dir_ / "err.txt").string();
    const int rc = std::system(cmd.c_str());
    auto slurp = [](const fs::path& p) {
      std::stringstream ss;
      ss << std::ifstream(p).rdbuf();
      return ss.str();
    };
    *out = slurp(dir_ / "out.txt");
    *err = slurp(dir_ / "err.txt");
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  nlohmann::json Sequence(const std::string& extra) {
    std::string out, err;
    const int rc = Eval("--sequence --json --gt " + split_.string() + " --est " +
                            (dir_ / "poses.txt").string() + " " + extra, &out, &err);
    EXPECT_EQ(rc, 0) << err;
    const nlohmann::json j = nlohmann::json::parse(out, nullptr, false);
    EXPECT_TRUE(j.is_object() && j.contains("sequence")) << out;
    return j.is_object() && j.contains("sequence") ? j["sequence"] : nlohmann::json::object();
  }

  fs::path dir_, split_;
};

TEST(EvalSequenceCheck, BinaryExists) {
  ASSERT_TRUE(fs::exists(std::string(VLOC_BIN_DIR) + "/vloc-eval"))
      << "build the vloc-eval target first";
}

TEST_F(EvalSequence, TrackedRun) {
  const nlohmann::json s = Sequence("--jsonl " + (dir_ / "run.jsonl").string());
  EXPECT_EQ(s["frames"], 16);
  EXPECT_EQ(s["frames_with_pose"], 15);  // frame 7 has none
  // Within (0.25 m, 2 deg): frames 0-3, 5, 6, 9, 13, 14, 15 (4 is 3 deg off) -> 10 of 16;
  // (0.5 m, 5 deg) adds 4 and 12 (0.3 m); (5 m, 10 deg) every posed frame.
  EXPECT_NEAR(s["within"]["0.25m,2deg"], 10.0 / 16, 1e-6);
  EXPECT_NEAR(s["within"]["0.5m,5deg"], 12.0 / 16, 1e-6);
  EXPECT_NEAR(s["within"]["5m,10deg"], 15.0 / 16, 1e-6);
  // Position errors of the 15 posed frames, sorted: 0 0 0 .01 .0224 .03 .04 [.1] .1 .1 .1 .3 .8
  // 4.5 4.5; rotation: thirteen 0, 1, 3.
  EXPECT_NEAR(s["median_m"], 0.1, 1e-6);
  EXPECT_NEAR(s["median_deg"], 0.0, 1e-6);

  // Jitter over pairs (k-1, k), both posed, not (9, 10): k = 1-6, 9, 11-15 -> 12 pairs:
  // 10, 20, |(.09,-.02,0)|, 0, 0, 0, |(0,-.8,.04)|, 0, |(4.5,0,.3)|, |(0,.03,-.3)|, 30, 0 (mm).
  // Sorted: 0 0 0 0 0 10 20 30 92.2 301.5 j10 j11; p(q) interpolates at h = 11 q.
  const double j10 = 1e3 * std::hypot(0.8, 0.04), j11 = 1e3 * std::hypot(4.5, 0.3);
  EXPECT_EQ(s["jitter_mm"]["pairs"], 12);
  EXPECT_NEAR(s["jitter_mm"]["p50"], 15.0, 1e-3);                     // h 5.5
  EXPECT_NEAR(s["jitter_mm"]["p95"], j10 + 0.45 * (j11 - j10), 1e-3);  // h 10.45
  EXPECT_NEAR(s["jitter_mm"]["p99"], j10 + 0.89 * (j11 - j10), 1e-3);  // h 10.89
  EXPECT_NEAR(s["jitter_mm"]["max"], j11, 1e-3);

  const nlohmann::json& tr = s["states"]["tracking"];
  EXPECT_EQ(tr["frames"], 10);
  EXPECT_EQ(tr["with_pose"], 10);
  EXPECT_NEAR(tr["worst_m"], 0.8, 1e-6);    // frame 8
  EXPECT_NEAR(tr["worst_deg"], 3.0, 1e-6);  // frame 4
  EXPECT_EQ(tr["over_0.5m"], 1);
  const nlohmann::json& re = s["states"]["relocalised"];
  EXPECT_EQ(re["frames"], 3);
  EXPECT_NEAR(re["worst_m"], 0.3, 1e-6);
  EXPECT_EQ(re["over_0.5m"], 0);
  const nlohmann::json& pr = s["states"]["predicted"];
  EXPECT_EQ(pr["frames"], 2);
  EXPECT_NEAR(pr["worst_m"], 4.5, 1e-6);
  EXPECT_EQ(pr["over_0.5m"], 2);
  EXPECT_EQ(s["states"]["lost"]["frames"], 1);
  EXPECT_EQ(s["states"]["lost"]["with_pose"], 0);
  EXPECT_FALSE(s["states"].contains("localised"));

  // The truth jumps 5 m into frame 10; 10 and 11 are predictions 4.5 m off, 12 is
  // relocalised 0.3 m off, 13 within: 3 frames.
  EXPECT_EQ(s["kidnap_source"], "ground_truth");
  ASSERT_EQ(s["kidnaps"].size(), 1u);
  EXPECT_EQ(s["kidnaps"][0]["index"], 10);
  EXPECT_EQ(s["kidnaps"][0]["image"], Name(10));
  EXPECT_EQ(s["kidnaps"][0]["timestamp"], Timestamp(10));
  EXPECT_EQ(s["kidnaps"][0]["recovery_frames"], 3);

  // times_ms.total: tracking 21-26, 28, 29, 34, 35 (h 4.5, 8.55); relocalised 80 100 120;
  // predicted 50 60; lost 90. Paths: prior = tracking + 50; global 80 100 120; prior+global 60 90.
  const nlohmann::json& t = s["time_ms"];
  EXPECT_EQ(t["by_state"]["tracking"]["frames"], 10);
  EXPECT_NEAR(t["by_state"]["tracking"]["median"], 25.5, 1e-9);
  EXPECT_NEAR(t["by_state"]["tracking"]["p95"], 34.55, 1e-9);
  EXPECT_EQ(t["by_state"]["relocalised"]["frames"], 3);
  EXPECT_NEAR(t["by_state"]["relocalised"]["median"], 100, 1e-9);
  EXPECT_NEAR(t["by_state"]["relocalised"]["p95"], 118, 1e-9);
  EXPECT_EQ(t["by_state"]["predicted"]["frames"], 2);
  EXPECT_NEAR(t["by_state"]["predicted"]["median"], 55, 1e-9);
  EXPECT_NEAR(t["by_state"]["predicted"]["p95"], 59.5, 1e-9);
  EXPECT_EQ(t["by_state"]["lost"]["frames"], 1);
  EXPECT_NEAR(t["by_state"]["lost"]["median"], 90, 1e-9);
  EXPECT_EQ(t["by_path"]["prior"]["frames"], 11);
  EXPECT_NEAR(t["by_path"]["prior"]["median"], 26, 1e-9);
  EXPECT_NEAR(t["by_path"]["prior"]["p95"], 42.5, 1e-9);  // h 9.5: 35 + .5 (50 - 35)
  EXPECT_EQ(t["by_path"]["global"]["frames"], 3);
  EXPECT_EQ(t["by_path"]["prior+global"]["frames"], 2);
  EXPECT_NEAR(t["by_path"]["prior+global"]["median"], 75, 1e-9);
  EXPECT_NEAR(t["by_path"]["prior+global"]["p95"], 88.5, 1e-9);
  EXPECT_EQ(s["fix"]["fused"], 13);
  EXPECT_EQ(s["fix"]["rejected"], 2);
  EXPECT_EQ(s["fix"]["none"], 1);
  EXPECT_FALSE(s.contains("kinds"));  // no sequence_details.txt
}

TEST_F(EvalSequence, FrameByFrameRun) {
  // No state fields: status ok = localised, else lost; recovery needs "localised".
  const nlohmann::json s = Sequence("--jsonl " + (dir_ / "frame_by_frame.jsonl").string());
  EXPECT_EQ(s["states"]["localised"]["frames"], 15);
  EXPECT_NEAR(s["states"]["localised"]["worst_m"], 4.5, 1e-6);
  EXPECT_EQ(s["states"]["localised"]["over_0.5m"], 3);  // 8, 10, 11
  EXPECT_EQ(s["states"]["lost"]["frames"], 1);
  EXPECT_FALSE(s["states"].contains("tracking"));
  EXPECT_EQ(s["kidnaps"][0]["recovery_frames"], 3);
  EXPECT_EQ(s["time_ms"]["by_state"]["localised"]["frames"], 15);
  EXPECT_TRUE(s["time_ms"]["by_path"].empty());
  // Without --jsonl at all, the same from the poses alone, and no times.
  const nlohmann::json p = Sequence("");
  EXPECT_EQ(p["states"]["localised"]["frames"], 15);
  EXPECT_FALSE(p.contains("time_ms"));
}

TEST_F(EvalSequence, SequenceDetails) {
  // Kinds: normal 0-5 and 11-15, dark 6-8, blur 9, kidnap 10.
  std::string details = "# timestamp, image_path, kind\n";
  for (int k = 0; k < kFrames; ++k) {
    const char* kind = k == 10 ? "kidnap" : k == 9 ? "blur" : (k >= 6 && k <= 8) ? "dark" : "normal";
    details += std::to_string(Timestamp(k)) + ", " + Name(k) + ", " + kind + "\n";
  }
  Write(split_ / "sequence_details.txt", details);
  const nlohmann::json s = Sequence("--jsonl " + (dir_ / "run.jsonl").string());
  EXPECT_EQ(s["kidnap_source"], "sequence_details");
  ASSERT_EQ(s["kidnaps"].size(), 1u);
  EXPECT_EQ(s["kidnaps"][0]["index"], 10);
  EXPECT_EQ(s["kidnaps"][0]["recovery_frames"], 3);
  // normal: within are 0-3, 5, 13, 14, 15 of 11; dark: 6 of 6, 7, 8; blur: 9; kidnap: not 10.
  EXPECT_EQ(s["kinds"]["normal"]["frames"], 11);
  EXPECT_NEAR(s["kinds"]["normal"]["0.25m,2deg"], 8.0 / 11, 1e-6);
  EXPECT_EQ(s["kinds"]["dark"]["frames"], 3);
  EXPECT_NEAR(s["kinds"]["dark"]["0.25m,2deg"], 1.0 / 3, 1e-6);
  EXPECT_NEAR(s["kinds"]["blur"]["0.25m,2deg"], 1.0, 1e-6);
  EXPECT_NEAR(s["kinds"]["kidnap"]["0.25m,2deg"], 0.0, 1e-6);
}

TEST_F(EvalSequence, NeverRecovers) {
  // Frames 13-15 0.3 m off too: nothing after the kidnap is within (0.25 m, 2 deg).
  std::ifstream in(dir_ / "poses.txt");
  std::string line, est;
  while (std::getline(in, line)) {
    for (int k = 13; k < kFrames; ++k) {
      if (line.rfind(Name(k) + " ", 0) == 0) {
        line = Name(k) + " " +
               PoseText(Eigen::Matrix3d::Identity(), TrueCentre(k) + Eigen::Vector3d(0.3, 0, 0));
      }
    }
    est += line + "\n";
  }
  in.close();
  Write(dir_ / "poses.txt", est);
  const nlohmann::json s = Sequence("--jsonl " + (dir_ / "run.jsonl").string());
  EXPECT_TRUE(s["kidnaps"][0]["recovery_frames"].is_null());
  std::string out, err;
  ASSERT_EQ(Eval("--sequence --gt " + split_.string() + " --est " + (dir_ / "poses.txt").string(),
                 &out, &err), 0) << err;
  EXPECT_NE(out.find("never recovered"), std::string::npos) << out;
}

TEST_F(EvalSequence, BadInputIsAnErrorThatSaysWhat) {
  const std::string gt = "--sequence --gt " + split_.string() + " --est ";
  std::string out, err;
  Write(dir_ / "extra.txt", "seq/f99.jpg 1 0 0 0 0 0 0\n");
  EXPECT_EQ(Eval(gt + (dir_ / "extra.txt").string(), &out, &err), 1);
  EXPECT_NE(err.find("seq/f99.jpg"), std::string::npos) << err;
  EXPECT_NE(err.find("not in the ground truth"), std::string::npos) << err;

  Write(dir_ / "bad.jsonl", "{\"image\": \"seq/nope.jpg\", \"status\": \"ok\"}\n");
  EXPECT_EQ(Eval(gt + (dir_ / "poses.txt").string() + " --jsonl " + (dir_ / "bad.jsonl").string(),
                 &out, &err), 1);
  EXPECT_NE(err.find("seq/nope.jpg"), std::string::npos) << err;

  EXPECT_EQ(Eval(gt + (dir_ / "missing.txt").string(), &out, &err), 1);
  EXPECT_NE(err.find("does not exist"), std::string::npos) << err;
  Write(dir_ / "empty.txt", "# nothing\n");
  EXPECT_EQ(Eval(gt + (dir_ / "empty.txt").string(), &out, &err), 1);
  EXPECT_NE(err.find("no pose lines"), std::string::npos) << err;
  EXPECT_EQ(Eval(gt + dir_.string(), &out, &err), 1);
  EXPECT_NE(err.find("is a folder"), std::string::npos) << err;

  // --jsonl without --sequence is a usage error (exit 2).
  EXPECT_EQ(Eval("--gt " + split_.string() + " --est " + (dir_ / "poses.txt").string() +
                     " --jsonl " + (dir_ / "run.jsonl").string(), &out, &err), 2);
}

}  // namespace
