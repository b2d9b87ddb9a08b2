// libFuzzer target: the kapture 1.1 text readers, on a folder written from the
// input. The input is up to five files cut at NUL bytes: sensors.txt,
// rigs.txt, trajectories.txt, records_camera.txt, records_accelerometer.txt
// (an absent part means an absent file). The image files that
// records_camera.txt names are created empty, so the reader gets past its
// file-exists check to the poses and rigs. Read by both readers:
// maps/mapping/kapture.cc (ReadKapture, ReadTrajectoryByTimestamp) and
// platform/kapture_text.cc (records, sensors with CameraFromSensor,
// accelerometer). Seeds: the shared datasets' sensors folders (scripts/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "mapping/kapture.h"
#include "platform/kapture_text.h"

namespace {

const char* const kFiles[] = {"sensors.txt", "rigs.txt", "trajectories.txt", "records_camera.txt",
                              "records_accelerometer.txt"};
constexpr size_t kNumFiles = sizeof(kFiles) / sizeof(kFiles[0]);

// Creates the image files of records_camera.txt lines (third field), when the
// name stays inside records_data/.
void TouchImages(vloc::fuzz::ScratchDir& dir, const std::string& records) {
  size_t begin = 0;
  int made = 0;
  while (begin < records.size() && made < 16) {
    size_t end = records.find('\n', begin);
    if (end == std::string::npos) end = records.size();
    const std::string line = records.substr(begin, end - begin);
    begin = end + 1;
    const std::vector<std::string> f = vloc::kapture::SplitFields(line);
    if (f.size() != 3 || f[2].empty() || f[2].size() > 64 || f[2][0] == '/' ||
        f[2].find("..") != std::string::npos || f[2].back() == '/') {
      continue;
    }
    dir.Write("sensors/records_data/" + f[2], "");
    ++made;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static vloc::fuzz::ScratchDir dir;
  if (size > 65536) return 0;
  dir.Reset();
  const std::vector<std::string> parts = vloc::fuzz::SplitParts(data, size, kNumFiles);
  for (size_t i = 0; i < parts.size(); ++i) dir.Write(std::string("sensors/") + kFiles[i], parts[i]);
  if (parts.size() > 3) TouchImages(dir, parts[3]);
  const std::string sensors = dir.path() + "/sensors/";

  vloc::ImageDataset dataset;
  (void)vloc::ReadKapture(dir.path(), /*require_poses=*/false, &dataset);
  (void)vloc::ReadKapture(dir.path(), /*require_poses=*/true, &dataset);
  std::map<int64_t, vloc::Pose> poses;
  (void)vloc::ReadTrajectoryByTimestamp(sensors + "trajectories.txt", &poses);

  std::string error;
  std::vector<vloc::kapture::CameraRecord> records;
  (void)vloc::kapture::ReadRecordsCamera(sensors + "records_camera.txt", &records, &error);
  std::vector<vloc::kapture::SensorRecord> sensor_records;
  if (vloc::kapture::ReadSensors(sensors + "sensors.txt", &sensor_records, &error) == VLOC_OK) {
    for (const vloc::kapture::SensorRecord& s : sensor_records) {
      vloc_camera camera;
      uint32_t width = 0, height = 0;
      (void)vloc::kapture::CameraFromSensor(s, "sensors.txt:1: ", &camera, &width, &height, &error);
    }
  }
  std::vector<vloc::kapture::AccelerometerRecord> accel;
  (void)vloc::kapture::ReadRecordsAccelerometer(sensors + "records_accelerometer.txt", &accel, &error);
  (void)vloc::kapture::FindSensorsFile(dir.path(), "records_camera.txt");
  return 0;
}
