// report.html of plcr video (--report): one self-contained page (every
// script and style inline, no network) that shows the run's headline, per
// track the reprojection error, the confidence and the joints' heights over
// time, the path on the floor, and a 3D view of the skeletons with a frame
// slider that follows overlay.mp4 (a <video> of it by its relative name)
// when the run wrote one. The per-frame data is one JSON object inside the
// page (ReportHtml); ReportDataFromHtml reads it back.
//
// The 3D view's camera (the page's "documented view parameters", also in
// docs/formats.md "report.html"): joints are first put in a y-up display
// frame (world: as is; camera: (x, -y, -z); view: as is); c is the centre of
// the bounding box of every finite joint of every track and frame, R half
// its diagonal (at least 1e-6). A point p is turned by yaw a about y, then
// pitch b about x:
//   x1 = cos(a) (p-c).x + sin(a) (p-c).z,  z1 = -sin(a) (p-c).x + cos(a) (p-c).z,  y1 = (p-c).y
//   x2 = x1,  y2 = cos(b) y1 - sin(b) z1,  z2 = sin(b) y1 + cos(b) z1
// and drawn orthographically (the default) at u = W/2 + s x2, v = H/2 - s y2
// with s = zoom * 0.45 * min(W, H) / R; a = 30 deg, b = 20 deg, zoom = 1 and a
// canvas of W x H = 640 x 480 CSS pixels at the start. Joints are discs of
// radius 4 px and bones lines of 3 px in the track's colour (track k: the
// k-th of kReportTrackColours, k in the order of the track ids).
#pragma once

#include "reconstruct/world_trajectory.h"
#include "skeleton/skeleton.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace plcr {

struct ReportOptions {
  bool write = false;  // report.html into --out
  // The time plots draw at most this many points per line (a long video's
  // frames in buckets, each its min and max); the 3D view has every frame.
  int max_plot_points = 2000;
  bool Check(std::string* error) const;
};

// The tracks' colours in the page, "#rrggbb" (the k-th track, cycling).
inline constexpr std::array<const char*, 8> kReportTrackColours = {"#ff7f0e", "#1f9bff", "#2ca02c", "#d62728",
                                                                   "#9467bd", "#e377c2", "#bcbd22", "#17becf"};

// The joints in the page's JSON are integers: the output frame's unit
// divided by this (world and camera: metres in mm; view: cm in mm).
double ReportJointUnitsPerInteger(OutputFrame frame);

// What the page is about besides the frames: the inputs, whether
// overlay.mp4 was written, summary.json's object (its fingerprint is left out).
struct ReportHeadline {
  std::string keypoints, video, out_dir;
  bool has_overlay = false;
  nlohmann::json summary = nlohmann::json::object();
};

// The frames of a run as they are written (in frame order): every frame, and
// each track's joints in the output frame, reprojection error and
// confidence. Memory: about 250 bytes per track and frame.
class ReportRecorder {
 public:
  explicit ReportRecorder(OutputFrame frame = OutputFrame::kWorld, int max_plot_points = 2000)
      : frame_(frame), max_plot_points_(max_plot_points) {}
  // A frame written (every frame of the run, once, in order).
  void AddFrame(int frame, double time_s);
  // A track's result in a frame (a frame added by AddFrame, before or after
  // this call). joints not all finite: a frame without a pose. confidence:
  // the mean of the 18 joints' confidences (0 for a missing joint).
  void AddTrackFrame(int track, int frame, const JointPositions& joints, double reprojection_error, double confidence);
  // The page's data (docs/formats.md "report.html"): headline, frames,
  // times, and per track its arrays from its first frame to its last
  // (null where it has no pose).
  nlohmann::json ToJson(const ReportHeadline& headline) const;

 private:
  struct TrackFrame {
    int frame = 0;
    bool has_pose = false;
    std::array<int32_t, kPoseDim> joints{};
    double reprojection_error = 0, confidence = 0;
  };
  OutputFrame frame_;
  int max_plot_points_;
  std::vector<int> frames_;
  std::vector<double> times_;
  std::map<int, std::vector<TrackFrame>> tracks_;
};

// The page with data inside (a <script type="application/json"
// id="plcr-data">, its '<', '>' and '&' written as \u003c ...; the title
// HTML-escaped).
std::string ReportHtml(const nlohmann::json& data);
// The data of a page made by ReportHtml. Throws InputError naming `where`
// when there is none or it does not parse.
nlohmann::json ReportDataFromHtml(const std::string& html, const std::string& where = "report.html");
// The page, written atomically (util/file.h); throws OutputError naming path.
void WriteReport(const std::string& path, const nlohmann::json& data);

// The page's HTML, CSS and script around the data (video_report_page.cc).
extern const char kReportPageHead[];  // up to <title>
extern const char kReportPageBody[];  // from </title> to the data's <script ...> element
extern const char kReportPageTail[];  // from the data's </script> on

}  // namespace plcr
