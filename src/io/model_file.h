// The versioned model file (.plcr): an 32-byte header (magic "PLCRMODL",
// format version, payload size, CRC-32 of the payload) and a little-endian
// payload: skeleton, global mean, tree, blocks, training options, data summary.
// Reading checks every part and says which byte and field is wrong.
#pragma once

#include "model/pose_model.h"

#include <cstdint>
#include <string>
#include <vector>

namespace plcr {

// Version 2 added the metadata (license, sources); version 1 files are read too.
inline constexpr uint32_t kModelFormatVersion = 2;

void WriteModel(const PoseModel& model, const std::string& path);
PoseModel ReadModel(const std::string& path);

// In memory (path only names the source in messages).
std::string SerializeModel(const PoseModel& model);
PoseModel DeserializeModel(const std::string& bytes, const std::string& path);

// A short stable id of a model's contents (16 hex digits, FNV-1a of the payload).
std::string ModelId(const PoseModel& model);

uint32_t Crc32(const void* data, size_t size);

// The folder of the bundled models: $PLCR_MODEL_DIR, else models/ beside the
// executable (the build tree), else ../share/plcr/models from it (installed).
// A program that is not the plcr executable (the Python module) names its
// own folders with SetBundledModelDirs.
std::string BundledModelDir();
// Replaces the folders BundledModelDir() tries after $PLCR_MODEL_DIR: the
// first that exists, else the last (named in messages). Call before the work
// starts; an empty list restores the folders beside the executable.
void SetBundledModelDirs(std::vector<std::string> dirs);
// Names of the bundled models (the .plcr files there, without the extension).
std::vector<std::string> BundledModelNames();
// The default model: $PLCR_MODEL, else BundledModelDir()/default.plcr.
std::string DefaultModelPath();
// The extension of model files (BundledModelNames() are the files of
// BundledModelDir() with it, without it).
inline constexpr const char* kModelExtension = ".plcr";
// Whether a --model value is a path rather than a bundled model's name: it
// holds a '/' or ends in kModelExtension.
bool LooksLikeModelPath(const std::string& name_or_path);
// A --model value: "" = the default model; the name of a bundled model
// ("default", "wide-research"), which wins over a file or folder of that name
// in the working folder (./default names that one); else an existing file.
// Throws OptionError(option) naming the bundled models when it is neither.
// option: what the error calls the value ("" = OptionName("model")).
std::string ResolveModelPath(const std::string& name_or_path, const std::string& option = "");

}  // namespace plcr
