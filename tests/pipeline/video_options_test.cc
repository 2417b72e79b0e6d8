// The table of VideoOptions' fields (pipeline/video_options.h): every member
// visited once, each one that changes an output changes the fingerprint and
// the others do not, and summary.json's options keep their keys.
#include "pipeline/fingerprint.h"
#include "pipeline/video_options.h"
#include "pipeline/video_summary.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace plcr {
namespace {

using video_options_internal::MemberCount;

// Another value of each kind of field.
void Change(bool& v) { v = !v; }
void Change(int& v) { v += 1; }
void Change(int64_t& v) { v += 1; }
void Change(double& v) { v = 2 * v + 1; }
void Change(std::string& v) { v += "x"; }
void Change(KeypointFormat& v) { v = v == KeypointFormat::kCoco ? KeypointFormat::kCsv : KeypointFormat::kCoco; }
void Change(std::optional<KeypointLayout>& v) {
  v = v == KeypointLayout::kCoco17 ? KeypointLayout::kH36m17 : KeypointLayout::kCoco17;
}
void Change(OutputFrame& v) { v = v == OutputFrame::kWorld ? OutputFrame::kCamera : OutputFrame::kWorld; }
void Change(OverlayPanel& v) { v = v == OverlayPanel::kInset ? OverlayPanel::kSide : OverlayPanel::kInset; }
void Change(SizeRef v) { v.width += 2; }
bool Changeable(const CancelToken&) { return false; }
template <class T>
bool Changeable(const T&) {
  return true;
}
void Change(CancelToken&) {}

// Options with every conditional line of the fingerprint in it (the report, a canvas, an image size).
VideoOptions Base() {
  VideoOptions o;
  o.report.write = true;
  o.canvas_width = 640;
  o.canvas_height = 480;
  o.read.image_width = 1920;
  o.read.image_height = 1080;
  return o;
}

TEST(VideoOptionFields, EveryMemberIsVisitedOnce) {
  VideoOptions o;
  std::set<const void*> members;
  std::set<std::string> names;
  int visits = 0;
  VisitVideoOptionFields(o, [&](const VideoOptionField& field, auto&& value) {
    ++visits;
    EXPECT_TRUE(names.insert(field.name).second) << field.name << " twice";
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, SizeRef>) {
      EXPECT_TRUE(members.insert(&value.width).second) << field.name;
      EXPECT_TRUE(members.insert(&value.height).second) << field.name;
    } else {
      EXPECT_TRUE(members.insert(&value).second) << field.name;
    }
    EXPECT_EQ(field.fingerprint == FingerprintUse::kNone, *field.fingerprint_key == '\0') << field.name;
    EXPECT_EQ(field.summary == SummaryUse::kNone, *field.summary_key == '\0') << field.name;
  });
  for (const void* m : members) {
    EXPECT_GE(static_cast<const char*>(m), reinterpret_cast<const char*>(&o));
    EXPECT_LT(static_cast<const char*>(m), reinterpret_cast<const char*>(&o + 1));
  }
  // The members of VideoOptions but its 8 option structs, and those structs' members.
  const int leaves = MemberCount<VideoOptions>() - 8 + MemberCount<KeypointStreamOptions>() +
                     MemberCount<KeypointReadOptions>() + MemberCount<TrackingOptions>() + MemberCount<WorldOptions>() +
                     MemberCount<OneEuroParameters>() + MemberCount<EncoderOptions>() + MemberCount<OverlayOptions>() +
                     MemberCount<ReportOptions>();
  EXPECT_EQ(static_cast<int>(members.size()), leaves);
  EXPECT_EQ(visits, leaves - 2);  // two sizes of two ints each
}

