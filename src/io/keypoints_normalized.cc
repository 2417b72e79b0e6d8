// The readers of normalized keypoints (io/keypoints_detectors.h, docs/formats.md):
// Ultralytics YOLO pose labels and MediaPipe Pose landmarks.
#include "io/keypoints_detectors.h"
#include "internal/keypoints_internal.h"
#include "util/csv.h"
#include "util/file.h"

#include <array>
#include <charconv>
#include <filesystem>
#include <map>
#include <set>

namespace plcr {

using namespace keypoints_internal;

namespace {

// |x| and |y| of a normalized keypoint at most this: a point a few images
// away is still a point (a limb out of the frame), beyond is a broken file.
constexpr double kMaxNormalized = 10;

constexpr int kYoloKeypoints = 17;
constexpr int kMediapipeLandmarks = 33;

// A fraction of the image checked (finite, |v| <= kMaxNormalized).
double CheckedFraction(double v, const std::string& path, const std::string& field) {
  if (!std::isfinite(v) || std::abs(v) > kMaxNormalized)
    throw InputError(path,
                     fmt::format("{}: {} is not a fraction of the image (|value| <= {})", field, v, kMaxNormalized));
  return v;
}

// ---- Ultralytics YOLO ----------------------------------------------------

// One label line as read: the keypoints in pixels (x, y, c triples) and the
// number that may follow them.
struct YoloLine {
  int frame = 0;
  std::string where;  // "labels/clip_3.txt:2"
  std::array<double, 3 * kYoloKeypoints> xyc{};
  std::optional<double> trailing;  // of a line with one number after the keypoints (confidence or track id)
  std::optional<double> track;     // of a line with two (confidence, track id)
};

double ParseYoloNumber(std::string_view token, const std::string& where, size_t index) {
  double v = 0;
  const auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || p != token.data() + token.size())
    throw InputError(where, fmt::format("number {}: expected a number, got '{}'", index + 1, token));
  if (!std::isfinite(v) || std::abs(v) > kMaxAbsKeypointValue)
    throw InputError(where, fmt::format("number {}: {} is out of range", index + 1, token));
  return v;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  size_t at = 0;
  while (at < line.size()) {
    while (at < line.size() && (line[at] == ' ' || line[at] == '\t' || line[at] == '\r')) ++at;
    const size_t begin = at;
    while (at < line.size() && line[at] != ' ' && line[at] != '\t' && line[at] != '\r') ++at;
    if (at > begin) tokens.push_back(line.substr(begin, at - begin));
  }
  return tokens;
}

YoloLine ParseYoloLine(const std::vector<std::string_view>& tokens, const std::string& where, int frame,
                       const KeypointReadOptions& options, ConfidenceClamps* clamps) {
  const size_t n = tokens.size();
  const bool visibility = n >= 5 + 3 * kYoloKeypoints && n <= 7 + 3 * kYoloKeypoints;
  if (!visibility && !(n >= 5 + 2 * kYoloKeypoints && n <= 7 + 2 * kYoloKeypoints))
    throw InputError(where, fmt::format("{} numbers, expected class cx cy w h and 17 keypoints x y visibility (56), "
                                        "or x y (39), then a box confidence and a track id, each optional",
                                        n));
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = ParseYoloNumber(tokens[i], where, i);
  if (v[0] != 0)
    throw InputError(where, fmt::format("class {}: only class 0 (person) of a pose model is read", tokens[0]));
  for (size_t i = 1; i < 5; ++i) CheckedFraction(v[i], where, fmt::format("number {} (box)", i + 1));
  YoloLine line;
  line.frame = frame;
  line.where = where;
  const size_t per = visibility ? 3 : 2;
  for (int k = 0; k < kYoloKeypoints; ++k) {
    const size_t at = 5 + per * k;
    const double x = CheckedFraction(v[at], where, fmt::format("keypoint {} x", k));
    const double y = CheckedFraction(v[at + 1], where, fmt::format("keypoint {} y", k));
    double c = x == 0 && y == 0 ? 0 : 1;  // without visibility: (0, 0) is Ultralytics' missing keypoint
    if (visibility)
      c = CheckedConfidence(v[at + 2], where, fmt::format("keypoint {} visibility", k), std::string(tokens[at + 2]),
                            clamps);
    line.xyc[3 * k] = x * options.image_width;
    line.xyc[3 * k + 1] = y * options.image_height;
    line.xyc[3 * k + 2] = c;
  }
  const size_t rest = 5 + per * kYoloKeypoints;
  if (n == rest + 1) line.trailing = v[rest];
  if (n == rest + 2) {
    CheckedConfidence(v[rest], where, "box confidence", std::string(tokens[rest]), clamps);
    line.track = v[rest + 1];
  }
  return line;
}

void ParseYoloText(const std::string& text, const std::string& path, int frame, const KeypointReadOptions& options,
                   ConfidenceClamps* clamps, std::vector<YoloLine>* lines, std::set<int>* frames) {
  frames->insert(frame);
  size_t begin = 0;
  for (int number = 1; begin < text.size(); ++number) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::vector<std::string_view> tokens = Tokens(std::string_view(text).substr(begin, end - begin));
    if (!tokens.empty()) lines->push_back(ParseYoloLine(tokens, FileLine(path, number), frame, options, clamps));
    begin = end + 1;
  }
}

