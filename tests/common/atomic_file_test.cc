// Atomic writes: a finished file is replaced only by a complete new one; a failed writer leaves the old file
// and no temporary behind.
#include "uavpursuit/common/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include "uavpursuit/common/error.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace uavpursuit {
namespace {

// A directory per test (ctest runs the tests of this file side by side, and some empty their directory first).
std::string TempPath(const std::string& name) {
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string dir = std::filesystem::temp_directory_path() / ("uavp_atomic_test_" + test);
  std::filesystem::create_directories(dir);
  return dir + "/" + name;
}

int FilesIn(const std::string& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFileTest, WriterByNameReplacesFileOnlyWhenItSucceeds) {
  const std::string path = TempPath("with.bin");
  const std::string dir = std::filesystem::path(path).parent_path();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  WriteFileAtomic(path, "old");
  WriteFileAtomicWith(path, [](const std::string& tmp) { std::ofstream(tmp) << "new content"; });
  EXPECT_EQ(ReadFile(path), "new content");
  EXPECT_EQ(FilesIn(dir), 1) << "no temporary file left";
  EXPECT_THROW(WriteFileAtomicWith(path,
                                   [](const std::string& tmp) {
                                     std::ofstream(tmp) << "half";
                                     throw std::runtime_error("writer failed");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadFile(path), "new content") << "the finished file survives a failed write";
  EXPECT_EQ(FilesIn(dir), 1) << "the failed writer's temporary file is removed";
  // A writer that produces no file: an InputError naming the path, the old file kept.
  try {
    WriteFileAtomicWith(path, [](const std::string&) {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(path), "new content");
}

TEST(AtomicFileTest, StagedFilesAreWrittenTogetherOrNotAtAll) {
  const std::string a = TempPath("a.json"), b = TempPath("b.csv");
  const std::string dir = std::filesystem::path(a).parent_path();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  WriteFileAtomic(a, "old a");
  WriteFileAtomic(b, "old b");
  {  // A path that cannot be written: the error names it, the files staged before it are not renamed.
    StagedFiles files;
    files.Add(a, "new a");
    EXPECT_EQ(ReadFile(a), "old a") << "nothing is in place before Commit";
    try {
      files.Add(dir + "/no_such_dir/c.csv", "c");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("no_such_dir/c.csv: cannot write"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ReadFile(a), "old a");
  EXPECT_EQ(FilesIn(dir), 2) << "the abandoned set's temporary files are removed";
  {
    StagedFiles files;
    files.Add(a, "new a");
    files.Add(b, "new b");
    EXPECT_THROW(files.Add(a, "again"), InputError) << "the same file twice";
    files.Commit();
  }
  EXPECT_EQ(ReadFile(a), "new a");
  EXPECT_EQ(ReadFile(b), "new b");
  EXPECT_EQ(FilesIn(dir), 2);
}

// Renaming over a device or a FIFO would replace it (root replaced /dev/full with `eval --out /dev/full`);
// reading one would never end (/dev/zero) or wait for a writer.
TEST(AtomicFileTest, DevicesAndFifosAreNeitherReplacedNorRead) {
  const std::string dir = std::filesystem::path(TempPath("x")).parent_path();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(WriteFileAtomic(fifo, "x"), InputError);
  EXPECT_TRUE(std::filesystem::is_fifo(fifo)) << "the FIFO is still there";
  EXPECT_EQ(FilesIn(dir), 1) << "no temporary file left";
  try {
    ReadFile(fifo);
    ADD_FAILURE() << "read a FIFO";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fifo + ": not a regular file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadFile("/dev/zero"), InputError);
  EXPECT_THROW(WriteFileAtomic(dir, "x"), InputError);  // a directory
  EXPECT_NO_THROW(CheckRegularFile(dir + "/missing"));  // the caller's open reports a missing file
}

}  // namespace
}  // namespace uavpursuit
