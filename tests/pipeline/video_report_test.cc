// report.html (pipeline/video_report.h): the data given comes back out of the
// page, names and paths are escaped, and a run with --report writes the
// CSV's joints into it while its other outputs stay byte for byte the same.
#include "pipeline/video_outputs.h"
#include "pipeline/video_report.h"
#include "util/error.h"
#include "../common/test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

namespace plcr {
namespace {

namespace fs = std::filesystem;

// Joints with distinct values per frame, joint and axis (metres).
JointPositions TestJoints(int frame) {
  JointPositions j;
  for (int l = 0; l < kNumJoints; ++l)
    for (int a = 0; a < 3; ++a) j(a, l) = 0.1 * frame + 0.01 * l - 0.5 * a + 0.00031;
  return j;
}

int CountOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

const std::string kNastyPath = "clips/</script><script>alert('x')</script> & \"quoted\" <b>";

TEST(VideoReport, TheDataComesBackOutOfThePage) {
  ReportRecorder recorder(OutputFrame::kWorld, 500);
  for (int f = 10; f < 15; ++f) recorder.AddFrame(f, f / 30.0);
  // Track 3 from frame 11: frame 12 missing, frame 13 without a pose.
  recorder.AddTrackFrame(3, 11, TestJoints(11), 4.256, 0.8123);
  recorder.AddTrackFrame(3, 13, JointPositions::Constant(std::numeric_limits<double>::quiet_NaN()),
                         std::numeric_limits<double>::quiet_NaN(), 0.2);
  recorder.AddTrackFrame(3, 14, TestJoints(14), 1.5, 1.0);
  recorder.AddTrackFrame(-1, 10, TestJoints(10), 2.0, 0.5);
  ReportHeadline headline;
  headline.keypoints = kNastyPath;
  headline.video = "v&deo.mp4";
  headline.has_overlay = true;
  headline.summary = {{"status", "complete"}, {"fingerprint", {{"x", 1}}}, {"tracks", {{"3", {{"frames", 3}}}}}};
  const nlohmann::json data = recorder.ToJson(headline);
  const std::string html = ReportHtml(data);
  const nlohmann::json back = ReportDataFromHtml(html);
  EXPECT_EQ(back, data);

  EXPECT_EQ(back["frames"], nlohmann::json({10, 11, 12, 13, 14}));
  EXPECT_DOUBLE_EQ(back["times"][1].get<double>(), 0.3667);
  EXPECT_EQ(back["clip"]["keypoints"], kNastyPath);
  EXPECT_EQ(back["overlay"], "overlay.mp4");
  EXPECT_EQ(back["unit"], "m");
  EXPECT_EQ(back["max_plot_points"], 500);
  EXPECT_FALSE(back["summary"].contains("fingerprint"));
  EXPECT_EQ(back["summary"]["status"], "complete");
  ASSERT_EQ(back["tracks"].size(), 2u);
  const nlohmann::json& first = back["tracks"][0];  // by id: -1, then 3
  EXPECT_EQ(first["id"], -1);
  EXPECT_EQ(first["start"], 0);
  const nlohmann::json& t = back["tracks"][1];
  EXPECT_EQ(t["id"], 3);
  EXPECT_EQ(t["start"], 1);
  ASSERT_EQ(t["joints"].size(), 4u);  // frames 11 to 14
  EXPECT_TRUE(t["joints"][1].is_null());
  EXPECT_TRUE(t["joints"][2].is_null());
  EXPECT_TRUE(t["reprojection_error_px"][2].is_null());
  EXPECT_DOUBLE_EQ(t["confidence"][2].get<double>(), 0.2);
  EXPECT_TRUE(t["confidence"][1].is_null());
  EXPECT_DOUBLE_EQ(t["reprojection_error_px"][0].get<double>(), 4.26);
  EXPECT_DOUBLE_EQ(t["confidence"][0].get<double>(), 0.812);
  const JointPositions j14 = TestJoints(14);
  ASSERT_EQ(t["joints"][3].size(), static_cast<size_t>(kPoseDim));
  for (int l = 0; l < kNumJoints; ++l)
    for (int a = 0; a < 3; ++a)
      EXPECT_EQ(t["joints"][3][3 * l + a].get<int>(), std::lround(j14(a, l) * 1000)) << l << " " << a;
  EXPECT_EQ(back["joint_names"].size(), static_cast<size_t>(kNumJoints));
  EXPECT_EQ(back["joint_parents"][0], -1);
}

TEST(VideoReport, NamesAndPathsAreEscaped) {
  ReportRecorder recorder;
  recorder.AddFrame(0, 0);
  ReportHeadline headline;
  headline.keypoints = kNastyPath;
  headline.summary = {{"warnings", {"a </script> in a warning", "<!-- a comment"}}};
  const std::string html = ReportHtml(recorder.ToJson(headline));
  // The page's own script elements only: the error hooks, the data, the page's script.
  EXPECT_EQ(CountOf(html, "</script>"), 3);
  EXPECT_EQ(CountOf(html, "<script"), 3);
  EXPECT_EQ(html.find("<!-- a"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("<title>plcr video: clips/&lt;/script&gt;&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; "
                      "&quot;quoted&quot; &lt;b&gt;</title>"),
            std::string::npos);
  EXPECT_EQ(ReportDataFromHtml(html)["summary"]["warnings"][0], "a </script> in a warning");
}

TEST(VideoReport, TheViewFrameIsInCentimetresAndTheUnitsAreSaid) {
  ReportRecorder recorder(OutputFrame::kView);
  recorder.AddFrame(5, 0.2);
  JointPositions j = JointPositions::Constant(12.34);  // cm
  recorder.AddTrackFrame(0, 5, j, 1, 1);
  const nlohmann::json data = recorder.ToJson({});
  EXPECT_EQ(data["unit"], "cm");
  EXPECT_DOUBLE_EQ(data["units_per_integer"].get<double>(), 0.1);
  EXPECT_EQ(data["tracks"][0]["joints"][0][0], 123);
  EXPECT_EQ(data["overlay"], nullptr);
}

TEST(VideoReport, APageWithoutDataOrWithBrokenDataIsAnInputError) {
  EXPECT_THROW(ReportDataFromHtml("<html></html>", "x.html"), InputError);
  const std::string html = ReportHtml(ReportRecorder().ToJson({}));
  std::string broken = html;
  broken.insert(broken.find("\"plcr_report\""), "{");
  EXPECT_THROW(ReportDataFromHtml(broken, "x.html"), InputError);
  ReportOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.max_plot_points = 1;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("max_plot_points"), std::string::npos) << why;
}

TEST(VideoReport, IsAnOutputName) {
  EXPECT_TRUE(IsVideoOutputName("report.html"));
  EXPECT_TRUE(IsVideoOutputOrTemporary("report.html.tmp-123"));
  EXPECT_FALSE(IsVideoOutputName("report.htm"));
}

// A run with --report: report.html holds the CSV's joints (mm), every other
// output byte for byte as without it.
TEST(VideoReport, ARunWritesTheCsvJointsAndChangesNoOtherOutput) {
  test::TempDir dir;
  ASSERT_EQ(test::RunPlcr("synth --bvh " + test::TestData("cmu_16_01_head.bvh") +
                          " --stride 1 --frames 12 --width 320 --height 240 --out " + (dir / "s"))
                .exit_code,
            0);
  const std::string common = "video --keypoints " + (dir / "s/openpose") + " --no-video --export bvh,trc --quiet";
  const auto plain = test::RunPlcr(common + " --out " + (dir / "a"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const auto with = test::RunPlcr(common + " --report --out " + (dir / "b"));
  ASSERT_EQ(with.exit_code, 0) << with.output;
  EXPECT_NE(with.output.find("report.html"), std::string::npos) << with.output;
  EXPECT_FALSE(fs::exists(dir / "a/report.html"));
  for (const char* name : {"trajectories.csv", "track_0.bvh", "track_0.trc"})
    EXPECT_EQ(test::ReadFile(dir / (std::string("a/") + name)), test::ReadFile(dir / (std::string("b/") + name)))
        << name;
  const nlohmann::json data = ReportDataFromHtml(test::ReadFile(dir / "b/report.html"));
  const nlohmann::json summary = nlohmann::json::parse(test::ReadFile(dir / "b/summary.json"));
  EXPECT_NE(std::find(summary["outputs"].begin(), summary["outputs"].end(), "report.html"), summary["outputs"].end());
  EXPECT_EQ(data["summary"]["status"], "complete");
  EXPECT_EQ(data["overlay"], nullptr);
  ASSERT_EQ(data["frames"].size(), 12u);
  ASSERT_EQ(data["tracks"].size(), 1u);
  const nlohmann::json& track = data["tracks"][0];
  const auto rows = test::ReadCsvRows(dir / "b/trajectories.csv");  // frame,time_s,track,joint,x_m,y_m,z_m,...
  ASSERT_EQ(rows.size(), 1u + 12u * kNumJoints);
  int checked = 0;
  for (size_t r = 1; r < rows.size(); ++r) {
    const int index = std::stoi(rows[r][0]) - data["frames"][0].get<int>() - track["start"].get<int>();
    const int joint = static_cast<int>((r - 1) % kNumJoints);
    ASSERT_TRUE(track["joints"][index].is_array()) << r;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(track["joints"][index][3 * joint + a].get<double>(), std::stod(rows[r][4 + a]) * 1000, 0.51)
          << "row " << r;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 12 * kPoseDim);
}

}  // namespace
}  // namespace plcr
