#include "batch/batch_record.h"

#include "pipeline/fingerprint.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

namespace plcr {
namespace {

namespace fs = std::filesystem;

constexpr size_t kEndBytes = 16 * 1024;

// Typed access to the fields of one JSON object of a file: a field of the wrong
// type is an InputError "path: field 'where.key': expected a string, got a number".
class Fields {
 public:
  Fields(const nlohmann::json& j, std::string path, std::string where)
      : j_(j), path_(std::move(path)), where_(std::move(where)) {
    if (!j_.is_object()) Fail("", "an object");
  }
  bool Has(const char* key) const { return j_.contains(key) && !j_.at(key).is_null(); }
  const nlohmann::json& Get(const char* key, bool (nlohmann::json::*is)() const noexcept, const char* what) const {
    if (!j_.contains(key)) Fail(key, what, "missing");
    const nlohmann::json& v = j_.at(key);
    if (!(v.*is)()) Fail(key, what);
    return v;
  }
  std::string String(const char* key) const {
    return Get(key, &nlohmann::json::is_string, "a string").get<std::string>();
  }
  std::string StringOr(const char* key, const std::string& fallback) const { return Has(key) ? String(key) : fallback; }
  int64_t Integer(const char* key) const {
    return Get(key, &nlohmann::json::is_number_integer, "a whole number").get<int64_t>();
  }
  int IntOr(const char* key, int fallback) const {
    if (!Has(key)) return fallback;
    const int64_t v = Integer(key);
    if (v < 0 || v > 2'000'000'000) Fail(key, "a whole number in [0, 2e9]");
    return static_cast<int>(v);
  }
  double NumberOr(const char* key, double fallback) const {
    return Has(key) ? Get(key, &nlohmann::json::is_number, "a number").get<double>() : fallback;
  }
  const nlohmann::json& Array(const char* key) const { return Get(key, &nlohmann::json::is_array, "an array"); }
  const nlohmann::json& Object(const char* key) const { return Get(key, &nlohmann::json::is_object, "an object"); }
  std::vector<std::string> Strings(const char* key) const {
    std::vector<std::string> out;
    const nlohmann::json& a = Array(key);
    for (size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) Fail(fmt::format("{}[{}]", key, i), "a string");
      out.push_back(a[i].get<std::string>());
    }
    return out;
  }
  std::string Where(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }
  [[noreturn]] void Fail(const std::string& key, const char* what, const char* got = nullptr) const {
    const std::string field = key.empty() ? where_ : Where(key);
    throw InputError(path_, fmt::format("{}expected {}, {}", field.empty() ? "" : "field '" + field + "': ", what,
                                        got ? got : "got " + std::string(TypeName(key))));
  }

 private:
  const char* TypeName(const std::string& key) const {
    const nlohmann::json& v = key.empty() || !j_.is_object() || !j_.contains(key) ? j_ : j_.at(key);
    return v.type_name();
  }
  const nlohmann::json& j_;
  std::string path_, where_;
};

nlohmann::json ParseJson(const std::string& text, const std::string& path) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, fmt::format("byte {}: not JSON ({})", e.byte, e.what()));
  } catch (const nlohmann::json::exception& e) {  // a number out of a double's range (1e400): out_of_range
    throw InputError(path, fmt::format("not JSON that can be read ({})", e.what()));
  }
}

std::string ReadSmallFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path, "missing");
  return ReadFileToString(path);
}

