// Atomic file replacement: write a temporary file beside the target, fsync it,
// rename it over the target, fsync the directory. A crash leaves either the old
// file or the new one, never half of one.
//
// Targets that are not regular files:
//  - a symlink is written through: the file it points to (resolved, all links
//    followed) is replaced atomically, by a temporary file in *that* file's
//    directory, and the link itself stays a link. A dangling link is refused.
//  - a device node, FIFO, socket or folder is never replaced. With
//    SpecialTarget::kRefuse (vloc-map) it is an error that says so; with
//    SpecialTarget::kWriteDirectly (vloc-localize's --out /dev/stdout, a FIFO,
//    /dev/full) it is opened and written as it is, and every write is checked.
//
// Temporary files: NAME.tmp.XXXXXX (mkstemp) beside the file NAME, held under
// an exclusive flock(2) from the moment it is created until it has been renamed
// to NAME. The kernel drops the lock when its writer dies, even by SIGKILL, so
// a NAME.tmp.XXXXXX that nobody holds locked was left by a killed writer: each
// writer of NAME removes those before it writes (RemoveStaleTemporaries). A
// live writer's temporary file is never touched, however long it runs.
#ifndef VLOC_UTIL_ATOMIC_FILE_H_
#define VLOC_UTIL_ATOMIC_FILE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"

namespace vloc {

enum class SpecialTarget { kRefuse, kWriteDirectly };

// An output file, written completely or not at all. Open checks that it can be
// written (before any work is done); Write buffers and checks each write;
// Commit makes the file appear under its name. Destroyed uncommitted, it
// removes its temporary file and leaves the target as it was.
class AtomicFile {
 public:
  AtomicFile() = default;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  Status Open(const std::string& path, SpecialTarget special = SpecialTarget::kRefuse);
  // The first error is kept; later writes do nothing and Commit returns it.
  Status Write(const void* data, size_t size);
  Status Write(const std::string& s) { return Write(s.data(), s.size()); }
  Status Commit();
  bool direct() const { return direct_; }  // written in place (not a regular file)

 private:
  Status Flush();
  void Abandon();

  std::string path_;    // as given, for messages
  std::string target_;  // the regular file replaced (symlinks resolved)
  std::string tmp_;     // empty when direct_
  int fd_ = -1;
  bool direct_ = false;
  std::string buffer_;
  Status error_;
};

// Writes the concatenation of `parts` (pointer, size pairs) to `path`
// atomically, as AtomicFile with SpecialTarget::kRefuse.
struct ByteSpan {
  const void* data;
  size_t size;
};
Status WriteFileAtomic(const std::string& path, const ByteSpan* parts, size_t num_parts);

// Removes the NAME.tmp.XXXXXX files beside `target` (a regular file's path,
// symlinks resolved) that no live writer holds locked. Returns how many.
size_t RemoveStaleTemporaries(const std::string& target);

}  // namespace vloc

#endif  // VLOC_UTIL_ATOMIC_FILE_H_
