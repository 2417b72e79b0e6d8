#include "pipeline/video_report.h"

#include "util/error.h"
#include "util/file.h"
#include "util/option_names.h"
#include "util/text.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace plcr {

namespace {

// x rounded to `decimals` places (the page's data is for the eye: 0.01 px, 0.001 of a confidence).
nlohmann::json Rounded(double x, int decimals) {
  if (!std::isfinite(x)) return nullptr;
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(x * scale) / scale;
  return r == 0 ? 0.0 : r;  // never -0
}

// One of summary.json's values for the page: all of it but the fingerprint
// (what plcr batch compares, of no use to a reader).
nlohmann::json SummaryForPage(const nlohmann::json& summary) {
  nlohmann::json s = summary;
  if (s.is_object()) s.erase("fingerprint");
  return s;
}

// JSON text safe inside a <script> element: '<', '>' and '&' occur only
// inside strings there, where \u003c ... mean the same.
std::string ScriptSafeJson(const nlohmann::json& data) {
  const std::string text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + 64);
  for (const char c : text) {
    if (c == '<')
      out += "\\u003c";
    else if (c == '>')
      out += "\\u003e";
    else if (c == '&')
      out += "\\u0026";
    else
      out += c;
  }
  return out;
}

constexpr char kDataOpen[] = "<script type=\"application/json\" id=\"plcr-data\">";
constexpr char kDataClose[] = "</script>";

}  // namespace

bool ReportOptions::Check(std::string* error) const {
  if (max_plot_points < 10 || max_plot_points > 1000000) {
    if (error)
      *error = fmt::format("{} must be in [10, 1000000] (the most points a line of the plots of {} draws), got {}",
                           OptionName("video.report.max_plot_points"), OptionName("video.report"), max_plot_points);
    return false;
  }
  return true;
}

double ReportJointUnitsPerInteger(OutputFrame frame) { return frame == OutputFrame::kView ? 0.1 : 0.001; }

void ReportRecorder::AddFrame(int frame, double time_s) {
  frames_.push_back(frame);
  times_.push_back(time_s);
}

void ReportRecorder::AddTrackFrame(int track, int frame, const JointPositions& joints, double reprojection_error,
                                   double confidence) {
  TrackFrame f;
  f.frame = frame;
  f.reprojection_error = reprojection_error;
  f.confidence = confidence;
  const double per_unit = 1.0 / ReportJointUnitsPerInteger(frame_);
  f.has_pose = true;
  for (int l = 0; l < kNumJoints; ++l)
    for (int a = 0; a < 3; ++a) {
      const double v = std::round(joints(a, l) * per_unit);
      // A joint beyond +-2000 km (world) is not a pose the page can show.
      if (!std::isfinite(v) || std::abs(v) > 2e9) f.has_pose = false;
      f.joints[3 * l + a] = f.has_pose ? static_cast<int32_t>(v) : 0;
    }
  tracks_[track].push_back(f);
}

nlohmann::json ReportRecorder::ToJson(const ReportHeadline& headline) const {
  nlohmann::json j;
  j["plcr_report"] = 1;
  j["clip"] = {{"keypoints", headline.keypoints}, {"video", headline.video}, {"out", headline.out_dir}};
  j["overlay"] = headline.has_overlay ? nlohmann::json("overlay.mp4") : nlohmann::json(nullptr);
  j["output_frame"] = OutputFrameName(frame_);
  j["unit"] = frame_ == OutputFrame::kView ? "cm" : "m";
  j["units_per_integer"] = ReportJointUnitsPerInteger(frame_);
  j["max_plot_points"] = max_plot_points_;
  j["frames"] = frames_;
  nlohmann::json times = nlohmann::json::array();
  for (const double t : times_) times.push_back(Rounded(t, 4));
  j["times"] = times;
  nlohmann::json names = nlohmann::json::array(), parents = nlohmann::json::array();
  for (int l = 0; l < kNumJoints; ++l) {
    names.push_back(std::string(JointName(l)));
    parents.push_back(JointParent(l));
  }
  j["joint_names"] = names;
  j["joint_parents"] = parents;
  j["summary"] = SummaryForPage(headline.summary);
  // A track's arrays are aligned with "frames" from index "start" on.
  std::map<int, size_t> index_of_frame;
  for (size_t i = 0; i < frames_.size(); ++i) index_of_frame.emplace(frames_[i], i);
  nlohmann::json tracks = nlohmann::json::array();
  for (const auto& [id, track_frames] : tracks_) {
    std::map<size_t, const TrackFrame*> at;
    for (const TrackFrame& f : track_frames) {
      const auto it = index_of_frame.find(f.frame);
      if (it != index_of_frame.end()) at[it->second] = &f;
    }
    if (at.empty()) continue;
    const size_t start = at.begin()->first, end = at.rbegin()->first;
    nlohmann::json joints = nlohmann::json::array(), errors = nlohmann::json::array(),
                   confidences = nlohmann::json::array();
    for (size_t i = start; i <= end; ++i) {
      const auto it = at.find(i);
      const TrackFrame* f = it == at.end() ? nullptr : it->second;
      joints.push_back(f && f->has_pose ? nlohmann::json(f->joints) : nlohmann::json(nullptr));
      errors.push_back(f && f->has_pose ? Rounded(f->reprojection_error, 2) : nlohmann::json(nullptr));
      confidences.push_back(f ? Rounded(f->confidence, 3) : nlohmann::json(nullptr));
    }
    tracks.push_back({{"id", id},
                      {"start", start},
                      {"joints", joints},
                      {"reprojection_error_px", errors},
                      {"confidence", confidences}});
  }
  j["tracks"] = tracks;
  j["track_colours"] = kReportTrackColours;
  return j;
}

std::string ReportHtml(const nlohmann::json& data) {
  std::string title = "plcr video";
  if (data.contains("clip") && data["clip"].value("keypoints", "") != "")
    title += ": " + data["clip"].value("keypoints", "");
  return std::string(kReportPageHead) + EscapeMarkup(title) + kReportPageBody + kDataOpen + ScriptSafeJson(data) +
         kDataClose + kReportPageTail;
}

nlohmann::json ReportDataFromHtml(const std::string& html, const std::string& where) {
  const size_t open = html.find(kDataOpen);
  if (open == std::string::npos) throw InputError(where, "no plcr-data script element: not a plcr report");
  const size_t begin = open + std::string(kDataOpen).size();
  const size_t close = html.find(kDataClose, begin);
  if (close == std::string::npos) throw InputError(where, "the plcr-data script element is not closed");
  try {
    return nlohmann::json::parse(html.substr(begin, close - begin));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(where, std::string("the plcr-data element is not JSON: ") + e.what());
  }
}

void WriteReport(const std::string& path, const nlohmann::json& data) { WriteFileAtomically(path, ReportHtml(data)); }

}  // namespace plcr
