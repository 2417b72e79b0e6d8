// Whole-file reads, atomic writes, temporaries, the executable's folder (util/file.h).
#include "util/file.h"
#include "util/error.h"
#include "../common/expect_error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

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

// Writers open and commit temporaries on 4 threads while another ends the
// process: what is left is complete files only, never a .tmp-<pid>.
TEST(File, RemoveTemporaryFilesAndExitLeavesNoTemporaryWhileWritersRun) {
  test::TempDir dir;
  const std::string folder = dir.path().string();
  EXPECT_EXIT(
      {
        std::atomic<int> opened{0};
        std::vector<std::thread> writers;
        for (int t = 0; t < 4; ++t)
          writers.emplace_back([&, t] {
            for (int n = 0;; ++n) {
              AtomicFileWriter writer(folder + "/w" + std::to_string(t) + "_" + std::to_string(n % 50));
              writer.Write("piece");
              ++opened;
              if (n % 2 == 0) writer.Commit();
            }
          });
        while (opened.load() < 400) std::this_thread::yield();
        RemoveTemporaryFilesAndExit(7, "stopped");
      },
      ::testing::ExitedWithCode(7), "stopped");
  int complete = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    complete += ReadFileToString(e.path().string()) == "piece";
  }
  EXPECT_GT(complete, 0);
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
