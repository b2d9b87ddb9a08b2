// Tests of util/atomic_file.h: whole or nothing, links written through,
// devices and FIFOs never replaced, and the clean-up of a killed writer's
// temporary files that never touches a live writer's.
#include "util/atomic_file.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using vloc::AtomicFile;
using vloc::SpecialTarget;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/atomic_file_test.XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  static void Put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  size_t Temporaries() const {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
      n += e.path().filename().string().find(".tmp.") != std::string::npos;
    }
    return n;
  }
  std::string dir_;
};

TEST_F(AtomicFileTest, ReplacesWholeOnCommitAndNothingWithout) {
  const std::string p = Path("a.txt");
  Put(p, "old");
  {
    AtomicFile f;
    ASSERT_TRUE(f.Open(p).ok());
    EXPECT_EQ(Temporaries(), 1u);
    ASSERT_TRUE(f.Write(std::string("new, half")).ok());
  }  // destroyed uncommitted
  EXPECT_EQ(Read(p), "old");
  EXPECT_EQ(Temporaries(), 0u);
  AtomicFile f;
  ASSERT_TRUE(f.Open(p).ok());
  ASSERT_TRUE(f.Write(std::string(3 << 20, 'x')).ok());  // past the buffer
  ASSERT_TRUE(f.Commit().ok());
  EXPECT_EQ(Read(p).size(), size_t(3 << 20));
  EXPECT_EQ(Temporaries(), 0u);
}

TEST_F(AtomicFileTest, SymlinkIsWrittenThroughAndStaysALink) {
  fs::create_directory(Path("real"));
  Put(Path("real/target.txt"), "old");
  fs::create_symlink("real/target.txt", Path("link.txt"));
  AtomicFile f;
  ASSERT_TRUE(f.Open(Path("link.txt")).ok());
  ASSERT_TRUE(f.Write(std::string("new")).ok());
  ASSERT_TRUE(f.Commit().ok());
  EXPECT_TRUE(fs::is_symlink(Path("link.txt")));
  EXPECT_EQ(Read(Path("real/target.txt")), "new");
  fs::create_symlink("nowhere/x.txt", Path("dangling.txt"));
  EXPECT_FALSE(f.Open(Path("dangling.txt")).ok());
}

TEST_F(AtomicFileTest, SpecialFilesAreRefusedOrWrittenInPlace) {
  ASSERT_EQ(mkfifo(Path("fifo").c_str(), 0644), 0);
  AtomicFile f;
  const vloc::Status st = f.Open(Path("fifo"));
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message.find("not a regular file"), std::string::npos) << st.message;
  EXPECT_TRUE(fs::is_fifo(Path("fifo")));
  EXPECT_FALSE(f.Open(dir_).ok());  // a folder
  ASSERT_TRUE(f.Open("/dev/null", SpecialTarget::kWriteDirectly).ok());
  EXPECT_TRUE(f.direct());
  ASSERT_TRUE(f.Write(std::string("x")).ok());
  EXPECT_TRUE(f.Commit().ok());
  ASSERT_TRUE(f.Open("/dev/full", SpecialTarget::kWriteDirectly).ok());
  f.Write(std::string("x"));
  EXPECT_FALSE(f.Commit().ok());  // ENOSPC, not a silent success
}

TEST_F(AtomicFileTest, RemovesOnlyUnlockedTemporariesOfItsOwnTarget) {
  const std::string p = Path("m.vloc");
  Put(p + ".tmp.Dead01", "left by a killed writer");
  Put(p + ".tmp.Live01", "a live writer's");
  Put(p + ".tmp.short", "not mkstemp's pattern");
  Put(Path("other.vloc.tmp.Dead02"), "another file's");
  const int live = ::open((p + ".tmp.Live01").c_str(), O_RDONLY);
  ASSERT_GE(live, 0);
  ASSERT_EQ(::flock(live, LOCK_EX), 0);
  EXPECT_EQ(vloc::RemoveStaleTemporaries(p), 1u);
  EXPECT_FALSE(fs::exists(p + ".tmp.Dead01"));
  EXPECT_TRUE(fs::exists(p + ".tmp.Live01"));
  EXPECT_TRUE(fs::exists(p + ".tmp.short"));
  EXPECT_TRUE(fs::exists(Path("other.vloc.tmp.Dead02")));
  ::close(live);  // its writer is gone now
  EXPECT_EQ(vloc::RemoveStaleTemporaries(p), 1u);
  EXPECT_FALSE(fs::exists(p + ".tmp.Live01"));
}

}  // namespace
