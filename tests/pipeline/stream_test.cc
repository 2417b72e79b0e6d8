// plcr video on keypoint streams: OpenPose JSON lines on stdin and a folder
// followed while it is written; the streams read here are written by the
// test (a thread, or a shell loop slower than the reader). The fixtures: the
// bundled sample (one person) and two people made from it (crossing, in
// shuffled people[] order, with a gap), and the real OpenPose clips of
// ../shared when present.
#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "pipeline/video_pipeline.h"
#include "tracking/tracking.h"
#include "util/error.h"
#include "util/file.h"
#include "video/video_io.h"
#include "../common/test_util.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <csignal>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

namespace plcr {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kSample = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30";

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The sample's OpenPose files, in frame order.
std::vector<Json> SampleFrames() {
  std::map<int, Json> frames;
  for (const auto& e : fs::directory_iterator(kSample + "/openpose")) {
    const auto n = OpenPoseFrameNumber(e.path().filename().string());
    if (n) frames[static_cast<int>(*n)] = Json::parse(ReadText(e.path().string()));
  }
  std::vector<Json> out;
  for (auto& [f, j] : frames) out.push_back(j);
  return out;
}

// Two people from the sample: person A = frame i, person B = frame i + 40
// moved from 200 px right to 200 px left (they cross); people[] order
// swapped on odd frames; frames 60-64 missing.
std::vector<Json> TwoPeopleFrames() {
  const std::vector<Json> one = SampleFrames();
  std::vector<Json> out;
  const int n = static_cast<int>(one.size()) - 40;
  for (int i = 0; i < n; ++i) {
    if (i >= 60 && i < 65) continue;
    Json a = one[i]["people"][0], b = one[i + 40]["people"][0];
    const double dx = 200.0 - 400.0 * i / n;
    auto& kp = b["pose_keypoints_2d"];
    for (size_t k = 0; k + 2 < kp.size(); k += 3)
      if (kp[k + 2].get<double>() > 0) kp[k] = kp[k].get<double>() + dx;
    Json frame = {{"version", 1.3}, {"people", Json::array()}};
    frame["people"].push_back(i % 2 ? b : a);
    frame["people"].push_back(i % 2 ? a : b);
    frame["frame"] = i;
    out.push_back(frame);
  }
  return out;
}

// The frames as an OpenPose folder.
void WriteFolder(const std::vector<Json>& frames, const std::string& dir) {
  fs::create_directories(dir);
  for (size_t i = 0; i < frames.size(); ++i) {
    const int frame = frames[i].value("frame", static_cast<int>(i));
    std::ofstream(fmt::format("{}/clip_{:012d}_keypoints.json", dir, frame)) << frames[i].dump(2);
  }
}

// The frames as the lines of a stream.
std::string Lines(const std::vector<Json>& frames) {
  std::string s;
  for (const Json& f : frames) s += f.dump() + "\n";
  return s;
}

void WriteAll(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    ASSERT_GT(n, 0);
    done += static_cast<size_t>(n);
  }
}

// Every frame of a stream.
std::vector<KeypointFrame> Drain(KeypointStream* stream) {
  std::vector<KeypointFrame> frames;
  while (auto f = stream->Next()) frames.push_back(std::move(*f));
  return frames;
}

// A stream of the text written to a pipe (by a thread, in pieces of `piece`
// bytes with `pause` between, or at once), read to its end.
struct PipeRead {
  std::vector<KeypointFrame> frames;
  KeypointStreamStats stats;
};
PipeRead ReadThroughPipe(const std::string& text, size_t piece = 0, std::chrono::milliseconds pause = {},
                         KeypointStreamOptions options = {}, bool close = true) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  std::thread writer([&] {
    if (piece == 0) WriteAll(fds[1], text);
    for (size_t at = 0; piece > 0 && at < text.size(); at += piece) {
      WriteAll(fds[1], text.substr(at, piece));
      std::this_thread::sleep_for(pause);
    }
    if (close) ::close(fds[1]);
  });
  auto stream = OpenKeypointLineStream(fds[0], "<pipe>", KeypointReadOptions{}, options);
  PipeRead out;
  out.frames = Drain(stream.get());
  out.stats = stream->stats();
  writer.join();
  if (!close) ::close(fds[1]);
  ::close(fds[0]);
  return out;
}

// The tracks of the detections, frame by frame.
std::vector<std::vector<int>> TrackIds(const std::vector<KeypointFrame>& frames) {
  std::vector<std::vector<int>> ids;
  for (const KeypointFrame& f : frames) {
    ids.emplace_back();
    for (const Detection& d : f.people) ids.back().push_back(d.track);
  }
  return ids;
}

void ExpectSameDetections(const std::vector<KeypointFrame>& a, const std::vector<KeypointFrame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].frame, b[i].frame);
    ASSERT_EQ(a[i].people.size(), b[i].people.size()) << "frame " << a[i].frame;
    for (size_t k = 0; k < a[i].people.size(); ++k) {
      EXPECT_EQ(a[i].people[k].observation.keypoints_in_image, b[i].people[k].observation.keypoints_in_image);
      EXPECT_EQ(a[i].people[k].observation.weights, b[i].people[k].observation.weights);
    }
  }
}

// ---- Online tracking equals offline -------------------------------------

// The stream read line by line and tracked online against the folder read
// whole and tracked by AssignTracks: the same detections, the same ids.
void ExpectOnlineEqualsOffline(const std::vector<Json>& frames, int min_tracks) {
  test::TempDir dir;
  WriteFolder(frames, dir / "openpose");
  KeypointSequence offline = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  const TrackingSummary offline_summary = AssignTracks(&offline, TrackingOptions{});

  const PipeRead read = ReadThroughPipe(Lines(frames));
  std::vector<KeypointFrame> online = read.frames;
  OnlineTracker tracker{TrackingOptions{}};
  for (KeypointFrame& f : online) tracker.Assign(&f);
  ExpectSameDetections(online, offline.frames);
  EXPECT_EQ(TrackIds(online), TrackIds(offline.frames));
  EXPECT_EQ(tracker.summary().tracks, offline_summary.tracks);
  EXPECT_EQ(tracker.summary().births, offline_summary.births);
  EXPECT_EQ(tracker.summary().deaths, offline_summary.deaths);
  EXPECT_GE(offline_summary.tracks, min_tracks);
  EXPECT_EQ(read.stats.skipped, 0);
}

TEST(OnlineTracking, EqualsOfflineOnTheSample) { ExpectOnlineEqualsOffline(SampleFrames(), 1); }

TEST(OnlineTracking, EqualsOfflineOnTwoPeopleCrossingWithAGap) {
  const std::vector<Json> frames = TwoPeopleFrames();
  ExpectOnlineEqualsOffline(frames, 2);
  // And the association is right: each person keeps its id through the
  // crossing and the shuffled order (A is people[0] on even frames).
  test::TempDir dir;
  WriteFolder(frames, dir / "openpose");
  KeypointSequence s = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  OnlineTracker tracker{TrackingOptions{}};
  for (KeypointFrame& f : s.frames) {
    tracker.Assign(&f);
    const int a = f.frame % 2 ? f.people[1].track : f.people[0].track;
    const int b = f.frame % 2 ? f.people[0].track : f.people[1].track;
    EXPECT_EQ(a, 0) << "frame " << f.frame;
    EXPECT_EQ(b, 1) << "frame " << f.frame;
  }
  EXPECT_EQ(tracker.live_tracks(), 2);
}

