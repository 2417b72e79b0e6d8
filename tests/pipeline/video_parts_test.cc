// plcr video's parts in-process (pipeline/keypoint_feed.h, video_outputs.h,
// video_stages.h, video_summary.h, fingerprint.h): each on data made here,
// without the executable or the flow graph.
#include "io/keypoint_stream.h"
#include "io/keypoints.h"
#include "pipeline/fingerprint.h"
#include "pipeline/keypoint_feed.h"
#include "pipeline/video_outputs.h"
#include "pipeline/video_stages.h"
#include "pipeline/video_summary.h"
#include "util/error.h"
#include "util/file.h"
#include "../common/test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kSampleOpenPose = std::string(PLCR_SOURCE_DIR) + "/samples/cmu_13_30/openpose";

// The sample's first person of frame i (OpenPose BODY_25 JSON).
Json SamplePerson(int i) {
  const std::string path = kSampleOpenPose + fmt::format("/synth_{:012d}_keypoints.json", i);
  return Json::parse(test::ReadFile(path))["people"][0];
}

// p with every observed x moved by dx; keeping only the first `joints` keypoints observed when joints >= 0.
Json Moved(Json p, double dx, int joints = -1) {
  Json& kp = p["pose_keypoints_2d"];
  int kept = 0;
  for (size_t k = 0; k + 2 < kp.size(); k += 3) {
    if (!(kp[k + 2].get<double>() > 0)) continue;
    if (joints >= 0 && kept++ >= joints) {
      kp[k] = kp[k + 1] = kp[k + 2] = 0.0;
      continue;
    }
    kp[k] = kp[k].get<double>() + dx;
  }
  return p;
}

// The lines as a pipe's read end, the writer closed (all of them fit the pipe's buffer).
int PipeOf(const std::vector<Json>& lines) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  std::string text;
  for (const Json& line : lines) text += line.dump() + "\n";
  EXPECT_LT(text.size(), 60000u);
  EXPECT_EQ(::write(fds[1], text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fds[1]);
  return fds[0];
}

struct FedFrame {
  int frame;
  std::vector<int> tracks;
};

std::vector<FedFrame> Drain(KeypointFeed* feed) {
  std::vector<FedFrame> out;
  while (KeypointFrame* f = feed->Peek()) {
    FedFrame fed{f->frame, {}};
    for (const Detection& d : f->people) fed.tracks.push_back(d.track);
    out.push_back(fed);
    feed->Pop();
  }
  return out;
}

// A file's frames come in order, once; CountFramesFrom sees all of them, also those visited.
TEST(KeypointFeed, AFilesFramesInOrderAndCountedFromAnyFrame) {
  KeypointSequence sequence;
  sequence.layout = KeypointLayout::kBody25;
  for (const int frame : {0, 2, 5}) {
    KeypointFrame f;
    f.frame = frame;
    f.people.resize(frame == 2 ? 2 : 1);
    for (size_t k = 0; k < f.people.size(); ++k) f.people[k].track = static_cast<int>(k);
    sequence.frames.push_back(f);
  }
  KeypointFeed feed(sequence);
  EXPECT_FALSE(feed.streaming());
  EXPECT_EQ(feed.frames_read(), 3);
  EXPECT_EQ(feed.detections(), 4);
  EXPECT_EQ(feed.layout(), KeypointLayout::kBody25);
  const std::vector<FedFrame> fed = Drain(&feed);
  ASSERT_EQ(fed.size(), 3u);
  EXPECT_EQ(fed[1].frame, 2);
  EXPECT_EQ(fed[1].tracks, (std::vector<int>{0, 1}));
  int first_beyond = 0;
  EXPECT_EQ(feed.CountFramesFrom(1, &first_beyond), 2);
  EXPECT_EQ(first_beyond, 2);
  EXPECT_EQ(feed.CountFramesFrom(6, &first_beyond), 0);
  EXPECT_EQ(first_beyond, -1);
  TrackingSummary offline;
  offline.tracks = 7;
  EXPECT_EQ(feed.tracking(offline).tracks, 7);  // a file's tracking is the offline one's
}

