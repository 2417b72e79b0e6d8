#include "io/keypoints.h"

#include "io/keypoints_csv.h"
#include "io/keypoints_detectors.h"
#include "internal/keypoints_internal.h"
#include "util/option_names.h"
#include "util/error.h"
#include "util/file.h"
#include "util/limits.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>

namespace plcr {

using namespace keypoints_internal;

namespace {

// The most keypoints of a layout OpenPose JSON holds (HALPE_26).
constexpr int kMaxOpenPoseLayoutSize = 26;

// Where a plcr joint comes from: one keypoint (a), the point between two
// (a, b) at b_weight from a (0.5: the midpoint), or nothing (a = -1).
struct Source {
  int a = -1;
  int b = -1;
  double b_weight = 0.5;
};
// The primary source, and the one used when the primary is missing.
struct JointRule {
  Source primary;
  Source fallback;
};
using LayoutTable = std::array<JointRule, kNumJoints>;

constexpr JointRule Direct(int a) { return {{a, -1}, {}}; }
constexpr JointRule Mid(int a, int b) { return {{a, b}, {}}; }
constexpr JointRule None() { return {}; }
// The midpoint of a and b, else (when either is missing) c.
constexpr JointRule MidOr(int a, int b, int c) { return {{a, b}, {c, -1}}; }

// Rows in plcr joint order: waist, spine, chest, neck, head, head_top,
// r_shoulder, r_elbow, r_wrist, l_shoulder, l_elbow, l_wrist, r_hip, r_knee,
// r_ankle, l_hip, l_knee, l_ankle.

// BODY_25: 0 Nose, 1 Neck, 2 RShoulder, 3 RElbow, 4 RWrist, 5 LShoulder,
// 6 LElbow, 7 LWrist, 8 MidHip, 9 RHip, 10 RKnee, 11 RAnkle, 12 LHip,
// 13 LKnee, 14 LAnkle, 15 REye, 16 LEye, 17 REar, 18 LEar, 19-24 feet.
constexpr LayoutTable kBody25Table = {{
    {{8, -1}, {9, 12}},  // waist = MidHip, else the midpoint of RHip, LHip
    None(),
    None(),       // spine, chest
    Direct(1),    // neck = Neck
    Mid(17, 18),  // head = midpoint of the ears
    Mid(15, 16),  // head_top = midpoint of the eyes
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(14),
}};

// OpenPose COCO-18: 0 Nose, 1 Neck, 2 RShoulder, 3 RElbow, 4 RWrist,
// 5 LShoulder, 6 LElbow, 7 LWrist, 8 RHip, 9 RKnee, 10 RAnkle, 11 LHip,
// 12 LKnee, 13 LAnkle, 14 REye, 15 LEye, 16 REar, 17 LEar.
constexpr LayoutTable kCoco18Table = {{
    Mid(8, 11),  // waist = midpoint of the hips
    None(),
    None(),
    Direct(1),    // neck
    Mid(16, 17),  // head = ears
    Mid(14, 15),  // head_top = eyes
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(8),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
}};

// COCO-17: 0 nose, 1 left_eye, 2 right_eye, 3 left_ear, 4 right_ear,
// 5 left_shoulder, 6 right_shoulder, 7 left_elbow, 8 right_elbow,
// 9 left_wrist, 10 right_wrist, 11 left_hip, 12 right_hip, 13 left_knee,
// 14 right_knee, 15 left_ankle, 16 right_ankle.
constexpr LayoutTable kCoco17Table = {{
    Mid(11, 12),                         // waist = midpoint of the hips
    None(), None(), Mid(5, 6),           // neck = midpoint of the shoulders
    Mid(3, 4),                           // head = ears
    Mid(1, 2),                           // head_top = eyes
    Direct(6), Direct(8), Direct(10),    // right arm
    Direct(5), Direct(7), Direct(9),     // left arm
    Direct(12), Direct(14), Direct(16),  // right leg
    Direct(11), Direct(13), Direct(15),  // left leg
}};

// HALPE_26 (AlphaPose's Halpe body; RTMLib, Sports2D, Pose2Sim): 0 nose,
// 1 left_eye, 2 right_eye, 3 left_ear, 4 right_ear, 5-16 the COCO-17 body
// (shoulders, elbows, wrists, hips, knees, ankles; left, right), 17 head,
// 18 neck, 19 hip, 20-25 big toes, small toes, heels (left, right). The
// torso and head as COCO-17's (so that its learnt mapping fits: docs/formats.md);
// Halpe's own neck and hip only when a shoulder or a hip is missing.
constexpr LayoutTable kHalpe26Table = {{
    MidOr(11, 12, 19),  // waist = midpoint of the hips, else hip
    None(),
    None(),
    MidOr(5, 6, 18),  // neck = midpoint of the shoulders, else neck
    Mid(3, 4),        // head = ears
    Mid(1, 2),        // head_top = eyes
    Direct(6),
    Direct(8),
    Direct(10),
    Direct(5),
    Direct(7),
    Direct(9),
    Direct(12),
    Direct(14),
    Direct(16),
    Direct(11),
    Direct(13),
    Direct(15),
}};

// Human3.6M-17 (MMPose's h36m): 0 root (pelvis), 1 right_hip, 2 right_knee,
// 3 right_foot, 4 left_hip, 5 left_knee, 6 left_foot, 7 spine, 8 thorax,
// 9 neck_base (neck/nose), 10 head (its top), 11 left_shoulder,
// 12 left_elbow, 13 left_wrist, 14 right_shoulder, 15 right_elbow,
// 16 right_wrist. Motion-capture joints, as the h36m BVH rig (io/bvh.cc)
// takes them: thorax = the neck base, neck_base = the skull base, head = the
// top; chest on the spine-thorax bone at the rig's 0.3444.
constexpr LayoutTable kH36m17Table = {{
    Direct(0),             // waist = root
    Direct(7),             // spine
    {{7, 8, 0.3444}, {}},  // chest
    Direct(8),             // neck = thorax
    Direct(9),             // head = neck_base
    Direct(10),            // head_top = head
    Direct(14),
    Direct(15),
    Direct(16),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(1),
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
}};

// MediaPipe Pose (BlazePose, 33): 0 nose, 1-3 left eye (inner, centre,
// outer), 4-6 right eye, 7 left_ear, 8 right_ear, 9-10 mouth, 11
// left_shoulder, 12 right_shoulder, 13-14 elbows, 15-16 wrists, 17-22 hands,
// 23 left_hip, 24 right_hip, 25-26 knees, 27-28 ankles, 29-32 heels and feet.
// The torso and head as COCO-17's.
constexpr LayoutTable kMediapipe33Table = {{
    Mid(23, 24),  // waist = midpoint of the hips
    None(),
    None(),
    Mid(11, 12),  // neck = midpoint of the shoulders
    Mid(7, 8),    // head = ears
    Mid(2, 5),    // head_top = eye centres
    Direct(12),
    Direct(14),
    Direct(16),
    Direct(11),
    Direct(13),
    Direct(15),
    Direct(24),
    Direct(26),
    Direct(28),
    Direct(23),
    Direct(25),
    Direct(27),
}};

constexpr LayoutTable kPlcr18Table = {{
    Direct(0),
    Direct(1),
    Direct(2),
    Direct(3),
    Direct(4),
    Direct(5),
    Direct(6),
    Direct(7),
    Direct(8),
    Direct(9),
    Direct(10),
    Direct(11),
    Direct(12),
    Direct(13),
    Direct(14),
    Direct(15),
    Direct(16),
    Direct(17),
}};

const LayoutTable& TableOf(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::kBody25: return kBody25Table;
    case KeypointLayout::kCoco18: return kCoco18Table;
    case KeypointLayout::kCoco17: return kCoco17Table;
    case KeypointLayout::kPlcr18: return kPlcr18Table;
    case KeypointLayout::kHalpe26: return kHalpe26Table;
    case KeypointLayout::kWholeBody133: return kCoco17Table;  // the body: COCO-17's first 17
    case KeypointLayout::kH36m17: return kH36m17Table;
    case KeypointLayout::kMediapipe33: return kMediapipe33Table;
  }
  PLCR_CHECK_MSG(false, "unknown keypoint layout");
  return kPlcr18Table;
}

// Keypoint k of a detector array, or nullopt when it is missing.
struct Point {
  Eigen::Vector2d xy;
  double confidence;
};
std::optional<Point> KeypointAt(const double* xyc, int k, double min_confidence) {
  const double x = xyc[3 * k], y = xyc[3 * k + 1], c = xyc[3 * k + 2];
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(c)) return std::nullopt;
  if (x == 0 && y == 0 && c == 0) return std::nullopt;  // OpenPose: not found
  if (c < min_confidence || c <= 0) return std::nullopt;
  return Point{{x, y}, c};
}

