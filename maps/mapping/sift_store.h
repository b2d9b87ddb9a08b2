// The raw SIFT descriptors of a map build (n x 128 bytes per image), held in
// memory while they fit a byte budget and spilled to an unlinked scratch file
// once they do not (vloc-map build --max-memory-mb). Reads then go through a
// bounded least-recently-used cache, so that matching image neighbourhoods in
// order touches a few images' descriptors at a time instead of all of them.
#ifndef VLOC_MAPPING_SIFT_STORE_H_
#define VLOC_MAPPING_SIFT_STORE_H_

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace vloc {

class SiftStore {
 public:
  using Block = std::shared_ptr<const std::vector<uint8_t>>;

  // `ram_budget` bytes of descriptors stay in memory; past it every block
  // goes to a scratch file in `scratch_dir` (created there, unlinked at once,
  // so it never outlives the process) and at most `cache_budget` bytes of
  // blocks are kept for reads. SIZE_MAX: never spill.
  SiftStore(size_t num_images, size_t ram_budget, size_t cache_budget, std::string scratch_dir);
  ~SiftStore();
  SiftStore(const SiftStore&) = delete;
  SiftStore& operator=(const SiftStore&) = delete;

  // Thread-safe. Throws vloc::Error (kIo) when the scratch file cannot be written.
  void Put(uint32_t image, std::vector<uint8_t> sift);
  // Thread-safe; the block stays valid while the caller holds it.
  Block Get(uint32_t image);
  // Frees the image's block (its last use) from memory and the cache.
  void Drop(uint32_t image);

  bool spilled() const { return fd_ >= 0; }
  size_t bytes() const { return total_bytes_; }
  uint64_t reads() const { return reads_; }  // blocks read back from the scratch file

 private:
  void SpillLocked();
  void WriteLocked(uint32_t image, const std::vector<uint8_t>& sift);

  std::mutex mu_;
  size_t ram_budget_, cache_budget_;
  std::string scratch_dir_;
  int fd_ = -1;
  uint64_t file_end_ = 0;
  size_t ram_bytes_ = 0, total_bytes_ = 0, cache_bytes_ = 0;
  uint64_t reads_ = 0;
  std::vector<Block> ram_;                        // before the spill
  std::vector<uint64_t> offset_, size_;           // after it
  std::list<uint32_t> lru_;                       // most recent first
  std::unordered_map<uint32_t, std::pair<Block, std::list<uint32_t>::iterator>> cache_;
};

}  // namespace vloc

#endif  // VLOC_MAPPING_SIFT_STORE_H_