TEST(OnlineTracking, EqualsOfflineOnTheRealClips) {
  const std::string shared = test::SharedDir();
  int clips = 0;
  for (const std::string clip : {"dgs-gebaerden", "raga-1person"}) {
    const std::string dir = shared + "/data/realclips/" + clip + "/output_json";
    if (shared.empty() || !fs::is_directory(dir)) continue;
    std::map<int, Json> by_frame;
    for (const auto& e : fs::directory_iterator(dir))
      if (auto n = OpenPoseFrameNumber(e.path().filename().string()))
        by_frame[static_cast<int>(*n)] = Json::parse(ReadText(e.path().string()));
    std::vector<Json> frames;
    for (auto& [n, j] : by_frame) {
      j["frame"] = n;
      frames.push_back(j);
    }
    SCOPED_TRACE(clip);
    ExpectOnlineEqualsOffline(frames, 1);
    ++clips;
  }
  if (clips == 0)
    GTEST_SKIP() << "no real clips: " << (shared.empty() ? "../shared" : shared) << "/data/realclips not found";
}

// The sample's person unseen in frames 20-39 (longer than --track-max-gap
// 10, within --track-stitch-gap 50): a file's CleanTracks joins the two
// tracks; the online tracker with stitching keeps the id at the return.
std::vector<Json> SampleWithAGap() {
  std::vector<Json> frames = SampleFrames();
  for (int i = 20; i < 40; ++i) frames[i]["people"] = Json::array();
  return frames;
}

TEST(OnlineTracking, StitchingAtBirthJoinsAGapAsCleanTracksDoes) {
  const std::vector<Json> frames = SampleWithAGap();
  test::TempDir dir;
  WriteFolder(frames, dir / "openpose");
  KeypointSequence offline = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  TrackingSummary offline_summary = AssignTracks(&offline, TrackingOptions{});
  EXPECT_EQ(offline_summary.tracks, 2) << "the gap ends the first track";
  CleanTracks(&offline, TrackingOptions{}, &offline_summary);
  EXPECT_EQ(offline_summary.stitched, 1);
  EXPECT_EQ(offline_summary.tracks, 1);

  KeypointSequence online = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  OnlineTracker tracker(TrackingOptions{}, /*stitch=*/true);
  for (KeypointFrame& f : online.frames) tracker.Assign(&f);
  EXPECT_EQ(TrackIds(online.frames), TrackIds(offline.frames));
  EXPECT_EQ(tracker.summary().stitched, 1);
  EXPECT_EQ(tracker.summary().tracks, 1);
  EXPECT_EQ(tracker.summary().deaths, 1) << "it died (unseen for more than max_gap) and came back";

  // Without stitching, or with a gap longer than --track-stitch-gap: a new track.
  KeypointSequence plain = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  OnlineTracker no_stitch{TrackingOptions{}};
  for (KeypointFrame& f : plain.frames) no_stitch.Assign(&f);
  EXPECT_EQ(no_stitch.summary().tracks, 2);
  TrackingOptions short_gap;
  short_gap.stitch_max_gap = 15;
  KeypointSequence far = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
  OnlineTracker too_late(short_gap, /*stitch=*/true);
  for (KeypointFrame& f : far.frames) too_late.Assign(&f);
  EXPECT_EQ(too_late.summary().tracks, 2);
  EXPECT_EQ(too_late.summary().stitched, 0);
}

// Someone else, at the other side of a wide picture (the person moved 1000
// px), or of another size (half as tall), is not taken for the one who left:
// by CleanTracks' test, online and offline alike.
TEST(OnlineTracking, StitchingNeedsTheSamePlaceAndSize) {
  for (const bool shift : {true, false}) {
    SCOPED_TRACE(shift ? "moved 1000 px" : "half as tall");
    std::vector<Json> frames = SampleWithAGap();
    for (int i = 40; i < static_cast<int>(frames.size()); ++i)
      for (auto& person : frames[i]["people"]) {
        auto& kp = person["pose_keypoints_2d"];
        for (size_t k = 0; k + 2 < kp.size(); k += 3) {
          if (kp[k + 2].get<double>() <= 0) continue;
          if (shift)
            kp[k] = kp[k].get<double>() + 1000;
          else
            kp[k + 1] = kp[k + 1].get<double>() * 0.5;
        }
      }
    test::TempDir dir;
    WriteFolder(frames, dir / "openpose");
    KeypointSequence s = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
    OnlineTracker tracker(TrackingOptions{}, /*stitch=*/true);
    for (KeypointFrame& f : s.frames) tracker.Assign(&f);
    EXPECT_EQ(tracker.summary().stitched, 0);
    EXPECT_EQ(tracker.summary().tracks, 2);
    KeypointSequence offline = ReadOpenPoseFolder(dir / "openpose", KeypointReadOptions{});
    TrackingSummary offline_summary = AssignTracks(&offline, TrackingOptions{});
    CleanTracks(&offline, TrackingOptions{}, &offline_summary);
    EXPECT_EQ(offline_summary.stitched, 0);
  }
}

TEST(OnlineTracking, FramesMustIncrease) {
  OnlineTracker tracker{TrackingOptions{}};
  KeypointFrame f;
  f.frame = 3;
  tracker.Assign(&f);
  EXPECT_THROW(tracker.Assign(&f), std::invalid_argument);
  TrackingOptions bad;
  bad.max_gap = -1;
  EXPECT_THROW(OnlineTracker{bad}, OptionError);
}

// The caps of a stream: a detection that would start a track beyond
// max_live_tracks (or max_tracks in all) gets -1 and is counted; a track that
// dies (no stitching) is reported once by TakeRetired.
// Keypoint frame `number`: the sample's first person once per shift, moved right by it (px).
KeypointFrame PeopleAt(int number, std::initializer_list<double> shifts) {
  static const Json person = SampleFrames()[0]["people"][0];
  Json f = {{"version", 1.3}, {"people", Json::array()}};
  for (double dx : shifts) {
    Json p = person;
    auto& kp = p["pose_keypoints_2d"];
    for (size_t k = 0; k + 2 < kp.size(); k += 3)
      if (kp[k + 2].get<double>() > 0) kp[k] = kp[k].get<double>() + dx;
    f["people"].push_back(p);
  }
  OpenPoseFolderLayout layout;
  return ParseOpenPoseFrame(f.dump(), "frame", number, KeypointReadOptions{}, &layout);
}

std::vector<int> TrackIds(const KeypointFrame& frame) {
  std::vector<int> ids;
  for (const Detection& d : frame.people) ids.push_back(d.track);
  return ids;
}

// A track that dies before a live one (listed after it) is the one kept for
// stitching, and the one reported finished past the gap. Both used to be the
// live one's copy (std::remove_if leaves unspecified elements at the end):
// the dead one's detection started a new track, and finishing a track still
// alive freed its state under the pipeline (a crash on the adversarial soak).
TEST(OnlineTracking, ADeadTrackIsStitchedAndFinishedByItsOwnId) {
  TrackingOptions options;
  options.max_gap = 0;
  options.stitch_max_gap = 3;
  OnlineTracker tracker(options, /*stitch=*/true);
  KeypointFrame f0 = PeopleAt(0, {0, 1000});  // A = 0, B = 1
  tracker.Assign(&f0);
  for (int i = 1; i <= 3; ++i) {
    KeypointFrame f = PeopleAt(i, {1000});  // A dies at frame 2
    tracker.Assign(&f);
    EXPECT_EQ(TrackIds(f), (std::vector<int>{1}));
  }
  KeypointFrame f4 = PeopleAt(4, {0});  // A again, 3 frames after its last: stitched to 0
  tracker.Assign(&f4);
  EXPECT_EQ(TrackIds(f4), (std::vector<int>{0}));
  EXPECT_EQ(tracker.summary().stitched, 1);
  EXPECT_TRUE(tracker.TakeRetired().empty());
  // Now B (last seen at 3) dies at 5, A (last seen at 4) at 6; each is finished 3 frames after.
  for (int i = 5; i <= 9; ++i) {
    KeypointFrame f = PeopleAt(i, {});
    tracker.Assign(&f);
    const std::vector<int> retired = tracker.TakeRetired();
    if (i == 8)
      EXPECT_EQ(retired, (std::vector<int>{1})) << "frame " << i;
    else if (i == 9)
      EXPECT_EQ(retired, (std::vector<int>{0})) << "frame " << i;
    else
      EXPECT_TRUE(retired.empty()) << "frame " << i;
  }
}

