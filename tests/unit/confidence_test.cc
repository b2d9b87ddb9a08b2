// The confidence models: fitting recovers known models; the map's typed
// ConfidenceModel table round trips in floats, and a malformed one makes the
// map corrupt.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "confidence/confidence.h"
#include "mapping/confidence_training.h"
#include "map/map_reader.h"
#include "map/vloc_map_generated.h"
#include "mapping/map_writer.h"
#include "support/synthetic_map.h"

namespace vloc {
namespace {

TEST(Logistic, RecoversAKnownModelAndIsCalibrated) {
  // y ~ Bernoulli(sigmoid(-1 + 2 x0 - 0.5 x1)), x on different scales.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n0(3, 2), n1(100, 30);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::vector<double>> x;
  std::vector<int> y;
  auto truth = [](double a, double b) { return 1 / (1 + std::exp(-(-1 + 2 * (a - 3) - 0.05 * (b - 100)))); };
  for (int i = 0; i < 20000; ++i) {
    const double a = n0(rng), b = n1(rng);
    x.push_back({a, b});
    y.push_back(u(rng) < truth(a, b));
  }
  const LinearModel m = FitLogistic(x, y, 1e-3);
  ASSERT_EQ(m.weights.size(), 2u);
  EXPECT_NEAR(m.weights[0], 2.0, 0.1);
  EXPECT_NEAR(m.weights[1], -0.05, 0.005);
  // Reliability: in each predicted-probability decile the observed rate agrees.
  for (double lo = 0.1; lo < 0.9; lo += 0.2) {
    size_t n = 0, pos = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double p = m.Probability(x[i].data(), 2);
      if (p >= lo && p < lo + 0.1) { ++n; pos += y[i]; }
    }
    ASSERT_GT(n, 100u);
    EXPECT_NEAR(double(pos) / n, lo + 0.05, 0.05) << "bin " << lo;
  }
}

TEST(Linear, RecoversAKnownLine) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0, 1);
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (int i = 0; i < 5000; ++i) {
    const double a = g(rng), b = 10 * g(rng);
    x.push_back({a, b});
    y.push_back(0.5 + 3 * a - 0.2 * b + 0.01 * g(rng));
  }
  const LinearModel m = FitLinear(x, y, 1e-6);
  EXPECT_NEAR(m.bias, 0.5, 1e-2);
  EXPECT_NEAR(m.weights[0], 3.0, 1e-2);
  EXPECT_NEAR(m.weights[1], -0.2, 1e-3);
}

// A model whose values are not all floats, so the test sees the rounding.
ConfidenceModel SomeModel() {
  ConfidenceModel m;
  m.retrieval.bias = 0.5;
  for (size_t i = 0; i < kRetrievalFeatures; ++i) m.retrieval.weights.push_back(0.25 + 0.1 * i);
  m.pose.bias = -1.0 / 3;
  for (size_t i = 0; i < kPoseFeatures; ++i) m.pose.weights.push_back(0.125 - 0.01 * i);
  m.log_error.bias = 2;
  m.log_error.weights.assign(kPoseFeatures, -0.5);
  m.threshold = 0.6;
  m.combination = Combination::kMean;
  return m;
}

// Opens a serialised map from 8-byte aligned storage, as mmap gives it.
struct OpenedMap {
  std::vector<uint64_t> storage;
  MapView view;
  Status status;
  explicit OpenedMap(const MapData& m) {
    const std::vector<uint8_t> bytes = SerializeMap(m);
    storage.resize(bytes.size() / 8 + 1);
    std::memcpy(storage.data(), bytes.data(), bytes.size());
    status = MapView::Open(reinterpret_cast<const uint8_t*>(storage.data()), bytes.size(), &view);
  }
};

std::vector<double> Floats(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v) out.push_back(double(float(x)));
  return out;
}