// A stream: a person every frame (track 0), a blip of one frame (a track too
// short for min_track_frames, dropped) and a person of 3 joints (too poor to
// reconstruct, dropped before tracking); the counts say so.
TEST(KeypointFeed, AStreamDropsPoorDetectionsAndShortTracksAndCountsThem) {
  std::vector<Json> lines;
  for (int i = 0; i < 10; ++i) {
    Json frame = {{"frame", i}, {"people", Json::array()}};
    frame["people"].push_back(SamplePerson(i));
    if (i == 3) frame["people"].push_back(Moved(SamplePerson(i), 300));
    if (i >= 1) frame["people"].push_back(Moved(SamplePerson(i), -300, 3));
    lines.push_back(frame);
  }
  const int fd = PipeOf(lines);
  TrackingOptions tracking;
  tracking.min_track_frames = 3;
  KeypointFeed feed(OpenKeypointLineStream(fd, "<pipe>", KeypointReadOptions{}, KeypointStreamOptions{}), tracking,
                    /*track_delay=*/3, /*min_joints=*/9, /*max_tracks=*/0);
  EXPECT_TRUE(feed.streaming());
  const std::vector<FedFrame> fed = Drain(&feed);
  ::close(fd);
  ASSERT_EQ(fed.size(), 10u);
  for (const FedFrame& f : fed) EXPECT_EQ(f.tracks, std::vector<int>{0}) << "frame " << f.frame;
  EXPECT_EQ(feed.frames_read(), 10);
  EXPECT_EQ(feed.detections(), 10 + 1 + 9);
  const TrackingSummary s = feed.tracking(TrackingSummary{});
  EXPECT_EQ(s.tracks, 1);
  EXPECT_EQ(s.poor_detections, 9);
  EXPECT_EQ(s.dropped_tracks, 1);
  EXPECT_EQ(s.dropped_detections, 1 + 9);
  EXPECT_EQ(feed.layout(), KeypointLayout::kBody25);
  for (const int id : feed.TakeRetired(1000)) EXPECT_EQ(id, 0) << "a dropped track is never retired as an output";
}

// A stream with max_tracks 1: the second person never gets a track, and is counted.
TEST(KeypointFeed, AStreamsTrackCapDropsTheDetectionsBeyondIt) {
  std::vector<Json> lines;
  for (int i = 0; i < 6; ++i) {
    Json frame = {{"frame", i}, {"people", Json::array()}};
    frame["people"].push_back(SamplePerson(i));
    frame["people"].push_back(Moved(SamplePerson(i), 300));
    lines.push_back(frame);
  }
  const int fd = PipeOf(lines);
  TrackingOptions tracking;
  KeypointFeed feed(OpenKeypointLineStream(fd, "<pipe>", KeypointReadOptions{}, KeypointStreamOptions{}), tracking,
                    /*track_delay=*/0, /*min_joints=*/9, /*max_tracks=*/1);
  const std::vector<FedFrame> fed = Drain(&feed);
  ::close(fd);
  ASSERT_EQ(fed.size(), 6u);
  for (const FedFrame& f : fed) EXPECT_EQ(f.tracks.size(), 1u) << "frame " << f.frame;
  const TrackingSummary s = feed.tracking(TrackingSummary{});
  EXPECT_EQ(s.capped_detections, 6);
  EXPECT_EQ(s.dropped_detections, 6);
  EXPECT_EQ(feed.max_tracks(), 1);
}

// A standing pose's joints in the model frame (cm, y up), 170 cm tall.
JointPositions StandingPose() {
  JointPositions j;
  const double xy[kNumJoints][2] = {{0, 100},   {0, 120},   {0, 140},   {0, 155},  {0, 165},  {0, 175},
                                    {-18, 150}, {-22, 125}, {-24, 100}, {18, 150}, {22, 125}, {24, 100},
                                    {-10, 98},  {-10, 52},  {-10, 8},   {10, 98},  {10, 52},  {10, 8}};
  for (int l = 0; l < kNumJoints; ++l) j.col(l) = Eigen::Vector3d(xy[l][0], xy[l][1], 0);
  return j;
}

