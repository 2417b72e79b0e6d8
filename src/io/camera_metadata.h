// What a video file says of its camera: the QuickTime metadata items (MP4 /
// MOV 'meta' boxes with a 'keys' table and an 'ilst' of values, at the movie
// level and in each track) that phones write, e.g. an iPhone's
// "com.apple.quicktime.camera.focal_length.35mm_equivalent" (in the video
// track's meta, where libavformat does not look). Read with our own box
// walker: only the box headers up to the 'moov' box and that box itself are
// read. A file with no such items, or not an ISO media file at all, simply
// has none: metadata is optional, so a malformed box is never an error, the
// walk just stops there.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plcr {

struct CameraMetadataItem {
  std::string key;               // the 'mdta' key, e.g. "com.apple.quicktime.make"
  std::string value;             // as text: a string as it is, a number printed
  std::optional<double> number;  // the value when it is a number (typed, or a text that is one)
  bool in_track = false;         // from a track's meta (else the movie's)
};

// The items of the file's bytes (the whole file in memory: tests, fuzzing).
std::vector<CameraMetadataItem> ParseCameraMetadata(std::string_view file_bytes);

// The items of the file at path: reads the top-level box headers and the
// 'moov' box (at most 64 MiB). A path that cannot be opened or read has none.
std::vector<CameraMetadataItem> ReadCameraMetadata(const std::string& path);

// The 35 mm-equivalent focal length (mm) the items give, with the key it came
// from: "com.apple.quicktime.camera.focal_length.35mm_equivalent" (or any key
// ending in "focal_length.35mm_equivalent" / "FocalLengthIn35mmFilm"), a value
// in [kMinFocalLength35mm, kMaxFocalLength35mm]; nullopt when none.
inline constexpr double kMinFocalLength35mm = 4, kMaxFocalLength35mm = 2000;
struct Focal35mm {
  double millimetres = 0;
  std::string key;
};
std::optional<Focal35mm> FindFocalLength35mm(const std::vector<CameraMetadataItem>& items);
// When the items have no valid focal length but one of those keys with
// another value (0, a negative or huge number, a text): that item, to warn of.
std::optional<CameraMetadataItem> FindInvalidFocalLength35mm(const std::vector<CameraMetadataItem>& items);

}  // namespace plcr