TEST(ConfidenceModel, TableRoundTripsInFloats) {
  MapData data = MakeSyntheticMap(3, 20, 16, false, 4);
  {
    const OpenedMap plain(data);
    ASSERT_TRUE(plain.status.ok()) << plain.status.message;
    EXPECT_FALSE(plain.view.calibrated());
    EXPECT_TRUE(plain.view.confidence_model().empty());
  }
  const ConfidenceModel m = SomeModel();
  data.confidence = m;
  const OpenedMap opened(data);
  ASSERT_TRUE(opened.status.ok()) << opened.status.message;
  ASSERT_TRUE(opened.view.calibrated());
  const ConfidenceModel back = opened.view.confidence_model();
  EXPECT_EQ(back.feature_set, kConfidenceFeatureSet);
  EXPECT_EQ(back.retrieval.bias, double(float(m.retrieval.bias)));
  EXPECT_EQ(back.retrieval.weights, Floats(m.retrieval.weights));
  EXPECT_EQ(back.pose.bias, double(float(m.pose.bias)));
  EXPECT_EQ(back.pose.weights, Floats(m.pose.weights));
  EXPECT_EQ(back.log_error.bias, 2.0);
  EXPECT_EQ(back.log_error.weights, Floats(m.log_error.weights));
  EXPECT_EQ(back.threshold, double(0.6f));
  EXPECT_EQ(back.combination, Combination::kMean);
  EXPECT_TRUE(back.Problem().empty()) << back.Problem();

  // What the localizer computes from it: the logistic and linear models by hand.
  RetrievalFeatures rf{};
  PoseFeatures pf{};
  rf = {1, 1, 1, 1, 1, 1};
  pf = {1, 1, 1000, 1, 1, 1, 1, 1, 1};  // 1 px at a 1000 px focal length: 1 mrad
  for (double v : pf.Values()) ASSERT_EQ(v, 1.0);
  double zr = double(0.5f), zp = double(float(-1.0 / 3));
  for (size_t i = 0; i < kRetrievalFeatures; ++i) zr += double(float(0.25 + 0.1 * i));
  for (size_t i = 0; i < kPoseFeatures; ++i) zp += double(float(0.125 - 0.01 * i));
  const ConfidenceOutput o = Evaluate(back, rf, pf);
  EXPECT_NEAR(o.retrieval, 1 / (1 + std::exp(-zr)), 1e-12);
  EXPECT_NEAR(o.pose, 1 / (1 + std::exp(-zp)), 1e-12);
  EXPECT_NEAR(o.overall, 0.5 * (o.retrieval + o.pose), 1e-12);
  EXPECT_NEAR(o.predicted_error, std::exp(2 - 0.5 * kPoseFeatures), 1e-12);

  // A map rewritten from its contents (vloc-map calibrate does) keeps the model bit for bit.
  MapData loaded;
  ASSERT_TRUE(LoadMapData(opened.view, &loaded).ok());
  const OpenedMap again(loaded);
  ASSERT_TRUE(again.status.ok()) << again.status.message;
  const ConfidenceModel twice = again.view.confidence_model();
  EXPECT_EQ(twice.retrieval.weights, back.retrieval.weights);
  EXPECT_EQ(twice.pose.weights, back.pose.weights);
  EXPECT_EQ(twice.log_error.weights, back.log_error.weights);
  EXPECT_EQ(twice.threshold, back.threshold);
  EXPECT_EQ(twice.combination, back.combination);
}

TEST(ConfidenceModel, MalformedTablesMakeTheMapCorrupt) {
  const MapData base = MakeSyntheticMap(3, 20, 16, false, 4);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* what;  // in the message
    void (*spoil)(ConfidenceModel*);
  };
  const Case cases[] = {
      {"retrieval model has 5 weights, expected 6", [](ConfidenceModel* m) { m->retrieval.weights.pop_back(); }},
      {"pose model has 9 weights", [](ConfidenceModel* m) { m->pose.weights.push_back(1); }},
      {"pose model has 0 weights", [](ConfidenceModel* m) { m->pose.weights.clear(); }},
      {"error model has 7 weights", [](ConfidenceModel* m) { m->log_error.weights.pop_back(); }},
      {"retrieval model weight 3 is not finite", [](ConfidenceModel* m) { m->retrieval.weights[3] = nan; }},
      {"pose model bias is not finite", [](ConfidenceModel* m) { m->pose.bias = inf; }},
      {"error model weight 0 is not finite", [](ConfidenceModel* m) { m->log_error.weights[0] = -inf; }},
      {"threshold is not in (0, 1)", [](ConfidenceModel* m) { m->threshold = 1.0; }},
      {"threshold is not in (0, 1)", [](ConfidenceModel* m) { m->threshold = 0.0; }},
      {"threshold is not in (0, 1)", [](ConfidenceModel* m) { m->threshold = nan; }},
      {"unknown combination 3", [](ConfidenceModel* m) { m->combination = Combination(3); }},
      {"feature set 4 is not one this library reads (1 to 3)", [](ConfidenceModel* m) { m->feature_set = 4; }},
      {"feature set 0", [](ConfidenceModel* m) { m->feature_set = 0; }},
  };
  for (const Case& c : cases) {
    MapData data = base;
    data.confidence = SomeModel();
    c.spoil(&data.confidence);
    const OpenedMap opened(data);
    EXPECT_EQ(opened.status.code, StatusCode::kMapCorrupt) << c.what;
    EXPECT_NE(opened.status.message.find("confidence model: "), std::string::npos)
        << opened.status.message;
    EXPECT_NE(opened.status.message.find(c.what), std::string::npos) << opened.status.message;
  }
}