TEST(VideoOptionFields, AFieldChangesTheFingerprintIfAndOnlyIfTheTableSaysItChangesAnOutput) {
  const std::string base_text = VideoOptionsText(Base());
  int visits = 0, in_fingerprint = 0;
  VideoOptions probe = Base();
  VisitVideoOptionFields(probe, [&](const VideoOptionField&, const auto&) { ++visits; });
  for (int k = 0; k < visits; ++k) {
    VideoOptions o = Base();
    int index = 0;
    VideoOptionField changed{""};
    bool changeable = false;
    VisitVideoOptionFields(o, [&](const VideoOptionField& field, auto&& value) {
      if (index++ != k) return;
      changed = field;
      changeable = Changeable(value);
      Change(value);
    });
    if (!changeable) continue;
    const bool in_text = changed.fingerprint != FingerprintUse::kNone;
    in_fingerprint += in_text;
    EXPECT_EQ(VideoOptionsText(o) != base_text, in_text) << changed.name;
  }
  EXPECT_GT(in_fingerprint, 40);
}

// The text (and so the hash) of the runs before the table: a batch resumed after the upgrade skips its clips.
TEST(VideoOptionFields, TheFingerprintOfEarlierRunsIsKept) {
  const std::string defaults =
      "format=auto\nmethod=default\nmapping=auto\nmin_confidence=0.050000000000000003\ntracking.max_cost=0.5\n"
      "tracking.max_gap=10\ntracking.min_common_joints=3\ntracking.stitch_max_gap=50\ntracking.stitch_max_cost=0.75\n"
      "tracking.min_track_frames=5\nwarm_start=true\ntrack_body=false\nsmoothing=true\none_euro.min_cutoff=3\n"
      "one_euro.beta=0.050000000000000003\none_euro.derivative_cutoff=1\nwrite_video=true\nfps=0\ncrf=23\n"
      "preset=veryfast\npanel=inset\npanel_width=0\ndraw_detections=true\ncsv_layout=long\nframe=world\n"
      "focal_px=0\nfov_deg=65\nperspective=true\nground=true\nground_frames=60\n";
  EXPECT_EQ(VideoOptionsText(VideoOptions()), defaults);
  EXPECT_EQ(Fnv1a64Hex(defaults), "92bcd7df3d964d57");  // the sample's summary.json before the table
  // --no-warm-start --track-body --no-ground --export bvh,trc,glb (the sample's run with them, before the table)
  VideoOptions o;
  o.warm_start = false;
  o.track_body = true;
  o.world.ground = false;
  o.write_trc = o.write_glb = true;
  EXPECT_EQ(Fnv1a64Hex(VideoOptionsText(o)), "b5172b8c899def46");
}

TEST(VideoOptionFields, TheFocalLengthFromTheVideosMetadataIsInTheFingerprint) {
  VideoOptions o;
  o.world.focal_from_metadata = false;  // --focal-px or --fov-deg given
  EXPECT_NE(VideoOptionsText(o), VideoOptionsText(VideoOptions()));
  EXPECT_NE(VideoOptionsText(o).find("focal_from_metadata=false\n"), std::string::npos);
}

TEST(VideoOptionFields, SummaryOptionsKeepTheirKeys) {
  VideoSummary s;
  VideoOptions o;
  std::set<std::string> keys;
  const nlohmann::json defaults = s.ToJson(o)["options"];
  for (const auto& [key, value] : defaults.items()) keys.insert(key);
  EXPECT_EQ(keys,
            (std::set<std::string>{"keypoints", "format", "layout", "video", "method", "mapping", "min_confidence",
                                   "warm_start", "frame", "smoothing", "track_body", "one_euro_min_cutoff",
                                   "one_euro_beta", "crf", "preset", "csv_layout", "panel", "max_frames_in_flight"}));
  s.streaming = true;
  o.csv_wide = true;
  o.write_bvh = false;
  o.write_glb = o.write_trc = o.report.write = o.encoder.fragmented = true;
  const nlohmann::json j = s.ToJson(o)["options"];
  EXPECT_EQ(j["csv_layout"], "wide");
  EXPECT_EQ(j["bvh"], false);
  for (const char* key : {"trc", "glb", "report", "fragmented_mp4"}) EXPECT_EQ(j[key], true) << key;
  EXPECT_EQ(j["follow"], false);
  EXPECT_EQ(j["idle_timeout_seconds"], 30.0);
  EXPECT_EQ(j["one_euro_min_cutoff"], 3.0);
  EXPECT_EQ(j["frame"], "world");
}

}  // namespace
}  // namespace plcr
