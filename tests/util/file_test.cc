// Whole-file reads, atomic writes, temporaries, the executable's folder (util/file.h).
#include "util/file.h"
#include "util/error.h"
#include "../common/expect_error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace plcr {
namespace {

namespace fs = std::filesystem;

TEST(File, AtomicWriteThenReadBackLeavesNoTemporary) {
  test::TempDir dir;
  const std::string path = dir / "out.txt";
  WriteFileAtomically(path, std::string("one\0two", 7));
  EXPECT_EQ(ReadFileToString(path), std::string("one\0two", 7));
  WriteFileAtomically(path, "replaced");
  EXPECT_EQ(ReadFileToString(path), "replaced");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(File, ReadErrorsNameThePath) {
  test::TempDir dir;
  test::ExpectError([&] { ReadFileToString(dir / "missing.txt"); }, {dir / "missing.txt"});
  test::ExpectError([&] { ReadFileToString(dir.path().string()); }, {dir.path().string()});
  WriteFileAtomically(dir / "big.txt", std::string(100, 'x'));
  test::ExpectError([&] { ReadFileToString(dir / "big.txt", 10); }, {dir / "big.txt"});
}

TEST(File, AtomicFileWriterWithoutCommitRemovesItsTemporary) {
  test::TempDir dir;
  const std::string path = dir / "piecewise.txt";
  {
    AtomicFileWriter writer(path);
    writer.Write("abandoned");
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir.path()));
  {
    AtomicFileWriter writer(path);
    writer.Write("a");
    writer.Write("b");
    writer.Commit();
  }
  EXPECT_EQ(ReadFileToString(path), "ab");
}

TEST(File, TemporaryNames) {
  const std::string part = PartPath("/x/overlay.mp4");
  EXPECT_EQ(part.rfind("/x/overlay.mp4.part-", 0), 0u) << part;
  EXPECT_TRUE(IsTemporaryOf("overlay.mp4.part", "overlay.mp4"));
  EXPECT_TRUE(IsTemporaryOf("overlay.mp4.part-123", "overlay.mp4"));
  EXPECT_TRUE(IsTemporaryOf("overlay.mp4.tmp-123", "overlay.mp4"));
  EXPECT_FALSE(IsTemporaryOf("overlay.mp4", "overlay.mp4"));
  EXPECT_FALSE(IsTemporaryOf("other.mp4.part", "overlay.mp4"));
}

TEST(File, ExecutableDirIsTheTestBinarysFolder) {
  const fs::path dir = ExecutableDir();
  EXPECT_TRUE(fs::is_directory(dir)) << dir;
  EXPECT_TRUE(fs::exists(dir / PLCR_TEST_BINARY_NAME)) << dir;
}

}  // namespace
}  // namespace plcr
