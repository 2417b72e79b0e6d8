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
