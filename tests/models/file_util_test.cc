// WriteFileAtomically: whole files or nothing, through symlinks, and never
// replacing what is not a regular file (a pipe, a device).
#include "common/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "absl/strings/match.h"
#include "gtest/gtest.h"

namespace stylemotion {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream out;
  out << in.rdbuf();
  return out.str();
}

class FileUtilTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  fs::path dir_;
};

TEST_F(FileUtilTest, WritesAndReplacesAWholeFileAndLeavesNoTemporary) {
  const fs::path file = dir_ / "clip.bvh";
  ASSERT_TRUE(WriteFileAtomically(file.string(), "first").ok());
  ASSERT_TRUE(WriteFileAtomically(file.string(), "second").ok());
  EXPECT_EQ(ReadAll(file), "second");
  EXPECT_FALSE(fs::exists(dir_ / "clip.bvh.tmp"));
}

TEST_F(FileUtilTest, WritesThroughASymlinkAndKeepsTheLink) {
  fs::create_directories(dir_ / "real");
  const fs::path target = dir_ / "real" / "clip.bvh";
  ASSERT_TRUE(WriteFileAtomically(target.string(), "old").ok());
  const fs::path link = dir_ / "latest.bvh";
  fs::create_symlink(target, link);
  ASSERT_TRUE(WriteFileAtomically(link.string(), "new").ok());
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(ReadAll(target), "new");
  // A dangling link: its target is created.
  const fs::path dangling = dir_ / "next.bvh";
  fs::create_symlink(dir_ / "real" / "next.bvh", dangling);
  ASSERT_TRUE(WriteFileAtomically(dangling.string(), "made").ok());
  EXPECT_TRUE(fs::is_symlink(dangling));
  EXPECT_EQ(ReadAll(dir_ / "real" / "next.bvh"), "made");
}

// `--bvh=/dev/stdout | ...` and named pipes: written in place, still a pipe.
TEST_F(FileUtilTest, WritesIntoAPipeWithoutReplacingIt) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = ReadAll(fifo); });
  const absl::Status status = WriteFileAtomically(fifo.string(), "frames");
  reader.join();
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(received, "frames");
  EXPECT_TRUE(fs::is_fifo(fifo));
}

// A full disk is an error, not a success; /dev/full stands in for it (and,
// being a device, must still be one afterwards).
TEST_F(FileUtilTest, AFullDiskIsAnError) {
  struct stat before;
  ASSERT_EQ(stat("/dev/full", &before), 0);
  ASSERT_TRUE(S_ISCHR(before.st_mode)) << "/dev/full is not a device here";
  const absl::Status status =
      WriteFileAtomically("/dev/full", std::string(100000, 'x'));
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(absl::StrContains(status.message(), "No space left on device"))
      << status;
  struct stat after;
  ASSERT_EQ(stat("/dev/full", &after), 0);
  EXPECT_TRUE(S_ISCHR(after.st_mode));
  EXPECT_FALSE(fs::exists("/dev/full.tmp"));
}

TEST_F(FileUtilTest, ADirectoryOrAMissingFolderIsAnError) {
  absl::Status status = WriteFileAtomically(dir_.string(), "x");
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(absl::StrContains(status.message(), "Is a directory")) << status;
  status = WriteFileAtomically((dir_ / "missing" / "clip.bvh").string(), "x");
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  EXPECT_TRUE(absl::StrContains(status.message(), "No such file or directory"))
      << status;
}

}  // namespace
}  // namespace stylemotion
