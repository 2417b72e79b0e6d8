// Tests of the QuickTime metadata walker: files built box by box here (the
// layouts phones and ffmpeg write: movie-level and track-level 'meta',
// QuickTime's and ISO's meta header, 'moov' after a large 'mdat', 64-bit
// sizes), every value type, and every truncation of a good file (never a
// crash or an exception, only fewer items).
#include "io/camera_metadata.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "../common/test_util.h"

namespace plcr {
namespace {

std::string U32(uint32_t v) { return test::BigEndian32(v); }
std::string Box(const std::string& type, const std::string& payload) { return test::Mp4Box(type, payload); }

// A box with a 64-bit size (size field 1).
std::string LargeBox(const std::string& type, const std::string& payload) {
  const uint64_t size = 16 + payload.size();
  return U32(1) + type + U32(static_cast<uint32_t>(size >> 32)) + U32(static_cast<uint32_t>(size)) + payload;
}

struct Value {
  uint32_t type;  // 1 UTF-8, 21 signed, 22 unsigned, 23 float32, 24 float64
  std::string bytes;
};

Value Text(const std::string& s) { return {1, s}; }
Value Float32(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  return {23, U32(bits)};
}
Value Signed16(int16_t v) {
  const uint16_t u = static_cast<uint16_t>(v);
  return {21, std::string{static_cast<char>(u >> 8), static_cast<char>(u & 0xff)}};
}

// A 'meta' box with 'hdlr' (mdta), 'keys' and 'ilst'; iso: with the version/flags word.
std::string Meta(const std::vector<std::pair<std::string, Value>>& items, bool iso = false) {
  std::string keys = U32(0) + U32(static_cast<uint32_t>(items.size()));
  std::string ilst;
  for (size_t i = 0; i < items.size(); ++i) {
    keys += U32(static_cast<uint32_t>(8 + items[i].first.size())) + "mdta" + items[i].first;
    const Value& v = items[i].second;
    ilst += Box(U32(static_cast<uint32_t>(i + 1)), Box("data", U32(v.type) + U32(0) + v.bytes));
  }
  const std::string hdlr = Box("hdlr", U32(0) + U32(0) + "mdta" + std::string(12, '\0') + std::string(1, '\0'));
  return Box("meta", (iso ? U32(0) : std::string()) + hdlr + Box("keys", keys) + Box("ilst", ilst));
}

const std::string kFocalKey = "com.apple.quicktime.camera.focal_length.35mm_equivalent";

// An iPhone-like file: file-level make/model, the focal length in the video track's meta.
std::string PhoneLikeFile(bool moov_last) {
  const std::string ftyp = Box("ftyp", "qt  " + U32(0) + "qt  ");
  const std::string mdat = Box("mdat", std::string(5000, 'x'));
  const std::string trak =
      Box("trak",
          Box("tkhd", std::string(84, '\0')) +
              Meta({{kFocalKey, Signed16(26)}, {"com.apple.quicktime.camera.lens_model", Text("iPhone back camera")}}));
  const std::string moov =
      Box("moov", Box("mvhd", std::string(100, '\0')) + Meta({{"com.apple.quicktime.make", Text("Apple")}}) + trak);
  return moov_last ? ftyp + mdat + moov : ftyp + moov + mdat;
}

TEST(CameraMetadata, MovieAndTrackItems) {
  const std::vector<CameraMetadataItem> items = ParseCameraMetadata(PhoneLikeFile(true));
  ASSERT_EQ(items.size(), 3u);
  EXPECT_EQ(items[0].key, "com.apple.quicktime.make");
  EXPECT_EQ(items[0].value, "Apple");
  EXPECT_FALSE(items[0].in_track);
  EXPECT_FALSE(items[0].number.has_value());
  EXPECT_EQ(items[1].key, kFocalKey);
  EXPECT_TRUE(items[1].in_track);
  ASSERT_TRUE(items[1].number.has_value());
  EXPECT_EQ(*items[1].number, 26.0);
  EXPECT_EQ(items[1].value, "26");
  EXPECT_EQ(items[2].value, "iPhone back camera");
  const std::optional<Focal35mm> f = FindFocalLength35mm(items);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->millimetres, 26.0);
  EXPECT_EQ(f->key, kFocalKey);
}

TEST(CameraMetadata, ValueTypesIsoMetaAndText) {
  const std::string file =
      Box("moov", Meta({{"a.float", Float32(27.5f)},
                        {"b.negative", Signed16(-3)},
                        {"c.double",
                         {24,
                          [] {
                            const double d = 13.25;
                            uint64_t bits;
                            std::memcpy(&bits, &d, 8);
                            return U32(static_cast<uint32_t>(bits >> 32)) + U32(static_cast<uint32_t>(bits));
                          }()}},
                        {"d.unsigned", {22, std::string{'\x01', '\x00'}}},
                        {"e.number_as_text", Text("52 ")},
                        {"f.odd_int_width", {21, "abc"}}},
                       /*iso=*/true));
  const std::vector<CameraMetadataItem> items = ParseCameraMetadata(file);
  ASSERT_EQ(items.size(), 5u) << "an integer of 3 bytes is no number: the item is left out";
  EXPECT_EQ(*items[0].number, 27.5);
  EXPECT_EQ(*items[1].number, -3.0);
  EXPECT_EQ(*items[2].number, 13.25);
  EXPECT_EQ(*items[3].number, 256.0);
  EXPECT_EQ(*items[4].number, 52.0);
  // Not a focal-length key: none found.
  EXPECT_FALSE(FindFocalLength35mm(items).has_value());
  // Out-of-range values are not taken.
  EXPECT_FALSE(FindFocalLength35mm(ParseCameraMetadata(Box("moov", Meta({{kFocalKey, Signed16(0)}})))).has_value());
  EXPECT_TRUE(FindFocalLength35mm(ParseCameraMetadata(Box("moov", Meta({{"x.FocalLengthIn35mmFilm", Text("35")}})))));
  // ... and are found to be warned of, with their key and value; a valid one leaves nothing to warn of.
  const std::optional<CameraMetadataItem> zero =
      FindInvalidFocalLength35mm(ParseCameraMetadata(Box("moov", Meta({{kFocalKey, Signed16(0)}}))));
  ASSERT_TRUE(zero.has_value());
  EXPECT_EQ(zero->key, kFocalKey);
  EXPECT_EQ(zero->value, "0");
  EXPECT_FALSE(FindInvalidFocalLength35mm(ParseCameraMetadata(Box("moov", Meta({{kFocalKey, Signed16(26)}})))));
  EXPECT_FALSE(FindInvalidFocalLength35mm(items));
}

TEST(CameraMetadata, ReadsTheFileWhereverMoovIs) {
  test::TempDir dir;
  for (const bool moov_last : {false, true}) {
    const std::string path = dir / (moov_last ? "last.mov" : "first.mov");
    std::ofstream(path, std::ios::binary) << PhoneLikeFile(moov_last);
    const std::optional<Focal35mm> f = FindFocalLength35mm(ReadCameraMetadata(path));
    ASSERT_TRUE(f.has_value()) << path;
    EXPECT_EQ(f->millimetres, 26.0);
  }
  // 64-bit box sizes (an mdat over 4 GiB has one).
  const std::string large = dir / "large.mp4";
  std::ofstream(large, std::ios::binary) << LargeBox("mdat", std::string(100, 'y'))
                                         << LargeBox("moov", Meta({{kFocalKey, Float32(24)}}));
  ASSERT_TRUE(FindFocalLength35mm(ReadCameraMetadata(large)).has_value());
  EXPECT_EQ(FindFocalLength35mm(ReadCameraMetadata(large))->millimetres, 24.0);
  // Not a file, not a media file: nothing.
  EXPECT_TRUE(ReadCameraMetadata(dir / "missing.mp4").empty());
  const std::string text = dir / "notes.txt";
  std::ofstream(text) << "just some text, no boxes at all\n";
  EXPECT_TRUE(ReadCameraMetadata(text).empty());
}

TEST(CameraMetadata, EveryTruncationIsHandled) {
  const std::string good = PhoneLikeFile(false);
  size_t most = 0;
  for (size_t n = 0; n <= good.size(); n += 3) {
    const std::vector<CameraMetadataItem> items = ParseCameraMetadata(std::string_view(good).substr(0, n));
    most = std::max(most, items.size());
  }
  EXPECT_EQ(most, 3u);
  // A box whose size runs past its parent, and one of size 3 (< its header).
  std::string broken = good;
  broken[40] = '\x7f';
  EXPECT_LE(ParseCameraMetadata(broken).size(), 3u);
  EXPECT_TRUE(ParseCameraMetadata(U32(3) + "moov" + std::string(20, '\0')).empty());
}

}  // namespace
}  // namespace plcr
