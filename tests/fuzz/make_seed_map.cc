// Writes small valid maps as the fuzzer's seed corpus: make_seed_map DIR. The
// maps with an index also carry a calibrated confidence model and look-alike
// links.
#include <cmath>
#include <cstdio>
#include <utility>
#include <string>

#include "mapping/map_writer.h"
#include "support/synthetic_map.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seed_map DIR\n");
    return 2;
  }
  int k = 0;
  for (uint32_t images : {2u, 4u}) {
    for (bool index : {false, true}) {
      vloc::MapData m = vloc::MakeSyntheticMap(images, 12, 8, index, 100 + k);
      if (index) {  // a calibrated model, so the fuzzer reaches its table and checks
        vloc::ConfidenceModel& c = m.confidence;
        c.retrieval.bias = -2;
        c.retrieval.weights.assign(vloc::kRetrievalFeatures, 0.5);
        c.pose.bias = -3;
        c.pose.weights.assign(vloc::kPoseFeatures, 0.25);
        c.log_error.bias = 1;
        c.log_error.weights.assign(vloc::kPoseFeatures, -0.125);
        c.combination = vloc::Combination::kPose;
        c.threshold = 0.6;
        // Links both ways between the first and last image, so that the fuzzer
        // reaches their checks at open and their use by place verification.
        vloc::LookAlikeLink l;
        l.from = 0;
        l.to = images - 1;
        l.inliers = 20;
        l.transform.R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
        m.look_alikes.push_back(l);
        std::swap(l.from, l.to);
        m.look_alikes.push_back(l);
      }
      const std::string path = std::string(argv[1]) + "/seed" + std::to_string(k++) + ".vloc";
      const vloc::Status st = vloc::WriteMap(m, path);
      if (!st.ok()) {
        std::fprintf(stderr, "%s\n", st.message.c_str());
        return 1;
      }
    }
  }
  return 0;
}
