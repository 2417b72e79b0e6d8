#include "fuzz/fuzz_targets.h"

#include "io/bvh.h"
#include "io/camera_metadata.h"
#include "io/keypoints.h"
#include "io/keypoints_detectors.h"
#include "io/keypoints_csv.h"
#include "io/manifest.h"
#include "io/mapping_file.h"
#include "io/model_file.h"
#include "batch/batch.h"
#include "batch/batch_record.h"
#include "util/error.h"

#include <array>
#include <cstring>
#include <string>

namespace plcr::fuzz {
namespace {

std::string Text(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

// Runs parse() and swallows InputError only; everything else escapes to the
// fuzzer (or the test), which reports it. The message must be printable (no
// raw input bytes reach a terminal or summary.json): else the process aborts.
template <typename Fn>
void SwallowInputError(const Fn& parse) {
  try {
    parse();
  } catch (const InputError& e) {
    const std::string what = e.what();
    if (PrintableText(what) != what) __builtin_trap();
  }
}

// What `plcr model info` and the reconstruction ask of a model that loaded:
// a validated tree must answer without trouble.
void Query(const PoseModel& model) {
  model.NumLeaves();
  model.Depth();
  model.NumBases();
  for (int i = 0; i < model.NumNodes(); ++i) {
    model.PathFromRoot(i);
    model.NodeDistance(i, 0);
  }
  ModelId(model);
}

void PutLe(std::string* bytes, size_t offset, uint64_t value, int width) {
  for (int i = 0; i < width; ++i) (*bytes)[offset + i] = static_cast<char>((value >> (8 * i)) & 0xFF);
}

}  // namespace

void FuzzBvh(const uint8_t* data, size_t size) {
  SwallowInputError([&] {
    const BvhMotion motion = ParseBvh(Text(data, size), "fuzz.bvh");
    const RigTable& rig = DetectRig(motion);
    ExtractJoints(motion, rig, TPosePolicy::kAuto);
  });
}

void FuzzManifest(const uint8_t* data, size_t size) {
  SwallowInputError([&] { ParseManifest(Text(data, size), "manifest.csv"); });
}

void FuzzBatchManifest(const uint8_t* data, size_t size) {
  SwallowInputError([&] { ParseBatchManifest(Text(data, size), "/fuzz/clips.csv", {"--no-video"}, nullptr, false); });
}

void FuzzBatchJson(const uint8_t* data, size_t size) {
  const std::string text = Text(data, size);
  SwallowInputError([&] { ParseVideoSummaryFile(text, "summary.json"); });
  SwallowInputError([&] { ParseClipRecord(text, "batch.json").ToJson("clip"); });
  SwallowInputError([&] { ParseBatchPlan(text, "batch_plan.json"); });
}

void FuzzKeypointsCsv(const uint8_t* data, size_t size) {
  SwallowInputError([&] { ParseKeypointsCsv(Text(data, size), "fuzz.csv"); });
}

void FuzzOpenPose(const uint8_t* data, size_t size) {
  SwallowInputError(
      [&] { ParseOpenPoseFrame(Text(data, size), "fuzz_000000000000_keypoints.json", 0, KeypointReadOptions{}); });
}

void FuzzCoco(const uint8_t* data, size_t size) {
  SwallowInputError([&] { ParseCocoResults(Text(data, size), "results.json", KeypointReadOptions{}); });
}

void FuzzModel(const uint8_t* data, size_t size) {
  SwallowInputError([&] { Query(DeserializeModel(Text(data, size), "fuzz.plcr")); });
}

void FuzzModelPayload(const uint8_t* data, size_t size) {
  // Header layout (model_file.cc): magic[8], u32 version, u32 flags,
  // u64 payload size, u32 CRC-32 of the payload, u32 reserved; little endian.
  constexpr size_t kHeader = 32;
  std::string bytes = Text(data, size);
  if (bytes.size() < kHeader) bytes.resize(kHeader, '\0');
  std::memcpy(bytes.data(), "PLCRMODL", 8);
  PutLe(&bytes, 8, kModelFormatVersion, 4);
  const size_t payload = bytes.size() - kHeader;
  PutLe(&bytes, 16, payload, 8);
  PutLe(&bytes, 24, Crc32(bytes.data() + kHeader, payload), 4);
  SwallowInputError([&] { Query(DeserializeModel(bytes, "fuzz.plcr")); });
}

void FuzzMapping(const uint8_t* data, size_t size) {
  SwallowInputError([&] {
    const KeypointMappingFile m = ParseKeypointMapping(Text(data, size), "mapping.json");
    // What was read writes and reads back.
    ParseKeypointMapping(SerializeKeypointMapping(m), "again.json");
  });
}

void FuzzCameraMetadata(const uint8_t* data, size_t size) {
  const std::vector<CameraMetadataItem> items =
      ParseCameraMetadata(std::string_view(reinterpret_cast<const char*>(data), size));
  FindFocalLength35mm(items);
}

void FuzzMmpose(const uint8_t* data, size_t size) {
  const std::string text = Text(data, size);
  SwallowInputError([&] { ParseMmpose(text, "frame_000001.json", 1, KeypointReadOptions{}); });
  KeypointReadOptions coco;
  coco.layout = KeypointLayout::kCoco17;
  SwallowInputError([&] { ParseMmpose(text, "frame_000001.json", 1, coco); });
}

namespace {
KeypointReadOptions Sized640x480() {
  KeypointReadOptions o;
  o.image_width = 640;
  o.image_height = 480;
  return o;
}
}  // namespace

void FuzzYolo(const uint8_t* data, size_t size) {
  SwallowInputError([&] { ParseYoloLabels(Text(data, size), "labels/clip_1.txt", 0, Sized640x480()); });
}

void FuzzMediapipe(const uint8_t* data, size_t size) {
  const std::string text = Text(data, size);
  SwallowInputError([&] { ParseMediapipeJson(text, "landmarks.json", 0, Sized640x480()); });
  SwallowInputError([&] { ParseMediapipeCsv(text, "landmarks.csv", Sized640x480()); });
}

const std::vector<FuzzTarget>& FuzzTargets() {
  static const std::vector<FuzzTarget> kTargets = {
      {"bvh", "bvh", FuzzBvh},
      {"manifest", "manifest", FuzzManifest},
      {"batch_manifest", "batch_manifest", FuzzBatchManifest},
      {"batch_json", "batch_json", FuzzBatchJson},
      {"keypoints_csv", "keypoints_csv", FuzzKeypointsCsv},
      {"openpose", "openpose", FuzzOpenPose},
      {"coco", "coco", FuzzCoco},
      {"mmpose", "mmpose", FuzzMmpose},
      {"yolo", "yolo", FuzzYolo},
      {"mediapipe", "mediapipe", FuzzMediapipe},
      {"model", "model", FuzzModel},
      {"model_payload", "model", FuzzModelPayload},
      {"mapping", "mapping", FuzzMapping},
      {"camera_metadata", "camera_metadata", FuzzCameraMetadata},
  };
  return kTargets;
}

}  // namespace plcr::fuzz
