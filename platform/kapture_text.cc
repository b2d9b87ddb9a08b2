#include "platform/kapture_text.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace vloc {
namespace kapture {
namespace {

namespace fs = std::filesystem;

std::string Where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

bool ParseInt64(const std::string& s, int64_t* v) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 10);
  if (errno == ERANGE || end != s.c_str() + s.size()) return false;
  *v = int64_t(x);
  return true;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(x)) return false;
  *v = x;
  return true;
}

// Reads the data lines of `path` and hands each, split, to `row`, which
// returns "" or what is wrong with the line.
template <typename Row>
vloc_status ForEachRow(const std::string& path, std::string* error, Row&& row) {
  std::vector<TextLine> lines;
  const vloc_status st = ReadDataLines(path, &lines, error);
  if (st != VLOC_OK) return st;
  for (const TextLine& line : lines) {
    const std::string what = row(line.number, SplitFields(line.text));
    if (!what.empty()) {
      *error = Where(path, line.number) + what;
      return VLOC_ERROR_INVALID_ARGUMENT;
    }
  }
  return VLOC_OK;
}

std::string Upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos
                                                                        : comma - start)));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

vloc_status ReadTextLines(const std::string& path, bool skip_blank_and_comments,
                          std::vector<TextLine>* lines, std::string* error) {
  lines->clear();
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open for reading; check that it exists and is readable";
    return VLOC_ERROR_IO;
  }
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (number == 1 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    if (skip_blank_and_comments) {
      const std::string t = Trim(text);
      if (t.empty() || t[0] == '#') continue;
    }
    lines->push_back({number, text});
  }
  if (in.bad()) {
    *error = Where(path, number + 1) + "read error";
    return VLOC_ERROR_IO;
  }
  return VLOC_OK;
}

vloc_status ReadDataLines(const std::string& path, std::vector<TextLine>* lines, std::string* error) {
  return ReadTextLines(path, /*skip_blank_and_comments=*/true, lines, error);
}

std::string FindSensorsFile(const std::string& path, const std::string& file_name) {
  const fs::path p(path);
  std::error_code ec;
  if (p.filename() == file_name && fs::is_regular_file(p, ec)) return p.string();
  for (const fs::path& c : {p / file_name, p / "sensors" / file_name, p / "query" / "sensors" / file_name}) {
    if (fs::is_regular_file(c, ec)) return c.string();
  }
  return "";
}

vloc_status ReadRecordsCamera(const std::string& path, std::vector<CameraRecord>* records,
                              std::string* error) {
  records->clear();
  return ForEachRow(path, error, [&](int line, const std::vector<std::string>& f) -> std::string {
    if (f.size() != 3) {
      return "expected 3 fields 'timestamp, device_id, image_path', got " + std::to_string(f.size());
    }
    CameraRecord r;
    r.line = line;
    if (!ParseInt64(f[0], &r.timestamp)) return "the timestamp '" + f[0] + "' is not an integer";
    if (f[2].empty()) return "empty image_path";
    r.device_id = f[1];
    r.image_path = f[2];
    records->push_back(std::move(r));
    return "";
  });
}

vloc_status ReadSensors(const std::string& path, std::vector<SensorRecord>* sensors,
                        std::string* error) {
  sensors->clear();
  return ForEachRow(path, error, [&](int line, const std::vector<std::string>& f) -> std::string {
    if (f.size() < 3) {
      return "expected 'sensor_id, name, sensor_type, [params]+', got " + std::to_string(f.size()) +
             " field(s)";
    }
    if (f[0].empty()) return "empty sensor_id";
    SensorRecord s;
    s.line = line;
    s.id = f[0];
    s.name = f[1];
    for (char c : f[2]) s.type += char(std::tolower(static_cast<unsigned char>(c)));
    s.params.assign(f.begin() + 3, f.end());
    sensors->push_back(std::move(s));
    return "";
  });
}