TEST(OnlineTracking, CapsRefuseNewTracksAndFinishedTracksAreReported) {
  auto frame_of = [](int number, std::initializer_list<double> shifts) { return PeopleAt(number, shifts); };
  TrackingOptions options;
  options.max_gap = 2;
  options.stitch_max_gap = 0;
  options.max_live_tracks = 3;
  options.max_tracks = 4;
  OnlineTracker tracker(options, /*stitch=*/true);
  KeypointFrame f0 = frame_of(0, {0, 1000, 2000, 3000, 4000});
  tracker.Assign(&f0);
  std::vector<int> ids;
  for (const Detection& d : f0.people) ids.push_back(d.track);
  EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, -1, -1}));
  EXPECT_EQ(tracker.summary().capped_detections, 2);
  EXPECT_TRUE(tracker.TakeRetired().empty());
  // Frame 4: the three died (unseen for 3 > max_gap frames); one more track fits max_tracks, not two.
  KeypointFrame f4 = frame_of(4, {5000, 6000});
  tracker.Assign(&f4);
  EXPECT_EQ(f4.people[0].track, 3);
  EXPECT_EQ(f4.people[1].track, -1);
  EXPECT_EQ(tracker.TakeRetired(), (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(tracker.TakeRetired().empty());
  EXPECT_EQ(tracker.summary().tracks, 4);
  EXPECT_EQ(tracker.summary().capped_detections, 3);
}

// ---- The line stream ----------------------------------------------------

TEST(KeypointLineStream, ASlowWriterInSmallPiecesGivesEveryFrame) {
  const std::vector<Json> frames = SampleFrames();
  // 700-byte pieces, 1 ms apart: lines arrive in several reads, the reader waits.
  const PipeRead read =
      ReadThroughPipe(Lines(std::vector<Json>(frames.begin(), frames.begin() + 30)), 700, std::chrono::milliseconds(1));
  ASSERT_EQ(read.frames.size(), 30u);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(read.frames[i].frame, i);  // no "frame" field: 0, 1, 2, ...
  EXPECT_EQ(read.stats.lines, 30);
  EXPECT_FALSE(read.stats.ended_mid_line);
  EXPECT_FALSE(read.stats.idle_timeout);
}

TEST(KeypointLineStream, BadLinesAreSkippedCountedAndNamed) {
  const std::vector<Json> frames = SampleFrames();
  std::string text;
  text += frames[0].dump() + "\n";                 // line 1: frame 0
  text += frames[1].dump().substr(0, 100) + "\n";  // line 2: truncated JSON
  text += "\n";                                    // blank: not counted
  Json f5 = frames[5];
  f5["frame"] = 5;
  text += f5.dump() + "\n";  // line 3: frame 5
  Json back = frames[2];
  back["frame"] = 4;
  text += back.dump() + "\n";  // line 4: backwards
  Json bad_field = frames[6];
  bad_field["people"][0]["pose_keypoints_2d"] = Json::array({1, 2, 3});
  text += bad_field.dump() + "\n";  // line 5: bad field
  Json bad_frame = frames[6];
  bad_frame["frame"] = "six";
  text += bad_frame.dump() + "\n";          // line 6: bad frame field
  text += frames[7].dump() + "\n";          // line 7: frame 6
  text += frames[8].dump().substr(0, 300);  // line 8: cut, no newline
  const PipeRead read = ReadThroughPipe(text);
  ASSERT_EQ(read.frames.size(), 3u);
  EXPECT_EQ(read.frames[0].frame, 0);
  EXPECT_EQ(read.frames[1].frame, 5);
  EXPECT_EQ(read.frames[2].frame, 6);
  EXPECT_EQ(read.stats.lines, 8);
  EXPECT_EQ(read.stats.skipped, 5);
  EXPECT_EQ(read.stats.frames_backwards, 1);
  EXPECT_TRUE(read.stats.ended_mid_line);
  ASSERT_EQ(read.stats.skips.size(), 5u);
  EXPECT_NE(read.stats.skips[0].find("<pipe>: line 2"), std::string::npos) << read.stats.skips[0];
  EXPECT_NE(read.stats.skips[0].find("invalid JSON"), std::string::npos) << read.stats.skips[0];
  EXPECT_NE(read.stats.skips[1].find("line 4: frame 4 is not after the previous frame 5"), std::string::npos)
      << read.stats.skips[1];
  EXPECT_NE(read.stats.skips[2].find("line 5"), std::string::npos) << read.stats.skips[2];
  EXPECT_NE(read.stats.skips[2].find("people[0].pose_keypoints_2d has 3 numbers"), std::string::npos)
      << read.stats.skips[2];
  EXPECT_NE(read.stats.skips[3].find("line 6: frame: expected an integer"), std::string::npos) << read.stats.skips[3];
  EXPECT_NE(read.stats.skips[4].find("line 8"), std::string::npos) << read.stats.skips[4];
  EXPECT_NE(read.stats.skips[4].find("the stream ended in this line"), std::string::npos) << read.stats.skips[4];
}

TEST(KeypointLineStream, TheLastLineWithoutANewlineIsRead) {
  const std::vector<Json> frames = SampleFrames();
  const PipeRead read = ReadThroughPipe(frames[0].dump() + "\n" + frames[1].dump());
  ASSERT_EQ(read.frames.size(), 2u);
  EXPECT_TRUE(read.stats.ended_mid_line);
  EXPECT_EQ(read.stats.skipped, 0);
}

TEST(KeypointLineStream, AStalledPipeEndsAfterTheIdleTimeout) {
  const std::vector<Json> frames = SampleFrames();
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 0.2;
  // The writer writes three lines and keeps the pipe open (a stalled producer).
  const PipeRead read = ReadThroughPipe(Lines(std::vector<Json>(frames.begin(), frames.begin() + 3)), 0, {}, options,
                                        /*close=*/false);
  EXPECT_EQ(read.frames.size(), 3u);
  EXPECT_TRUE(read.stats.idle_timeout);
}

TEST(KeypointLineStream, ACancelEndsAWaitingRead) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 0;  // for ever
  CancelToken cancel;
  auto stream = OpenKeypointLineStream(fds[0], "<pipe>", KeypointReadOptions{}, options, cancel);
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    cancel.Cancel();
  });
  EXPECT_FALSE(stream->Next().has_value());
  canceller.join();
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST(KeypointLineStream, ALineLongerThanTheLimitIsSkipped) {
  const std::vector<Json> frames = SampleFrames();
  KeypointStreamOptions options;
  options.max_line_bytes = 4096;
  const std::string text =
      frames[0].dump() + "\n" + std::string(10000, ' ') + frames[1].dump() + "\n" + frames[2].dump() + "\n";
  const PipeRead read = ReadThroughPipe(text, 1500, std::chrono::milliseconds(0), options);
  ASSERT_EQ(read.frames.size(), 2u);
  EXPECT_EQ(read.stats.skipped, 1);
  ASSERT_FALSE(read.stats.skips.empty());
  EXPECT_NE(read.stats.skips[0].find("line 2: longer than 4096 bytes"), std::string::npos) << read.stats.skips[0];
  EXPECT_EQ(read.frames[1].frame, 1);  // the previous frame + 1: the skipped line gave no frame
}

// ---- A followed folder --------------------------------------------------