// A result as the reconstruct and smooth stages leave it: the pose seen by a
// level camera (camera y down), its waist at waist_in_camera (metres).
TrackResult Placed(int track, const Eigen::Vector3d& waist_in_camera) {
  TrackResult r;
  r.track = track;
  r.ok = true;
  r.status = "ok";
  r.joints_in_model = StandingPose();
  r.pose_in_camera.camera_from_model = Eigen::Vector3d(1, -1, -1).asDiagonal();
  r.pose_in_camera.waist_in_camera = waist_in_camera;
  r.joints_in_camera = JointsInCamera(r.joints_in_model, r.pose_in_camera);
  r.joints_in_view = r.joints_in_model;
  r.reprojection_error = 1.5;
  for (int l = 0; l < kNumJoints; ++l) r.observed.weights[l] = 0.9;
  return r;
}

// The floor from the first ground_frames poses: the camera's height above the
// ankles plus kAnkleAboveFloorMetres, up along the camera's -y; before it,
// no world frame; after it, each track's path on the floor, at most kPathFrames long.
TEST(WorldPlacement, TheFloorComesFromTheFirstPosesAndThePathsFollow) {
  WorldOptions world;
  world.ground_frames = 5;
  WorldPlacement placement(world);
  std::vector<TrackState> states(1);
  const Eigen::Vector3d waist(0.2, 1.5 - 0.92, 4.0);  // waist 0.92 m above the ankles, which are 1.5 m below the camera
  for (int f = 0; f < 400; ++f) {
    FrameJob job;
    job.frame = f;
    job.results = {Placed(0, waist + Eigen::Vector3d(0.01 * f, 0, 0))};
    job.states = {&states[0]};
    placement.Place(&job);
    if (f < 4) {
      EXPECT_FALSE(job.world) << f;
      EXPECT_TRUE(job.results[0].path_on_floor.empty());
      continue;
    }
    ASSERT_TRUE(job.world) << f;
    EXPECT_EQ(job.results[0].path_on_floor.size(), std::min<size_t>(f - 3, kPathFrames));
  }
  ASSERT_TRUE(placement.world());
  EXPECT_EQ(placement.ground_poses(), 5);
  const double ankle_below_camera = JointsInCamera(StandingPose(), Placed(0, waist).pose_in_camera)(1, kRAnkle);
  EXPECT_NEAR(placement.world()->camera_height_m(), ankle_below_camera + kAnkleAboveFloorMetres, 1e-9);
  EXPECT_TRUE(placement.world()->world_from_camera.row(1).transpose().isApprox(Eigen::Vector3d(0, -1, 0), 1e-9));
  // The path is the waist's (x, z) on the floor in cm: it moved 1 cm a frame along x.
  FrameJob last;
  last.results = {Placed(0, waist + Eigen::Vector3d(4.0, 0, 0))};
  last.states = {&states[0]};
  placement.Place(&last);
  const std::vector<Eigen::Vector2d>& path = last.results[0].path_on_floor;
  EXPECT_NEAR(path.back().x() - path[path.size() - 2].x(), 1.0, 1e-6);
}

TEST(WorldPlacement, WithoutTheGroundTheLevelCameraAtOnceAndFinalWithFewerPoses) {
  WorldOptions level;
  level.ground = false;
  WorldPlacement at_once(level);
  ASSERT_TRUE(at_once.world());
  EXPECT_EQ(at_once.world()->camera_height_m(), LevelCameraFrame().camera_height_m());
  // Fewer poses than ground_frames: Final() estimates from those there are.
  WorldOptions ground;
  ground.ground_frames = 60;
  WorldPlacement few(ground);
  std::vector<TrackState> states(1);
  for (int f = 0; f < 3; ++f) {
    FrameJob job;
    job.results = {Placed(0, Eigen::Vector3d(0, 0.58, 4))};
    job.states = {&states[0]};
    few.Place(&job);
  }
  EXPECT_FALSE(few.world());
  EXPECT_GT(few.Final().camera_height_m(), 1.0);
  EXPECT_TRUE(few.world());
  WorldPlacement none(ground);
  EXPECT_EQ(none.Final().camera_height_m(), LevelCameraFrame().camera_height_m());
}