std::optional<Point> Evaluate(const Source& s, const double* xyc, double min_confidence) {
  if (s.a < 0) return std::nullopt;
  const std::optional<Point> a = KeypointAt(xyc, s.a, min_confidence);
  if (s.b < 0 || !a) return a;
  const std::optional<Point> b = KeypointAt(xyc, s.b, min_confidence);
  if (!b) return std::nullopt;
  return Point{(1 - s.b_weight) * a->xy + s.b_weight * b->xy, std::min(a->confidence, b->confidence)};
}

}  // namespace

namespace keypoints_internal {
namespace {

// "[json.exception.parse_error.101] parse error at ..." -> "parse error at ...".
std::string StripJsonPrefix(const char* what) {
  std::string s = what;
  if (!s.empty() && s[0] == '[') {
    const size_t close = s.find("] ");
    if (close != std::string::npos) s.erase(0, close + 2);
  }
  return s;
}

// A DOM builder on nlohmann's public SAX interface (json_sax) that keeps a
// parse error (including a number that overflows a double, which json::parse
// reports without a position) with its byte offset instead of throwing.
class PositionedDomParser : public nlohmann::json_sax<Json> {
 public:
  explicit PositionedDomParser(Json& root) : root_(root) {}
  bool null() override { return Add(nullptr); }
  bool boolean(bool value) override { return Add(value); }
  bool number_integer(number_integer_t value) override { return Add(value); }
  bool number_unsigned(number_unsigned_t value) override { return Add(value); }
  bool number_float(number_float_t value, const string_t& /*text*/) override { return Add(value); }
  bool string(string_t& value) override { return Add(std::move(value)); }
  bool binary(binary_t& value) override { return Add(Json::binary(std::move(value))); }
  bool start_object(std::size_t /*elements*/) override { return Open(Json::object()); }
  bool key(string_t& name) override {
    key_ = std::move(name);
    return true;
  }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t /*elements*/) override { return Open(Json::array()); }
  bool end_array() override { return Close(); }
  bool parse_error(std::size_t byte, const std::string& /*last_token*/, const Json::exception& ex) override {
    failed = true;
    error_byte = byte;
    error_message = StripJsonPrefix(ex.what());
    return false;
  }
  bool failed = false;
  std::size_t error_byte = 0;
  std::string error_message;

