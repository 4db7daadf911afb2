// The atomic writer's handling of what a target path may be (train/io/atomic_file.h, issue
// 22): a symbolic link is followed and kept, a FIFO and a character device are written in
// place with their write errors reported, a directory is refused, and nothing but a regular
// file is ever renamed over.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <thread>

#include "tests/support/test_support.h"
#include "train/io/atomic_file.h"
#include "train/io/hdf5_file.h"
#include "train/io/text_file.h"

namespace mograd {
namespace {

namespace fs = std::filesystem;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_char_device(const char* path) {
  struct stat st {};
  return ::stat(path, &st) == 0 && S_ISCHR(st.st_mode);
}

class AtomicFile : public test::TempDirTest {};

TEST_F(AtomicFile, ASymbolicLinkIsFollowedAndKept) {
  std::ofstream(path("target.csv")) << "old\n";
  fs::create_symlink("target.csv", path("link.csv"));
  write_text_atomically(path("link.csv"), "new\n");
  EXPECT_TRUE(fs::is_symlink(path("link.csv")));
  EXPECT_EQ(fs::read_symlink(path("link.csv")), "target.csv");
  EXPECT_EQ(read_all(path("target.csv")), "new\n");
}

TEST_F(AtomicFile, ADanglingLinkGetsItsTargetCreated) {
  fs::create_directories(path("sub"));
  fs::create_symlink("sub/new.csv", path("link.csv"));
  write_text_atomically(path("link.csv"), "x\n");
  EXPECT_TRUE(fs::is_symlink(path("link.csv")));
  EXPECT_EQ(read_all(path("sub/new.csv")), "x\n");
}

TEST_F(AtomicFile, AnHdf5FileThroughALinkKeepsTheLink) {
  fs::create_symlink("real.h5", path("link.h5"));
  h5::write_atomically(path("link.h5"), [](h5::File& f) { f.write_attr("/", "answer", std::int64_t{42}); });
  EXPECT_TRUE(fs::is_symlink(path("link.h5")));
  EXPECT_EQ(h5::File::open(path("real.h5")).read_int_attr("/", "answer"), 42);
}

TEST_F(AtomicFile, AFifoIsWrittenInPlace) {
  ASSERT_EQ(::mkfifo(path("pipe").c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = read_all(path("pipe")); });
  write_text_atomically(path("pipe"), "through the pipe\n");
  reader.join();
  EXPECT_EQ(got, "through the pipe\n");
  EXPECT_TRUE(fs::is_fifo(path("pipe")));
  EXPECT_NE(test::error_of([&] { require_replaceable(path("pipe"), "a checkpoint"); }).find("is a device or a FIFO"),
            std::string::npos);
}

TEST_F(AtomicFile, DevNullTakesTheTextAndStaysADevice) {
  write_text_atomically("/dev/null", "gone\n");
  EXPECT_TRUE(is_char_device("/dev/null"));
}

TEST_F(AtomicFile, DevFullGivesNoSpaceLeftAndStaysADevice) {
  if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "/dev/full is not writable by this user";
  const std::string e = test::error_of([] { write_text_atomically("/dev/full", std::string(100000, 'x')); });
  EXPECT_NE(e.find("/dev/full: could not write: No space left on device"), std::string::npos) << e;
  const std::string h = test::error_of(
      [] { h5::write_atomically("/dev/full", [](h5::File& f) { f.write_attr("/", "a", std::int64_t{1}); }); });
  EXPECT_NE(h.find("No space left on device"), std::string::npos) << h;
  EXPECT_TRUE(is_char_device("/dev/full"));
  EXPECT_FALSE(fs::exists("/dev/full.tmp." + std::to_string(::getpid())));
  EXPECT_FALSE(fs::exists(fs::temp_directory_path() / ("mograd.full.tmp." + std::to_string(::getpid()))));
}

TEST_F(AtomicFile, ADirectoryIsRefused) {
  fs::create_directories(path("dir"));
  const std::string e = test::error_of([&] { write_text_atomically(path("dir"), "x"); });
  EXPECT_NE(e.find("dir: is a directory: refusing to write over it"), std::string::npos) << e;
  EXPECT_TRUE(fs::is_directory(path("dir")));
}

TEST_F(AtomicFile, ALoopOfLinksIsRefused) {
  fs::create_symlink("b", path("a"));
  fs::create_symlink("a", path("b"));
  EXPECT_NE(test::error_of([&] { write_text_atomically(path("a"), "x"); }).find("too many levels of symbolic links"),
            std::string::npos);
}

}  // namespace
}  // namespace mograd
