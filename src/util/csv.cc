#include "util/csv.h"

#include "util/error.h"

namespace plcr {

std::string CsvField(std::string_view value) {
  if (value.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(value);
  std::string quoted = "\"";
  for (char c : value) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && IsBlank(s[b])) ++b;
  while (e > b && IsBlank(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

}  // namespace

CsvReader::CsvReader(std::string_view text, const std::string& path, bool skip_comment_lines)
    : text_(text), path_(path), skip_comment_lines_(skip_comment_lines) {
  if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
      static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF) {
    pos_ = 3;
  }
}

bool CsvReader::Next(CsvRecord* record) {
  while (pos_ < text_.size()) {
    if (skip_comment_lines_) {
      size_t p = pos_;
      while (p < text_.size() && IsBlank(text_[p])) ++p;
      if (p < text_.size() && text_[p] == '#') {
        const size_t end = text_.find('\n', p);
        pos_ = end == std::string_view::npos ? text_.size() : end + 1;
        ++line_;
        continue;
      }
    }
    record->fields.clear();
    record->line = line_;
    bool blank = true;  // one unquoted field of whitespace only
    while (true) {
      bool quoted = false;
      std::string field = ReadField(&quoted);
      if (quoted || !field.empty()) blank = false;
      record->fields.push_back(std::move(field));
      if (pos_ < text_.size() && text_[pos_] == ',') {
        blank = false;
        ++pos_;
        continue;
      }
      // End of line or of the text.
      if (pos_ < text_.size()) {
        ++pos_;  // the '\n'
        ++line_;
      }
      break;
    }
    if (!blank) return true;
  }
  return false;
}

std::string CsvReader::ReadField(bool* quoted) {
  while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  if (pos_ < text_.size() && text_[pos_] == '"') {
    *quoted = true;
    const int open_line = line_;
    ++pos_;
    std::string value;
    while (true) {
      if (pos_ >= text_.size()) {
        throw InputError(FileLine(path_, open_line),
                         "expected a closing '\"' for the quoted field opened on this line, got the end "
                         "of the file");
      }
      const char c = text_[pos_++];
      if (c == '"') {
        if (pos_ < text_.size() && text_[pos_] == '"') {
          value += '"';
          ++pos_;
          continue;
        }
        break;
      }
      if (c == '\n') ++line_;
      value += c;
    }
    while (pos_ < text_.size() && IsBlank(text_[pos_])) ++pos_;
    if (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '\n') {
      throw InputError(FileLine(path_, line_), std::string("expected ',' or the end of the line after a "
                                                           "closing '\"', got '") +
                                                   text_[pos_] + "'");
    }
    return Trim(value);
  }
  *quoted = false;
  const size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '\n') ++pos_;
  return Trim(text_.substr(start, pos_ - start));
}

}  // namespace plcr