TEST(FollowedFolder, FilesWrittenSlowlyAndHalfWrittenAreReadInOrderToTheSentinel) {
  const std::vector<Json> frames = SampleFrames();
  test::TempDir dir;
  fs::create_directories(dir / "op");
  // Two files there before, then the writer (slower than the reader): each
  // file written in two halves with a pause, a file out of order (frame 1
  // after 3: skipped), then END.
  WriteFolder({frames[0]}, dir / "op");
  std::atomic<int> last_read{-1};
  std::thread writer([&] {
    for (int i = 2; i < 12; ++i) {
      const std::string path = fmt::format("{}/clip_{:012d}_keypoints.json", dir / "op", i);
      const std::string text = frames[i].dump(1);
      {
        std::ofstream out(path);
        out << text.substr(0, text.size() / 2) << std::flush;
        std::this_thread::sleep_for(std::chrono::milliseconds(30));
        out << text.substr(text.size() / 2);
      }
      if (i == 3) {  // once frame 3 is read, frame 1 appears: too late
        while (last_read.load() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        std::ofstream(fmt::format("{}/clip_{:012d}_keypoints.json", dir / "op", 1)) << frames[1].dump();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::ofstream(dir / "op/END") << "";
  });
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 0;  // only the sentinel ends it
  auto stream = FollowOpenPoseFolder(dir / "op", KeypointReadOptions{}, options);
  std::vector<KeypointFrame> read;
  while (auto f = stream->Next()) {
    last_read.store(f->frame);
    read.push_back(std::move(*f));
  }
  writer.join();
  std::vector<int> numbers;
  for (const KeypointFrame& f : read) numbers.push_back(f.frame);
  EXPECT_EQ(numbers, (std::vector<int>{0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  EXPECT_TRUE(stream->stats().sentinel);
  EXPECT_EQ(stream->stats().skipped, 1);
  EXPECT_EQ(stream->stats().frames_backwards, 1);
  KeypointSequence whole = ReadOpenPoseFolder(dir / "op", KeypointReadOptions{});
  whole.frames.erase(whole.frames.begin() + 1);  // frame 1, skipped by the stream
  ExpectSameDetections(read, whole.frames);
}

TEST(FollowedFolder, EndsAfterTheIdleTimeoutAndSkipsAFileLeftHalfWritten) {
  const std::vector<Json> frames = SampleFrames();
  test::TempDir dir;
  WriteFolder({frames[0], frames[1]}, dir / "op");
  std::ofstream(dir / "op/clip_000000000002_keypoints.json") << frames[2].dump().substr(0, 50);
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 0.2;
  auto stream = FollowOpenPoseFolder(dir / "op", KeypointReadOptions{}, options);
  EXPECT_EQ(Drain(stream.get()).size(), 2u);
  EXPECT_TRUE(stream->stats().idle_timeout);
  EXPECT_EQ(stream->stats().skipped, 1);
  ASSERT_FALSE(stream->stats().skips.empty());
  EXPECT_NE(stream->stats().skips[0].find("clip_000000000002_keypoints.json"), std::string::npos);
  EXPECT_NE(stream->stats().skips[0].find("cut short"), std::string::npos);
  // A folder that never appears: waited for up to the idle timeout, then an error naming it.
  auto none = FollowOpenPoseFolder(dir / "none", KeypointReadOptions{}, options);
  try {
    none->Next();
    ADD_FAILURE() << "no error for a folder that never appeared";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("none: no such folder after waiting 0.2 s"), std::string::npos) << e.what();
  }
}

// 400 files written one by one while the follower reads: every frame in
// order, and the folder listed once (at the start), not at every poll (a
// listing per poll made following 6000 files take 42.6 s).
TEST(FollowedFolder, APollDoesNotListTheFolderAgain) {
  const int probe = ::inotify_init1(IN_CLOEXEC);
  if (probe < 0) GTEST_SKIP() << "no inotify here: the follower lists the folder at every poll";
  ::close(probe);
  const std::vector<Json> frames = SampleFrames();
  test::TempDir dir;
  fs::create_directories(dir / "op");
  constexpr int kFiles = 400;
  std::thread writer([&] {
    for (int i = 0; i < kFiles; ++i) {
      Json f = frames[i % frames.size()];
      f["frame"] = i;
      WriteFolder({f}, dir / "op");
    }
    std::ofstream(dir / "op/END") << "";
  });
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 10;
  auto stream = FollowOpenPoseFolder(dir / "op", KeypointReadOptions{}, options);
  const std::vector<KeypointFrame> read = Drain(stream.get());
  writer.join();
  ASSERT_EQ(read.size(), static_cast<size_t>(kFiles));
  for (int i = 0; i < kFiles; ++i) ASSERT_EQ(read[i].frame, i);
  EXPECT_TRUE(stream->stats().sentinel);
  EXPECT_EQ(stream->stats().skipped, 0);
  EXPECT_LE(stream->stats().folder_listings, 2);
}

// As on stdin: a second file of a frame and a frame number above the limit
// are skipped and counted (the duplicate also as a frame not after the
// previous); a frame beyond max_frame_span from the first is skipped too.
TEST(FollowedFolder, DuplicatesFramesAboveTheLimitAndBeyondTheSpanAreCounted) {
  const std::vector<Json> frames = SampleFrames();
  test::TempDir dir;
  WriteFolder({frames[0], frames[1], frames[2]}, dir / "op");
  std::ofstream(dir / "op/other_000000000001_keypoints.json") << frames[1].dump();
  std::ofstream(dir / "op/clip_000010000001_keypoints.json") << frames[3].dump();
  std::ofstream(dir / "op/clip_000000000150_keypoints.json") << frames[4].dump();
  std::ofstream(dir / "op/END") << "";
  KeypointStreamOptions options;
  options.max_frame_span = 100;
  auto stream = FollowOpenPoseFolder(dir / "op", KeypointReadOptions{}, options);
  const std::vector<KeypointFrame> read = Drain(stream.get());
  ASSERT_EQ(read.size(), 3u);
  EXPECT_EQ(read[2].frame, 2);
  const KeypointStreamStats& st = stream->stats();
  EXPECT_EQ(st.lines, 6);
  EXPECT_EQ(st.skipped, 3);
  EXPECT_EQ(st.frames_backwards, 1);
  const std::string skips = fmt::format("{}", fmt::join(st.skips, "\n"));
  EXPECT_NE(skips.find("frame 1 again (already"), std::string::npos) << skips;
  EXPECT_NE(skips.find("clip_000010000001_keypoints.json: the frame number 10000001 of the file name is out of range"),
            std::string::npos)
      << skips;
  EXPECT_NE(skips.find("clip_000000000150_keypoints.json: frame 150 is more than 99 frames after the stream's first "
                       "frame 0"),
            std::string::npos)
      << skips;
}

// A folder made after the follower started is waited for; removed mid-run,
// it ends the stream (as an idle timeout does, said in the stats), no error.
TEST(FollowedFolder, WaitsForItsFolderAndEndsWhenItIsRemoved) {
  const std::vector<Json> frames = SampleFrames();
  test::TempDir dir;
  std::atomic<int> read_count{0};
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    WriteFolder({frames[0], frames[1], frames[2]}, dir / "later");
    for (int i = 0; i < 500 && read_count.load() < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    fs::remove_all(dir / "later");
  });
  KeypointStreamOptions options;
  options.idle_timeout_seconds = 5;
  auto stream = FollowOpenPoseFolder(dir / "later", KeypointReadOptions{}, options);
  std::vector<KeypointFrame> read;
  while (auto f = stream->Next()) {
    read.push_back(std::move(*f));
    read_count.store(static_cast<int>(read.size()));
  }
  writer.join();
  EXPECT_EQ(read.size(), 3u);
  EXPECT_TRUE(stream->stats().folder_removed);
  EXPECT_FALSE(stream->stats().idle_timeout);
}

// ---- plcr video on a stream ---------------------------------------------

using test::RunShell;

Json ReadJson(const std::string& path) { return Json::parse(ReadText(path)); }

// The CSV of the stream (written by a shell loop slower than plcr, a line
// every 5 ms) equals the CSV of the same frames as a folder, with the
// offline track cleaning off (the stream has none).
TEST(VideoStream, StdinFromASlowWriterGivesTheFolderCsv) {
  test::TempDir dir;
  const std::vector<Json> frames = TwoPeopleFrames();
  WriteFolder(frames, dir / "op");
  std::ofstream(dir / "lines.jsonl") << Lines(frames);
  const std::string common = " --canvas 640x480 --no-video --track-stitch-gap 0 --min-track-frames 1 --quiet";
  const auto file = test::RunPlcr("video --keypoints " + (dir / "op") + " --out " + (dir / "file") + common);
  ASSERT_EQ(file.exit_code, 0) << file.output;
  const auto stream =
      RunShell("while IFS= read -r line; do printf '%s\\n' \"$line\"; sleep 0.005; done < " + (dir / "lines.jsonl") +
               " | " + PLCR_BINARY + " video --keypoints - --out " + (dir / "stream") + common);
  ASSERT_EQ(stream.exit_code, 0) << stream.output;
  const std::string csv = ReadText(dir / "stream/trajectories.csv");
  EXPECT_EQ(csv, ReadText(dir / "file/trajectories.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * static_cast<long>(frames.size()) * kNumJoints);
  const Json summary = ReadJson(dir / "stream/summary.json");
  EXPECT_EQ(summary["status"], "complete");
  EXPECT_EQ(summary["tracking"]["mode"], "online");
  EXPECT_EQ(summary["tracking"]["tracks"], 2);
  EXPECT_EQ(summary["input"]["stream"]["lines"], static_cast<int>(frames.size()));
  EXPECT_EQ(summary["input"]["stream"]["ended_by"], "end_of_input");
  EXPECT_EQ(summary["input"]["keypoint_frames"], static_cast<int>(frames.size()));
  EXPECT_TRUE(fs::exists(dir / "stream/track_0.bvh"));
  EXPECT_TRUE(fs::exists(dir / "stream/track_1.bvh"));
}

// Bad lines in the stream: skipped, counted and named in summary.json and
// on stderr; every good frame's rows are in the CSV.
TEST(VideoStream, BadLinesAreCountedInTheSummaryAndNoRowIsLost) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  std::string text;
  for (int i = 0; i < 20; ++i) {
    Json f = frames[i];
    f["frame"] = i;
    std::string line = f.dump();
    if (i == 7) line = line.substr(0, line.size() / 2);  // truncated
    text += line + "\n";
    if (i == 12) {  // a frame number going backwards
      f["frame"] = 3;
      text += f.dump() + "\n";
    }
  }
  text += frames[20].dump().substr(0, 200);  // ends mid-frame
  std::ofstream(dir / "lines.jsonl") << text;
  const auto run = test::RunPlcr("video --keypoints - --canvas 640x480 --no-video --out " + (dir / "out") + " < " +
                                 (dir / "lines.jsonl"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("<stdin>: 3 of 22 lines skipped (first: <stdin>: line 8: byte"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("invalid JSON"), std::string::npos) << run.output;
  const Json s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["input"]["stream"]["skipped"], 3);
  EXPECT_EQ(s["input"]["stream"]["frames_backwards"], 1);
  EXPECT_EQ(s["input"]["stream"]["ended_mid_line"], true);
  EXPECT_EQ(s["input"]["keypoint_frames"], 19);
  const std::string csv = ReadText(dir / "out/trajectories.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 19 * kNumJoints);
  EXPECT_EQ(csv.find("\n7,"), std::string::npos);  // the truncated frame has no rows
}

TEST(VideoStream, AStalledPipeEndsAtTheIdleTimeoutWithCompleteOutputs) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  std::ofstream(dir / "lines.jsonl") << Lines(std::vector<Json>(frames.begin(), frames.begin() + 5));
  // The writer sends five lines and then holds the pipe open (sleep in the
  // background, so the shell does not wait for it; killed at the end).
  const auto run = RunShell("{ cat " + (dir / "lines.jsonl") + "; sleep 20 & echo $! > " + (dir / "sleep.pid") +
                            "; } | " + PLCR_BINARY + " video --keypoints - --canvas 640x480 --no-video " +
                            "--idle-timeout 0.5 --out " + (dir / "out") + " --quiet; status=$?; kill $(cat " +
                            (dir / "sleep.pid") + ") 2>/dev/null; exit $status");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("no new keypoints for 0.5 s (--idle-timeout)"), std::string::npos) << run.output;
  const Json s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["input"]["stream"]["ended_by"], "idle_timeout");
  const std::string csv = ReadText(dir / "out/trajectories.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 5 * kNumJoints);
}

TEST(VideoStream, RunVideoPipelineFollowsAFolderWrittenByAThread) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  fs::create_directories(dir / "op");
  std::thread writer([&] {
    for (int i = 0; i < 25; ++i) {
      WriteFolder({[&] {
                    Json f = frames[i];
                    f["frame"] = i;
                    return f;
                  }()},
                  dir / "op");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::ofstream(dir / "op/END") << "";
  });
  VideoOptions o;
  o.keypoints = dir / "op";
  o.follow = true;
  o.stream.idle_timeout_seconds = 0;
  o.out_dir = dir / "out";
  o.write_video = false;
  o.canvas_width = 640;
  o.canvas_height = 480;
  o.cancel = CancelToken();
  const VideoSummary s = RunVideoPipeline(o);
  writer.join();
  EXPECT_EQ(s.frames, 25);
  EXPECT_EQ(s.keypoint_frames, 25);
  EXPECT_FALSE(s.interrupted);
  const Json j = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(j["input"]["stream"]["ended_by"], "sentinel");
  const std::string csv = ReadText(dir / "out/trajectories.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 25 * kNumJoints);
}

TEST(VideoStream, ACancelTokenStopsOneRunWaitingOnAFolder) {
  test::TempDir dir;
  WriteFolder({SampleFrames()[0]}, dir / "op");
  VideoOptions o;
  o.keypoints = dir / "op";
  o.follow = true;
  o.stream.idle_timeout_seconds = 0;  // would wait for ever
  o.out_dir = dir / "out";
  o.write_video = false;
  o.canvas_width = 640;
  o.canvas_height = 480;
  o.cancel = CancelToken();
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    o.cancel.Cancel();
  });
  const VideoSummary s = RunVideoPipeline(o);
  canceller.join();
  EXPECT_TRUE(s.interrupted);
  EXPECT_FALSE(VideoStopRequested());  // the process-wide token is untouched
  EXPECT_EQ(ReadJson(dir / "out/summary.json")["status"], "interrupted");
  EXPECT_TRUE(fs::exists(dir / "out/trajectories.csv"));
}

// --video -: the sample's MP4 through a pipe (read forward only) gives the
// CSV of the file; --fragmented-mp4 plays (decodes) with every frame.
TEST(VideoStream, VideoFromAPipeAndAFragmentedOverlay) {
  test::TempDir dir;
  const auto file = test::RunPlcr("video --keypoints " + kSample + "/openpose --video " + kSample +
                                  "/video.mp4 --no-video --out " + (dir / "file") + " --quiet");
  ASSERT_EQ(file.exit_code, 0) << file.output;
  const auto pipe = RunShell("cat " + kSample + "/video.mp4 | " + PLCR_BINARY + " video --keypoints " + kSample +
                             "/openpose --video - --fragmented-mp4 --out " + (dir / "pipe") + " --quiet");
  ASSERT_EQ(pipe.exit_code, 0) << pipe.output;
  EXPECT_EQ(ReadText(dir / "pipe/trajectories.csv"), ReadText(dir / "file/trajectories.csv"));
  const std::string mp4 = ReadText(dir / "pipe/overlay.mp4");
  EXPECT_NE(mp4.find("moof"), std::string::npos);  // fragments
  EXPECT_NE(mp4.find("mvex"), std::string::npos);  // the empty moov announces them
  auto reader = VideoReader::Open(dir / "pipe/overlay.mp4");
  Image frame;
  int frames = 0;
  while (reader->Read(&frame)) ++frames;
  EXPECT_EQ(frames, 150);
  EXPECT_EQ(ReadJson(dir / "pipe/summary.json")["options"]["fragmented_mp4"], true);
  const auto missing = test::RunPlcr("video --keypoints " + kSample + "/openpose --video - --out " + (dir / "none") +
                                     " --quiet < /dev/null");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("-: "), std::string::npos) << missing.output;
}

// SIGINT while plcr waits on stdin for the next line (the pipe still open,
// no idle timeout): the signal handler's RequestVideoStop reaches the waiting
// reader through the cancel token; exit 5 with the frames so far complete.
TEST(VideoStream, SigintWhileWaitingOnStdinEndsTheRun) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string out = dir / "out", log_path = dir / "log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(fds[0], 0);
    ::close(fds[1]);
    FILE* log = std::fopen(log_path.c_str(), "w");
    ::dup2(fileno(log), 1);
    ::dup2(fileno(log), 2);
    ::execl(PLCR_BINARY, PLCR_BINARY, "video", "--keypoints", "-", "--canvas", "640x480", "--no-video",
            "--idle-timeout", "0", "--ground-frames", "5", "--out", out.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[0]);
  // (--ground-frames 5: the world frame's rows wait for the floor's first 5 poses, then go out per frame.)
  WriteAll(fds[1], Lines(std::vector<Json>(frames.begin(), frames.begin() + 10)));
  // Wait (bounded) until the ten frames' rows are in the CSV's temporary file: plcr then waits for line 11.
  const std::string csv_temporary = out + "/trajectories.csv.tmp-" + std::to_string(pid);
  auto rows = [&] {
    const std::string text = ReadText(csv_temporary);
    return std::count(text.begin(), text.end(), '\n');
  };
  for (int i = 0; i < 3000 && rows() < 1 + 10 * kNumJoints; ++i) ::usleep(10000);
  ASSERT_EQ(rows(), 1 + 10 * kNumJoints);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ::close(fds[1]);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 5) << ReadText(log_path);
  const Json s = ReadJson(out + "/summary.json");
  EXPECT_EQ(s["status"], "interrupted");
  EXPECT_EQ(s["input"]["stream"]["ended_by"], "interrupted");
  EXPECT_EQ(s["timing"]["frames"], 10);
  const std::string csv = ReadText(out + "/trajectories.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 10 * kNumJoints);
}

// --stream-track-delay: a person seen in two frames only (a detector's blip)
// is dropped as --min-track-frames drops it from a file, and the CSV is the
// file's (stitching off on both sides).
TEST(VideoStream, TheOnlineMinTrackFramesDropsABlipAsAFileDoes) {
  test::TempDir dir;
  std::vector<Json> frames = TwoPeopleFrames();
  for (int i : {20, 21}) {  // a third, small person far from the others, in two frames
    Json blip = frames[i]["people"][0];
    auto& kp = blip["pose_keypoints_2d"];
    for (size_t k = 0; k + 2 < kp.size(); k += 3)
      if (kp[k + 2].get<double>() > 0) kp[k + 1] = kp[k + 1].get<double>() * 0.3;
    frames[i]["people"].push_back(blip);
  }
  WriteFolder(frames, dir / "op");
  std::ofstream(dir / "lines.jsonl") << Lines(frames);
  const std::string common = " --canvas 640x480 --no-video --track-stitch-gap 0 --min-track-frames 5 --quiet";
  const auto file = test::RunPlcr("video --keypoints " + (dir / "op") + " --out " + (dir / "file") + common);
  ASSERT_EQ(file.exit_code, 0) << file.output;
  const auto stream = test::RunPlcr("video --keypoints - --stream-track-delay 4 --out " + (dir / "stream") + common +
                                    " < " + (dir / "lines.jsonl"));
  ASSERT_EQ(stream.exit_code, 0) << stream.output;
  EXPECT_EQ(ReadText(dir / "stream/trajectories.csv"), ReadText(dir / "file/trajectories.csv"));
  const Json s = ReadJson(dir / "stream/summary.json"), f = ReadJson(dir / "file/summary.json");
  EXPECT_EQ(s["tracking"]["tracks"], 2);
  EXPECT_EQ(s["tracking"]["dropped_tracks"], 1);
  EXPECT_EQ(s["tracking"]["dropped_detections"], 2);
  EXPECT_EQ(f["tracking"]["dropped_detections"], 2);
  EXPECT_EQ(s["tracking"]["stream_track_delay"], 4);
  // Without the delay the blip is a track of its own.
  const auto keep =
      test::RunPlcr("video --keypoints - --out " + (dir / "keep") + common + " < " + (dir / "lines.jsonl"));
  ASSERT_EQ(keep.exit_code, 0) << keep.output;
  EXPECT_EQ(ReadJson(dir / "keep/summary.json")["tracking"]["tracks"], 3);
}

// A stream with a gap: stitched online (summary.json says so), the CSV the
// file's, where CleanTracks stitched the same gap.
TEST(VideoStream, AGapIsStitchedAsInAFile) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleWithAGap();
  WriteFolder(frames, dir / "op");
  std::ofstream(dir / "lines.jsonl") << Lines(frames);
  const std::string common = " --canvas 640x480 --no-video --quiet";
  const auto file = test::RunPlcr("video --keypoints " + (dir / "op") + " --out " + (dir / "file") + common);
  ASSERT_EQ(file.exit_code, 0) << file.output;
  const auto stream =
      test::RunPlcr("video --keypoints - --out " + (dir / "stream") + common + " < " + (dir / "lines.jsonl"));
  ASSERT_EQ(stream.exit_code, 0) << stream.output;
  EXPECT_EQ(ReadText(dir / "stream/trajectories.csv"), ReadText(dir / "file/trajectories.csv"));
  const Json s = ReadJson(dir / "stream/summary.json"), f = ReadJson(dir / "file/summary.json");
  EXPECT_EQ(s["tracking"]["stitched"], 1);
  EXPECT_EQ(f["tracking"]["stitched"], 1);
  EXPECT_EQ(s["tracking"]["tracks"], 1);
  EXPECT_TRUE(fs::exists(dir / "stream/track_0.bvh"));
  EXPECT_FALSE(fs::exists(dir / "stream/track_1.bvh"));
  EXPECT_NE(s["notes"].dump().find("--track-stitch-gap 50"), std::string::npos) << s["notes"];
}

// The names in out that are temporaries (.part-<pid>, .tmp-<pid>).
std::vector<std::string> Temporaries(const std::string& out) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name.find(".part") != std::string::npos || name.find(".tmp-") != std::string::npos) found.push_back(name);
  }
  return found;
}

