#include "mapping/sift_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>

#include "common/status.h"

namespace vloc {
namespace {

void WriteAll(int fd, const uint8_t* data, size_t size, uint64_t offset) {
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, data, size, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw Error(StatusCode::kIo, std::string("cannot write the build's scratch file: ") +
                                       std::strerror(errno) +
                                       " (free disk space, or raise --max-memory-mb)");
    }
    data += n;
    size -= size_t(n);
    offset += uint64_t(n);
  }
}

void ReadAll(int fd, uint8_t* data, size_t size, uint64_t offset) {
  while (size > 0) {
    const ssize_t n = ::pread(fd, data, size, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw Error(StatusCode::kIo, std::string("cannot read the build's scratch file back: ") +
                                       (n == 0 ? "short read" : std::strerror(errno)));
    }
    data += n;
    size -= size_t(n);
    offset += uint64_t(n);
  }
}

}  // namespace

SiftStore::SiftStore(size_t num_images, size_t ram_budget, size_t cache_budget,
                     std::string scratch_dir)
    : ram_budget_(ram_budget),
      cache_budget_(cache_budget),
      scratch_dir_(std::move(scratch_dir)),
      ram_(num_images),
      offset_(num_images, 0),
      size_(num_images, 0) {}

SiftStore::~SiftStore() {
  if (fd_ >= 0) ::close(fd_);
}

void SiftStore::SpillLocked() {
  std::string path = (scratch_dir_.empty() ? std::string(".") : scratch_dir_) + "/.vloc-build-sift.XXXXXX";
  std::vector<char> name(path.begin(), path.end());
  name.push_back('\0');
  fd_ = ::mkstemp(name.data());
  if (fd_ < 0) {
    throw Error(StatusCode::kIo, "cannot create a scratch file in " + scratch_dir_ + ": " +
                                     std::strerror(errno) +
                                     " (give a writable --out folder, or raise --max-memory-mb)");
  }
  ::unlink(name.data());  // gone with the process, whatever happens
  for (uint32_t i = 0; i < ram_.size(); ++i) {
    if (!ram_[i]) continue;
    WriteLocked(i, *ram_[i]);
    ram_[i].reset();
  }
  ram_bytes_ = 0;
}

void SiftStore::WriteLocked(uint32_t image, const std::vector<uint8_t>& sift) {
  WriteAll(fd_, sift.data(), sift.size(), file_end_);
  offset_[image] = file_end_;
  size_[image] = sift.size();
  file_end_ += sift.size();
}

void SiftStore::Put(uint32_t image, std::vector<uint8_t> sift) {
  std::lock_guard<std::mutex> lock(mu_);
  total_bytes_ += sift.size();
  if (fd_ < 0 && ram_bytes_ + sift.size() > ram_budget_) SpillLocked();
  if (fd_ >= 0) {
    WriteLocked(image, sift);
    return;
  }
  ram_bytes_ += sift.size();
  ram_[image] = std::make_shared<const std::vector<uint8_t>>(std::move(sift));
}

SiftStore::Block SiftStore::Get(uint32_t image) {
  std::lock_guard<std::mutex> lock(mu_);
  if (fd_ < 0) return ram_[image] ? ram_[image] : std::make_shared<const std::vector<uint8_t>>();
  auto it = cache_.find(image);
  if (it != cache_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.second);
    return it->second.first;
  }
  auto block = std::make_shared<std::vector<uint8_t>>(size_[image]);
  ReadAll(fd_, block->data(), block->size(), offset_[image]);
  ++reads_;
  while (!lru_.empty() && cache_bytes_ + block->size() > cache_budget_) {
    auto last = cache_.find(lru_.back());
    cache_bytes_ -= last->second.first->size();
    cache_.erase(last);
    lru_.pop_back();
  }
  lru_.push_front(image);
  cache_bytes_ += block->size();
  Block b = std::move(block);
  cache_.emplace(image, std::make_pair(b, lru_.begin()));
  return b;
}

void SiftStore::Drop(uint32_t image) {
  std::lock_guard<std::mutex> lock(mu_);
  if (fd_ < 0) {
    if (ram_[image]) ram_bytes_ -= ram_[image]->size();
    ram_[image].reset();
    return;
  }
  auto it = cache_.find(image);
  if (it == cache_.end()) return;
  cache_bytes_ -= it->second.first->size();
  lru_.erase(it->second.second);
  cache_.erase(it);
}

}  // namespace vloc