bool IsTrackId(double v) { return v >= 1 && v == std::floor(v) && v <= INT32_MAX; }

// The sequence of the lines: a single trailing number is a track id when it
// is a whole number >= 1 on every line that has one, else a confidence.
KeypointSequence AssembleYolo(const std::string& path, std::vector<YoloLine> lines, const std::set<int>& frame_set,
                              const ConfidenceClamps& clamps, const KeypointReadOptions& options) {
  bool trailing_ids = false, any_trailing = false;
  for (const YoloLine& l : lines)
    if (l.trailing) {
      trailing_ids = any_trailing ? trailing_ids && IsTrackId(*l.trailing) : IsTrackId(*l.trailing);
      any_trailing = true;
    }
  std::map<int, std::vector<Detection>> frames;
  for (int f : frame_set) frames[f];
  std::map<std::pair<int, int>, std::string> line_of_track;
  std::string duplicate_where, duplicate;  // the first track id seen twice in a frame
  bool tracked = !lines.empty();
  ConfidenceClamps own = clamps;
  for (YoloLine& l : lines) {
    std::optional<double> track = l.track;
    if (l.trailing && trailing_ids) track = l.trailing;
    if (l.trailing && !trailing_ids)
      CheckedConfidence(*l.trailing, l.where, "box confidence", fmt::format("{}", *l.trailing), &own);
    Detection d = MakeDetection(KeypointLayout::kCoco17, l.xyc.data(), kYoloKeypoints, options.min_confidence);
    if (track) {
      if (*track < 0 || *track != std::floor(*track) || *track > INT32_MAX)
        throw InputError(l.where, fmt::format("track id {} is not a whole number >= 0", *track));
      d.track = static_cast<int>(*track);
      // Once per frame; checked below, as the ids only count when every line has one.
      const auto [at, inserted] = line_of_track.try_emplace({l.frame, d.track}, l.where);
      if (!inserted && duplicate_where.empty()) {
        duplicate_where = l.where;
        duplicate = fmt::format("track id {} is already in frame {} ({})", d.track, l.frame, at->second);
      }
    } else {
      tracked = false;
    }
    frames[l.frame].push_back(std::move(d));
  }
  if (tracked && !duplicate.empty()) throw InputError(duplicate_where, duplicate);
  if (!tracked)
    for (auto& [frame, people] : frames)
      for (Detection& d : people) d.track = -1;
  return MakeSequence(path, KeypointFormat::kYolo, KeypointLayout::kCoco17, tracked, std::move(frames), own, options);
}

constexpr std::string_view kYoloOffsetNote =
    "frame = the number - 1: Ultralytics numbers a video's frames, and their label files, from 1";