long CountLines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

// A --video pipe that stalls (half the sample's MP4, the pipe held open):
// SIGTERM stops the run at once (exit 5, the rows so far, no temporary); and
// without a signal the run ends at --idle-timeout (exit 0, a warning, the
// frames decoded so far). Before, both waited for the source to close.
TEST(VideoStream, AStalledVideoPipeStopsOnSigtermAndAtTheIdleTimeout) {
  test::TempDir dir;
  const std::string mp4 = ReadText(kSample + "/video.mp4");
  const std::string half = mp4.substr(0, mp4.size() / 2);
  // SIGTERM, no idle timeout: only the signal can end it.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string out = dir / "term", log_path = dir / "term.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(fds[0], 0);
    ::close(fds[1]);
    FILE* log = std::fopen(log_path.c_str(), "w");
    ::dup2(fileno(log), 1);
    ::dup2(fileno(log), 2);
    const std::string keypoints = kSample + "/openpose";
    ::execl(PLCR_BINARY, PLCR_BINARY, "video", "--keypoints", keypoints.c_str(), "--video", "-", "--no-video",
            "--frame", "view", "--idle-timeout", "0", "--out", out.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[0]);
  WriteAll(fds[1], half);
  const std::string csv_temporary = out + "/trajectories.csv.tmp-" + std::to_string(pid);
  for (int i = 0; i < 10000 && CountLines(ReadText(csv_temporary)) < 1 + 10 * kNumJoints; ++i) ::usleep(1000);
  ASSERT_GE(CountLines(ReadText(csv_temporary)), 1 + 10 * kNumJoints) << ReadText(log_path);
  // Let the decoder drain what there is: plcr then waits in the read.
  ::usleep(200000);
  const auto signalled = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const double stop_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  ::close(fds[1]);
  ASSERT_TRUE(WIFEXITED(status)) << ReadText(log_path);
  EXPECT_EQ(WEXITSTATUS(status), 5) << ReadText(log_path);
  EXPECT_LT(stop_seconds, 5.0);  // the frames in flight, not the 20 s of the source
  const Json s = ReadJson(out + "/summary.json");
  EXPECT_EQ(s["status"], "interrupted");
  EXPECT_EQ(s["input"]["video_ended_by"], "interrupted");
  const int frames = s["timing"]["frames"];
  EXPECT_GE(frames, 10);
  EXPECT_LT(frames, 150);
  EXPECT_EQ(CountLines(ReadText(out + "/trajectories.csv")), 1 + frames * kNumJoints);
  EXPECT_TRUE(Temporaries(out).empty()) << fmt::format("{}", fmt::join(Temporaries(out), " "));

  // SIGTERM before the header has come: exit 5 at once, a run of no frames.
  ASSERT_EQ(::pipe(fds), 0);
  const std::string early = dir / "early";
  fs::create_directories(early);  // its lock gets plcr's pid once the signal handler is in place
  const pid_t waiting = ::fork();
  ASSERT_GE(waiting, 0);
  if (waiting == 0) {
    ::dup2(fds[0], 0);
    ::close(fds[1]);
    FILE* log = std::fopen((dir / "early.log").c_str(), "w");
    ::dup2(fileno(log), 1);
    ::dup2(fileno(log), 2);
    const std::string keypoints = kSample + "/openpose";
    ::execl(PLCR_BINARY, PLCR_BINARY, "video", "--keypoints", keypoints.c_str(), "--video", "-", "--no-video",
            "--idle-timeout", "0", "--out", early.c_str(), static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[0]);
  const std::string pid_text = std::to_string(waiting);
  for (int i = 0; i < 5000 && ReadText(early + "/.plcr.lock").find(pid_text) == std::string::npos; ++i) ::usleep(1000);
  ASSERT_NE(ReadText(early + "/.plcr.lock").find(pid_text), std::string::npos) << ReadText(dir / "early.log");
  ::usleep(100000);  // on into the wait for the header (a signal before it is seen at its start)
  ASSERT_EQ(::kill(waiting, SIGTERM), 0);
  ASSERT_EQ(::waitpid(waiting, &status, 0), waiting);
  ::close(fds[1]);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 5) << ReadText(dir / "early.log");
  const Json e = ReadJson(early + "/summary.json");
  EXPECT_EQ(e["status"], "interrupted");
  EXPECT_EQ(e["timing"]["frames"], 0);
  EXPECT_TRUE(Temporaries(early).empty());

  // No signal: --idle-timeout 0.3 ends the video there.
  std::ofstream(dir / "half.mp4") << half;
  const auto run = RunShell(
      "{ cat " + (dir / "half.mp4") + "; sleep 20 & echo $! > " + (dir / "sleep.pid") + "; } | " + PLCR_BINARY +
      " video --keypoints " + kSample + "/openpose --video - --no-video --frame view " + "--idle-timeout 0.3 --out " +
      (dir / "idle") + " --quiet; status=$?; kill $(cat " + (dir / "sleep.pid") + ") 2>/dev/null; exit $status");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("-: no video data for 0.3 s (--idle-timeout): the video was ended there"),
            std::string::npos)
      << run.output;
  const Json idle = ReadJson(dir / "idle/summary.json");
  EXPECT_EQ(idle["status"], "complete");
  EXPECT_EQ(idle["input"]["video_ended_by"], "idle_timeout");
  EXPECT_EQ(idle["input"]["video_truncated"], false);
  const int idle_frames = idle["input"]["video_frames"];
  EXPECT_GE(idle_frames, 10);
  EXPECT_LT(idle_frames, 150);
  EXPECT_EQ(CountLines(ReadText(dir / "idle/trajectories.csv")), 1 + idle_frames * kNumJoints);
}

