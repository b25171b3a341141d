// server/io/atomic_file.h: a file is replaced whole or not at all. A write
// that cannot be made (a missing directory, a directory in the way) throws
// naming the path and leaves the old contents and no PATH.tmp behind.
#include "server/io/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace gran {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gran_atomic_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AtomicFile, ReplacesTheWholeFile) {
  const fs::path p = dir_ / "state.json";
  write_file_atomically(p, "first, and longer than the second");
  EXPECT_EQ(slurp(p), "first, and longer than the second");
  write_file_atomically(p, "second");
  EXPECT_EQ(slurp(p), "second");  // no tail of the first left
  EXPECT_FALSE(fs::exists(dir_ / "state.json.tmp"));
  write_file_atomically(p, "");
  EXPECT_EQ(fs::file_size(p), 0u);
}

TEST_F(AtomicFile, AFailedWriteKeepsTheOldFileAndSaysWhy) {
  const fs::path missing = dir_ / "no_such_dir" / "state.json";
  try {
    write_file_atomically(missing, "x");
    FAIL() << "wrote into a directory that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  // A directory where the file should go: the rename fails, nothing is lost.
  const fs::path blocked = dir_ / "blocked";
  fs::create_directories(blocked / "inside");
  std::ofstream(blocked / "inside" / "keep") << "kept";
  EXPECT_THROW(write_file_atomically(blocked, "x"), std::runtime_error);
  EXPECT_EQ(slurp(blocked / "inside" / "keep"), "kept");
  EXPECT_FALSE(fs::exists(dir_ / "blocked.tmp"));
}

// The probe that tells a failed data dir from a recovered one: it leaves
// nothing behind, makes a missing dir, and fails where no file can go (under
// a plain file, which stops root too).
TEST_F(AtomicFile, WritableProbesWithoutATrace) {
  EXPECT_TRUE(writable(dir_));
  EXPECT_FALSE(std::filesystem::exists(dir_ / ".granserve-probe"));
  EXPECT_TRUE(writable(dir_ / "new" / "sub"));
  std::ofstream(dir_ / "plain") << "x";
  EXPECT_FALSE(writable(dir_ / "plain"));
  EXPECT_FALSE(writable(dir_ / "plain" / "below"));
}

}  // namespace
}  // namespace gran
