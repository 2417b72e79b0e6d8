// The batch manifest (docs/batch.md "The manifest"): parsed, every clip's
// options checked as plcr video checks them, before any clip runs.
#include "batch/batch.h"

#include "util/csv.h"
#include "util/error.h"
#include "util/file.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

namespace plcr {
namespace {

namespace fs = std::filesystem;

bool ValidColumn(const std::string& name) {
  if (name.empty() || !std::islower(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_' ||
          c == '-'))
      return false;
  return true;
}

// plcr video options the batch sets itself (per clip or per batch).
bool ReservedOption(const std::string& option) {
  for (const char* r : {"--keypoints", "-k", "--video", "--out", "-o", "--threads", "--quiet", "-q"}) {
    if (option == r || option.rfind(std::string(r) + "=", 0) == 0) return true;
  }
  return false;
}

// The option names ("--fps") among plcr video arguments ("--fps=30", "--fps", "30").
std::map<std::string, std::string> OptionNames(const std::vector<std::string>& arguments) {
  std::map<std::string, std::string> names;  // name -> the argument as given
  for (const std::string& a : arguments)
    if (a.size() > 1 && a[0] == '-' && !(std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.'))
      names.emplace(a.substr(0, a.find('=')), a);
  return names;
}

// The clip's own arguments for a check: what plcr batch gives its plcr video.
std::vector<std::string> CheckedCommandLine(const std::string& keypoints, const std::string& video,
                                            const std::vector<std::string>& options) {
  std::vector<std::string> all = {"--keypoints", keypoints, "--out", "out"};
  if (!video.empty()) all.insert(all.end(), {"--video", video});
  all.insert(all.end(), options.begin(), options.end());
  return all;
}

}  // namespace

bool IsClipFolderName(const std::string& name) {
  if (name.empty() || name[0] == '.' || name.size() > 200) return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

bool IsBatchFileName(const std::string& name) {
  for (const char* n : {"batch_summary.json", "batch_summary.csv", "batch_plan.json", "slurm"})
    if (name == n) return true;
  return IsTemporaryOf(name, "batch_summary.json") || IsTemporaryOf(name, "batch_summary.csv") ||
         IsTemporaryOf(name, "batch_plan.json");
}

namespace {

// The manifest's lines in order: the header (the columns), then a clip per line.
class ManifestParser {
 public:
  ManifestParser(const std::string& path, const std::vector<std::string>& common_arguments,
                 const VideoArgumentCheck& check, bool check_files)
      : path_(path),
        base_(fs::absolute(fs::path(path)).parent_path()),
        common_(common_arguments),
        check_(check),
        check_files_(check_files) {
    CheckCommonArguments();
  }

  // One record of the CSV (comments and blank lines are skipped by the reader).
  void Record(const CsvRecord& record) {
    const std::string where = FileLine(path_, record.line);
    if (header_.empty()) {
      Header(record.fields, where);
    } else {
      clips_.push_back(Clip(record.fields, record.line, where));
    }
  }

  std::vector<BatchClip> Finish() {
    if (header_.empty())
      throw InputError(path_, "empty manifest: expected a header line keypoints[,video][,out][,option...]");
    if (clips_.empty()) throw InputError(path_, "the manifest lists no clips");
    return std::move(clips_);
  }

 private:
  // The options after --: none the batch sets itself, and valid for plcr video.
  void CheckCommonArguments() {
    for (const std::string& a : common_)
      if (ReservedOption(a))
        throw OptionError("--", fmt::format("'{}' is set by plcr batch for every clip (keypoints, video and out from "
                                            "the manifest, --threads from --threads-per-clip)",
                                            a));
    common_names_ = OptionNames(common_);
    if (check_ && !common_.empty()) {
      if (const std::string why = check_(CheckedCommandLine("k.csv", "", common_)); !why.empty())
        throw OptionError("--", "the plcr video options given to every clip: " + why);
    }
  }

  void Header(const std::vector<std::string>& fields, const std::string& where) {
    header_ = fields;
    std::set<std::string> seen;
    for (size_t c = 0; c < header_.size(); ++c) {
      const std::string& h = header_[c];
      if (!seen.insert(h).second) throw InputError(where, fmt::format("column '{}' appears twice", h));
      if (h == "keypoints")
        keypoints_column_ = static_cast<int>(c);
      else if (h == "video")
        video_column_ = static_cast<int>(c);
      else if (h == "out")
        out_column_ = static_cast<int>(c);
      else if (!ValidColumn(h))
        throw InputError(where, fmt::format("column {} '{}': expected keypoints, video, out or a plcr video option "
                                            "name (lower case, e.g. fps or one_euro_beta)",
                                            c + 1, h));
      else if (ReservedOption("--" + h) || h == "k" || h == "o" || h == "q")
        throw InputError(where, fmt::format("column '{}': set by plcr batch, not per clip", h));
      else if (h == "help" || h == "h" || h == "version")
        throw InputError(where, fmt::format("column '{}': not a plcr video option of a clip", h));
    }
    if (keypoints_column_ < 0)
      throw InputError(where, "the header has no 'keypoints' column (keypoints[,video][,out][,option...])");
  }

  BatchClip Clip(const std::vector<std::string>& fields, int number, const std::string& where) {
    if (fields.size() != header_.size())
      throw InputError(where, fmt::format("{} fields, the header has {} ({})", fields.size(), header_.size(),
                                          fmt::join(header_, ",")));
    BatchClip clip;
    clip.line = number;
    ClipInputs(fields, where, &clip);
    clip.name = ClipName(fields, clip.keypoints, where);
    if (auto [it, inserted] = names_.emplace(clip.name, number); !inserted)
      throw InputError(where, fmt::format("field 'out': '{}' is also the folder of line {}", clip.name, it->second));
    clip.arguments = ClipOptions(fields, where);
    // The clip as a whole, as its plcr video will check it (options that only clash together).
    if (check_) {
      if (const std::string why = check_(CheckedCommandLine(clip.keypoints, clip.video, clip.arguments)); !why.empty())
        throw InputError(where,
                         fmt::format("the clip's plcr video options ({}): {}", fmt::join(clip.arguments, " "), why));
    }
    return clip;
  }

  std::string Resolve(const std::string& p) const {
    return (fs::path(p).is_absolute() ? fs::path(p) : base_ / p).lexically_normal().string();
  }

  void ClipInputs(const std::vector<std::string>& fields, const std::string& where, BatchClip* clip) const {
    const std::string& keypoints = fields[static_cast<size_t>(keypoints_column_)];
    if (keypoints.empty()) throw InputError(where, "field 'keypoints': empty");
    clip->keypoints = Resolve(keypoints);
    std::error_code ec;
    if (check_files_ && !fs::exists(clip->keypoints, ec))
      throw InputError(where, fmt::format("field 'keypoints': {} does not exist", clip->keypoints));
    if (video_column_ >= 0 && !fields[static_cast<size_t>(video_column_)].empty()) {
      clip->video = Resolve(fields[static_cast<size_t>(video_column_)]);
      if (check_files_ && !fs::is_regular_file(clip->video, ec))
        throw InputError(where, fmt::format("field 'video': {} is not a file", clip->video));
    }
  }

  // The "out" cell, else the keypoints' file or folder name.
  std::string ClipName(const std::vector<std::string>& fields, const std::string& keypoints,
                       const std::string& where) const {
    std::string name;
    if (out_column_ >= 0 && !fields[static_cast<size_t>(out_column_)].empty()) {
      name = fields[static_cast<size_t>(out_column_)];
      if (!IsClipFolderName(name))
        throw InputError(where, fmt::format("field 'out': '{}' is not a folder name (letters, digits, '_', '-', '.'; "
                                            "not starting with '.')",
                                            name));
    } else {
      fs::path p(keypoints);
      if (p.filename().empty()) p = p.parent_path();
      std::error_code ec;
      name = fs::is_directory(p, ec) ? p.filename().string() : p.stem().string();
      if (!IsClipFolderName(name))
        throw InputError(where, fmt::format("field 'out': empty, and the keypoints' name '{}' is not a folder name: "
                                            "give out",
                                            name));
    }
    if (IsBatchFileName(name))
      throw InputError(where,
                       fmt::format("field 'out': '{}' is a file of the batch's own in --out (batch_summary.json, "
                                   "batch_summary.csv, batch_plan.json, slurm): give the clip another name",
                                   name));
    return name;
  }

  // "--<column>=<cell>" per non-empty option cell, each checked, then the options after --.
  std::vector<std::string> ClipOptions(const std::vector<std::string>& fields, const std::string& where) const {
    std::vector<std::string> arguments;
    for (size_t c = 0; c < header_.size(); ++c) {
      if (static_cast<int>(c) == keypoints_column_ || static_cast<int>(c) == video_column_ ||
          static_cast<int>(c) == out_column_ || fields[c].empty())
        continue;
      std::string option = "--" + header_[c];
      std::replace(option.begin(), option.end(), '_', '-');
      if (auto it = common_names_.find(option); it != common_names_.end())
        throw InputError(where, fmt::format("field '{}': {} is also given to every clip after -- ('{}'): give it in "
                                            "one place (the column, or after --)",
                                            header_[c], option, it->second));
      const std::string argument = option + "=" + fields[c];
      if (check_) {
        std::vector<std::string> with_common = {argument};
        with_common.insert(with_common.end(), common_.begin(), common_.end());
        if (const std::string why = check_(CheckedCommandLine("k.csv", "", with_common)); !why.empty())
          throw InputError(where, fmt::format("field '{}': {}", header_[c], why));
      }
      arguments.push_back(argument);
    }
    arguments.insert(arguments.end(), common_.begin(), common_.end());
    return arguments;
  }

  const std::string path_;
  const fs::path base_;
  const std::vector<std::string>& common_;
  const VideoArgumentCheck& check_;
  const bool check_files_;
  std::map<std::string, std::string> common_names_;
  std::vector<std::string> header_;
  int keypoints_column_ = -1, video_column_ = -1, out_column_ = -1;
  std::map<std::string, int> names_;  // clip name -> line
  std::vector<BatchClip> clips_;
};

}  // namespace

std::vector<BatchClip> ParseBatchManifest(const std::string& text, const std::string& path,
                                          const std::vector<std::string>& common_arguments,
                                          const VideoArgumentCheck& check, bool check_files) {
  ManifestParser parser(path, common_arguments, check, check_files);
  CsvReader reader(text, path, /*skip_comment_lines=*/true);
  CsvRecord record;
  while (reader.Next(&record)) parser.Record(record);
  return parser.Finish();
}

std::vector<BatchClip> ReadBatchManifest(const std::string& path, const std::vector<std::string>& common_arguments,
                                         const VideoArgumentCheck& check) {
  return ParseBatchManifest(ReadFileToString(path), path, common_arguments, check, /*check_files=*/true);
}

void CheckClipFolders(const std::vector<BatchClip>& clips, const std::string& out_dir) {
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(fs::absolute(out_dir), ec);
  auto inside = [](const fs::path& path, const fs::path& folder) {  // path is folder or below it
    auto p = path.begin(), f = folder.begin();
    for (; f != folder.end() && !f->empty(); ++f, ++p)
      if (p == path.end() || *p != *f) return false;
    return true;
  };
  for (const BatchClip& clip : clips) {
    const fs::path dir = out / clip.name;
    for (const auto& [role, input] : {std::pair<const char*, std::string>{"keypoints", clip.keypoints},
                                      std::pair<const char*, std::string>{"video", clip.video}}) {
      if (input.empty()) continue;
      const fs::path p = fs::weakly_canonical(input, ec);
      const bool folder = fs::is_directory(p, ec);
      // Outputs among the inputs: a keypoint folder that is (or holds) the clip's folder,
      // or the clip's folder holding a keypoint folder, changes with every run.
      if (inside(dir, p) && (folder || dir == p))
        throw OptionError("--out", fmt::format("the folder of clip '{}' ({}) is inside its {} folder {}: its outputs "
                                               "would be written among its inputs; give another --out",
                                               clip.name, dir.string(), role, p.string()));
      if (folder && inside(p, dir))
        throw OptionError("--out", fmt::format("the {} folder {} of clip '{}' is inside the clip's folder {}: its "
                                               "outputs would be written among its inputs; give another --out",
                                               role, p.string(), clip.name, dir.string()));
    }
  }
}

}  // namespace plcr
