// --format auto: which reader a path is for, from the folder's files, a file's
// extension and the first bytes of its JSON (a SAX pass that stops early).
#include "io/keypoints.h"

#include "io/keypoints_detectors.h"
#include "internal/keypoints_internal.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace plcr {

using namespace keypoints_internal;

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
}  // namespace

namespace keypoints_internal {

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

}  // namespace keypoints_internal

KeypointFormat DetectKeypointFormat(const std::string& path, KeypointFormat format) {
  if (format != KeypointFormat::kAuto) return format;
  std::string text;
  return DetectFormat(path, &text);
}

}  // namespace plcr