// The sample's MP4 with its moov box moved after mdat (the chunk offsets
// moved with it): what an encoder without +faststart writes.
std::string MoovAtTheEnd(const std::string& mp4) {
  auto word = [&](size_t at) {
    return (uint32_t(uint8_t(mp4[at])) << 24) | (uint32_t(uint8_t(mp4[at + 1])) << 16) |
           (uint32_t(uint8_t(mp4[at + 2])) << 8) | uint32_t(uint8_t(mp4[at + 3]));
  };
  std::string before, moov;
  for (size_t at = 0; at + 8 <= mp4.size();) {
    const uint32_t size = word(at);
    const std::string box = mp4.substr(at, size);
    (box.compare(4, 4, "moov") == 0 ? moov : before) += box;
    at += size;
  }
  EXPECT_FALSE(moov.empty());
  const size_t stco = moov.find("stco");
  EXPECT_NE(stco, std::string::npos);
  EXPECT_EQ(moov.find("co64"), std::string::npos);
  const size_t count_at = stco + 8, first = stco + 12;
  const uint32_t count = (uint32_t(uint8_t(moov[count_at])) << 24) | (uint32_t(uint8_t(moov[count_at + 1])) << 16) |
                         (uint32_t(uint8_t(moov[count_at + 2])) << 8) | uint32_t(uint8_t(moov[count_at + 3]));
  for (uint32_t i = 0; i < count; ++i) {
    const size_t at = first + 4 * i;
    const uint32_t offset = (uint32_t(uint8_t(moov[at])) << 24) | (uint32_t(uint8_t(moov[at + 1])) << 16) |
                            (uint32_t(uint8_t(moov[at + 2])) << 8) | uint32_t(uint8_t(moov[at + 3]));
    moov.replace(at, 4, test::BigEndian32(offset - static_cast<uint32_t>(moov.size())));
  }
  return before + moov;
}

