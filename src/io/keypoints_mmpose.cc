// MMPose's inferencer and demo JSON (io/keypoints_detectors.h, docs/formats.md "MMPose").
#include "io/keypoints_detectors.h"
#include "internal/keypoints_internal.h"
#include "util/option_names.h"
#include "util/file.h"

#include <array>
#include <filesystem>
#include <map>

namespace plcr {

using namespace keypoints_internal;

namespace {

constexpr int kMaxMmposeKeypoints = 133;

// What the files of one sequence share: the layout (set by the first
// instance), the 17-keypoint layout meta_info or the options say, the clamps.
struct MmposeState {
  std::optional<KeypointLayout> layout;
  std::string layout_where;                // the instance that set layout
  std::optional<KeypointLayout> layout17;  // from meta_info or options.layout
  std::string layout17_source;             // "meta_info.dataset_name \"coco\"", "the option"
  ConfidenceClamps clamps;
};

// The 17-keypoint layout meta_info names (dataset_name, else keypoint_id2name's
// first name), nullopt when it names neither COCO nor Human3.6M.
std::optional<KeypointLayout> LayoutOfMeta(const Json& meta, std::string* source) {
  if (!meta.is_object()) return std::nullopt;
  const auto name = meta.find("dataset_name");
  if (name != meta.end() && name->is_string()) {
    const std::string& n = name->get_ref<const std::string&>();
    *source = fmt::format("meta_info.dataset_name \"{}\"", n);
    if (n == "coco" || n == "coco_wholebody") return KeypointLayout::kCoco17;
    if (n == "h36m") return KeypointLayout::kH36m17;
  }
  const auto names = meta.find("keypoint_id2name");
  if (names != meta.end() && names->is_object()) {
    const auto first = names->find("0");
    if (first != names->end() && first->is_string()) {
      const std::string& n = first->get_ref<const std::string&>();
      *source = fmt::format("meta_info.keypoint_id2name[\"0\"] \"{}\"", n);
      if (n == "nose") return KeypointLayout::kCoco17;
      if (n == "root") return KeypointLayout::kH36m17;
    }
  }
  return std::nullopt;
}

// Sets state->layout17 from meta_info and the options; their disagreeing is an error.
void SetLayout17(const Json* meta, const std::string& path, const KeypointReadOptions& options, MmposeState* state) {
  const bool option17 =
      options.layout && KeypointLayoutSize(*options.layout) == 17 && *options.layout != KeypointLayout::kPlcr18;
  if (option17) {
    state->layout17 = options.layout;
    state->layout17_source = fmt::format("the layout asked for ({})", KeypointLayoutName(*options.layout));
  }
  if (!meta) return;
  std::string source;
  const std::optional<KeypointLayout> from_meta = LayoutOfMeta(*meta, &source);
  if (!from_meta) return;
  if (state->layout17 && *state->layout17 != *from_meta)
    throw InputError(path,
                     fmt::format("{} says {}, but {}", source, KeypointLayoutName(*from_meta), state->layout17_source));
  state->layout17 = from_meta;
  state->layout17_source = source;
}

KeypointLayout LayoutOfCount(size_t count, const std::string& path, const std::string& field, MmposeState* state) {
  KeypointLayout layout;
  if (count == 26) {
    layout = KeypointLayout::kHalpe26;
  } else if (count == 133) {
    layout = KeypointLayout::kWholeBody133;
  } else if (count == 17) {
    if (!state->layout17)
      throw InputError(path, fmt::format("{} has 17 keypoints: COCO-17 or Human3.6M-17? The file has no meta_info "
                                         "that says (dataset_name); give the layout ({} coco17 or h36m17)",
                                         field, OptionName("read.layout")));
    layout = *state->layout17;
  } else {
    throw InputError(path, fmt::format("{} has {} keypoints, expected 17 (COCO-17 or Human3.6M-17), 26 (HALPE_26) or "
                                       "133 (COCO-WholeBody)",
                                       field, count));
  }
  if (!state->layout) {
    state->layout = layout;
    state->layout_where = path + ": " + field;
  } else if (*state->layout != layout) {
    throw InputError(
        path, fmt::format("{} is {} ({} keypoints) but {} is {}: one layout per sequence", field,
                          KeypointLayoutName(layout), count, state->layout_where, KeypointLayoutName(*state->layout)));
  }
  return layout;
}

// One instance: {"keypoints": [[x, y], ...], "keypoint_scores": [...]}.
Detection ParseInstance(const Json& instance, const std::string& path, const std::string& field,
                        const KeypointReadOptions& options, MmposeState* state) {
  if (!instance.is_object())
    throw InputError(path, fmt::format("{}: expected an instance object, got {}", field, Describe(instance)));
  const auto keypoints = instance.find("keypoints");
  if (keypoints == instance.end()) throw InputError(path, fmt::format("{}: no keypoints", field));
  if (!keypoints->is_array())
    throw InputError(path,
                     fmt::format("{}.keypoints: expected an array of [x, y], got {}", field, Describe(*keypoints)));
  const auto scores = instance.find("keypoint_scores");
  if (scores == instance.end()) throw InputError(path, fmt::format("{}: no keypoint_scores", field));
  if (!scores->is_array())
    throw InputError(path, fmt::format("{}.keypoint_scores: expected an array, got {}", field, Describe(*scores)));
  if (scores->size() != keypoints->size())
    throw InputError(path, fmt::format("{}.keypoint_scores has {} numbers for {} keypoints", field, scores->size(),
                                       keypoints->size()));
  const KeypointLayout layout = LayoutOfCount(keypoints->size(), path, field + ".keypoints", state);
  const int count = KeypointLayoutSize(layout);
  std::array<double, 3 * kMaxMmposeKeypoints> xyc{};
  for (int k = 0; k < count; ++k) {
    const Json& point = (*keypoints)[k];
    if (!point.is_array() || point.size() != 2)
      throw InputError(path,
                       fmt::format("{}.keypoints[{}]: expected [x, y] (pixels), got {}", field, k, Describe(point)));
    for (int c = 0; c < 2; ++c)
      xyc[3 * k + c] = CheckedNumber(point[c], path, [&] { return fmt::format("{}.keypoints[{}][{}]", field, k, c); });
    const std::string where = fmt::format("{}.keypoint_scores[{}]", field, k);
    const double score = CheckedNumber((*scores)[k], path, [&] { return where; });
    xyc[3 * k + 2] = CheckedConfidence(score, path, where, (*scores)[k].dump(), &state->clamps);
  }
  return MakeDetection(layout, xyc.data(), count, options.min_confidence);
}

void ParseInstances(const Json& instances, const std::string& path, const std::string& field, int frame,
                    const KeypointReadOptions& options, MmposeState* state,
                    std::map<int, std::vector<Detection>>* frames) {
  if (!instances.is_array())
    throw InputError(path, fmt::format("{}: expected an array of instances, got {}", field, Describe(instances)));
  std::vector<Detection>& people = (*frames)[frame];
  for (size_t i = 0; i < instances.size(); ++i)
    people.push_back(ParseInstance(instances[i], path, fmt::format("{}[{}]", field, i), options, state));
}

// The frame of a video file's {"frame_id": n, "instances": [...]} (`field` names it); index without frame_id.
int FrameOfFrameId(const Json& entry, const std::string& path, const std::string& field, size_t index) {
  const auto id = entry.find("frame_id");
  if (id == entry.end()) return static_cast<int>(std::min<size_t>(index, kMaxFrameNumber + size_t{1}));
  if (!id->is_number_integer() || (id->is_number_unsigned() && id->get<uint64_t>() > uint64_t{kMaxFrameNumber}) ||
      id->get<int64_t>() < 0 || id->get<int64_t>() > kMaxFrameNumber)
    throw InputError(path, fmt::format("{}.frame_id: expected a frame number 0 to {}, got {}", field, kMaxFrameNumber,
                                       Describe(*id)));
  return static_cast<int>(id->get<int64_t>());
}

// [{"frame_id", "instances"}, ...] at `field`.
void ParseFrameList(const Json& list, const std::string& path, const std::string& field,
                    const KeypointReadOptions& options, MmposeState* state,
                    std::map<int, std::vector<Detection>>* frames) {
  if (!list.is_array())
    throw InputError(path, fmt::format("{}: expected an array of frames {{\"frame_id\", \"instances\"}}, got {}", field,
                                       Describe(list)));
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string entry_field = fmt::format("{}[{}]", field.empty() ? "" : field, i);
    const Json& entry = list[i];
    if (!entry.is_object() || !entry.contains("instances"))
      throw InputError(
          path, fmt::format("{}: expected {{\"frame_id\", \"instances\"}}, got {}", entry_field, Describe(entry)));
    const int frame = FrameOfFrameId(entry, path, entry_field, i);
    if (frame > kMaxFrameNumber)
      throw InputError(path,
                       fmt::format("{}: frame {} is out of range (0 to {})", entry_field, frame, kMaxFrameNumber));
    if (frames->count(frame)) throw InputError(path, fmt::format("{}: frame {} appears twice", entry_field, frame));
    ParseInstances(entry["instances"], path, entry_field + ".instances", frame, options, state, frames);
  }
}

// {"predictions": [[instances]]} or {"predictions": [instances]}: one image.
void ParsePredictions(const Json& predictions, const std::string& path, int frame, const KeypointReadOptions& options,
                      MmposeState* state, std::map<int, std::vector<Detection>>* frames) {
  if (!predictions.is_array())
    throw InputError(path, fmt::format("predictions: expected an array, got {}", Describe(predictions)));
  if (!predictions.empty() && predictions[0].is_array()) {
    if (predictions.size() != 1)
      throw InputError(path, fmt::format("predictions has {} images, expected one per file", predictions.size()));
    ParseInstances(predictions[0], path, "predictions[0]", frame, options, state, frames);
    return;
  }
  ParseInstances(predictions, path, "predictions", frame, options, state, frames);
}

void ParseMmposeRoot(const Json& root, const std::string& path, int frame, const KeypointReadOptions& options,
                     MmposeState* state, std::map<int, std::vector<Detection>>* frames) {
  if (root.is_array()) {
    SetLayout17(nullptr, path, options, state);
    if (!root.empty() && root[0].is_object() && root[0].contains("instances"))
      ParseFrameList(root, path, "", options, state, frames);
    else
      ParseInstances(root, path, "", frame, options, state, frames);
    return;
  }
  if (!root.is_object())
    throw InputError(path, fmt::format("expected MMPose predictions (an array of instances or of frames, or an "
                                       "object with instance_info or predictions), got {}",
                                       Describe(root)));
  const auto meta = root.find("meta_info");
  SetLayout17(meta == root.end() ? nullptr : &*meta, path, options, state);
  if (const auto info = root.find("instance_info"); info != root.end())
    return ParseFrameList(*info, path, "instance_info", options, state, frames);
  if (const auto predictions = root.find("predictions"); predictions != root.end())
    return ParsePredictions(*predictions, path, frame, options, state, frames);
  if (const auto instances = root.find("instances"); instances != root.end())
    return ParseInstances(*instances, path, "instances", frame, options, state, frames);
  throw InputError(path, "no instance_info, predictions or instances (not an MMPose predictions file?)");
}

KeypointSequence Assemble(const std::string& path, const MmposeState& state,
                          std::map<int, std::vector<Detection>> frames, const KeypointReadOptions& options) {
  // Nobody in any frame: the layout asked for, else COCO-17 (MMPose's most common).
  const KeypointLayout layout = state.layout.value_or(options.layout.value_or(KeypointLayout::kCoco17));
  return MakeSequence(path, KeypointFormat::kMmpose, layout, false, std::move(frames), state.clamps, options);
}

// The frame of a per-image file: the last number of its name, 0 without one.
int FrameOfFileName(const std::string& path) {
  const std::optional<int64_t> n = LastNumberOf(std::filesystem::path(path).stem().string());
  if (!n) return 0;
  if (*n > kMaxFrameNumber)
    throw InputError(path, fmt::format("the number of the file name is out of range (0 to {})", kMaxFrameNumber));
  return static_cast<int>(*n);
}

}  // namespace