// The views' helpers agree: a pose put in the view frame by a camera reprojects onto that camera's projection.
TEST(VideoStages, TheViewFrameReprojectsWhereTheCameraProjects) {
  WeakPerspectiveCamera camera;
  camera.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  camera.scale = 1.7;
  camera.translation = Eigen::Vector2d(310, 250);
  const Eigen::Vector2d centre(320, 240);
  const JointPositions pose = StandingPose();
  const JointPositions view = ToViewFrame(pose, camera, centre);
  Observation observed;
  for (int l = 0; l < kNumJoints; ++l) {
    observed.keypoints_in_image.col(l) = camera.scale * (camera.rotation * pose.col(l)).head<2>() + camera.translation;
    observed.weights[l] = 1;
    EXPECT_TRUE(ViewToImage(view, l, camera.scale, centre).isApprox(observed.keypoints_in_image.col(l), 1e-9)) << l;
  }
  EXPECT_NEAR(ViewReprojectionError(view, camera.scale, centre, observed), 0, 1e-9);
  observed.weights.setZero();
  EXPECT_TRUE(std::isnan(ViewReprojectionError(view, camera.scale, centre, observed)));
  // WithBoneLengths: every bone at the mean length times its group's scale.
  std::array<double, kNumBones> mean;
  mean.fill(20.0);
  BodyScales body = UnitBodyScales();
  const JointPositions scaled = WithBoneLengths(pose, mean, body);
  for (int b = 0; b < kNumBones; ++b)
    EXPECT_NEAR((scaled.col(b + 1) - scaled.col(JointParent(b + 1))).norm(), 20.0, 1e-9) << b;
}

VideoOptions OutputOptions(const std::string& out, OutputFrame frame) {
  VideoOptions o;
  o.keypoints = "k.csv";
  o.out_dir = out;
  o.write_video = false;
  o.world.frame = frame;
  return o;
}

