#include "pipeline/fingerprint.h"

#include <fmt/format.h>

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <utility>
#include <vector>

namespace plcr {
namespace {

namespace fs = std::filesystem;

int64_t MtimeNs(const struct stat& st) {
  return static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
}

}  // namespace

nlohmann::json InputFingerprint(const std::string& role, const std::string& path) {
  nlohmann::json j = {{"role", role}, {"path", path}};
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0) {
    j["missing"] = true;
    return j;
  }
  if (S_ISDIR(st.st_mode)) {
    int64_t size = 0, mtime = MtimeNs(st);
    int files = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(path, ec)) {
      struct stat fst {};
      if (::stat(e.path().c_str(), &fst) != 0 || !S_ISREG(fst.st_mode)) continue;
      size += fst.st_size;
      mtime = std::max(mtime, MtimeNs(fst));
      ++files;
    }
    j["size"] = size;
    j["mtime_ns"] = mtime;
    j["files"] = files;
  } else {
    j["size"] = static_cast<int64_t>(st.st_size);
    j["mtime_ns"] = MtimeNs(st);
  }
  return j;
}

namespace {

// (field, its text) of every field of the table (video_options.h), in its order.
std::vector<std::pair<VideoOptionField, std::string>> FieldTexts(const VideoOptions& options) {
  VideoOptions copy = options;
  std::vector<std::pair<VideoOptionField, std::string>> texts;
  VisitVideoOptionFields(copy, [&texts](const VideoOptionField& field, const auto& value) {
    texts.emplace_back(field, VideoOptionText(field, value));
  });
  return texts;
}

}  // namespace

std::string VideoOptionsText(const VideoOptions& o) {
  // One "key=value" a line, in the table's order (VisitVideoOptionFields); %.17g keeps every double exact.
  static const std::vector<std::pair<VideoOptionField, std::string>> defaults = FieldTexts(VideoOptions());
  const std::vector<std::pair<VideoOptionField, std::string>> texts = FieldTexts(o);
  std::string s;
  for (size_t i = 0; i < texts.size(); ++i) {
    const auto& [field, text] = texts[i];
    const bool changed = text != defaults[i].second;
    bool write = false;
    switch (field.fingerprint) {
      case FingerprintUse::kNone: break;
      case FingerprintUse::kAlways: write = true; break;
      case FingerprintUse::kWhenNotDefault: write = changed; break;
      case FingerprintUse::kWhenReportNotDefault: write = changed && o.report.write; break;
    }
    if (write) s += fmt::format("{}={}\n", field.fingerprint_key, text);
  }
  return s;
}

std::string Fnv1a64Hex(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", h);
}

nlohmann::json VideoInputFingerprints(const VideoOptions& options, const std::string& model_path) {
  nlohmann::json inputs = nlohmann::json::array();
  inputs.push_back(InputFingerprint("keypoints", options.keypoints));
  if (!options.video.empty()) inputs.push_back(InputFingerprint("video", options.video));
  inputs.push_back(InputFingerprint("model", model_path));
  return inputs;
}

nlohmann::json VideoFingerprint(const VideoOptions& options, const nlohmann::json& inputs) {
  const std::string text = VideoOptionsText(options);
  return {{"inputs", inputs}, {"options", Fnv1a64Hex(text)}, {"options_text", text}};
}

}  // namespace plcr