 private:
  // The value goes to the root, the open array, or the open object under the last key
  // (a repeated key keeps the last value, as json::parse does).
  Json* Place(Json value) {
    if (open_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Json& parent = *open_.back();
    if (parent.is_array()) {
      parent.push_back(std::move(value));
      return &parent.back();
    }
    Json& slot = parent[key_];
    slot = std::move(value);
    return &slot;
  }
  bool Add(Json value) {
    Place(std::move(value));
    return true;
  }
  bool Open(Json container) {
    open_.push_back(Place(std::move(container)));
    return true;
  }
  bool Close() {
    open_.pop_back();
    return true;
  }
  Json& root_;
  std::vector<Json*> open_;  // the arrays and objects not closed yet, outermost first
  std::string key_;
};

}  // namespace

Json ParseJson(const std::string& text, const std::string& path) {
  Json root;
  PositionedDomParser sax(root);
  const bool ok = Json::sax_parse(text, &sax);
  if (!ok || sax.failed) {
    throw InputError(
        fmt::format("{}: byte {}", path, sax.error_byte),
        "invalid JSON (" + (sax.error_message.empty() ? std::string("parse error") : sax.error_message) + ")");
  }
  return root;
}

namespace {

// Appends v's compact JSON text (as v.dump()) to *out, but stops once *out is
// longer than limit: the text of a huge value is never built, and the
// recursion is at most limit levels deep (v.dump() recurses once per nesting
// level: 10,000 nested arrays overflowed the stack of the fuzz build).
void AppendJsonPrefix(const Json& v, size_t limit, std::string* out) {
  if (out->size() > limit) return;
  if (v.is_array() || v.is_object()) {
    *out += v.is_array() ? '[' : '{';
    bool first = true;
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (out->size() > limit) return;
      if (!first) *out += ',';
      first = false;
      if (v.is_object()) *out += Json(it.key()).dump() + ":";
      AppendJsonPrefix(it.value(), limit, out);
    }
    *out += v.is_array() ? ']' : '}';
    return;
  }
  *out += v.dump();
}

}  // namespace

std::string Describe(const Json& v) {
  std::string text;
  AppendJsonPrefix(v, 40, &text);
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return fmt::format("{} {}", v.type_name(), text);
}

double CheckedConfidence(double c, const std::string& path, const std::string& where, const std::string& shown,
                         ConfidenceClamps* clamps) {
  if (c < 0) throw InputError(path, fmt::format("{}: confidence {} is negative", where, c));
  if (c > 1) {
    if (clamps->count++ == 0) clamps->first = fmt::format("{}: {}: {}", path, where, shown);
    return 1;
  }
  return c;
}

Detection MakeDetection(KeypointLayout layout, const double* xyc, int count, double min_confidence) {
  Detection d;
  d.observation = MapKeypoints(layout, xyc, count, min_confidence);
  d.box = ObservedBox(d.observation);
  return d;
}

namespace {
void Finish(KeypointSequence* sequence) {
  sequence->extent.setEmpty();
  for (const KeypointFrame& frame : sequence->frames)
    for (const Detection& d : frame.people)
      if (!d.box.isEmpty()) sequence->extent.extend(d.box);
}

}  // namespace

void CheckOptions(const KeypointReadOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw OptionError("keypoint options", why);
}

}  // namespace keypoints_internal

