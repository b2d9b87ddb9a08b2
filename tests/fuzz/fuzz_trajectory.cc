// libFuzzer target: the robot-trajectory readers (maps/mapping/trajectory_input.cc,
// vloc-map build --tum/--kitti). The input is up to four parts cut at NUL
// bytes: the poses file, an --image-list file, a --camera spec and a
// --camera-to-body spec. Each is read as TUM and as KITTI, with and without
// the list, against a folder whose images are named by time (1.0.png ...,
// created empty) so that file-name timestamps and the nearest-pose match run
// too. Seeds: a TUM and a KITTI log of the virtual gallery (scripts/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "mapping/trajectory_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static vloc::fuzz::ScratchDir dir;
  if (size > 65536) return 0;
  dir.Reset();
  const std::vector<std::string> parts = vloc::fuzz::SplitParts(data, size, 4);
  auto part = [&](size_t i) { return i < parts.size() ? parts[i] : std::string(); };
  dir.Write("poses.txt", part(0));
  dir.Write("list.txt", part(1));
  for (const char* name : {"0.0.png", "1.0.png", "1.5.png", "2.000001.png", "frame.jpg"}) {
    dir.Write(std::string("images/") + name, "");
  }
  vloc::TrajectoryInput in;
  in.poses_path = dir.path() + "/poses.txt";
  in.images_dir = dir.path() + "/images";
  if (!vloc::ParseCameraSpec(part(2), &in.camera).ok()) {
    (void)vloc::ParseCameraSpec("PINHOLE, 64, 48, 50, 50, 32, 24", &in.camera);
  }
  vloc::Pose c2b;
  if (vloc::ParseRigidTransform(part(3), &c2b).ok()) in.camera_to_body = c2b;
  for (vloc::TrajectoryFormat f : {vloc::TrajectoryFormat::kTum, vloc::TrajectoryFormat::kKitti}) {
    for (bool list : {false, true}) {
      in.format = f;
      in.image_list = list ? dir.path() + "/list.txt" : "";
      vloc::ImageDataset ds;
      vloc::TrajectoryReport rep;
      if (vloc::ReadTrajectoryDataset(in, &ds, &rep).ok()) {
        (void)vloc::SubsampleByMotion(&ds, 0.5, 10);
      }
    }
  }
  return 0;
}
