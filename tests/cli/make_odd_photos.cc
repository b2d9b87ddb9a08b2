// Writes the odd-photo test set (issue 14, part 1) from one query of a kapture
// dataset: make_odd_photos QUERY_DIR INDEX OUT_DIR.
//
// Three kapture query folders, each run through vloc-localize by
// odd_photos.sh: OUT/plain (no option), OUT/turn (--exif-orientation), OUT/exif
// (--intrinsics exif). Every image's trajectory line is the ground truth of the
// camera of its stored pixels; OUT/expected.txt says, per folder and image,
// "ok" (localised within 0.25 m, 2 degrees) or "refused <words of the message>".
#include <cstddef>
#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>  // after cstdio: it needs FILE and size_t
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mapping/api_glue.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "support/exif_writer.h"

namespace {

namespace fs = std::filesystem;
using vloc::testing::EncodeJpeg;
using vloc::testing::ExifFields;
using vloc::testing::WithExif;
using vloc::testing::WriteBytes;

// Adobe-style CMYK (stored inverted, as Photoshop writes it and OpenCV reads it),
// with libjpeg: OpenCV cannot write CMYK.
std::vector<uint8_t> EncodeCmykJpeg(const cv::Mat& bgr) {
  jpeg_compress_struct c;
  jpeg_error_mgr e;
  c.err = jpeg_std_error(&e);
  jpeg_create_compress(&c);
  unsigned char* mem = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &mem, &size);
  c.image_width = JDIMENSION(bgr.cols);
  c.image_height = JDIMENSION(bgr.rows);
  c.input_components = 4;
  c.in_color_space = JCS_CMYK;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, 95, TRUE);
  jpeg_start_compress(&c, TRUE);
  std::vector<uint8_t> row(size_t(bgr.cols) * 4);
  while (c.next_scanline < c.image_height) {
    const uint8_t* p = bgr.ptr<uint8_t>(int(c.next_scanline));
    for (int x = 0; x < bgr.cols; ++x) {
      // Inverted C, M, Y with no black: R, G, B themselves, K = 255.
      row[size_t(x) * 4 + 0] = p[3 * x + 2];
      row[size_t(x) * 4 + 1] = p[3 * x + 1];
      row[size_t(x) * 4 + 2] = p[3 * x + 0];
      row[size_t(x) * 4 + 3] = 255;
    }
    JSAMPROW r = row.data();
    jpeg_write_scanlines(&c, &r, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<uint8_t> out(mem, mem + size);
  jpeg_destroy_compress(&c);
  std::free(mem);
  return out;
}

struct Folder {
  fs::path dir;
  std::ofstream sensors, records, trajectories;
  int next = 1;
  explicit Folder(const fs::path& d) : dir(d) {
    fs::create_directories(d / "sensors" / "records_data");
    sensors.open(d / "sensors" / "sensors.txt");
    records.open(d / "sensors" / "records_camera.txt");
    trajectories.open(d / "sensors" / "trajectories.txt");
    sensors << "# kapture format: 1.1\n# sensor_id, name, sensor_type, [sensor_params]+\n";
    records << "# kapture format: 1.1\n# timestamp, device_id, image_path\n";
    trajectories << "# kapture format: 1.1\n# timestamp, device_id, qw, qx, qy, qz, tx, ty, tz\n";
    sensors.precision(17);
    trajectories.precision(17);
  }
  // An image (already written under records_data/) with its camera and ground truth.
  void Add(const std::string& file, int w, int h, const vloc_camera& c, const vloc::Pose& gt) {
    const std::string id = fs::path(file).stem().string();
    sensors << id << ", , camera, OPENCV, " << w << ", " << h << ", " << c.fx << ", " << c.fy << ", "
            << c.cx << ", " << c.cy << ", " << c.k1 << ", " << c.k2 << ", " << c.p1 << ", " << c.p2 << "\n";
    records << next << ", " << id << ", " << file << "\n";
    const Eigen::Quaterniond q = gt.Quaternion();
    trajectories << next << ", " << id << ", " << q.w() << ", " << q.x() << ", " << q.y() << ", "
                 << q.z() << ", " << gt.t.x() << ", " << gt.t.y() << ", " << gt.t.z() << "\n";
    ++next;
  }
  std::string Path(const std::string& file) const { return (dir / "sensors" / "records_data" / file).string(); }
};

// The pose of the camera of `orig` turned by `turn` (x_turned = M x_orig).
vloc::Pose Turned(const vloc::Pose& p, const vloc::ExifTurn& turn) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  M.topLeftCorner<2, 2>() = turn.A;
  vloc::Pose out;
  out.R = M * p.R;
  out.t = M * p.t;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: make_odd_photos QUERY_DIR INDEX OUT_DIR\n");
    return 2;
  }
  vloc::ImageDataset ds;
  vloc::Status st = vloc::ReadKapture(argv[1], /*require_poses=*/true, &ds);
  if (!st.ok()) {
    std::fprintf(stderr, "make_odd_photos: %s\n", st.message.c_str());
    return 1;
  }
  const size_t index = size_t(std::atoi(argv[2]));
  if (index >= ds.images.size()) return 2;
  const vloc::PosedImage& q = ds.images[index];
  const cv::Mat orig = vloc::ReadImagePixels(q.path);
  if (orig.empty()) return 1;
  const int W = orig.cols, H = orig.rows;
  const vloc_camera cam = vloc::ToVlocCamera(q.camera);
  const vloc::Pose gt = q.pose;
  const fs::path out = argv[3];
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream expected(out / "expected.txt");
  const std::vector<uint8_t> jpeg = EncodeJpeg(orig);
  // Stored turned 90 degrees anticlockwise, EXIF 6 (show it turned clockwise).
  const vloc::ExifTurn to_stored6 = vloc::ExifOrientationTurn(8, W, H);
  const cv::Mat stored6 = vloc::TurnImage(orig, 8);
  ExifFields six;
  six.orientation = 6;
  const std::vector<uint8_t> rot6 = WithExif(EncodeJpeg(stored6), six);
  const vloc::ExifTurn to_stored3 = vloc::ExifOrientationTurn(3, W, H);
  ExifFields three;
  three.orientation = 3;
  const std::vector<uint8_t> rot3 = WithExif(EncodeJpeg(vloc::TurnImage(orig, 3)), three);
  const std::vector<uint8_t> phone6 = WithExif(jpeg, six);
  ExifFields two;
  two.orientation = 2;
  const std::vector<uint8_t> mirror2 = WithExif(jpeg, two);

  {
    Folder f(out / "plain");
    auto add = [&](const std::string& name, const std::vector<uint8_t>& bytes, int w, int h,
                   const vloc_camera& c, const vloc::Pose& p, const std::string& expect) {
      WriteBytes(f.Path(name), bytes);
      f.Add(name, w, h, c, p);
      expected << "plain " << name << " " << expect << "\n";
    };
    add("original.jpg", jpeg, W, H, cam, gt, "ok");
    // The photo: the sensor's pixels, 1920x1080, with EXIF 6 (a phone
    // held upright). OpenCV's imread turned it and vloc stretched the camera.
    add("phone6.jpg", phone6, W, H, cam, gt, "ok");
    add("rot6.jpg", rot6, H, W, vloc::TurnCamera(cam, to_stored6), Turned(gt, to_stored6), "ok");
    // The case: the camera of the photo as shown, 1920x1080, for
    // stored pixels of 1080x1920. Stretched before; now refused.
    add("rot6_shown_camera.jpg", rot6, W, H, cam, gt, "refused turned 90 degrees");
    add("mirror2.jpg", mirror2, W, H, cam, gt, "ok");
    cv::Mat grey;
    cv::cvtColor(orig, grey, cv::COLOR_BGR2GRAY);
    add("grey.jpg", EncodeJpeg(grey), W, H, cam, gt, "ok");
    cv::Mat sixteen;
    orig.convertTo(sixteen, CV_16UC3, 257.0);
    std::vector<uint8_t> png16;
    cv::imencode(".png", sixteen, png16);
    add("png16.png", png16, W, H, cam, gt, "ok");
    add("cmyk.jpg", EncodeCmykJpeg(orig), W, H, cam, gt, "ok");
    add("truncated.jpg", std::vector<uint8_t>(jpeg.begin(), jpeg.begin() + long(jpeg.size() * 6 / 10)), W,
        H, cam, gt, "refused truncated JPEG");
    std::vector<uint8_t> png;
    cv::imencode(".png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(90, 90, 90)), png);
    vloc_camera c1 = cam;
    c1.cx = c1.cy = 0;
    add("one_pixel.png", png, 1, 1, c1, gt, "refused each side must be 16");
    cv::imencode(".png", orig.row(H / 2), png);
    vloc_camera strip = cam;
    strip.cy = 0;
    add("strip_1920x1.png", png, W, 1, strip, gt, "refused each side must be 16");
    cv::Mat half;
    cv::resize(orig, half, cv::Size(W / 2, H / 2), 0, 0, cv::INTER_AREA);
    WriteBytes(f.Path("half_size.jpg"), EncodeJpeg(half));
    f.Add("half_size.jpg", W, H, cam, gt);
    expected << "plain half_size.jpg refused never stretches\n";
  }
  {
    Folder f(out / "turn");
    auto add = [&](const std::string& name, const std::vector<uint8_t>& bytes, int w, int h,
                   const vloc_camera& c, const vloc::Pose& p, const std::string& expect) {
      WriteBytes(f.Path(name), bytes);
      f.Add(name, w, h, c, p);
      expected << "turn " << name << " " << expect << "\n";
    };
    add("original.jpg", jpeg, W, H, cam, gt, "ok");
    add("phone6.jpg", phone6, W, H, cam, gt, "ok");
    add("rot6.jpg", rot6, H, W, vloc::TurnCamera(cam, to_stored6), Turned(gt, to_stored6), "ok");
    add("rot3.jpg", rot3, W, H, vloc::TurnCamera(cam, to_stored3), Turned(gt, to_stored3), "ok");
    add("mirror2.jpg", mirror2, W, H, cam, gt, "refused shows it mirrored");
    add("rot6_shown_camera.jpg", rot6, W, H, cam, gt, "refused the camera is still that of the pixels as stored");
  }
  {
    Folder f(out / "exif");
    auto add = [&](const std::string& name, const std::vector<uint8_t>& bytes, const std::string& expect) {
      WriteBytes(f.Path(name), bytes);
      f.Add(name, W, H, cam, gt);  // the camera given is not used
      expected << "exif " << name << " " << expect << "\n";
    };
    // 35 mm equivalent, rounded to whole mm as cameras write it.
    ExifFields e35;
    e35.focal_length_35mm = int(std::lround(cam.fx * std::hypot(36.0, 24.0) / std::hypot(double(W), double(H))));
    add("exif35.jpg", WithExif(jpeg, e35), "ok");
    // A 4 mm lens on a sensor of fx / 4 pixels per mm (given per cm).
    ExifFields plane;
    plane.focal_length_mm = 4;
    plane.focal_plane_x_res = cam.fx / 4 * 10;
    plane.focal_plane_unit = 3;
    add("exif_plane.jpg", WithExif(jpeg, plane), "ok");
    add("no_exif.jpg", jpeg, "refused has no intrinsics");
    ExifFields only_mm;
    only_mm.focal_length_mm = 4;
    add("focal_mm_only.jpg", WithExif(jpeg, only_mm), "refused has no intrinsics");
  }
  std::printf("make_odd_photos: %s (%dx%d) -> %s\n", q.name.c_str(), W, H, out.c_str());
  return 0;
}
