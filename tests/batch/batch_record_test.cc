// What plcr batch reads back from a clip's folder, in-process: the record
// round-trips, a wrongly typed field names the file and the field, an output's
// state sees a change even when its size and mtime are put back.
#include "batch/batch_record.h"
#include "util/error.h"
#include "../common/expect_error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace plcr {
namespace {

namespace fs = std::filesystem;

TEST(BatchRecord, RoundTripsThroughItsJson) {
  ClipRecord r;
  r.status = ClipStatus::kComplete;
  r.error = "";
  r.seconds = 1.25;
  r.attempts = 2;
  r.keypoints = "/data/k.csv";
  r.video = "/data/v.mp4";
  r.arguments = {"--no-video", "--fps=30"};
  r.options_fingerprint = "0123456789abcdef";
  r.outputs = {{"trajectories.csv", 10, 1234567890123, "00000000000000aa"}, {"summary.json", 5, 7, "bb"}};
  const ClipRecord back = ParseClipRecord(r.ToJson("clip").dump(), "batch.json");
  EXPECT_EQ(back.status, r.status);
  EXPECT_EQ(back.seconds, r.seconds);
  EXPECT_EQ(back.attempts, r.attempts);
  EXPECT_EQ(back.keypoints, r.keypoints);
  EXPECT_EQ(back.video, r.video);
  EXPECT_EQ(back.arguments, r.arguments);
  EXPECT_EQ(back.options_fingerprint, r.options_fingerprint);
  EXPECT_EQ(back.outputs, r.outputs);
}

TEST(BatchRecord, WronglyTypedFieldsNameTheFileAndTheField) {
  test::ExpectError([] { ParseClipRecord(R"({"status": 5})", "a/batch.json"); },
                    {"a/batch.json: field 'status': expected a string, got number"});
  test::ExpectError([] { ParseClipRecord(R"({"status": "done"})", "a/batch.json"); },
                    {"field 'status': 'done' is not a clip status"});
  test::ExpectError(
      [] { ParseClipRecord(R"({"status": "complete", "outputs": [{"name": "x", "size": "1"}]})", "b.json"); },
      {"b.json: field 'outputs[0].size': expected a whole number, got string"});
  test::ExpectError([] { ParseClipRecord(R"({"status": "complete", "outputs": [{"name": "../x"}]})", "b.json"); },
                    {"field 'outputs[0].name'"});
  test::ExpectError([] { ParseVideoSummaryFile(R"({"status": "complete", "timing": {"frames": -3}})", "s.json"); },
                    {"s.json: field 'timing.frames': expected a whole number in [0, 2e9]"});
  test::ExpectError(
      [] {
        ParseVideoSummaryFile(R"({"status": "complete", "fingerprint": {"options": "x", "inputs": [{"role": 1}]}})",
                              "s.json");
      },
      {"field 'fingerprint.inputs[0].role': expected a string"});
  test::ExpectError([] { ParseVideoSummaryFile("[1, 2", "s.json"); }, {"s.json: byte", "not JSON"});
  test::ExpectError(
      [] {
        ParseBatchPlan(R"({"clips": [{"name": "batch_summary.json", "keypoints": "k", "arguments": []}]})", "p.json");
      },
      {"p.json: field 'clips[0].name': expected a clip's folder name"});
}

TEST(BatchRecord, AnOutputsStateSeesAChangeUnderTheSameSizeAndTime) {
  test::TempDir dir;
  const std::string path = dir / "trajectories.csv";
  std::string text(40000, 'a');
  { std::ofstream(path, std::ios::binary) << text; }
  OutputFileState before;
  ASSERT_TRUE(StatOutputFile(dir.path().string(), "trajectories.csv", &before));
  EXPECT_EQ(before.size, 40000);
  const auto time = fs::last_write_time(path);
  for (size_t at : {size_t{100}, text.size() - 100}) {  // in the first and in the last 16 KiB
    std::string changed = text;
    changed[at] = 'b';
    { std::ofstream(path, std::ios::binary) << changed; }
    fs::last_write_time(path, time);
    OutputFileState after;
    ASSERT_TRUE(StatOutputFile(dir.path().string(), "trajectories.csv", &after));
    EXPECT_EQ(after.size, before.size);
    EXPECT_EQ(after.mtime_ns, before.mtime_ns);
    EXPECT_NE(after, before) << "a byte changed at " << at;
  }
  OutputFileState none;
  EXPECT_FALSE(StatOutputFile(dir.path().string(), "missing.csv", &none));
  EXPECT_FALSE(StatOutputFile(dir.path().string(), ".", &none));  // a folder is not an output file
}

}  // namespace
}  // namespace plcr