std::vector<std::string> Files(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Two tracks through the sink: the CSV has the header and 18 rows per track
// and frame, track 0's BVH its frames; track 1, never reconstructed, no BVH
// and a note. Until closed only temporaries are in the folder.
TEST(VideoOutputs, RowsAndBvhFramesOfEachTrackAndNoBvhOfARestPose) {
  test::TempDir dir;
  const VideoOptions o = OutputOptions(dir.path().string(), OutputFrame::kCamera);
  const OverlayRenderer renderer(640, 480, OverlayOptions{});
  std::array<double, kNumBones> bones;
  bones.fill(20);
  BvhWriteOptions bvh;
  VideoSummary summary;
  Failures failures;
  {
    VideoOutputs outputs(dir.path(), o, 25, renderer, bones, bvh, /*live=*/false);
    EXPECT_FALSE(outputs.has_video());
    for (int f = 0; f < 3; ++f) {
      FrameJob job;
      job.frame = 10 + f;
      job.time_s = job.frame / 25.0;
      TrackResult failed;
      failed.track = 1;
      failed.status = "too_few_joints";
      job.results = {Placed(0, Eigen::Vector3d(0, 0.58, 4)), failed};
      outputs.WriteCoordinates(job);
    }
    for (const std::string& name : Files(dir.path().string()))
      EXPECT_TRUE(name.find(".tmp-") != std::string::npos || name.find(".part-") != std::string::npos) << name;
    outputs.CloseVideoAndCsv(&summary, &failures);
    outputs.CloseBvhFiles(&summary, &failures);
  }
  EXPECT_FALSE(failures.any()) << failures.Message();
  EXPECT_EQ(summary.outputs, (std::vector<std::string>{"trajectories.csv", "track_0.bvh"}));
  ASSERT_EQ(summary.notes.size(), 1u);
  EXPECT_NE(summary.notes[0].find("no track_1.bvh"), std::string::npos) << summary.notes[0];
  EXPECT_EQ(Files(dir.path().string()), (std::vector<std::string>{"track_0.bvh", "trajectories.csv"}));
  const auto rows = test::ReadCsvRows(dir / "trajectories.csv");
  ASSERT_EQ(rows.size(), 1u + 3 * 2 * kNumJoints);
  EXPECT_EQ(test::ReadFile(dir / "trajectories.csv").substr(0, TrajectoryCsvHeader(false, OutputFrame::kCamera).size()),
            TrajectoryCsvHeader(false, OutputFrame::kCamera));
  EXPECT_EQ(rows[1][0], "10");
  EXPECT_EQ(rows[1][2], "0");
  EXPECT_EQ(rows[1 + kNumJoints][2], "1");
  EXPECT_EQ(rows[1 + kNumJoints][4], "nan");
  // The camera frame's rows are the joints in the camera, metres.
  const JointPositions in_camera = Placed(0, Eigen::Vector3d(0, 0.58, 4)).joints_in_camera;
  EXPECT_NEAR(std::stod(rows[1][6]), in_camera(2, 0), 1e-4);
  EXPECT_NE(test::ReadFile(dir / "track_0.bvh").find("Frames: 3"), std::string::npos);
}

// --frame world before the floor is known: rows wait; the next frame with the
// world frame writes them first, in frame order.
TEST(VideoOutputs, WorldRowsWaitForTheFloorAndComeInFrameOrder) {
  test::TempDir dir;
  const VideoOptions o = OutputOptions(dir.path().string(), OutputFrame::kWorld);
  const OverlayRenderer renderer(640, 480, OverlayOptions{});
  std::array<double, kNumBones> bones;
  bones.fill(20);
  VideoSummary summary;
  Failures failures;
  VideoOutputs outputs(dir.path(), o, 25, renderer, bones, BvhWriteOptions{}, false);
  for (int f = 0; f < 3; ++f) {
    FrameJob job;
    job.frame = f;
    job.results = {Placed(0, Eigen::Vector3d(0, 0.58, 4))};
    if (f == 2) job.world = LevelCameraFrame();
    outputs.WriteCoordinates(job);
    EXPECT_EQ(outputs.has_pending(), f < 2) << f;
  }
  outputs.CloseVideoAndCsv(&summary, &failures);
  outputs.CloseBvhFiles(&summary, &failures);
  EXPECT_FALSE(failures.any()) << failures.Message();
  const auto rows = test::ReadCsvRows(dir / "trajectories.csv");
  ASSERT_EQ(rows.size(), 1u + 3 * kNumJoints);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(rows[1 + f * kNumJoints][0], std::to_string(f));
}

// Destroyed without closing (an exception in the run): nothing is left.
TEST(VideoOutputs, DestroyedBeforeClosingLeavesNothing) {
  test::TempDir dir;
  const VideoOptions o = OutputOptions(dir.path().string(), OutputFrame::kView);
  const OverlayRenderer renderer(640, 480, OverlayOptions{});
  std::array<double, kNumBones> bones;
  bones.fill(20);
  {
    VideoOutputs outputs(dir.path(), o, 25, renderer, bones, BvhWriteOptions{}, false);
    FrameJob job;
    job.results = {Placed(0, Eigen::Vector3d(0, 0.58, 4))};
    outputs.WriteCoordinates(job);
  }
  EXPECT_TRUE(Files(dir.path().string()).empty());
}

TEST(VideoOutputs, OutputNamesAndTheirTemporaries) {
  for (const char* name :
       {"overlay.mp4", "trajectories.csv", "summary.json", "track_0.bvh", "track_-1.bvh", "track_4.trc", "track_0.glb"})
    EXPECT_TRUE(IsVideoOutputName(name)) << name;
  for (const char* name : {"track_.bvh", "track_a.bvh", "track_a.glb", "track_1.gltf", "notes.txt", "overlay.mp4.bak"})
    EXPECT_FALSE(IsVideoOutputName(name)) << name;
  EXPECT_TRUE(IsVideoOutputOrTemporary("track_3.bvh.part-123"));
  EXPECT_TRUE(IsVideoOutputOrTemporary("track_3.glb.part-123"));
  EXPECT_TRUE(IsVideoOutputOrTemporary("summary.json.tmp-9"));
  EXPECT_FALSE(IsVideoOutputOrTemporary("mine.csv.tmp-9"));
  test::TempDir dir;
  for (const char* name : {"overlay.mp4", "track_2.bvh.part-5", "mine.csv"}) std::ofstream(dir / name) << "x";
  RemoveEarlierOutputs(dir.path());
  EXPECT_EQ(Files(dir.path().string()), std::vector<std::string>{"mine.csv"});
}

// Failures: the first error's kind, with the others appended.
TEST(VideoOutputs, FailuresKeepTheFirstKindAndAppendTheOthers) {
  Failures failures;
  EXPECT_EQ(failures.Message(), "");
  try {
    throw OutputError("a.csv", "disk full");
  } catch (const std::exception& e) {
    failures.Remember(e);
  }
  try {
    throw InputError("b.json", "bad");
  } catch (const std::exception& e) {
    failures.Remember(e);
  }
  EXPECT_EQ(failures.Message(), "a.csv: disk full; also b.json: bad");
  try {
    failures.Throw();
    FAIL() << "no throw";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.where(), "a.csv");
    EXPECT_EQ(std::string(e.what()), "a.csv: disk full; also b.json: bad");
  }
}

