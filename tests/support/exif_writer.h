// Writes JPEGs with an EXIF block, for the tests of photos as phones write
// them: the APP1 segment is built with libexif and put right after SOI of
// OpenCV's JPEG.
#ifndef VLOC_TESTS_SUPPORT_EXIF_WRITER_H_
#define VLOC_TESTS_SUPPORT_EXIF_WRITER_H_

#include <libexif/exif-data.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace vloc {
namespace testing {

struct ExifFields {
  int orientation = 0;               // 0: no tag
  double focal_length_mm = 0;        // 0: no tag
  int focal_length_35mm = 0;         // 0: no tag
  double focal_plane_x_res = 0;      // pixels per unit; 0: no tag
  int focal_plane_unit = 0;          // 2 inch, 3 cm; 0: no tag
};

inline void AddExifEntry(ExifData* ed, ExifIfd ifd, ExifTag tag, ExifFormat format,
                         const void* value, unsigned size) {
  ExifEntry* e = exif_entry_new();
  e->tag = tag;
  e->format = format;
  e->components = 1;
  e->size = size;
  e->data = static_cast<unsigned char*>(std::malloc(size));  // freed by libexif's default allocator
  std::memcpy(e->data, value, size);
  exif_content_add_entry(ed->ifd[ifd], e);
  exif_entry_unref(e);
}

// The APP1 payload ("Exif\0\0" + TIFF) for `f`.
inline std::vector<uint8_t> ExifBlock(const ExifFields& f) {
  ExifData* ed = exif_data_new();
  exif_data_set_byte_order(ed, EXIF_BYTE_ORDER_INTEL);
  const ExifByteOrder o = EXIF_BYTE_ORDER_INTEL;
  unsigned char b[8];
  if (f.orientation) {
    exif_set_short(b, o, ExifShort(f.orientation));
    AddExifEntry(ed, EXIF_IFD_0, EXIF_TAG_ORIENTATION, EXIF_FORMAT_SHORT, b, 2);
  }
  auto rational = [&](double v) {
    ExifRational r{uint32_t(std::llround(v * 10000)), 10000};
    exif_set_rational(b, o, r);
  };
  if (f.focal_length_mm > 0) {
    rational(f.focal_length_mm);
    AddExifEntry(ed, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH, EXIF_FORMAT_RATIONAL, b, 8);
  }
  if (f.focal_length_35mm > 0) {
    exif_set_short(b, o, ExifShort(f.focal_length_35mm));
    AddExifEntry(ed, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM, EXIF_FORMAT_SHORT, b, 2);
  }
  if (f.focal_plane_x_res > 0) {
    rational(f.focal_plane_x_res);
    AddExifEntry(ed, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_X_RESOLUTION, EXIF_FORMAT_RATIONAL, b, 8);
  }
  if (f.focal_plane_unit) {
    exif_set_short(b, o, ExifShort(f.focal_plane_unit));
    AddExifEntry(ed, EXIF_IFD_EXIF, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT, EXIF_FORMAT_SHORT, b, 2);
  }
  unsigned char* data = nullptr;
  unsigned int size = 0;
  exif_data_save_data(ed, &data, &size);
  std::vector<uint8_t> out(data, data + size);
  std::free(data);
  exif_data_unref(ed);
  return out;
}

// `jpeg` (a whole JPEG file) with an APP1 EXIF segment inserted after SOI.
inline std::vector<uint8_t> WithExif(const std::vector<uint8_t>& jpeg, const ExifFields& f) {
  const std::vector<uint8_t> app1 = ExifBlock(f);
  std::vector<uint8_t> out(jpeg.begin(), jpeg.begin() + 2);
  const size_t len = app1.size() + 2;
  out.insert(out.end(), {0xFF, 0xE1, uint8_t(len >> 8), uint8_t(len & 0xFF)});
  out.insert(out.end(), app1.begin(), app1.end());
  out.insert(out.end(), jpeg.begin() + 2, jpeg.end());
  return out;
}

inline std::vector<uint8_t> EncodeJpeg(const cv::Mat& img, int quality = 95) {
  std::vector<uint8_t> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return buf;
}

inline bool WriteBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  return bool(f);
}

}  // namespace testing
}  // namespace vloc

#endif  // VLOC_TESTS_SUPPORT_EXIF_WRITER_H_
