#include "util/error.h"

#include <cstdio>
#include <cstdlib>

namespace plcr {

std::string PrintableText(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  const auto* bytes = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  auto escape = [&](unsigned char b) {
    static const char kHex[] = "0123456789abcdef";
    out += "\\x";
    out += kHex[b >> 4];
    out += kHex[b & 15];
  };
  for (size_t i = 0; i < n;) {
    const unsigned char b = bytes[i];
    if (b < 0x80) {
      if ((b < 0x20 && b != '\t') || b == 0x7f)
        escape(b);
      else
        out += static_cast<char>(b);
      ++i;
      continue;
    }
    // The length of a well-formed UTF-8 sequence starting here (RFC 3629:
    // no overlong forms, no surrogates, at most U+10FFFF), or 0.
    size_t len = 0;
    unsigned char lo = 0x80, hi = 0xbf;  // the second byte's range
    if (b >= 0xc2 && b <= 0xdf)
      len = 2;
    else if (b >= 0xe0 && b <= 0xef) {
      len = 3;
      if (b == 0xe0) lo = 0xa0;
      if (b == 0xed) hi = 0x9f;
    } else if (b >= 0xf0 && b <= 0xf4) {
      len = 4;
      if (b == 0xf0) lo = 0x90;
      if (b == 0xf4) hi = 0x8f;
    }
    bool ok = len > 0 && i + len <= n;
    for (size_t k = 1; ok && k < len; ++k) {
      const unsigned char c = bytes[i + k];
      ok = k == 1 ? (c >= lo && c <= hi) : (c >= 0x80 && c <= 0xbf);
    }
    // C1 controls (U+0080..U+009F) are invisible too.
    if (ok && len == 2 && b == 0xc2 && bytes[i + 1] < 0xa0) ok = false;
    if (!ok) {
      escape(b);
      ++i;
      continue;
    }
    out.append(text, i, len);
    i += len;
  }
  return out;
}

InputError::InputError(std::string where, const std::string& what)
    : std::runtime_error(PrintableText(where.empty() ? what : where + ": " + what)), where_(std::move(where)) {}

std::string FileLine(const std::string& path, int64_t line) {
  if (line <= 0) return path;
  return path + ":" + std::to_string(line);
}

void CheckFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "plcr: internal error (a bug, please report): %s:%d: check failed: %s%s%s\n", file, line, expr,
               msg.empty() ? "" : ": ", msg.c_str());
  std::abort();
}

}  // namespace plcr