// A map calibrated by an older library (feature set 1) still opens, and its
// model sees the reprojection error in working pixels, as it was trained; a
// model of today's set sees it as an angle, so the same error on a camera of
// twice the focal length (a finer working image) counts the same.
TEST(ConfidenceModel, EachFeatureSetSeesTheReprojectionErrorAsItWasTrained) {
  MapData data = MakeSyntheticMap(3, 20, 16, false, 4);
  data.confidence = SomeModel();
  data.confidence.feature_set = 1;
  const OpenedMap old_map(data);
  ASSERT_TRUE(old_map.status.ok()) << old_map.status.message;
  EXPECT_EQ(old_map.view.confidence_model().feature_set, 1u);

  PoseFeatures at_500;
  at_500.reprojection_px = 1.0;
  at_500.focal_px = 500;
  PoseFeatures at_1000 = at_500;
  at_1000.reprojection_px = 2.0;
  at_1000.focal_px = 1000;
  EXPECT_EQ(at_500.Values(1)[1], 1.0);
  EXPECT_EQ(at_1000.Values(1)[1], 2.0);
  EXPECT_DOUBLE_EQ(at_500.Values()[1], 2.0);  // milliradians
  EXPECT_DOUBLE_EQ(at_1000.Values()[1], 2.0);
  EXPECT_STREQ(PoseFeatureName(1), "reprojection mrad");

  // Evaluate follows the model's set: only the reprojection weight is non-zero.
  ConfidenceModel m = SomeModel();
  m.retrieval.weights.assign(kRetrievalFeatures, 0.0);
  m.pose.weights.assign(kPoseFeatures, 0.0);
  m.pose.weights[1] = -1.0;
  m.pose.bias = 0.0;
  m.combination = Combination::kPose;
  const RetrievalFeatures rf;
  m.feature_set = 1;
  EXPECT_GT(Evaluate(m, rf, at_500).pose, Evaluate(m, rf, at_1000).pose);
  m.feature_set = kConfidenceFeatureSet;
  EXPECT_DOUBLE_EQ(Evaluate(m, rf, at_500).pose, Evaluate(m, rf, at_1000).pose);
}

