// The versioned model file (.plcr): an 32-byte header (magic "PLCRMODL",
// format version, payload size, CRC-32 of the payload) and a little-endian
// payload: skeleton, global mean, tree, blocks, training options, data summary.
// Reading checks every part and says which byte and field is wrong.
#pragma once

#include "model/pose_model.h"

#include <cstdint>
#include <string>

namespace plcr {

inline constexpr uint32_t kModelFormatVersion = 1;

void WriteModel(const PoseModel& model, const std::string& path);
PoseModel ReadModel(const std::string& path);

// In memory (path only names the source in messages).
std::string SerializeModel(const PoseModel& model);
PoseModel DeserializeModel(const std::string& bytes, const std::string& path);

// A short stable id of a model's contents (16 hex digits, FNV-1a of the payload).
std::string ModelId(const PoseModel& model);

uint32_t Crc32(const void* data, size_t size);

// The bundled model: $PLCR_MODEL, else models/default.plcr of the source tree.
std::string DefaultModelPath();

}  // namespace plcr
