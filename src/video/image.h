// A packed 8-bit BGR image (row stride = 3 * width), the currency between the
// decoder, the renderer and the encoder. No OpenCV or libav types here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace plcr {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> bgr;  // width * height * 3 bytes, row-major, B G R

  Image() = default;
  Image(int w, int h, uint8_t fill = 0) : width(w), height(h), bgr(static_cast<size_t>(w) * h * 3, fill) {}
  bool empty() const { return width <= 0 || height <= 0; }
  uint8_t* row(int y) { return bgr.data() + static_cast<size_t>(y) * width * 3; }
  const uint8_t* row(int y) const { return bgr.data() + static_cast<size_t>(y) * width * 3; }
};

}  // namespace plcr
