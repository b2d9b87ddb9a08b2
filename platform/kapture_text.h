// Kapture 1.1 text files (naver/kapture, kapture_format.adoc), as the platform
// backends read them: records_camera.txt and sensors.txt for the files
// backend, records_accelerometer.txt for the IMU replay. Standard library and
// vloc.h only, so that the SDK's own reader (maps/mapping/kapture.cc) can
// use the same helpers (maps/mapping/kapture.cc).
//
// Every reader returns VLOC_OK, VLOC_ERROR_IO (a file that cannot be read) or
// VLOC_ERROR_INVALID_ARGUMENT (bad content), and on failure one line in
// *error: "<file>:<line>: <what is wrong>". They check the syntax of each line
// (field counts, numbers); what the lines mean together (a device defined in
// sensors.txt, one sample per timestamp) is left to the caller.
#ifndef VLOC_PLATFORM_KAPTURE_TEXT_H_
#define VLOC_PLATFORM_KAPTURE_TEXT_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vloc/vloc.h"

namespace vloc {
namespace kapture {

// `s` without white space at either end.
std::string Trim(const std::string& s);

// Kapture fields: comma separated, white space around each ignored; a
// trailing comma gives a last, empty field.
std::vector<std::string> SplitFields(const std::string& line);

struct TextLine {
  int number = 0;  // 1-based
  std::string text;
};

// The lines that hold data: '\r' and a leading UTF-8 BOM removed, blank lines
// and '#' comments dropped.
vloc_status ReadDataLines(const std::string& path, std::vector<TextLine>* lines, std::string* error);
// The same, keeping blank and comment lines when `skip_blank_and_comments` is
// false (COLMAP's images.txt, whose empty second lines carry meaning).
vloc_status ReadTextLines(const std::string& path, bool skip_blank_and_comments,
                          std::vector<TextLine>* lines, std::string* error);

// Where `file_name` (e.g. "records_camera.txt") is for a kapture path given by a
// user: the file itself, <path>/<file_name>, <path>/sensors/<file_name> (a
// split) or <path>/query/sensors/<file_name> (a dataset). "" if none.
std::string FindSensorsFile(const std::string& path, const std::string& file_name);

// records_camera.txt: timestamp, device_id, image_path.
struct CameraRecord {
  int line = 0;
  int64_t timestamp = 0;
  std::string device_id;
  std::string image_path;  // relative to sensors/records_data/
};
vloc_status ReadRecordsCamera(const std::string& path, std::vector<CameraRecord>* records,
                              std::string* error);

// sensors.txt: sensor_id, name, sensor_type, [sensor_params]+.
struct SensorRecord {
  int line = 0;
  std::string id, name;
  std::string type;                 // lower case: "camera", "accelerometer", ...
  std::vector<std::string> params;  // for a camera: MODEL, width, height, parameters...
};
vloc_status ReadSensors(const std::string& path, std::vector<SensorRecord>* sensors,
                        std::string* error);

// A camera sensor's intrinsics (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL,
// RADIAL, OPENCV, with COLMAP's parameter order) as a vloc_camera, and the
// image size they are given for. `where` prefixes the error ("file:line: ").
vloc_status CameraFromSensor(const SensorRecord& sensor, const std::string& where,
                             vloc_camera* camera, uint32_t* width, uint32_t* height,
                             std::string* error);

// records_accelerometer.txt: timestamp, device_id, x_acc, y_acc, z_acc (m/s^2).
struct AccelerometerRecord {
  int line = 0;
  int64_t timestamp = 0;
  std::string device_id;
  std::array<double, 3> accel{};
};
vloc_status ReadRecordsAccelerometer(const std::string& path,
                                     std::vector<AccelerometerRecord>* records, std::string* error);

}  // namespace kapture
}  // namespace vloc

#endif  // VLOC_PLATFORM_KAPTURE_TEXT_H_