// The frame of one label file: the last number of its name - 1.
int YoloFrameOfFile(const std::string& path) {
  const std::optional<int64_t> n = LastNumberOf(std::filesystem::path(path).stem().string());
  if (!n) throw InputError(path, "the file name has no frame number (Ultralytics writes <name>_<n>.txt)");
  if (*n < 1 || *n > kMaxFrameNumber + int64_t{1})
    throw InputError(path, fmt::format("the number {} of the file name is out of range ({})", *n, kYoloOffsetNote));
  return static_cast<int>(*n - 1);
}

// ---- MediaPipe -------------------------------------------------------------

constexpr std::array<std::string_view, kMediapipeLandmarks> kMediapipeNames = {
    "nose",        "left_eye_inner",  "left_eye",        "left_eye_outer", "right_eye_inner",
    "right_eye",   "right_eye_outer", "left_ear",        "right_ear",      "mouth_left",
    "mouth_right", "left_shoulder",   "right_shoulder",  "left_elbow",     "right_elbow",
    "left_wrist",  "right_wrist",     "left_pinky",      "right_pinky",    "left_index",
    "right_index", "left_thumb",      "right_thumb",     "left_hip",       "right_hip",
    "left_knee",   "right_knee",      "left_ankle",      "right_ankle",    "left_heel",
    "right_heel",  "left_foot_index", "right_foot_index"};

// A landmark object {x, y, z?, visibility?, presence?} into xyc (pixels, confidence).
void ReadLandmark(const Json& landmark, const std::string& path, const std::string& field,
                  const KeypointReadOptions& options, ConfidenceClamps* clamps, double* xyc) {
  if (!landmark.is_object())
    throw InputError(path, fmt::format("{}: expected a landmark {{\"x\", \"y\", \"z\", \"visibility\"}}, got {}", field,
                                       Describe(landmark)));
  // protobuf's JSON leaves a field that is 0 out.
  auto value = [&](const char* name) -> std::optional<double> {
    const auto it = landmark.find(name);
    if (it == landmark.end()) return std::nullopt;
    return CheckedNumber(*it, path, [&] { return fmt::format("{}.{}", field, name); });
  };
  const double x = CheckedFraction(value("x").value_or(0), path, field + ".x");
  const double y = CheckedFraction(value("y").value_or(0), path, field + ".y");
  value("z");  // depth, relative to the hips: checked, not used
  const auto dump = [&](const char* name) { return landmark[name].dump(); };
  const std::optional<double> visibility = value("visibility");
  double c = visibility ? CheckedConfidence(*visibility, path, field + ".visibility", dump("visibility"), clamps) : 0;
  if (const std::optional<double> presence = value("presence"))
    c = std::min(c, CheckedConfidence(*presence, path, field + ".presence", dump("presence"), clamps));
  xyc[0] = x * options.image_width;
  xyc[1] = y * options.image_height;
  xyc[2] = c;
}

Detection ReadLandmarkList(const Json& list, const std::string& path, const std::string& field,
                           const KeypointReadOptions& options, ConfidenceClamps* clamps) {
  if (!list.is_array())
    throw InputError(path, fmt::format("{}: expected an array of 33 landmarks, got {}", field, Describe(list)));
  if (list.size() != kMediapipeLandmarks)
    throw InputError(path, fmt::format("{} has {} landmarks, expected 33 (MediaPipe Pose)", field, list.size()));
  std::array<double, 3 * kMediapipeLandmarks> xyc{};
  for (int k = 0; k < kMediapipeLandmarks; ++k)
    ReadLandmark(list[k], path, fmt::format("{}[{}]", field, k), options, clamps, &xyc[3 * k]);
  return MakeDetection(KeypointLayout::kMediapipe33, xyc.data(), kMediapipeLandmarks, options.min_confidence);
}