// summary.json from the plain data: status and error, the coordinates only
// outside the view frame, the stream only for a stream, NaN as null, no -0.
TEST(VideoSummary, ToJsonSaysWhatTheRunUsed) {
  VideoOptions o;
  o.world.frame = OutputFrame::kWorld;
  VideoSummary s;
  s.tracks[0] = TrackSummary{10, 10, std::numeric_limits<double>::quiet_NaN(), 0, 9};
  s.coordinates.focal_px = 1234.5;
  s.coordinates.focal_from = "--focal-px";
  s.coordinates.up_in_camera = Eigen::Vector3d(-0.0, -1, 0);
  s.threads = 3;
  Json j = s.ToJson(o);
  EXPECT_EQ(j["status"], "complete");
  EXPECT_FALSE(j.contains("error"));
  EXPECT_EQ(j["coordinates"]["focal_px"], 1234.5);
  EXPECT_EQ(j["coordinates"]["focal_from"], "--focal-px");
  EXPECT_FALSE(std::signbit(j["coordinates"]["up_in_camera"][0].get<double>()));
  EXPECT_TRUE(j["tracks"]["0"]["mean_reprojection_error_px"].is_null());
  EXPECT_EQ(j["timing"]["threads"], 3);
  EXPECT_FALSE(j["input"].contains("stream"));
  EXPECT_FALSE(j["tracking"].contains("mode"));
  s.error = "x.csv: disk full";
  s.streaming = true;
  s.stream = StreamSummary{"<stdin>", KeypointStreamStats{}, "end_of_input"};
  o.world.frame = OutputFrame::kView;
  j = s.ToJson(o);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["error"], "x.csv: disk full");
  EXPECT_FALSE(j.contains("coordinates"));
  EXPECT_EQ(j["input"]["stream"]["ended_by"], "end_of_input");
  EXPECT_EQ(j["tracking"]["mode"], "online");
}