namespace {

// Parses one OpenPose frame file (text, named path) into frame->people;
// *layout is set by the first person seen in the folder and must be the same
// for every person.
void ParseOpenPoseRoot(const Json& root, const std::string& path, double min_confidence,
                       std::optional<KeypointLayout>* layout, std::string* layout_file, KeypointFrame* frame,
                       ConfidenceClamps* clamps) {
  if (!root.is_object())
    throw InputError(path, fmt::format("expected an OpenPose JSON object with \"people\", got {}", Describe(root)));
  const auto people = root.find("people");
  if (people == root.end()) throw InputError(path, "no \"people\" array (not an OpenPose keypoints file?)");
  if (!people->is_array()) throw InputError(path, fmt::format("people: expected an array, got {}", Describe(*people)));
  std::array<double, 3 * kMaxOpenPoseLayoutSize> xyc{};
  frame->people.reserve(people->size());
  for (size_t p = 0; p < people->size(); ++p) {
    const Json& person = (*people)[p];
    if (!person.is_object())
      throw InputError(path, fmt::format("people[{}]: expected an object, got {}", p, Describe(person)));
    const auto pose = person.find("pose_keypoints_2d");
    if (pose == person.end()) throw InputError(path, fmt::format("people[{}]: no pose_keypoints_2d", p));
    if (!pose->is_array())
      throw InputError(path,
                       fmt::format("people[{}].pose_keypoints_2d: expected an array, got {}", p, Describe(*pose)));
    KeypointLayout this_layout;
    if (pose->size() == 75) {
      this_layout = KeypointLayout::kBody25;
    } else if (pose->size() == 54) {
      this_layout = KeypointLayout::kCoco18;
    } else if (pose->size() == 78) {
      this_layout = KeypointLayout::kHalpe26;
    } else {
      throw InputError(path, fmt::format("people[{}].pose_keypoints_2d has {} numbers, expected 75 (BODY_25), 54 "
                                         "(COCO-18) or 78 (HALPE_26)",
                                         p, pose->size()));
    }
    if (!*layout) {
      *layout = this_layout;
      *layout_file = path;
    } else if (**layout != this_layout) {
      throw InputError(path, fmt::format("people[{}].pose_keypoints_2d is {} ({} numbers) but {} is {}: one layout per "
                                         "folder",
                                         p, KeypointLayoutName(this_layout), pose->size(), *layout_file,
                                         KeypointLayoutName(**layout)));
    }
    const int count = KeypointLayoutSize(this_layout);
    ReadTriples(
        *pose, count, path, [&] { return fmt::format("people[{}].pose_keypoints_2d", p); }, xyc.data(), clamps);
    frame->people.push_back(MakeDetection(this_layout, xyc.data(), count, min_confidence));
  }
}

// The frame of a COCO result's image_id: the last run of digits of a name, or
// an integer; 0 to kMaxFrameNumber.
int FrameOfImageId(const Json& id, const std::string& path, size_t index) {
  int64_t v = -1;
  if (id.is_string()) {
    const std::string& s = id.get_ref<const std::string&>();
    const std::optional<int64_t> number = LastNumberOf(s);
    if (!number)
      throw InputError(path, fmt::format("[{}].image_id: \"{}\" has no frame number (expected a name like "
                                         "\"35.jpg\" or \"frame_000035.png\", or a number)",
                                         index, s));
    if (*number > kMaxFrameNumber)
      throw InputError(path, fmt::format("[{}].image_id: the frame number of \"{}\" is out of range (0 to {})", index,
                                         s, kMaxFrameNumber));
    v = *number;
    return static_cast<int>(v);
  }
  if (id.is_number_integer()) {
    v = id.get<int64_t>();
  } else if (id.is_number_float()) {
    const double d = id.get<double>();
    if (!std::isfinite(d) || d != std::floor(d))
      throw InputError(path, fmt::format("[{}].image_id: {} is not a frame number", index, id.dump()));
    if (d < 0 || d > kMaxFrameNumber)
      throw InputError(path, fmt::format("[{}].image_id: frame number {} is out of range (0 to {})", index, id.dump(),
                                         kMaxFrameNumber));
    v = static_cast<int64_t>(d);
  } else {
    throw InputError(path,
                     fmt::format("[{}].image_id: expected a frame file name or number, got {}", index, Describe(id)));
  }
  if (v < 0 || v > kMaxFrameNumber)
    throw InputError(path, fmt::format("[{}].image_id: frame number {} is out of range (0 to {})", index, id.dump(),
                                       kMaxFrameNumber));
  return static_cast<int>(v);
}

// The track id of a COCO result's idx: an integer, or a list of floats (the
// first, rounded). nullopt when absent, null or an empty list.
std::optional<int> TrackOfIdx(const Json& result, const std::string& path, size_t index) {
  const auto it = result.find("idx");
  if (it == result.end() || it->is_null()) return std::nullopt;
  const Json* value = &*it;
  if (it->is_array()) {
    if (it->empty()) return std::nullopt;
    value = &(*it)[0];
  }
  const double d =
      CheckedNumber(*value, path, [&] { return fmt::format("[{}].idx{}", index, it->is_array() ? "[0]" : ""); });
  const double rounded = std::round(d);
  if (rounded < 0) throw InputError(path, fmt::format("[{}].idx: track id {} is negative", index, value->dump()));
  return static_cast<int>(rounded);
}

KeypointSequence ParseCocoResultsText(const std::string& text, const std::string& path,
                                      const KeypointReadOptions& options) {
  const Json root = ParseJson(text, path);
  if (!root.is_array())
    throw InputError(path, fmt::format("expected a JSON array of COCO results [{{\"image_id\", \"keypoints\", ...}}], "
                                       "got {}",
                                       Describe(root)));
  constexpr int kCount = 17;
  std::map<int, std::vector<Detection>> frames;
  std::map<std::pair<int, int>, size_t> result_of_track;  // (frame, track) -> its result's index
  std::string duplicate;                                  // the first track id seen twice in a frame
  ConfidenceClamps clamps;
  bool tracked = !root.empty();
  std::array<double, 3 * kCount> xyc{};
  for (size_t i = 0; i < root.size(); ++i) {
    const Json& result = root[i];
    if (!result.is_object())
      throw InputError(path, fmt::format("[{}]: expected an object, got {}", i, Describe(result)));
    const auto id = result.find("image_id");
    if (id == result.end()) throw InputError(path, fmt::format("[{}]: no image_id", i));
    const int frame = FrameOfImageId(*id, path, i);
    const auto keypoints = result.find("keypoints");
    if (keypoints == result.end()) throw InputError(path, fmt::format("[{}]: no keypoints", i));
    if (!keypoints->is_array())
      throw InputError(path, fmt::format("[{}].keypoints: expected an array, got {}", i, Describe(*keypoints)));
    if (keypoints->size() != 3 * kCount)
      throw InputError(path, fmt::format("[{}].keypoints has {} numbers, expected 51 (17 COCO keypoints as x, y, "
                                         "score)",
                                         i, keypoints->size()));
    ReadTriples(
        *keypoints, kCount, path, [&] { return fmt::format("[{}].keypoints", i); }, xyc.data(), &clamps);
    Detection d = MakeDetection(KeypointLayout::kCoco17, xyc.data(), kCount, options.min_confidence);
    const std::optional<int> track = TrackOfIdx(result, path, i);
    if (track) {
      // A track is one person: once per frame (the pipeline keeps one state
      // per track). Checked below, as the ids only count when all results have one.
      const auto [at, inserted] = result_of_track.try_emplace({frame, *track}, i);
      if (!inserted && duplicate.empty())
        duplicate =
            fmt::format("[{}].idx: track id {} is already in frame {} (result [{}])", i, *track, frame, at->second);
      d.track = *track;
    } else {
      tracked = false;
    }
    frames[frame].push_back(std::move(d));
  }
  if (tracked && !duplicate.empty()) throw InputError(path, duplicate);
  KeypointSequence sequence;
  sequence.source = path;
  sequence.format = KeypointFormat::kCoco;
  sequence.layout = KeypointLayout::kCoco17;
  sequence.tracked = tracked;
  sequence.frames.reserve(frames.size());
  for (auto& [frame, people] : frames) sequence.frames.push_back({frame, std::move(people)});
  Finish(&sequence);
  sequence.clamps = clamps;
  return sequence;
}

}  // namespace

