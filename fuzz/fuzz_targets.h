// The bodies of the libFuzzer harnesses (one *_fuzzer.cc per target defines
// LLVMFuzzerTestOneInput and calls one of these). Each feeds the bytes to a
// reader and swallows plcr::InputError only: the readers' contract is that bad
// input is an InputError naming the file and the line/byte/field; any other
// exception, a crash, a sanitizer report, a hang or a huge allocation is a
// bug. Also compiled into plcr_fuzz_tests (tests/fuzz/fuzz_corpus_test.cc replays
// fuzz/corpus/ and fuzz/crashes/ through them), so nothing here may depend on
// libFuzzer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace plcr::fuzz {

// ParseBvh, then DetectRig + ExtractJoints when it parses (what `plcr train`
// and `plcr synth` do with a file).
void FuzzBvh(const uint8_t* data, size_t size);
// ParseManifest.
void FuzzManifest(const uint8_t* data, size_t size);
// ParseBatchManifest (a plcr batch manifest; the inputs are not looked for).
void FuzzBatchManifest(const uint8_t* data, size_t size);
// The JSON files plcr batch reads back: the same bytes as a clip's
// summary.json, its batch.json and OUT/batch_plan.json.
void FuzzBatchJson(const uint8_t* data, size_t size);
// ParseKeypointsCsv (the `plcr lift` input).
void FuzzKeypointsCsv(const uint8_t* data, size_t size);
// ParseOpenPoseFrame: one OpenPose *_keypoints.json frame file.
void FuzzOpenPose(const uint8_t* data, size_t size);
// ParseCocoResults: a COCO results JSON array.
void FuzzCoco(const uint8_t* data, size_t size);
// ParseMmpose: an MMPose inferencer / demo JSON file, with and without the
// COCO-17 layout given (17 keypoints need it or meta_info).
void FuzzMmpose(const uint8_t* data, size_t size);
// ParseYoloLabels: one Ultralytics YOLO pose label file (a 640 x 480 image).
void FuzzYolo(const uint8_t* data, size_t size);
// ParseMediapipeJson and ParseMediapipeCsv on the same bytes (a 640 x 480 image).
void FuzzMediapipe(const uint8_t* data, size_t size);
// ParseKeypointMapping (a `--mapping` file), then its serialization.
void FuzzMapping(const uint8_t* data, size_t size);
// DeserializeModel on the bytes as they are (mostly exercises the header
// and the CRC check), then the tree queries (leaves, depth, paths) and
// ModelId on a model that loads.
void FuzzModel(const uint8_t* data, size_t size);
// DeserializeModel after repairing the 32-byte header: magic, version,
// payload size and CRC-32 are rewritten to match the payload, so every input
// reaches the field parsing. Inputs shorter than the header are padded.
// Then the same queries.
void FuzzModelPayload(const uint8_t* data, size_t size);
// ParseCameraMetadata (a video file's QuickTime metadata boxes), then
// FindFocalLength35mm: metadata is optional, so nothing may throw at all.
void FuzzCameraMetadata(const uint8_t* data, size_t size);

struct FuzzTarget {
  std::string_view name;    // the fuzzer is plcr_fuzz_<name>
  std::string_view corpus;  // seed folder fuzz/corpus/<corpus>
  void (*run)(const uint8_t* data, size_t size);
};
// Every target above, in a fixed order.
const std::vector<FuzzTarget>& FuzzTargets();

}  // namespace plcr::fuzz
