// The one CSV reader of plcr (manifest.csv, the keypoint CSV): RFC 4180-style
// (double-quoted fields may hold commas, "" escapes and line breaks), LF or
// CRLF, a UTF-8 byte order mark skipped, blank lines skipped, every field
// trimmed of blanks (space, tab, CR, VT, FF); optionally lines whose first
// non-blank character is '#' skipped as comments (plcr batch's manifest).
// Errors are InputErrors naming path:line.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace plcr {

struct CsvRecord {
  std::vector<std::string> fields;
  int line = 0;  // line where the record starts
};

// A field as a CSV writer puts it (batch_summary.csv): in double quotes, a '"' doubled, when it holds a comma, a
// quote or a line break; else as it is. CsvReader reads it back (but for blanks at its ends, which it trims).
std::string CsvField(std::string_view value);

// Reads records from text (not copied: it must outlive the reader).
class CsvReader {
 public:
  CsvReader(std::string_view text, const std::string& path, bool skip_comment_lines = false);
  // Next non-blank record; false at the end of the text.
  bool Next(CsvRecord* record);

 private:
  // Reads one field and leaves pos_ at the ',' or '\n' after it (or the end).
  std::string ReadField(bool* quoted);

  std::string_view text_;
  std::string path_;
  size_t pos_ = 0;
  int line_ = 1;
  bool skip_comment_lines_ = false;
};

}  // namespace plcr
