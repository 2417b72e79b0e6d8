// QuickTime metadata of a video file: an ISO base media box walker (no
// libav), see camera_metadata.h.
#include "io/camera_metadata.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace plcr {
namespace {

constexpr uint64_t kMaxMoovBytes = uint64_t{64} << 20;
constexpr int kMaxDepth = 8;  // moov/trak/meta/ilst/item/data is 5 deep

uint32_t Be32(std::string_view b, size_t at) {
  return (uint32_t{static_cast<uint8_t>(b[at])} << 24) | (uint32_t{static_cast<uint8_t>(b[at + 1])} << 16) |
         (uint32_t{static_cast<uint8_t>(b[at + 2])} << 8) | uint32_t{static_cast<uint8_t>(b[at + 3])};
}

uint64_t Be64(std::string_view b, size_t at) { return (uint64_t{Be32(b, at)} << 32) | Be32(b, at + 4); }

constexpr uint32_t FourCc(const char (&s)[5]) {
  return (uint32_t{static_cast<uint8_t>(s[0])} << 24) | (uint32_t{static_cast<uint8_t>(s[1])} << 16) |
         (uint32_t{static_cast<uint8_t>(s[2])} << 8) | uint32_t{static_cast<uint8_t>(s[3])};
}

// A box header: size (with the header; 0 = to the end of what holds it),
// type, and the header's own length (8, or 16 with a 64-bit size).
struct BoxHeader {
  uint64_t size = 0;
  uint32_t type = 0;
  uint64_t length = 8;
};

// The header at the start of head (8 bytes, or 16 when head holds them and
// the size field is 1); nullopt when it does not fit or is smaller than itself.
std::optional<BoxHeader> ParseBoxHeader(std::string_view head) {
  if (head.size() < 8) return std::nullopt;
  BoxHeader h{Be32(head, 0), Be32(head, 4), 8};
  if (h.size == 1) {
    if (head.size() < 16) return std::nullopt;
    h.size = Be64(head, 8);
    h.length = 16;
  }
  if (h.size != 0 && h.size < h.length) return std::nullopt;
  return h;
}

struct Box {
  uint32_t type = 0;
  std::string_view payload;
};

// The boxes one after the other in bytes; stops at the first that does not fit.
std::vector<Box> Children(std::string_view bytes) {
  std::vector<Box> boxes;
  size_t at = 0;
  while (const std::optional<BoxHeader> h = ParseBoxHeader(bytes.substr(at))) {
    const uint64_t size = h->size == 0 ? bytes.size() - at : h->size;  // 0: to the end
    if (size > bytes.size() - at) break;
    boxes.push_back({h->type, bytes.substr(at + h->length, static_cast<size_t>(size - h->length))});
    at += static_cast<size_t>(size);
  }
  return boxes;
}

std::optional<double> NumberOfText(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (end == text.c_str() || (end && *end != '\0') || !std::isfinite(v)) return std::nullopt;
  return v;
}

// One 'data' box's value (its payload: type indicator, locale, value).
void ReadData(std::string_view data, CameraMetadataItem* item) {
  if (data.size() < 8) return;
  const uint32_t type = Be32(data, 0) & 0xffffff;
  const std::string_view v = data.substr(8);
  switch (type) {
    case 1:  // UTF-8
    case 0:  // reserved: taken as text
      item->value.assign(v.data(), v.size());
      while (!item->value.empty() && item->value.back() == '\0') item->value.pop_back();
      item->number = NumberOfText(item->value);
      return;
    case 23:  // big-endian float32
      if (v.size() == 4) {
        const uint32_t bits = Be32(v, 0);
        float f;
        std::memcpy(&f, &bits, 4);
        item->number = f;
      }
      break;
    case 24:  // big-endian float64
      if (v.size() == 8) {
        const uint64_t bits = Be64(v, 0);
        double d;
        std::memcpy(&d, &bits, 8);
        item->number = d;
      }
      break;
    case 21:    // big-endian signed integer
    case 22: {  // unsigned
      if (v.empty() || v.size() > 8 || (v.size() & (v.size() - 1)) != 0) break;
      uint64_t u = 0;
      for (char c : v) u = (u << 8) | static_cast<uint8_t>(c);
      if (type == 21 && v.size() < 8 && (u >> (8 * v.size() - 1)) & 1) u |= ~uint64_t{0} << (8 * v.size());
      item->number = type == 21 ? static_cast<double>(static_cast<int64_t>(u)) : static_cast<double>(u);
      break;
    }
    default: return;
  }
  if (item->number && std::isfinite(*item->number))
    item->value = fmt::format("{:g}", *item->number);
  else
    item->number.reset();
}

// A 'meta' box: QuickTime's has its children at once, ISO's a version and
// flags first (then 'hdlr' is the first child either way).
void ReadMeta(std::string_view meta, bool in_track, std::vector<CameraMetadataItem>* items) {
  if (meta.size() >= 12 && Be32(meta, 4) != FourCc("hdlr") && Be32(meta, 8) == FourCc("hdlr")) meta.remove_prefix(4);
  std::vector<std::string> keys;
  std::string_view ilst;
  for (const Box& b : Children(meta)) {
    if (b.type == FourCc("keys")) {
      if (b.payload.size() < 8) continue;
      const uint32_t count = Be32(b.payload, 4);
      size_t at = 8;
      for (uint32_t k = 0; k < count && b.payload.size() - at >= 8; ++k) {
        const uint32_t size = Be32(b.payload, at);
        if (size < 8 || size > b.payload.size() - at) break;
        keys.emplace_back(b.payload.substr(at + 8, size - 8));
        at += size;
      }
    } else if (b.type == FourCc("ilst")) {
      ilst = b.payload;
    }
  }
  for (const Box& entry : Children(ilst)) {
    // The entry's type is the key's index, from 1.
    if (entry.type == 0 || entry.type > keys.size()) continue;
    for (const Box& data : Children(entry.payload)) {
      if (data.type != FourCc("data")) continue;
      CameraMetadataItem item;
      item.key = keys[entry.type - 1];
      item.in_track = in_track;
      ReadData(data.payload, &item);
      if (!item.value.empty()) items->push_back(std::move(item));
      break;
    }
  }
}

void Walk(std::string_view bytes, int depth, bool in_track, std::vector<CameraMetadataItem>* items) {
  if (depth > kMaxDepth) return;
  for (const Box& b : Children(bytes)) {
    if (b.type == FourCc("meta"))
      ReadMeta(b.payload, in_track, items);
    else if (b.type == FourCc("trak"))
      Walk(b.payload, depth + 1, true, items);
    else if (b.type == FourCc("udta"))
      Walk(b.payload, depth + 1, in_track, items);
  }
}

}  // namespace

