#include "common/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>
#include <string>

namespace vloc {
namespace {

const char* FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a plain file";
}

}  // namespace

MappedFile::~MappedFile() {
  if (data_ != nullptr && size_ > 0 && copy_ == nullptr) munmap(const_cast<uint8_t*>(data_), size_);
}

Status MappedFile::Open(const std::string& path, bool copy) {
  // O_NONBLOCK: opening a FIFO (or a device that waits for a peer) must not
  // block before the regular-file check below refuses it. It changes nothing
  // for a regular file, and the descriptor is closed once the file is mapped.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    return {StatusCode::kIo, "cannot open '" + path + "': " + std::strerror(errno)};
  }
  struct stat st;
  if (fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return {StatusCode::kIo, "cannot stat '" + path + "': " + std::strerror(e)};
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return {StatusCode::kIo, "'" + path + "' is not a regular file (" + FileKind(st.st_mode) +
                                 "): give the path of a .vloc map file"};
  }
  size_ = static_cast<size_t>(st.st_size);
  if (size_ == 0) {
    ::close(fd);
    return {StatusCode::kMapTruncated, "'" + path + "' is empty"};
  }
  if (copy) {
    copy_.reset(new (std::nothrow) uint64_t[(size_ + 7) / 8]);
    if (copy_ == nullptr) {
      ::close(fd);
      size_ = 0;
      return {StatusCode::kOutOfMemory, "cannot allocate " + std::to_string(st.st_size) +
                                            " bytes to read '" + path + "' into memory"};
    }
    uint8_t* dst = reinterpret_cast<uint8_t*>(copy_.get());
    size_t done = 0;
    while (done < size_) {
      const ssize_t n = ::read(fd, dst + done, size_ - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int e = n < 0 ? errno : 0;
        ::close(fd);
        copy_.reset();
        const size_t want = size_;
        size_ = 0;
        return {StatusCode::kIo, "cannot read '" + path + "': " +
                                     (e ? std::strerror(e)
                                        : "it shrank while read (" + std::to_string(done) + " of " +
                                              std::to_string(want) + " bytes)")};
      }
      done += size_t(n);
    }
    ::close(fd);
    data_ = dst;
    return Status::Ok();
  }
  void* p = mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd, 0);
  const int e = errno;
  ::close(fd);
  if (p == MAP_FAILED) {
    size_ = 0;
    return {StatusCode::kIo, "cannot mmap '" + path + "': " + std::strerror(e)};
  }
  data_ = static_cast<const uint8_t*>(p);
  return Status::Ok();
}

void MappedFile::AdviseScattered(bool scattered) const {
  if (copy_ || data_ == nullptr || size_ == 0) return;
  // Advice only: a kernel that refuses it reads as before.
  (void)madvise(const_cast<uint8_t*>(data_), size_, scattered ? MADV_RANDOM : MADV_NORMAL);
}

}  // namespace vloc