namespace keypoints_internal {

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::optional<int64_t> LastNumberOf(std::string_view s) {
  size_t end = s.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(s[end - 1]))) --end;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(s[begin - 1]))) --begin;
  if (begin == end) return std::nullopt;
  while (begin + 1 < end && s[begin] == '0') ++begin;  // leading zeros
  int64_t v = 0;
  if (end - begin > 10 || std::from_chars(s.data() + begin, s.data() + end, v).ec != std::errc() || v > kMaxFrameNumber)
    return int64_t{kMaxFrameNumber} + 1;
  return v;
}

std::map<int, std::string> NumberedFiles(const std::string& dir, std::string_view ext, int frame_offset,
                                         std::string_view offset_note) {
  namespace fs = std::filesystem;
  std::map<int, std::string> files;  // frame -> path
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
    const fs::path& p = it->path();
    if (LowerExtension(p.string()) != ext) continue;
    const std::optional<int64_t> number = LastNumberOf(p.stem().string());
    if (!number) continue;
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    const int64_t frame = *number + frame_offset;
    if (frame < 0 || frame > kMaxFrameNumber)
      throw InputError(
          p.string(),
          fmt::format("the number {} of the file name makes frame {}, out of range (0 to {}){}", *number, frame,
                      kMaxFrameNumber, offset_note.empty() ? "" : fmt::format(" ({})", offset_note)));
    const auto [slot, inserted] = files.emplace(static_cast<int>(frame), p.string());
    if (!inserted) throw InputError(p.string(), fmt::format("frame {} appears twice, also in {}", frame, slot->second));
  }
  if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
  return files;
}

void CheckLayoutOption(const std::string& path, KeypointLayout layout, const KeypointReadOptions& options) {
  if (options.layout && *options.layout != layout)
    throw InputError(
        path, fmt::format("the keypoints are {} ({} keypoints), not the {} asked for", KeypointLayoutName(layout),
                          KeypointLayoutSize(layout), KeypointLayoutName(*options.layout)));
}

KeypointSequence MakeSequence(const std::string& path, KeypointFormat format, KeypointLayout layout, bool tracked,
                              std::map<int, std::vector<Detection>> frames, const ConfidenceClamps& clamps,
                              const KeypointReadOptions& options) {
  CheckLayoutOption(path, layout, options);
  KeypointSequence sequence;
  sequence.source = path;
  sequence.format = format;
  sequence.layout = layout;
  sequence.tracked = tracked;
  sequence.frames.reserve(frames.size());
  for (auto& [frame, people] : frames) sequence.frames.push_back({frame, std::move(people)});
  Finish(&sequence);
  sequence.clamps = clamps;
  return sequence;
}

void RequireImageSize(const std::string& path, KeypointFormat format, const KeypointReadOptions& options) {
  if (options.image_width > 0 && options.image_height > 0) return;
  throw InputError(path, fmt::format("{} keypoints are fractions of the image: the image size is needed to turn them "
                                     "into pixels (give the video, or the image size: {} WxH)",
                                     KeypointFormatName(format), OptionName("read.image_size")));
}

}  // namespace keypoints_internal

std::optional<int64_t> OpenPoseFrameNumber(std::string_view name) {
  static constexpr std::string_view kSuffix = "_keypoints.json";
  if (name.size() < kSuffix.size() + 13 || name.substr(name.size() - kSuffix.size()) != kSuffix) return std::nullopt;
  const std::string_view digits = name.substr(name.size() - kSuffix.size() - 12, 12);
  if (name[name.size() - kSuffix.size() - 13] != '_') return std::nullopt;
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  int64_t v = 0;
  std::from_chars(digits.data(), digits.data() + digits.size(), v);
  return v;
}

bool KeypointReadOptions::Check(std::string* error) const {
  if (!(min_confidence >= 0 && min_confidence <= 1)) {
    if (error) *error = fmt::format("min_confidence must be in [0, 1], got {}", min_confidence);
    return false;
  }
  const bool none = image_width == 0 && image_height == 0;
  const bool valid = image_width >= 1 && image_width <= kMaxKeypointImageSide && image_height >= 1 &&
                     image_height <= kMaxKeypointImageSide;
  if (!none && !valid) {
    if (error)
      *error = fmt::format("image_width x image_height must be 0 x 0 (not known) or within 1 to {} each, got {}x{}",
                           kMaxKeypointImageSide, image_width, image_height);
    return false;
  }
  return true;
}

int KeypointSequence::NumDetections() const {
  int n = 0;
  for (const KeypointFrame& f : frames) n += static_cast<int>(f.people.size());
  return n;
}

std::string_view KeypointFormatName(KeypointFormat format) {
  switch (format) {
    case KeypointFormat::kAuto: return "auto";
    case KeypointFormat::kOpenPose: return "openpose";
    case KeypointFormat::kCoco: return "coco";
    case KeypointFormat::kCsv: return "csv";
    case KeypointFormat::kMmpose: return "mmpose";
    case KeypointFormat::kMediapipe: return "mediapipe";
    case KeypointFormat::kYolo: return "yolo";
  }
  return "unknown";
}

std::string_view KeypointLayoutName(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::kBody25: return "body25";
    case KeypointLayout::kCoco18: return "coco18";
    case KeypointLayout::kCoco17: return "coco17";
    case KeypointLayout::kPlcr18: return "plcr18";
    case KeypointLayout::kHalpe26: return "halpe26";
    case KeypointLayout::kWholeBody133: return "wholebody133";
    case KeypointLayout::kH36m17: return "h36m17";
    case KeypointLayout::kMediapipe33: return "mediapipe33";
  }
  return "unknown";
}

