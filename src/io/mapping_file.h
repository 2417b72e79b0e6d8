// Keypoint mapping files (reconstruct/detector_mapping.h): per detector
// layout, the offset of each torso and head keypoint from the model's joint,
// as JSON:
//   {"format": "plcr keypoint mapping", "version": 1, "layout": "body25",
//    "units": "cm, model frame: +y up, +x from the right hip to the left, facing +z",
//    "offsets": {"neck": [x, y, z], ...},        // joints not listed: 0
//    "fit": {...}}                               // how it was made (free form, kept as read)
// The bundled ones are BundledModelDir()/mapping-<layout>.json.
#pragma once

#include "reconstruct/detector_mapping.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace plcr {

struct KeypointMappingFile {
  KeypointOffsets offsets;
  nlohmann::json fit = nlohmann::json::object();  // provenance: model, sources, frames, figures
};

// Throws InputError naming the file and the field.
KeypointMappingFile ReadKeypointMapping(const std::string& path);
KeypointMappingFile ParseKeypointMapping(const std::string& text, const std::string& path);
// Atomic write; throws OutputError.
void WriteKeypointMapping(const std::string& path, const KeypointMappingFile& mapping);
std::string SerializeKeypointMapping(const KeypointMappingFile& mapping);

// The layout whose mapping a layout without one of its own uses ("halpe26",
// "wholebody133", "mediapipe33" -> "coco17": the same torso and head
// keypoints), "" for none.
std::string BorrowedMappingLayout(const std::string& layout);
// The bundled mapping of a layout ("body25" -> BundledModelDir()/mapping-body25.json), else that of
// its BorrowedMappingLayout, "" when there is none.
std::string BundledMappingPath(const std::string& layout);
// A --mapping value for keypoints of `layout`: "none" -> no offsets; "auto" ->
// the bundled mapping of the layout, if any; else a file, whose layout must
// be `layout` (or its BorrowedMappingLayout). *path gets the file used ("" for none). Throws OptionError / InputError.
std::optional<KeypointOffsets> ResolveKeypointMapping(const std::string& value, const std::string& layout,
                                                      std::string* path);

}  // namespace plcr