// The fingerprint: every option that changes an output changes the options
// hash; --out, --threads and --max-frames-in-flight do not. The inputs'
// fingerprints follow the files.
TEST(VideoFingerprint, EveryOutputChangingOptionChangesItAndOnlyThose) {
  const VideoOptions base;
  const std::string reference = VideoFingerprint(base, Json::array())["options"];
  const std::map<std::string, std::function<void(VideoOptions&)>> changes = {
      {"format", [](VideoOptions& o) { o.format = KeypointFormat::kCsv; }},
      {"method", [](VideoOptions& o) { o.method = "sparse"; }},
      {"mapping", [](VideoOptions& o) { o.mapping = "none"; }},
      {"min_confidence", [](VideoOptions& o) { o.read.min_confidence = 0.2; }},
      {"tracking.max_cost", [](VideoOptions& o) { o.tracking.max_cost = 0.4; }},
      {"tracking.max_gap", [](VideoOptions& o) { o.tracking.max_gap = 3; }},
      {"tracking.min_common_joints", [](VideoOptions& o) { o.tracking.min_common_joints = 5; }},
      {"tracking.stitch_max_gap", [](VideoOptions& o) { o.tracking.stitch_max_gap = 0; }},
      {"tracking.stitch_max_cost", [](VideoOptions& o) { o.tracking.stitch_max_cost = 0.5; }},
      {"tracking.min_track_frames", [](VideoOptions& o) { o.tracking.min_track_frames = 1; }},
      {"warm_start", [](VideoOptions& o) { o.warm_start = false; }},
      {"track_body", [](VideoOptions& o) { o.track_body = true; }},
      {"smoothing", [](VideoOptions& o) { o.smoothing = false; }},
      {"one_euro.min_cutoff", [](VideoOptions& o) { o.one_euro.min_cutoff = 1; }},
      {"one_euro.beta", [](VideoOptions& o) { o.one_euro.beta = 1; }},
      {"one_euro.derivative_cutoff", [](VideoOptions& o) { o.one_euro.derivative_cutoff = 2; }},
      {"write_video", [](VideoOptions& o) { o.write_video = false; }},
      {"write_bvh", [](VideoOptions& o) { o.write_bvh = false; }},
      {"write_trc", [](VideoOptions& o) { o.write_trc = true; }},
      {"fps", [](VideoOptions& o) { o.fps = 30; }},
      {"crf", [](VideoOptions& o) { o.encoder.crf = 30; }},
      {"preset", [](VideoOptions& o) { o.encoder.preset = "fast"; }},
      {"fragmented", [](VideoOptions& o) { o.encoder.fragmented = true; }},
      {"panel", [](VideoOptions& o) { o.overlay.panel = OverlayPanel::kSide; }},
      {"panel_width", [](VideoOptions& o) { o.overlay.panel_width = 100; }},
      {"panel_scale", [](VideoOptions& o) { o.overlay.panel_scale = 2; }},
      {"draw_detections", [](VideoOptions& o) { o.overlay.draw_detections = false; }},
      {"csv_wide", [](VideoOptions& o) { o.csv_wide = true; }},
      {"frame", [](VideoOptions& o) { o.world.frame = OutputFrame::kCamera; }},
      {"focal_px", [](VideoOptions& o) { o.world.focal_px = 1000; }},
      {"fov_deg", [](VideoOptions& o) { o.world.fov_deg = 50; }},
      {"focal_35mm_mm", [](VideoOptions& o) { o.world.focal_35mm_mm = 28; }},
      {"focal_from_metadata", [](VideoOptions& o) { o.world.focal_from_metadata = false; }},
      {"perspective", [](VideoOptions& o) { o.world.perspective = false; }},
      {"ground", [](VideoOptions& o) { o.world.ground = false; }},
      {"ground_frames", [](VideoOptions& o) { o.world.ground_frames = 10; }},
      {"canvas", [](VideoOptions& o) { o.canvas_width = o.canvas_height = 100; }},
      {"stream_track_delay", [](VideoOptions& o) { o.stream_track_delay = 5; }},
      {"stream_max_tracks", [](VideoOptions& o) { o.stream_max_tracks = 3; }},
      {"read.layout", [](VideoOptions& o) { o.read.layout = KeypointLayout::kH36m17; }},
      {"read.image_size", [](VideoOptions& o) { o.read.image_width = o.read.image_height = 640; }},
  };
  std::set<std::string> hashes{reference};
  for (const auto& [name, change] : changes) {
    VideoOptions o = base;
    change(o);
    const std::string hash = VideoFingerprint(o, Json::array())["options"];
    EXPECT_NE(hash, reference) << name << " does not change the fingerprint";
    EXPECT_TRUE(hashes.insert(hash).second) << name << " has the fingerprint of another change";
  }
  for (const auto& same : std::vector<std::function<void(VideoOptions&)>>{
           [](VideoOptions& o) { o.out_dir = "elsewhere"; }, [](VideoOptions& o) { o.threads = 7; },
           [](VideoOptions& o) { o.max_frames_in_flight = 3; }, [](VideoOptions& o) { o.keypoints = "other"; }}) {
    VideoOptions o = base;
    same(o);
    EXPECT_EQ(VideoFingerprint(o, Json::array())["options"], reference);
  }
  // The inputs: a file's size and time, a missing one never equal to a real one.
  test::TempDir dir;
  std::ofstream(dir / "k.csv") << "one";
  const Json before = InputFingerprint("keypoints", dir / "k.csv");
  std::ofstream(dir / "k.csv") << "other text";
  EXPECT_NE(InputFingerprint("keypoints", dir / "k.csv"), before);
  EXPECT_TRUE(InputFingerprint("keypoints", dir / "missing.csv").value("missing", false));
}

}  // namespace
}  // namespace plcr