KeypointSequence ParseMmpose(const std::string& text, const std::string& path, int frame,
                             const KeypointReadOptions& options) {
  CheckOptions(options);
  MmposeState state;
  std::map<int, std::vector<Detection>> frames;
  ParseMmposeRoot(ParseJson(text, path), path, frame, options, &state, &frames);
  return Assemble(path, state, std::move(frames), options);
}

KeypointSequence ReadMmpose(const std::string& path, const KeypointReadOptions& options) {
  namespace fs = std::filesystem;
  CheckOptions(options);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file or folder");
  if (!fs::is_directory(path, ec))
    return ParseMmpose(ReadFileToString(path, kMaxKeypointFileBytes), path, FrameOfFileName(path), options);
  const std::map<int, std::string> files = NumberedFiles(path, ".json", 0);
  if (files.empty()) throw InputError(path, "no numbered *.json files (MMPose's per-image predictions) in the folder");
  MmposeState state;
  std::map<int, std::vector<Detection>> frames;
  for (const auto& [frame, file] : files) {
    const Json root = ParseJson(ReadFileToString(file, kMaxKeypointFileBytes), file);
    std::map<int, std::vector<Detection>> own;
    ParseMmposeRoot(root, file, frame, options, &state, &own);
    if (own.size() > 1 || (own.size() == 1 && own.begin()->first != frame))
      throw InputError(file,
                       "a video's predictions (frames with frame_id) in a folder of per-image files: give the "
                       "file itself");
    frames[frame] = own.empty() ? std::vector<Detection>() : std::move(own.begin()->second);
  }
  return Assemble(path, state, std::move(frames), options);
}

}  // namespace plcr