namespace {
constexpr KeypointFormat kFormats[] = {KeypointFormat::kAuto, KeypointFormat::kOpenPose, KeypointFormat::kCoco,
                                       KeypointFormat::kCsv,  KeypointFormat::kMmpose,   KeypointFormat::kMediapipe,
                                       KeypointFormat::kYolo};
constexpr KeypointLayout kLayouts[] = {
    KeypointLayout::kBody25,  KeypointLayout::kCoco18,       KeypointLayout::kCoco17, KeypointLayout::kPlcr18,
    KeypointLayout::kHalpe26, KeypointLayout::kWholeBody133, KeypointLayout::kH36m17, KeypointLayout::kMediapipe33};
}  // namespace

std::optional<KeypointFormat> KeypointFormatFromName(std::string_view name) {
  for (KeypointFormat f : kFormats)
    if (KeypointFormatName(f) == name) return f;
  return std::nullopt;
}

std::optional<KeypointLayout> KeypointLayoutFromName(std::string_view name) {
  for (KeypointLayout l : kLayouts)
    if (KeypointLayoutName(l) == name) return l;
  return std::nullopt;
}

std::string KeypointFormatNames() {
  std::string s;
  for (KeypointFormat f : kFormats) s += (s.empty() ? "" : ", ") + std::string(KeypointFormatName(f));
  return s;
}

std::string KeypointLayoutNames() {
  std::string s;
  for (KeypointLayout l : kLayouts) s += (s.empty() ? "" : ", ") + std::string(KeypointLayoutName(l));
  return s;
}

bool KeypointFormatIsNormalized(KeypointFormat format) {
  return format == KeypointFormat::kMediapipe || format == KeypointFormat::kYolo;
}

int KeypointLayoutSize(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::kBody25: return 25;
    case KeypointLayout::kCoco18: return 18;
    case KeypointLayout::kCoco17: return 17;
    case KeypointLayout::kPlcr18: return kNumJoints;
    case KeypointLayout::kHalpe26: return 26;
    case KeypointLayout::kWholeBody133: return 133;
    case KeypointLayout::kH36m17: return 17;
    case KeypointLayout::kMediapipe33: return 33;
  }
  return 0;
}

Observation MapKeypoints(KeypointLayout layout, const double* xyc, int count, double min_confidence) {
  PLCR_CHECK_MSG(count == KeypointLayoutSize(layout),
                 fmt::format("{} keypoints for layout {}", count, KeypointLayoutName(layout)));
  const LayoutTable& table = TableOf(layout);
  Observation obs;
  obs.keypoints_in_image.setZero();
  obs.weights.setZero();
  for (int j = 0; j < kNumJoints; ++j) {
    std::optional<Point> p = Evaluate(table[j].primary, xyc, min_confidence);
    if (!p) p = Evaluate(table[j].fallback, xyc, min_confidence);
    if (!p) continue;
    obs.keypoints_in_image.col(j) = p->xy;
    obs.weights[j] = p->confidence;
  }
  return obs;
}

Eigen::AlignedBox2d ObservedBox(const Observation& observation) {
  Eigen::AlignedBox2d box;  // empty
  for (int j = 0; j < kNumJoints; ++j)
    if (observation.weights[j] > 0) box.extend(Eigen::Vector2d(observation.keypoints_in_image.col(j)));
  return box;
}

KeypointSequence ReadOpenPoseFolder(const std::string& dir, const KeypointReadOptions& options) {
  namespace fs = std::filesystem;
  CheckOptions(options);
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, "no such folder");
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, "is a file, expected a folder of OpenPose *_<12 digits>_keypoints.json files");
  std::map<int, std::string> files;  // frame -> path
  fs::directory_iterator it(dir, ec), end;
  if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
    const std::string name = it->path().filename().string();
    const std::optional<int64_t> number = OpenPoseFrameNumber(name);
    if (!number) continue;
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    const std::string path = it->path().string();
    if (*number > kMaxFrameNumber)
      throw InputError(path, fmt::format("the frame number {} of the file name is out of range (0 to {})", *number,
                                         kMaxFrameNumber));
    const auto [slot, inserted] = files.emplace(static_cast<int>(*number), path);
    if (!inserted) throw InputError(path, fmt::format("frame {} appears twice, also in {}", *number, slot->second));
  }
  if (ec) throw InputError(dir, "cannot list the folder: " + ec.message());
  // RTMLib, Sports2D and Pose2Sim name their OpenPose files <video>_<6 digits>.json.
  // A *_keypoints.json name without its 12 digits is not OpenPose's: not read.
  if (files.empty()) {
    files = NumberedFiles(dir, ".json", 0);
    std::erase_if(files, [](const auto& file) {
      static constexpr std::string_view kSuffix = "_keypoints.json";
      const std::string name = std::filesystem::path(file.second).filename().string();
      return name.size() >= kSuffix.size() && name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0;
    });
  }
  if (files.empty())
    throw InputError(dir, fmt::format("no *_<12 digits>_keypoints.json files in {} (nor numbered *.json files)", dir));

  KeypointSequence sequence;
  sequence.source = dir;
  sequence.format = KeypointFormat::kOpenPose;
  sequence.tracked = false;
  sequence.frames.reserve(files.size());
  OpenPoseFolderLayout folder_layout;
  for (const auto& [frame, path] : files)
    sequence.frames.push_back(ParseOpenPoseFrame(ReadFileToString(path, kMaxKeypointFileBytes), path, frame, options,
                                                 &folder_layout, &sequence.clamps));
  sequence.layout = folder_layout.layout.value_or(KeypointLayout::kBody25);  // nobody in any frame: OpenPose's default
  Finish(&sequence);
  if (folder_layout.layout) CheckLayoutOption(dir, sequence.layout, options);
  return sequence;
}