// --video - with an MP4 whose index is at the end: refused (exit 2) with the
// way out, where it used to end "complete" with no frames. The same file
// by its path reads every frame.
TEST(VideoStream, AnMp4WithItsIndexAtTheEndIsRefusedFromAPipe) {
  test::TempDir dir;
  std::ofstream(dir / "moov_last.mp4", std::ios::binary) << MoovAtTheEnd(ReadText(kSample + "/video.mp4"));
  auto reader = VideoReader::Open(dir / "moov_last.mp4");
  Image image;
  int frames = 0;
  while (reader->Read(&image)) ++frames;
  EXPECT_EQ(frames, 150);
  const auto pipe = RunShell("cat " + (dir / "moov_last.mp4") + " | " + PLCR_BINARY + " video --keypoints " + kSample +
                             "/openpose --video - --no-video --out " + (dir / "out") + " --quiet");
  EXPECT_EQ(pipe.exit_code, 2) << pipe.output;
  EXPECT_NE(pipe.output.find("-: an MP4 whose index (the moov box) is at the end cannot be read from a pipe"),
            std::string::npos)
      << pipe.output;
  EXPECT_NE(pipe.output.find("-movflags +faststart"), std::string::npos) << pipe.output;
  EXPECT_FALSE(fs::exists(dir / "out/trajectories.csv"));
}