vloc_status CameraFromSensor(const SensorRecord& sensor, const std::string& where,
                             vloc_camera* camera, uint32_t* width, uint32_t* height,
                             std::string* error) {
  struct Model {
    const char* name;
    size_t count;
    // Indices of fx, fy, cx, cy, k1, k2, p1, p2 in the parameters; -1: zero.
    int index[8];
  };
  static const Model kModels[] = {
      {"SIMPLE_PINHOLE", 3, {0, 0, 1, 2, -1, -1, -1, -1}},
      {"PINHOLE", 4, {0, 1, 2, 3, -1, -1, -1, -1}},
      {"SIMPLE_RADIAL", 4, {0, 0, 1, 2, 3, -1, -1, -1}},
      {"RADIAL", 5, {0, 0, 1, 2, 3, 4, -1, -1}},
      {"OPENCV", 8, {0, 1, 2, 3, 4, 5, 6, 7}},
  };
  const std::string at = where + "camera '" + sensor.id + "': ";
  if (sensor.params.size() < 3) {
    *error = at + "needs 'MODEL, width, height, params...' after the sensor type";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  const std::string model = Upper(sensor.params[0]);
  const Model* m = nullptr;
  for (const Model& k : kModels) {
    if (model == k.name) m = &k;
  }
  if (!m) {
    *error = at + "unknown camera model '" + sensor.params[0] +
             "'; use SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL or OPENCV";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  int64_t w = 0, h = 0;
  if (!ParseInt64(sensor.params[1], &w) || !ParseInt64(sensor.params[2], &h) || w <= 0 || h <= 0 ||
      w > 1000000 || h > 1000000) {
    *error = at + "width and height must be positive integers";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  std::vector<double> p(sensor.params.size() - 3);
  for (size_t i = 0; i < p.size(); ++i) {
    if (!ParseDouble(sensor.params[i + 3], &p[i])) {
      *error = at + "parameter '" + sensor.params[i + 3] + "' is not a finite number";
      return VLOC_ERROR_INVALID_ARGUMENT;
    }
  }
  if (p.size() != m->count) {
    *error = at + m->name + " takes " + std::to_string(m->count) + " parameters, got " +
             std::to_string(p.size());
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  double v[8];
  for (int i = 0; i < 8; ++i) v[i] = m->index[i] < 0 ? 0.0 : p[size_t(m->index[i])];
  if (!(v[0] > 0) || !(v[1] > 0)) {
    *error = at + "the focal length must be positive";
    return VLOC_ERROR_INVALID_ARGUMENT;
  }
  *camera = vloc_camera{};
  camera->struct_size = sizeof(*camera);
  camera->fx = v[0];
  camera->fy = v[1];
  camera->cx = v[2];
  camera->cy = v[3];
  camera->k1 = v[4];
  camera->k2 = v[5];
  camera->p1 = v[6];
  camera->p2 = v[7];
  camera->has_distortion = (v[4] != 0 || v[5] != 0 || v[6] != 0 || v[7] != 0) ? 1 : 0;
  *width = uint32_t(w);
  *height = uint32_t(h);
  return VLOC_OK;
}

vloc_status ReadRecordsAccelerometer(const std::string& path,
                                     std::vector<AccelerometerRecord>* records, std::string* error) {
  records->clear();
  return ForEachRow(path, error, [&](int line, const std::vector<std::string>& f) -> std::string {
    if (f.size() != 5) {
      return "expected 5 fields 'timestamp, device_id, x_acc, y_acc, z_acc', got " +
             std::to_string(f.size());
    }
    AccelerometerRecord r;
    r.line = line;
    if (!ParseInt64(f[0], &r.timestamp)) return "the timestamp '" + f[0] + "' is not an integer";
    r.device_id = f[1];
    for (size_t k = 0; k < 3; ++k) {
      if (!ParseDouble(f[2 + k], &r.accel[k])) return "'" + f[2 + k] + "' is not a number";
    }
    records->push_back(std::move(r));
    return "";
  });
}

}  // namespace kapture
}  // namespace vloc
