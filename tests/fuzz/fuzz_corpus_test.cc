// Replays the libFuzzer seed corpora (fuzz/corpus/<corpus>/) and the
// reproducers of the bugs the fuzzers found (fuzz/crashes/<target>/) through
// the harness bodies of fuzz/fuzz_targets.cc: each must return (a bad input
// is an InputError, swallowed there), never throw anything else or crash.
// Under the sanitizer build (.ci/run) this also catches the ASan/UBSan
// reports the fuzzers found.
#include "fuzz/fuzz_targets.h"

#include "io/bvh.h"
#include "io/keypoints.h"
#include "io/model_file.h"
#include "util/error.h"
#include "util/file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = PLCR_FUZZ_DIR;

// Regular files of dir, sorted; none when dir does not exist.
std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// "" when run returns, else what escaped.
std::string Replay(const fuzz::FuzzTarget& target, const fs::path& file) {
  const std::string bytes = ReadFileToString(file.string());
  try {
    target.run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  } catch (const std::exception& e) {
    return std::string("exception: ") + e.what();
  } catch (...) {
    return "a non-std exception";
  }
  return "";
}

class FuzzCorpus : public ::testing::TestWithParam<fuzz::FuzzTarget> {};

TEST_P(FuzzCorpus, SeedsAndReproducersAreHandled) {
  const fuzz::FuzzTarget& target = GetParam();
  const std::vector<fs::path> seeds = FilesIn(kFuzzDir / "corpus" / std::string(target.corpus));
  EXPECT_GE(seeds.size(), 2u) << "seed corpus fuzz/corpus/" << target.corpus << " is missing or nearly empty";
  std::vector<fs::path> files = seeds;
  const std::vector<fs::path> crashes = FilesIn(kFuzzDir / "crashes" / std::string(target.name));
  files.insert(files.end(), crashes.begin(), crashes.end());
  for (const fs::path& file : files) EXPECT_EQ(Replay(target, file), "") << file;
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzCorpus, ::testing::ValuesIn(fuzz::FuzzTargets()),
                         [](const ::testing::TestParamInfo<fuzz::FuzzTarget>& info) {
                           return std::string(info.param.name);
                         });

// The seed models are valid (else the payload fuzzer starts from nothing);
// after a format change, regenerate them (fuzz/make_model_seeds.cc).
TEST(FuzzCorpusSeeds, ModelSeedsAreValidModels) {
  const std::vector<fs::path> seeds = FilesIn(kFuzzDir / "corpus" / "model");
  ASSERT_FALSE(seeds.empty());
  for (const fs::path& file : seeds) {
    EXPECT_NO_THROW(ReadModel(file.string())) << file << ": regenerate with plcr_fuzz_make_model_seeds";
    EXPECT_LT(fs::file_size(file), 100u * 1024u) << file;
  }
}

// The BVH seeds parse, so the fuzzer starts inside the MOTION section.
TEST(FuzzCorpusSeeds, BvhSeedsParse) {
  const std::vector<fs::path> seeds = FilesIn(kFuzzDir / "corpus" / "bvh");
  ASSERT_FALSE(seeds.empty());
  for (const fs::path& file : seeds) EXPECT_NO_THROW(ReadBvh(file.string())) << file;
}

// What escaped fn as an InputError ("" when nothing did).
template <typename Fn>
std::string InputErrorOf(const Fn& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The stack overflows of fuzz/crashes/{bvh,openpose,coco}, at the depth a
// large file could have (the reproducers are the smallest that overflowed the
// fuzz build's stack; the normal build's frames are smaller).
TEST(FuzzRegression, DeeplyNestedBvhJointsAreAnInputError) {
  auto nested = [](int levels) {
    std::string text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n";
    for (int i = 0; i < levels; ++i) text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
    for (int i = 0; i < levels; ++i) text += "}\n";
    return text + "}\nMOTION\nFrames: 0\nFrame Time: 0.01\n";
  };
  EXPECT_EQ(ParseBvh(nested(256), "ok.bvh").joints.size(), 257u);
  const std::string error = InputErrorOf([&] { ParseBvh(nested(200000), "deep.bvh"); });
  // JOINT i (from 0) opens on line 5 + 3i; the first too deep is i = 256 (depth 257).
  EXPECT_NE(error.find("deep.bvh:773: expected at most 256 levels of nested JOINTs"), std::string::npos) << error;
}

TEST(FuzzRegression, DeeplyNestedJsonIsAnInputError) {
  constexpr int kLevels = 200000;
  const std::string nested = std::string(kLevels, '[') + std::string(kLevels, ']');
  std::string error = InputErrorOf([&] { ParseOpenPoseFrame(nested, "f_000000000000_keypoints.json", 0, {}); });
  EXPECT_NE(error.find("f_000000000000_keypoints.json: expected an OpenPose JSON object with \"people\", got array "
                       "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[..."),
            std::string::npos)
      << error;
  error = InputErrorOf([&] { ParseCocoResults("[" + nested + "]", "r.json", {}); });
  EXPECT_NE(error.find("r.json: [0]: expected an object, got array [[[["), std::string::npos) << error;
  // Short values are described in full, as before.
  error = InputErrorOf([&] { ParseCocoResults(R"([{"image_id":[1,{"a":null}]}])", "r.json", {}); });
  EXPECT_NE(error.find(R"([0].image_id: expected a frame file name or number, got array [1,{"a":null}])"),
            std::string::npos)
      << error;
}

// fuzz/crashes/model_payload/huge_node_count_1M.plcr: a 2 KB file whose node
// count (1,048,576, within the old limit) made the reader allocate ~600 MB
// of nodes and blocks before reading the first one.
TEST(FuzzRegression, NodeCountTheFileCannotHoldIsRefusedUpFront) {
  const fs::path file = kFuzzDir / "crashes" / "model_payload" / "huge_node_count_1M.plcr";
  const std::string error = InputErrorOf([&] { ReadModel(file.string()); });
  EXPECT_NE(error.find(": byte 1008: node count: count 1048576 needs at least"), std::string::npos) << error;
}

// fuzz/crashes/model/signed_overflow_child_pose_counts.plcr: two children of
// INT_MAX poses each overflowed the int sum in PoseModel::Validate (UBSan).
TEST(FuzzRegression, HugeChildPoseCountsAreAnInvalidModel) {
  const fs::path file = kFuzzDir / "crashes" / "model" / "signed_overflow_child_pose_counts.plcr";
  const std::string error = InputErrorOf([&] { ReadModel(file.string()); });
  EXPECT_NE(error.find("invalid model: node 0: children hold 4294967294 poses, the node 5"), std::string::npos)
      << error;
}

// Every dictionary line is one libFuzzer reads: a comment, blank, or
// [name=]"..." whose escapes are only \\, \" and \xNN (libFuzzer refuses
// "\n" and stops the target before it runs).
TEST(FuzzDictionaries, EveryLineIsOneLibFuzzerReads) {
  const std::regex entry(R"re(^([A-Za-z0-9_]+=)?"([^"\\]|\\\\|\\"|\\x[0-9A-Fa-f]{2})*"\s*$)re");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(kFuzzDir / "dict")) {
    std::istringstream lines(ReadFileToString(e.path().string()));
    int number = 0;
    for (std::string line; std::getline(lines, line);) {
      ++number;
      if (line.empty() || line[0] == '#') continue;
      ++entries;
      EXPECT_TRUE(std::regex_match(line, entry)) << e.path().string() << ":" << number << ": " << line;
    }
  }
  EXPECT_GT(entries, 50);
}

}  // namespace
}  // namespace plcr