// Without --video a line beyond the 1,000,000-frame span from the first
// frame (a jumped frame number) is skipped and counted as a bad line; the
// stream goes on. It used to end the run with exit 2, the rows lost.
TEST(VideoStream, AFrameBeyondTheSpanIsSkippedAndCounted) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  std::string text;
  for (int i = 0; i < 12; ++i) {
    Json f = frames[i];
    f["frame"] = i == 6 ? 5000000 : i < 6 ? i : i - 1;
    text += f.dump() + "\n";
  }
  std::ofstream(dir / "lines.jsonl") << text;
  const auto run = test::RunPlcr("video --keypoints - --canvas 640x480 --no-video --frame view --out " + (dir / "out") +
                                 " < " + (dir / "lines.jsonl"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("<stdin>: 1 of 12 lines skipped (first: <stdin>: line 7: frame 5000000 is more than 999999 "
                            "frames after the stream's first frame 0"),
            std::string::npos)
      << run.output;
  const Json s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["input"]["stream"]["skipped"], 1);
  EXPECT_EQ(s["input"]["keypoint_frames"], 11);
  EXPECT_EQ(CountLines(ReadText(dir / "out/trajectories.csv")), 1 + 11 * kNumJoints);
}

// A stream of detections that would each start a track: a MidHip-only
// person (too few joints to reconstruct) and a whole person somewhere new in
// every frame. The poor ones make no track, the new people stop at
// --max-tracks; all counted, the BVH files (closed as their tracks end) and
// summary.json bounded. Before: a track and a BVH file per detection.
TEST(VideoStream, PoorDetectionsAndANewPersonEveryFrameStayBounded) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  constexpr int kFrames = 200, kMaxTracks = 25;
  std::string text;
  for (int i = 0; i < kFrames; ++i) {
    Json person = frames[i % frames.size()]["people"][0];
    auto& kp = person["pose_keypoints_2d"];
    const double dx = (i % 12) * 400.0;  // never where a live track is (they die after 10 frames)
    for (size_t k = 0; k + 2 < kp.size(); k += 3)
      if (kp[k + 2].get<double>() > 0) kp[k] = kp[k].get<double>() + dx;
    Json mid_hip = person;
    mid_hip["pose_keypoints_2d"] = Json::array();
    for (int k = 0; k < 75; ++k) mid_hip["pose_keypoints_2d"].push_back(0.0);
    mid_hip["pose_keypoints_2d"][8 * 3] = 300.0;
    mid_hip["pose_keypoints_2d"][8 * 3 + 1] = 200.0;
    mid_hip["pose_keypoints_2d"][8 * 3 + 2] = 0.9;
    text += Json{{"frame", i}, {"people", {mid_hip, person}}}.dump() + "\n";
  }
  std::ofstream(dir / "lines.jsonl") << text;
  const auto ok = test::RunPlcr(
      "video --keypoints - --canvas 3840x2000 --no-video --frame view --track-stitch-gap 0 "
      "--max-tracks " +
      std::to_string(kMaxTracks) + " --out " + (dir / "out") + " < " + (dir / "lines.jsonl"));
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find(fmt::format("{} detections with fewer than 5 observed joints", kFrames)), std::string::npos)
      << ok.output;
  const Json s = ReadJson(dir / "out/summary.json");
  EXPECT_EQ(s["tracking"]["poor_detections"], kFrames);
  EXPECT_EQ(s["tracking"]["tracks"], kMaxTracks);
  EXPECT_EQ(s["tracking"]["capped_detections"], kFrames - kMaxTracks);
  EXPECT_EQ(s["tracking"]["dropped_detections"], 2 * kFrames - kMaxTracks);
  EXPECT_EQ(s["tracking"]["max_tracks"], kMaxTracks);
  EXPECT_EQ(s["tracks"].size(), static_cast<size_t>(kMaxTracks));
  int bvh = 0;
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("track_", 0) != 0) continue;
    ++bvh;
    EXPECT_NE(ReadText(e.path().string()).find("Frames: 1\n"), std::string::npos) << name;
  }
  EXPECT_EQ(bvh, kMaxTracks);
  EXPECT_TRUE(Temporaries(dir / "out").empty());
  EXPECT_EQ(CountLines(ReadText(dir / "out/trajectories.csv")), 1 + kMaxTracks * kNumJoints);
}

// --follow on a folder made only after the start (waited for, --idle-timeout),
// then removed mid-run: the run ends complete with a warning, every row kept.
TEST(VideoStream, AFollowedFolderMadeLateAndRemovedMidRunEndsComplete) {
  test::TempDir dir;
  const std::vector<Json> frames = SampleFrames();
  WriteFolder(std::vector<Json>(frames.begin(), frames.begin() + 5), dir / "staged");
  const std::string out = dir / "out";
  // In the background: make the folder after 0.3 s, wait (bounded) for the five frames' rows, remove it.
  const std::string producer = "( sleep 0.3; mkdir " + (dir / "op") + "; cp " + (dir / "staged") + "/* " +
                               (dir / "op") + "; for i in $(seq 1000); do [ \"$(cat " + out +
                               "/trajectories.csv.tmp-* 2>/dev/null | "
                               "wc -l)\" -ge " +
                               std::to_string(1 + 5 * kNumJoints) +
                               " ] && break; sleep 0.01; done; "
                               "rm -rf " +
                               (dir / "op") + " ) &";
  const auto run = RunShell(producer + " " + PLCR_BINARY + " video --keypoints " + (dir / "op") +
                            " --follow --canvas 640x480 --no-video --frame view --idle-timeout 20 --out " + out +
                            " --quiet; status=$?; wait; exit $status");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("the followed folder was removed: the stream was ended there"), std::string::npos)
      << run.output;
  const Json s = ReadJson(out + "/summary.json");
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["input"]["stream"]["ended_by"], "folder_removed");
  EXPECT_EQ(CountLines(ReadText(out + "/trajectories.csv")), 1 + 5 * kNumJoints);
}

TEST(VideoStream, OptionsAreChecked) {
  VideoOptions o;
  o.keypoints = "-";
  o.out_dir = "/tmp/x";
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("video.canvas"), std::string::npos) << why;
  o.canvas_width = 640;
  EXPECT_FALSE(o.Check(&why));
  o.canvas_height = 480;
  EXPECT_TRUE(o.Check(&why)) << why;
  o.follow = true;
  EXPECT_FALSE(o.Check(&why));
  o.follow = false;
  o.video = "-";
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("cannot both read stdin"), std::string::npos) << why;
  o.video.clear();
  o.format = KeypointFormat::kCoco;
  EXPECT_FALSE(o.Check(&why));
  o.format = KeypointFormat::kAuto;
  o.stream.idle_timeout_seconds = -1;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("stream.idle_timeout_seconds"), std::string::npos) << why;
  const auto cli = test::RunPlcr("video --keypoints - --canvas 640by480 --out /tmp/plcr-none");
  EXPECT_NE(cli.exit_code, 0);
  EXPECT_NE(cli.output.find("--canvas"), std::string::npos) << cli.output;
}

}  // namespace
}  // namespace plcr