KeypointFrame ParseOpenPoseFrame(const std::string& text, const std::string& path, int frame,
                                 const KeypointReadOptions& options, OpenPoseFolderLayout* folder,
                                 ConfidenceClamps* clamps) {
  CheckOptions(options);
  OpenPoseFolderLayout own;
  if (folder == nullptr) folder = &own;
  ConfidenceClamps uncounted;
  KeypointFrame f;
  f.frame = frame;
  ParseOpenPoseRoot(ParseJson(text, path), path, options.min_confidence, &folder->layout, &folder->file, &f,
                    clamps ? clamps : &uncounted);
  return f;
}

KeypointFrame ParseKeypointLine(const std::string& line, const std::string& where, int default_frame,
                                const KeypointReadOptions& options, OpenPoseFolderLayout* layout) {
  CheckOptions(options);
  PLCR_CHECK(layout != nullptr);
  const Json root = ParseJson(line, where);
  if (!root.is_object())
    throw InputError(where, fmt::format("expected an OpenPose JSON object with \"people\", got {}", Describe(root)));
  KeypointFrame f;
  f.frame = default_frame;
  const auto frame = root.find("frame");
  if (frame != root.end()) {
    if (!frame->is_number_integer())
      throw InputError(where, fmt::format("frame: expected an integer, got {}", Describe(*frame)));
    const int64_t number = frame->is_number_unsigned() && frame->get<uint64_t>() > uint64_t{kMaxFrameNumber}
                               ? int64_t{kMaxFrameNumber} + 1
                               : frame->get<int64_t>();
    if (number < 0 || number > kMaxFrameNumber)
      throw InputError(where, fmt::format("frame: {} is out of range (0 to {})", frame->dump(), kMaxFrameNumber));
    f.frame = static_cast<int>(number);
  }
  ConfidenceClamps uncounted;  // a stream's: clamped, not counted
  ParseOpenPoseRoot(root, where, options.min_confidence, &layout->layout, &layout->file, &f, &uncounted);
  return f;
}

KeypointSequence ParseCocoResults(const std::string& text, const std::string& path,
                                  const KeypointReadOptions& options) {
  CheckOptions(options);
  return ParseCocoResultsText(text, path, options);
}

KeypointSequence ReadCocoResults(const std::string& path, const KeypointReadOptions& options) {
  CheckOptions(options);
  return ParseCocoResultsText(ReadFileToString(path, kMaxKeypointFileBytes), path, options);
}

KeypointSequence ReadKeypointCsvSequence(const std::string& path, const KeypointReadOptions& options) {
  CheckOptions(options);
  ConfidenceClamps clamps;
  const std::vector<TrackFrame> rows = ReadKeypointsCsv(path, &clamps);  // sorted by (track, frame)
  std::map<int, std::vector<Detection>> frames;
  for (const TrackFrame& tf : rows) {
    Detection d;
    d.observation = tf.observation;
    for (int j = 0; j < kNumJoints; ++j) {
      if (!(d.observation.weights[j] > 0) || d.observation.weights[j] < options.min_confidence) {
        d.observation.weights[j] = 0;
        d.observation.keypoints_in_image.col(j).setZero();
      }
    }
    d.track = tf.track;
    d.box = ObservedBox(d.observation);
    frames[tf.frame].push_back(std::move(d));
  }
  KeypointSequence sequence;
  sequence.source = path;
  sequence.format = KeypointFormat::kCsv;
  sequence.layout = KeypointLayout::kPlcr18;
  sequence.tracked = true;
  sequence.frames.reserve(frames.size());
  for (auto& [frame, people] : frames) sequence.frames.push_back({frame, std::move(people)});
  Finish(&sequence);
  sequence.clamps = clamps;
  return sequence;
}

namespace {

// The format a JSON text's structure shows, from the keys of the top object
// or of an array's first element: a SAX pass that stops at the first key
// that decides (a COCO results array's first result is read, not the array).
class FormatSniffer : public nlohmann::json_sax<Json> {
 public:
  std::optional<KeypointFormat> format;
  bool failed = false;  // not JSON (or cut short before anything decided)

  bool null() override { return Value(); }
  bool boolean(bool) override { return Value(); }
  bool number_integer(number_integer_t) override { return Value(); }
  bool number_unsigned(number_unsigned_t) override { return Value(); }
  bool number_float(number_float_t, const string_t&) override { return Value(); }
  bool string(string_t&) override { return Value(); }
  bool binary(binary_t&) override { return Value(); }
  bool start_object(std::size_t) override {
    ++depth_;
    return true;
  }
  bool end_object() override {
    --depth_;
    if (top_array_ && depth_ == 1) return Decide(KeypointFormat::kCoco);  // a first result without a deciding key
    if (depth_ == 0) return false;  // an object without a deciding key: nothing known
    return true;
  }
  bool start_array(std::size_t) override {
    if (depth_ == 0)
      top_array_ = true;
    else if (top_array_ && depth_ == 1)
      return Decide(KeypointFormat::kCoco);  // not objects: COCO's reader says so
    ++depth_;
    return true;
  }
  bool end_array() override {
    --depth_;
    if (depth_ == 0) return Decide(KeypointFormat::kCoco);  // an empty array: no results
    return true;
  }
  bool key(string_t& name) override {
    if (depth_ != (top_array_ ? 2 : 1)) return true;
    if (name == "image_id") return Decide(KeypointFormat::kCoco);
    if (name == "people") return Decide(KeypointFormat::kOpenPose);
    if (name == "instances" || name == "frame_id" || name == "keypoint_scores" || name == "instance_info" ||
        name == "meta_info" || name == "predictions")
      return Decide(KeypointFormat::kMmpose);
    if (name == "landmark" || name == "pose_landmarks") return Decide(KeypointFormat::kMediapipe);
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const Json::exception&) override {
    failed = true;
    return false;
  }