TEST(ConfidenceModel, TablesWithoutASubModelAreRefused) {
  // Hand-built tables: the writer always writes all three models.
  for (int missing = 0; missing < 3; ++missing) {
    flatbuffers::FlatBufferBuilder fbb;
    const std::vector<float> wr(kRetrievalFeatures, 0.5f), wp(kPoseFeatures, 0.5f);
    const auto r = fb::CreateLogisticModel(fbb, 0.f, fbb.CreateVector(wr));
    const auto p = fb::CreateLogisticModel(fbb, 0.f, fbb.CreateVector(wp));
    const auto e = fb::CreateLinearModel(fbb, 0.f, fbb.CreateVector(wp));
    fbb.Finish(fb::CreateConfidenceModel(
        fbb, kConfidenceFeatureSet, missing == 0 ? 0 : r, missing == 1 ? 0 : p, missing == 2 ? 0 : e,
        fb::ConfidenceCombination::Pose, 0.5f));
    const auto* table = flatbuffers::GetRoot<fb::ConfidenceModel>(fbb.GetBufferPointer());
    ConfidenceModel out;
    const Status st = ReadConfidenceModel(*table, &out);
    EXPECT_EQ(st.code, StatusCode::kMapCorrupt) << missing;
    const char* name[3] = {"no retrieval model", "no pose model", "no error model"};
    EXPECT_NE(st.message.find(name[missing]), std::string::npos) << st.message;
  }
  // ... and with all three it reads.
  flatbuffers::FlatBufferBuilder fbb;
  const std::vector<float> wr(kRetrievalFeatures, 0.5f), wp(kPoseFeatures, 0.25f);
  const auto r = fb::CreateLogisticModel(fbb, 1.f, fbb.CreateVector(wr));
  const auto p = fb::CreateLogisticModel(fbb, 2.f, fbb.CreateVector(wp));
  const auto e = fb::CreateLinearModel(fbb, 3.f, fbb.CreateVector(wp));
  fbb.Finish(fb::CreateConfidenceModel(fbb, kConfidenceFeatureSet, r, p, e,
                                       fb::ConfidenceCombination::Pose, 0.5f));
  ConfidenceModel out;
  ASSERT_TRUE(ReadConfidenceModel(*flatbuffers::GetRoot<fb::ConfidenceModel>(fbb.GetBufferPointer()), &out).ok());
  EXPECT_EQ(out.combination, Combination::kPose);
  EXPECT_EQ(out.log_error.bias, 3.0);
  EXPECT_EQ(out.pose.weights, std::vector<double>(kPoseFeatures, 0.25));
}

// The build calibrates on its serialised map and writes the model into the
// file in place: the result must be the very bytes of serialising the map with
// that model, for every combination (Product is the schema's default, stored
// anyway), and a patch that does not fit must leave the file as it was.
TEST(ConfidenceModel, PatchedInPlaceGivesTheSerialisedBytes) {
  MapData data = MakeSyntheticMap(3, 20, 16, true, 4);
  data.created_unix_s = 1700000000;
  data.confidence = ConfidenceModelSlot();
  EXPECT_TRUE(data.confidence.Problem().empty()) << data.confidence.Problem();
  const std::vector<uint8_t> slot = SerializeMap(data);
  for (Combination c : {Combination::kMean, Combination::kProduct, Combination::kPose}) {
    ConfidenceModel m = SomeModel();
    m.combination = c;
    data.confidence = m;
    const std::vector<uint8_t> expected = SerializeMap(data);
    std::vector<uint8_t> patched = slot;
    ASSERT_TRUE(PatchConfidenceModel(patched.data(), patched.size(), m).ok());
    EXPECT_EQ(patched, expected) << int(c);
    // ... a valid map that reads the model back (in floats).
    std::vector<uint64_t> storage(patched.size() / 8 + 1);
    std::memcpy(storage.data(), patched.data(), patched.size());
    MapView view;
    ASSERT_TRUE(MapView::Open(reinterpret_cast<const uint8_t*>(storage.data()), patched.size(), &view).ok());
    EXPECT_EQ(view.confidence_model().combination, c);
    EXPECT_EQ(view.confidence_model().pose.weights, Floats(m.pose.weights));
  }
  // Refused, the file unchanged: a model the library cannot use, and a file
  // without a slot.
  std::vector<uint8_t> bytes = slot;
  ConfidenceModel bad = SomeModel();
  bad.pose.weights.pop_back();
  Status st = PatchConfidenceModel(bytes.data(), bytes.size(), bad);
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("pose model has 7 weights"), std::string::npos) << st.message;
  EXPECT_EQ(bytes, slot);
  data.confidence = ConfidenceModel();
  std::vector<uint8_t> plain = SerializeMap(data);
  const std::vector<uint8_t> plain_copy = plain;
  st = PatchConfidenceModel(plain.data(), plain.size(), SomeModel());
  EXPECT_EQ(st.code, StatusCode::kInvalidArgument);
  EXPECT_NE(st.message.find("no confidence model"), std::string::npos) << st.message;
  EXPECT_EQ(plain, plain_copy);
}

}  // namespace
}  // namespace vloc
