// Words and numbers in messages and outputs: counts with their noun in the
// right number, fixed-point numbers without a "-0.000", text for markup.
#pragma once

#include <cstdint>
#include <string>

namespace plcr {

// "1 track", "2 tracks", "0 tracks": n and the noun, plural unless n is 1
// (plural: the noun + "s" unless given).
std::string Plural(int64_t n, const std::string& noun, const std::string& plural = "");

// v with `decimals` digits after the point, as fmt's {:.Nf}, but a value that
// rounds to zero is "0.000...", never "-0.000..." (a sign that is only noise).
std::string FormatFixed(double v, int decimals);

// text with & < > " ' as entities (&#39; for the quote), safe as HTML or XML
// text and attribute values (report.html, the eval's SVG figures).
std::string EscapeMarkup(const std::string& text);

}  // namespace plcr