 private:
  bool Value() { return top_array_ && depth_ == 1 ? Decide(KeypointFormat::kCoco) : true; }
  bool Decide(KeypointFormat f) {
    format = f;
    return false;
  }
  int depth_ = 0;
  bool top_array_ = false;
};

std::optional<KeypointFormat> SniffJson(const std::string& text) {
  FormatSniffer sniffer;
  Json::sax_parse(text, &sniffer);
  return sniffer.failed ? std::nullopt : sniffer.format;
}

// The header line of a CSV (at most 64 KiB of it).
std::string FirstLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line(size_t{64} << 10, '\0');
  in.read(line.data(), static_cast<std::streamsize>(line.size()));
  line.resize(static_cast<size_t>(in.gcount()));
  return line.substr(0, line.find('\n'));
}

KeypointFormat DetectFolderFormat(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (OpenPoseFrameNumber(it->path().filename().string())) return KeypointFormat::kOpenPose;
  const std::map<int, std::string> json = NumberedFiles(dir, ".json", 0);
  const std::map<int, std::string> txt = NumberedFiles(dir, ".txt", 0);
  if (!json.empty() && !txt.empty())
    throw InputError(dir, fmt::format("numbered .json files ({}) and .txt files ({}) in one folder: cannot tell the "
                                      "keypoint format (give it)",
                                      json.begin()->second, txt.begin()->second));
  if (!txt.empty()) return KeypointFormat::kYolo;
  if (json.empty()) return KeypointFormat::kOpenPose;  // its reader says what is missing
  const std::string& first = json.begin()->second;
  const std::string text = ReadFileToString(first, kMaxKeypointFileBytes);
  const std::optional<KeypointFormat> f = SniffJson(text);
  if (!f) ParseJson(text, first);  // a parse error, with its byte
  if (f == KeypointFormat::kOpenPose || f == KeypointFormat::kMmpose || f == KeypointFormat::kMediapipe) return *f;
  throw InputError(first,
                   "cannot tell the keypoint format: expected an OpenPose frame (\"people\"), MMPose "
                   "predictions (instances with keypoints and keypoint_scores) or MediaPipe landmarks "
                   "(\"landmark\", \"pose_landmarks\") (or give the format)");
}

// DetectKeypointFormat; *text gets a .json file's text (read once for the sniff and the reader).
KeypointFormat DetectFormat(const std::string& path, std::string* text) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) return DetectFolderFormat(path);
  if (!fs::exists(path, ec)) throw InputError(path, "no such file or folder");
  const std::string ext = LowerExtension(path);
  if (ext == ".csv") {
    const std::string header = FirstLine(path);
    return header.find("landmark") != std::string::npos && header.find("visibility") != std::string::npos
               ? KeypointFormat::kMediapipe
               : KeypointFormat::kCsv;
  }
  if (ext == ".txt") return KeypointFormat::kYolo;
  if (ext != ".json")
    throw InputError(path,
                     "cannot tell the keypoint format from the name: expected a folder (OpenPose, MMPose, "
                     "MediaPipe, YOLO labels), a .json (COCO results, MMPose, MediaPipe), a .csv (plcr's, "
                     "MediaPipe's) or a YOLO label .txt (or give the format)");
  *text = ReadFileToString(path, kMaxKeypointFileBytes);
  const std::optional<KeypointFormat> f = SniffJson(*text);
  if (f) return *f;
  const size_t first = text->find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (*text)[first] == '[')
    return KeypointFormat::kCoco;  // its reader says what is wrong
  const Json root = ParseJson(*text, path);
  throw InputError(path, fmt::format("expected a JSON array of COCO results, MMPose predictions, MediaPipe landmarks "
                                     "or an OpenPose folder, got {}",
                                     Describe(root)));
}

// The number in a single file's name (a frame of its own), 0 without one.
int FrameOfSingleFile(const std::string& path) {
  const std::optional<int64_t> n = LastNumberOf(std::filesystem::path(path).stem().string());
  return n && *n <= kMaxFrameNumber ? static_cast<int>(*n) : 0;
}

}  // namespace

KeypointFormat DetectKeypointFormat(const std::string& path, KeypointFormat format) {
  if (format != KeypointFormat::kAuto) return format;
  std::string text;
  return DetectFormat(path, &text);
}

KeypointSequence ReadKeypoints(const std::string& path, KeypointFormat format, const KeypointReadOptions& options) {
  namespace fs = std::filesystem;
  CheckOptions(options);
  std::string text;  // a .json file's, when auto-detection read it
  if (format == KeypointFormat::kAuto) format = DetectFormat(path, &text);
  KeypointSequence sequence;
  switch (format) {
    case KeypointFormat::kOpenPose:
      if (!text.empty()) {
        const std::string folder = fs::path(path).parent_path().string();
        throw InputError(path, fmt::format("a single OpenPose frame file: pass the folder that holds the "
                                           "*_<12 digits>_keypoints.json files ({}) to read the sequence",
                                           folder.empty() ? "." : folder));
      }
      return ReadOpenPoseFolder(path, options);
    case KeypointFormat::kCoco:
      sequence = text.empty() ? ReadCocoResults(path, options) : ParseCocoResults(text, path, options);
      break;
    case KeypointFormat::kCsv: sequence = ReadKeypointCsvSequence(path, options); break;
    case KeypointFormat::kMmpose:
      sequence = text.empty() ? ReadMmpose(path, options) : ParseMmpose(text, path, FrameOfSingleFile(path), options);
      break;
    case KeypointFormat::kMediapipe:
      sequence = text.empty() ? ReadMediapipe(path, options)
                              : ParseMediapipeJson(text, path, FrameOfSingleFile(path), options);
      break;
    case KeypointFormat::kYolo: sequence = ReadYoloLabels(path, options); break;
    case KeypointFormat::kAuto: break;
  }
  CheckLayoutOption(path, sequence.layout, options);
  return sequence;
}

}  // namespace plcr