uint64_t Fnv1a(uint64_t h, const char* data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace

bool StatOutputFile(const std::string& dir, const std::string& name, OutputFileState* state) {
  const std::string path = (fs::path(dir) / name).string();
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  state->name = name;
  state->size = static_cast<int64_t>(st.st_size);
  state->mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  uint64_t h = 0xcbf29ce484222325ULL;
  std::string buffer(kEndBytes, '\0');
  auto hash_at = [&](off_t offset, size_t n) {
    const ssize_t got = ::pread(fd, buffer.data(), n, offset);
    if (got > 0) h = Fnv1a(h, buffer.data(), static_cast<size_t>(got));
  };
  const size_t size = static_cast<size_t>(st.st_size);
  hash_at(0, std::min(size, kEndBytes));
  if (size > kEndBytes)
    hash_at(static_cast<off_t>(size - std::min(size - kEndBytes, kEndBytes)), std::min(size - kEndBytes, kEndBytes));
  ::close(fd);
  state->ends_fnv = fmt::format("{:016x}", h);
  return true;
}

VideoSummaryFile ParseVideoSummaryFile(const std::string& text, const std::string& path) {
  const nlohmann::json j = ParseJson(text, path);
  const Fields f(j, path, "");
  VideoSummaryFile s;
  s.status = f.String("status");
  s.error = f.StringOr("error", "");
  if (f.Has("timing")) s.frames = Fields(f.Object("timing"), path, "timing").IntOr("frames", 0);
  if (f.Has("tracks")) s.tracks = static_cast<int>(f.Object("tracks").size());
  if (f.Has("outputs")) s.outputs = f.Strings("outputs");
  for (size_t i = 0; i < s.outputs.size(); ++i)
    if (!IsClipFolderName(s.outputs[i]))
      throw InputError(path,
                       fmt::format("field 'outputs[{}]': '{}' is not a file name of the folder", i, s.outputs[i]));
  if (f.Has("fingerprint")) {
    const Fields fp(f.Object("fingerprint"), path, "fingerprint");
    s.options_fingerprint = fp.String("options");
    s.inputs = fp.Array("inputs");
    for (size_t i = 0; i < s.inputs.size(); ++i) {
      const Fields input(s.inputs[i], path, fmt::format("fingerprint.inputs[{}]", i));
      input.String("role");
      input.String("path");
    }
  }
  return s;
}

nlohmann::json ClipRecord::ToJson(const std::string& name) const {
  nlohmann::json outputs_json = nlohmann::json::array();
  for (const OutputFileState& o : outputs)
    outputs_json.push_back({{"name", o.name}, {"size", o.size}, {"mtime_ns", o.mtime_ns}, {"ends_fnv", o.ends_fnv}});
  return {{"name", name},
          {"status", ClipStatusName(status)},
          {"error", error},
          {"seconds", seconds},
          {"attempts", attempts},
          {"keypoints", keypoints},
          {"video", video},
          {"arguments", arguments},
          {"options_fingerprint", options_fingerprint},
          {"outputs", outputs_json}};
}

ClipRecord ParseClipRecord(const std::string& text, const std::string& path) {
  const nlohmann::json j = ParseJson(text, path);
  const Fields f(j, path, "");
  ClipRecord r;
  const std::string status = f.String("status");
  const std::optional<ClipStatus> parsed = ClipStatusFromName(status);
  if (!parsed) throw InputError(path, fmt::format("field 'status': '{}' is not a clip status", status));
  r.status = *parsed;
  r.error = f.StringOr("error", "");
  r.seconds = f.NumberOr("seconds", 0);
  r.attempts = f.IntOr("attempts", 0);
  r.keypoints = f.StringOr("keypoints", "");
  r.video = f.StringOr("video", "");
  if (f.Has("arguments")) r.arguments = f.Strings("arguments");
  r.options_fingerprint = f.StringOr("options_fingerprint", "");
  if (f.Has("outputs")) {
    const nlohmann::json& outputs = f.Array("outputs");
    for (size_t i = 0; i < outputs.size(); ++i) {
      const Fields o(outputs[i], path, fmt::format("outputs[{}]", i));
      OutputFileState s;
      s.name = o.String("name");
      if (!IsClipFolderName(s.name)) o.Fail("name", "a file name of the folder");
      s.size = o.Integer("size");
      s.mtime_ns = o.Integer("mtime_ns");
      s.ends_fnv = o.String("ends_fnv");
      r.outputs.push_back(s);
    }
  }
  return r;
}

std::vector<BatchClip> ParseBatchPlan(const std::string& text, const std::string& path) {
  const nlohmann::json j = ParseJson(text, path);
  const Fields f(j, path, "");
  const nlohmann::json& list = f.Array("clips");
  std::vector<BatchClip> clips;
  for (size_t i = 0; i < list.size(); ++i) {
    const Fields c(list[i], path, fmt::format("clips[{}]", i));
    BatchClip clip;
    clip.name = c.String("name");
    if (!IsClipFolderName(clip.name) || IsBatchFileName(clip.name)) c.Fail("name", "a clip's folder name");
    clip.keypoints = c.String("keypoints");
    clip.video = c.StringOr("video", "");
    clip.arguments = c.Strings("arguments");
    clip.line = c.IntOr("line", 0);
    clips.push_back(std::move(clip));
  }
  return clips;
}

std::string WhyNotComplete(const BatchClip& clip, const std::string& dir, ClipResult* result) {
  const std::string summary_path = (fs::path(dir) / "summary.json").string();
  const std::string record_path = (fs::path(dir) / "batch.json").string();
  std::error_code ec;
  if (!fs::exists(summary_path, ec)) return "no summary.json: not run, or stopped before it was written";
  if (!fs::exists(record_path, ec)) return "no batch.json: not run by plcr batch to its end";
  VideoSummaryFile summary;
  ClipRecord record;
  try {
    summary = ParseVideoSummaryFile(ReadSmallFile(summary_path), summary_path);
    record = ParseClipRecord(ReadSmallFile(record_path), record_path);
  } catch (const InputError& e) {
    return e.what();
  }
  if (summary.status != "complete") return fmt::format("{} says '{}'", summary_path, summary.status);
  if (record.status != ClipStatus::kComplete)
    return fmt::format("{} says '{}'", record_path, ClipStatusName(record.status));
  if (record.keypoints != clip.keypoints)
    return fmt::format("run with the keypoints {}, now {}", record.keypoints, clip.keypoints);
  if (record.video != clip.video) return fmt::format("run with the video '{}', now '{}'", record.video, clip.video);
  if (record.arguments != clip.arguments)
    return fmt::format("run with the options '{}', now '{}'", fmt::join(record.arguments, " "),
                       fmt::join(clip.arguments, " "));
  if (record.options_fingerprint.empty() || record.options_fingerprint != summary.options_fingerprint)
    return fmt::format("{}: the options fingerprint is not that of {}", record_path, summary_path);
  bool keypoints_seen = false;
  for (const nlohmann::json& input : summary.inputs) {
    const std::string role = input["role"].get<std::string>(), path = input["path"].get<std::string>();
    if (role == "keypoints") keypoints_seen = path == clip.keypoints;
    if (InputFingerprint(role, path) != input) return fmt::format("the {} {} changed since the run", role, path);
  }
  if (!keypoints_seen) return fmt::format("{}: the fingerprint has not the keypoints {}", summary_path, clip.keypoints);
  // Every output as it was when the run ended (the record lists summary.json too).
  if (record.outputs.empty()) return fmt::format("{} lists no outputs (written by an older plcr)", record_path);
  for (const std::string& name : summary.outputs) {
    const bool listed = std::any_of(record.outputs.begin(), record.outputs.end(),
                                    [&](const OutputFileState& o) { return o.name == name; });
    if (!listed) return fmt::format("{}: the output {} is not in {}", summary_path, name, record_path);
  }
  for (const OutputFileState& expected : record.outputs) {
    OutputFileState now;
    if (!StatOutputFile(dir, expected.name, &now)) return fmt::format("the output {}/{} is gone", dir, expected.name);
    if (now != expected)
      return fmt::format("the output {}/{} changed since the run ended ({} bytes then, {} now)", dir, expected.name,
                         expected.size, now.size);
  }
  result->frames = summary.frames;
  result->tracks = summary.tracks;
  return "";
}

}  // namespace plcr
