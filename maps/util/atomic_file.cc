#include "util/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace vloc {
namespace {

constexpr size_t kFlushBytes = size_t(1) << 20;

Status Fail(const std::string& what, const std::string& path, int err) {
  return {StatusCode::kIo, what + " '" + path + "': " + std::strerror(err)};
}

std::string DirName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

Status WriteAll(int fd, const char* p, size_t left, const std::string& name) {
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Fail("cannot write", name, errno);
    }
    if (n == 0) return Fail("cannot write", name, EIO);
    p += n;
    left -= static_cast<size_t>(n);
  }
  return Status::Ok();
}

}  // namespace

size_t RemoveStaleTemporaries(const std::string& target) {
  const std::string dir = DirName(target), prefix = BaseName(target) + ".tmp.";
  DIR* d = ::opendir(dir.c_str());
  if (!d) return 0;
  std::vector<std::string> names;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    // Exactly mkstemp's pattern: the prefix and six letters or digits.
    if (name.size() != prefix.size() + 6 || name.compare(0, prefix.size(), prefix) != 0) continue;
    bool pattern = true;
    for (size_t i = prefix.size(); i < name.size(); ++i) {
      pattern = pattern && std::isalnum(static_cast<unsigned char>(name[i]));
    }
    if (pattern) names.push_back(name);
  }
  ::closedir(d);
  size_t removed = 0;
  for (const std::string& name : names) {
    const std::string full = dir + "/" + name;
    const int fd = ::open(full.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat held, now;
    // Unlocked: its writer is gone. Still under that name: not renamed since.
    if (::fstat(fd, &held) == 0 && S_ISREG(held.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0 &&
        ::lstat(full.c_str(), &now) == 0 && now.st_ino == held.st_ino && now.st_dev == held.st_dev &&
        ::unlink(full.c_str()) == 0) {
      ++removed;
    }
    ::close(fd);
  }
  return removed;
}

AtomicFile::~AtomicFile() { Abandon(); }

void AtomicFile::Abandon() {
  if (fd_ >= 0) {
    if (!tmp_.empty()) ::unlink(tmp_.c_str());  // before the lock goes with the close
    ::close(fd_);
  }
  fd_ = -1;
  tmp_.clear();
}

Status AtomicFile::Open(const std::string& path, SpecialTarget special) {
  Abandon();
  path_ = path;
  target_ = path;
  direct_ = false;
  buffer_.clear();
  error_ = Status::Ok();
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode)) {
      char resolved[PATH_MAX];
      if (!::realpath(path.c_str(), resolved) || ::stat(resolved, &st) != 0) {
        return Fail("cannot follow the symbolic link", path, errno);
      }
      target_ = resolved;
    }
    if (S_ISDIR(st.st_mode)) return {StatusCode::kIo, "'" + path + "' is a folder; give a file name"};
    if (!S_ISREG(st.st_mode)) {
      if (special == SpecialTarget::kRefuse) {
        return {StatusCode::kIo, "'" + path + "' is not a regular file (a device node, FIFO or "
                                 "socket); refusing to replace it: give a file path"};
      }
      fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
      if (fd_ < 0) return Fail("cannot open", path, errno);
      direct_ = true;
      return Status::Ok();
    }
  } else if (errno != ENOENT) {
    return Fail("cannot look at", path, errno);
  }
  RemoveStaleTemporaries(target_);
  for (int attempt = 0; attempt < 5; ++attempt) {
    std::string tmpl = target_ + ".tmp.XXXXXX";
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    const int fd = ::mkstemp(name.data());
    if (fd < 0) return Fail("cannot create a temporary file beside", target_, errno);
    struct stat held, now;
    // Locked, and still ours: another writer's clean-up may have removed it
    // between mkstemp and flock.
    if (::flock(fd, LOCK_EX) == 0 && ::fstat(fd, &held) == 0 && ::lstat(name.data(), &now) == 0 &&
        now.st_ino == held.st_ino && now.st_dev == held.st_dev) {
      fd_ = fd;
      tmp_ = name.data();
      return Status::Ok();
    }
    ::close(fd);
  }
  return {StatusCode::kIo, "cannot hold a temporary file beside '" + target_ + "'"};
}

Status AtomicFile::Flush() {
  if (!error_.ok() || buffer_.empty()) return error_;
  error_ = WriteAll(fd_, buffer_.data(), buffer_.size(), direct_ ? path_ : tmp_);
  buffer_.clear();
  return error_;
}

Status AtomicFile::Write(const void* data, size_t size) {
  if (fd_ < 0 && error_.ok()) error_ = {StatusCode::kInternal, "AtomicFile::Write before Open"};
  if (!error_.ok()) return error_;
  if (buffer_.size() + size < kFlushBytes) {
    buffer_.append(static_cast<const char*>(data), size);
    return Status::Ok();
  }
  if (!Flush().ok()) return error_;
  error_ = WriteAll(fd_, static_cast<const char*>(data), size, direct_ ? path_ : tmp_);
  return error_;
}

Status AtomicFile::Commit() {
  if (fd_ < 0 && error_.ok()) error_ = {StatusCode::kInternal, "AtomicFile::Commit before Open"};
  Flush();
  if (!error_.ok()) {
    Abandon();
    return error_;
  }
  if (direct_) {
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) return Fail("cannot write", path_, errno);
    return Status::Ok();
  }
  if (::fchmod(fd_, 0644) != 0) {
    error_ = Fail("cannot chmod", tmp_, errno);
  } else if (::fsync(fd_) != 0) {
    error_ = Fail("cannot fsync", tmp_, errno);
  } else if (::rename(tmp_.c_str(), target_.c_str()) != 0) {
    // Renamed while still locked, so no clean-up can take it in between.
    error_ = Fail("cannot rename the temporary file to", target_, errno);
  }
  if (!error_.ok()) {
    Abandon();
    return error_;
  }
  tmp_.clear();
  ::close(fd_);  // fsync'd already: a close error cannot lose data here
  fd_ = -1;
  const int dfd = ::open(DirName(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);  // best effort: the rename is durable once the directory is
    ::close(dfd);
  }
  return Status::Ok();
}

Status WriteFileAtomic(const std::string& path, const ByteSpan* parts, size_t num_parts) {
  AtomicFile f;
  Status st = f.Open(path, SpecialTarget::kRefuse);
  for (size_t i = 0; st.ok() && i < num_parts; ++i) st = f.Write(parts[i].data, parts[i].size);
  return st.ok() ? f.Commit() : st;
}

}  // namespace vloc