// The people of a frame object: {"landmark": [...]} or {"pose_landmarks": [[...], ...]}.
std::vector<Detection> ReadMediapipeFrame(const Json& frame, const std::string& path, const std::string& field,
                                          const KeypointReadOptions& options, ConfidenceClamps* clamps) {
  const std::string prefix = field.empty() ? "" : field + ".";
  if (!frame.is_object())
    throw InputError(path, fmt::format("{}: expected a frame {{\"landmark\"}} or {{\"pose_landmarks\"}}, got {}",
                                       field.empty() ? "the file" : field, Describe(frame)));
  std::vector<Detection> people;
  if (const auto landmark = frame.find("landmark"); landmark != frame.end()) {
    people.push_back(ReadLandmarkList(*landmark, path, prefix + "landmark", options, clamps));
    return people;
  }
  const auto poses = frame.find("pose_landmarks");
  if (poses == frame.end())
    throw InputError(path, fmt::format("{}no \"landmark\" or \"pose_landmarks\" (not MediaPipe Pose landmarks?)",
                                       field.empty() ? "" : field + ": "));
  const std::string poses_field = prefix + "pose_landmarks";
  if (poses->is_object()) {  // the legacy result: {"pose_landmarks": {"landmark": [...]}}
    people.push_back(
        ReadLandmarkList(poses->value("landmark", Json()), path, poses_field + ".landmark", options, clamps));
    return people;
  }
  if (!poses->is_array())
    throw InputError(path, fmt::format("{}: expected a list of poses, got {}", poses_field, Describe(*poses)));
  for (size_t p = 0; p < poses->size(); ++p) {
    const Json& pose = (*poses)[p];
    const std::string pose_field = fmt::format("{}[{}]", poses_field, p);
    if (pose.is_object() && pose.contains("landmark"))
      people.push_back(ReadLandmarkList(pose["landmark"], path, pose_field + ".landmark", options, clamps));
    else
      people.push_back(ReadLandmarkList(pose, path, pose_field, options, clamps));
  }
  return people;
}

// A frame object's "frame" (0 to kMaxFrameNumber), or fallback without one.
int MediapipeFrameNumber(const Json& frame, const std::string& path, const std::string& field, int64_t fallback) {
  const auto it = frame.is_object() ? frame.find("frame") : frame.end();
  int64_t v = fallback;
  if (frame.is_object() && it != frame.end()) {
    if (!it->is_number_integer() || (it->is_number_unsigned() && it->get<uint64_t>() > uint64_t{kMaxFrameNumber}))
      throw InputError(
          path, fmt::format("{}frame: expected a frame number 0 to {}, got {}", field, kMaxFrameNumber, Describe(*it)));
    v = it->get<int64_t>();
  }
  if (v < 0 || v > kMaxFrameNumber)
    throw InputError(path, fmt::format("{}frame: {} is out of range (0 to {})", field, v, kMaxFrameNumber));
  return static_cast<int>(v);
}

void ReadMediapipeRoot(const Json& root, const std::string& path, int frame, const KeypointReadOptions& options,
                       ConfidenceClamps* clamps, std::map<int, std::vector<Detection>>* frames) {
  if (!root.is_array()) {
    const int f = MediapipeFrameNumber(root, path, "", frame);
    (*frames)[f] = ReadMediapipeFrame(root, path, "", options, clamps);
    return;
  }
  for (size_t i = 0; i < root.size(); ++i) {
    const std::string field = fmt::format("[{}]", i);
    const int f = MediapipeFrameNumber(root[i], path, field + ".", static_cast<int64_t>(i));
    if (frames->count(f)) throw InputError(path, fmt::format("{}: frame {} appears twice", field, f));
    (*frames)[f] = ReadMediapipeFrame(root[i], path, field, options, clamps);
  }
}

// The long CSV's landmark column: an index 0-32 or a name.
int LandmarkOfField(std::string_view f, const std::string& where) {
  int v = -1;
  const auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  if (ec == std::errc() && p == f.data() + f.size() && !f.empty() && v >= 0 && v < kMediapipeLandmarks) return v;
  for (int k = 0; k < kMediapipeLandmarks; ++k)
    if (kMediapipeNames[k] == f) return k;
  throw InputError(where, fmt::format("column 'landmark': '{}' is not a MediaPipe Pose landmark (0 to 32, or a name "
                                      "such as left_shoulder)",
                                      f));
}

}  // namespace