std::vector<CameraMetadataItem> ParseCameraMetadata(std::string_view file_bytes) {
  std::vector<CameraMetadataItem> items;
  for (const Box& b : Children(file_bytes))
    if (b.type == FourCc("moov")) Walk(b.payload, 0, false, &items);
  return items;
}

std::vector<CameraMetadataItem> ReadCameraMetadata(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) return {};
  uint64_t at = 0;
  for (int boxes = 0; boxes < 1000; ++boxes) {
    char head[16];
    if (std::fseek(file.get(), static_cast<long>(at), SEEK_SET) != 0) break;
    const std::optional<BoxHeader> h = ParseBoxHeader(std::string_view(head, std::fread(head, 1, 16, file.get())));
    if (!h) break;
    if (h->type == FourCc("moov")) {
      // size 0: to the end of the file (at most kMaxMoovBytes of it are read).
      const uint64_t payload = h->size == 0 ? kMaxMoovBytes : h->size - h->length;
      if (payload > kMaxMoovBytes || std::fseek(file.get(), static_cast<long>(at + h->length), SEEK_SET) != 0) break;
      std::string moov(static_cast<size_t>(payload), '\0');
      moov.resize(std::fread(moov.data(), 1, moov.size(), file.get()));
      std::vector<CameraMetadataItem> items;
      Walk(moov, 0, false, &items);
      return items;
    }
    if (h->size == 0) break;  // the last box, and not the moov
    at += h->size;
  }
  return {};
}

namespace {

bool IsFocalLength35mmKey(const std::string& key) {
  auto ends_with = [&key](std::string_view suffix) {
    return key.size() >= suffix.size() && key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  return ends_with("focal_length.35mm_equivalent") || ends_with("FocalLengthIn35mmFilm");
}

bool IsValidFocalLength35mm(const CameraMetadataItem& item) {
  return item.number && *item.number >= kMinFocalLength35mm && *item.number <= kMaxFocalLength35mm;
}

}  // namespace

std::optional<Focal35mm> FindFocalLength35mm(const std::vector<CameraMetadataItem>& items) {
  for (const CameraMetadataItem& item : items)
    if (IsFocalLength35mmKey(item.key) && IsValidFocalLength35mm(item)) return Focal35mm{*item.number, item.key};
  return std::nullopt;
}

std::optional<CameraMetadataItem> FindInvalidFocalLength35mm(const std::vector<CameraMetadataItem>& items) {
  if (FindFocalLength35mm(items)) return std::nullopt;
  for (const CameraMetadataItem& item : items)
    if (IsFocalLength35mmKey(item.key)) return item;
  return std::nullopt;
}

}  // namespace plcr
