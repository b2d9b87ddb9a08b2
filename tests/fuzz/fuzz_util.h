// Helpers shared by the fuzz harnesses: input split into parts, files written
// to a private temporary folder (tmpfs where there is one), map checksums
// recomputed so that a mutated map reaches the decoders behind its hashes.
#ifndef VLOC_TESTS_FUZZ_FUZZ_UTIL_H_
#define VLOC_TESTS_FUZZ_FUZZ_UTIL_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vloc {
namespace fuzz {

// The input cut at NUL bytes (text files never hold one): part i becomes file
// i. At most `max_parts`; the last part keeps any further NULs.
std::vector<std::string> SplitParts(const uint8_t* data, size_t size, size_t max_parts);

// A folder made once per process (under /dev/shm if it exists, else TMPDIR),
// emptied by Reset() before each input and removed at exit.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  const std::string& path() const { return path_; }
  void Reset();  // removes everything inside
  // Writes `bytes` to path()/relative, creating folders on the way.
  void Write(const std::string& relative, const std::string& bytes);

 private:
  std::string path_;
};

// Makes a map file in `file` (8-byte aligned, `size` bytes) pass the header
// and checksum checks whatever was mutated, as maps/mapping/map_writer.cc
// computes them: the header fields and its XXH3, and, when the payload passes
// the FlatBuffers verifier and its checksum table has the right length, every
// section's XXH3 and the Meta checksum. Returns false when the payload does not
// verify (the open call is then still worth making: it must reject it).
bool FixMapChecksums(uint8_t* file, size_t size);

}  // namespace fuzz
}  // namespace vloc

#endif  // VLOC_TESTS_FUZZ_FUZZ_UTIL_H_