KeypointSequence ParseYoloLabels(const std::string& text, const std::string& path, int frame,
                                 const KeypointReadOptions& options) {
  CheckOptions(options);
  RequireImageSize(path, KeypointFormat::kYolo, options);
  std::vector<YoloLine> lines;
  std::set<int> frames;
  ConfidenceClamps clamps;
  ParseYoloText(text, path, frame, options, &clamps, &lines, &frames);
  return AssembleYolo(path, std::move(lines), frames, clamps, options);
}

KeypointSequence ReadYoloLabels(const std::string& path, const KeypointReadOptions& options) {
  namespace fs = std::filesystem;
  CheckOptions(options);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file or folder");
  RequireImageSize(path, KeypointFormat::kYolo, options);
  if (!fs::is_directory(path, ec))
    return ParseYoloLabels(ReadFileToString(path, kMaxKeypointFileBytes), path, YoloFrameOfFile(path), options);
  const std::map<int, std::string> files = NumberedFiles(path, ".txt", -1, kYoloOffsetNote);
  if (files.empty()) throw InputError(path, "no numbered *.txt files (Ultralytics YOLO pose labels) in the folder");
  std::vector<YoloLine> lines;
  std::set<int> frames;
  ConfidenceClamps clamps;
  for (const auto& [frame, file] : files)
    ParseYoloText(ReadFileToString(file, kMaxKeypointFileBytes), file, frame, options, &clamps, &lines, &frames);
  return AssembleYolo(path, std::move(lines), frames, clamps, options);
}

KeypointSequence ParseMediapipeJson(const std::string& text, const std::string& path, int frame,
                                    const KeypointReadOptions& options) {
  CheckOptions(options);
  RequireImageSize(path, KeypointFormat::kMediapipe, options);
  ConfidenceClamps clamps;
  std::map<int, std::vector<Detection>> frames;
  ReadMediapipeRoot(ParseJson(text, path), path, frame, options, &clamps, &frames);
  return MakeSequence(path, KeypointFormat::kMediapipe, KeypointLayout::kMediapipe33, false, std::move(frames), clamps,
                      options);
}

KeypointSequence ParseMediapipeCsv(const std::string& text, const std::string& path,
                                   const KeypointReadOptions& options) {
  CheckOptions(options);
  RequireImageSize(path, KeypointFormat::kMediapipe, options);
  enum Column { kFrame, kPerson, kLandmark, kX, kY, kZ, kVisibility, kPresence, kNumColumns };
  static constexpr std::array<const char*, kNumColumns> kNames = {"frame", "person", "landmark",   "x",
                                                                  "y",     "z",      "visibility", "presence"};
  std::array<int, kNumColumns> column{};
  column.fill(-1);
  std::map<std::pair<int, int>, std::array<double, 3 * kMediapipeLandmarks>> people;  // (frame, person)
  std::map<std::pair<int, int>, std::string> seen;  // (frame, person) -> landmarks seen, one char each
  ConfidenceClamps clamps;
  CsvReader reader(text, path);
  CsvRecord record;
  size_t num_fields = 0;
  while (reader.Next(&record)) {
    const std::vector<std::string>& f = record.fields;
    const std::string where = FileLine(path, record.line);
    if (num_fields == 0) {
      for (size_t i = 0; i < f.size(); ++i)
        for (int c = 0; c < kNumColumns; ++c)
          if (f[i] == kNames[c]) column[c] = static_cast<int>(i);
      for (int c : {kFrame, kLandmark, kX, kY, kVisibility})
        if (column[c] < 0)
          throw InputError(where, fmt::format("header has no '{}' column (expected frame,person,landmark,x,y,z,"
                                              "visibility; person, z and presence optional)",
                                              kNames[c]));
      num_fields = f.size();
      continue;
    }
    if (f.size() != num_fields)
      throw InputError(where, fmt::format("{} fields, expected {} as in the header", f.size(), num_fields));
    auto number = [&](int c) {
      double v = 0;
      const std::string& s = f[column[c]];
      const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (ec != std::errc() || p != s.data() + s.size() || s.empty() || !std::isfinite(v) ||
          std::abs(v) > kMaxAbsKeypointValue)
        throw InputError(where, fmt::format("column '{}': expected a number, got '{}'", kNames[c], s));
      return v;
    };
    auto whole = [&](int c) {
      const double v = number(c);
      if (v < 0 || v != std::floor(v) || v > kMaxFrameNumber)
        throw InputError(where, fmt::format("column '{}': expected a whole number 0 to {}, got '{}'", kNames[c],
                                            kMaxFrameNumber, f[column[c]]));
      return static_cast<int>(v);
    };
    const std::pair<int, int> key{whole(kFrame), column[kPerson] < 0 ? 0 : whole(kPerson)};
    const int k = LandmarkOfField(f[column[kLandmark]], where);
    std::string& have = seen.try_emplace(key, std::string(kMediapipeLandmarks, '0')).first->second;
    if (have[k] == '1')
      throw InputError(where, fmt::format("landmark {} of frame {} person {} appears twice", kMediapipeNames[k],
                                          key.first, key.second));
    have[k] = '1';
    double* xyc = &people.try_emplace(key).first->second[3 * k];
    xyc[0] = CheckedFraction(number(kX), where, "column 'x'") * options.image_width;
    xyc[1] = CheckedFraction(number(kY), where, "column 'y'") * options.image_height;
    if (column[kZ] >= 0) number(kZ);
    xyc[2] = CheckedConfidence(number(kVisibility), where, "column 'visibility'", f[column[kVisibility]], &clamps);
    if (column[kPresence] >= 0)
      xyc[2] = std::min(
          xyc[2], CheckedConfidence(number(kPresence), where, "column 'presence'", f[column[kPresence]], &clamps));
  }
  if (num_fields == 0) throw InputError(path, "empty file: expected the header frame,person,landmark,x,y,z,visibility");
  std::map<int, std::vector<Detection>> frames;
  for (const auto& [key, xyc] : people)  // sorted by (frame, person)
    frames[key.first].push_back(
        MakeDetection(KeypointLayout::kMediapipe33, xyc.data(), kMediapipeLandmarks, options.min_confidence));
  return MakeSequence(path, KeypointFormat::kMediapipe, KeypointLayout::kMediapipe33, false, std::move(frames), clamps,
                      options);
}

KeypointSequence ReadMediapipe(const std::string& path, const KeypointReadOptions& options) {
  namespace fs = std::filesystem;
  CheckOptions(options);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file or folder");
  RequireImageSize(path, KeypointFormat::kMediapipe, options);
  if (!fs::is_directory(path, ec)) {
    const std::string text = ReadFileToString(path, kMaxKeypointFileBytes);
    if (LowerExtension(path) == ".csv") return ParseMediapipeCsv(text, path, options);
    const std::optional<int64_t> n = LastNumberOf(fs::path(path).stem().string());
    return ParseMediapipeJson(text, path, n && *n <= kMaxFrameNumber ? static_cast<int>(*n) : 0, options);
  }
  const std::map<int, std::string> files = NumberedFiles(path, ".json", 0);
  if (files.empty()) throw InputError(path, "no numbered *.json files (MediaPipe Pose landmarks) in the folder");
  ConfidenceClamps clamps;
  std::map<int, std::vector<Detection>> frames;
  for (const auto& [frame, file] : files) {
    const Json root = ParseJson(ReadFileToString(file, kMaxKeypointFileBytes), file);
    if (root.is_array())
      throw InputError(file, "an array of frames in a folder of per-frame files: give the file itself");
    frames[frame] = ReadMediapipeFrame(root, file, "", options, &clamps);
  }
  return MakeSequence(path, KeypointFormat::kMediapipe, KeypointLayout::kMediapipe33, false, std::move(frames), clamps,
                      options);
}

}  // namespace plcr
