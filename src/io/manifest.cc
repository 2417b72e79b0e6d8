// manifest.csv reader: RFC 4180-style CSV (double-quoted fields may hold
// commas, "" escapes and line breaks), LF or CRLF, blank lines skipped, every
// field trimmed. Columns are found by name in the header row (case-insensitive).
#include "io/manifest.h"

#include "util/error.h"
#include "util/file.h"

#include <filesystem>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string_view>

namespace plcr {
namespace {

struct CsvRecord {
  std::vector<std::string> fields;
  int line = 0;  // line where the record starts
};

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && IsBlank(s[b])) ++b;
  while (e > b && IsBlank(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

std::string Lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

class CsvReader {
 public:
  CsvReader(std::string_view text, const std::string& path) : text_(text), path_(path) {
    if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
        static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF) {
      pos_ = 3;
    }
  }

  // Next non-blank record; false at the end of the text.
  bool Next(CsvRecord* record) {
    while (pos_ < text_.size()) {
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

 private:
  // Reads one field and leaves pos_ at the ',' or '\n' after it (or the end).
  std::string ReadField(bool* quoted) {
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

  std::string_view text_;
  const std::string& path_;
  size_t pos_ = 0;
  int line_ = 1;
};


}  // namespace

std::vector<ManifestEntry> ParseManifest(const std::string& text, const std::string& path) {
  static constexpr std::array<const char*, 4> kRequired = {"category", "role", "subject", "trial"};
  CsvReader reader(text, path);
  CsvRecord header;
  if (!reader.Next(&header)) {
    throw InputError(FileLine(path, 0),
                     "expected a header row naming the columns category, role, subject, trial; the file is "
                     "empty");
  }
  std::array<int, kRequired.size()> column;
  column.fill(-1);
  for (size_t c = 0; c < header.fields.size(); ++c) {
    const std::string name = Lower(header.fields[c]);
    for (size_t r = 0; r < kRequired.size(); ++r) {
      if (name != kRequired[r]) continue;
      if (column[r] >= 0) {
        throw InputError(FileLine(path, header.line),
                         std::string("expected one column '") + kRequired[r] + "' in the header, got two (" +
                             std::to_string(column[r] + 1) + " and " + std::to_string(c + 1) + ")");
      }
      column[r] = static_cast<int>(c);
    }
  }
  std::string missing;
  for (size_t r = 0; r < kRequired.size(); ++r) {
    if (column[r] >= 0) continue;
    if (!missing.empty()) missing += ", ";
    missing += std::string("'") + kRequired[r] + "'";
  }
  if (!missing.empty()) {
    throw InputError(FileLine(path, header.line),
                     "expected the header to name the columns category, role, subject, trial; missing " +
                         missing);
  }

  std::vector<ManifestEntry> entries;
  CsvRecord row;
  while (reader.Next(&row)) {
    if (row.fields.size() != header.fields.size()) {
      throw InputError(FileLine(path, row.line),
                       "expected " + std::to_string(header.fields.size()) +
                           " fields (as in the header), got " + std::to_string(row.fields.size()));
    }
    for (size_t r = 0; r < kRequired.size(); ++r) {
      if (row.fields[static_cast<size_t>(column[r])].empty()) {
        throw InputError(FileLine(path, row.line),
                         std::string("expected a value in column '") + kRequired[r] + "', got an empty field");
      }
    }
    ManifestEntry e;
    e.category = std::move(row.fields[static_cast<size_t>(column[0])]);
    e.role = std::move(row.fields[static_cast<size_t>(column[1])]);
    e.subject = std::move(row.fields[static_cast<size_t>(column[2])]);
    e.trial = std::move(row.fields[static_cast<size_t>(column[3])]);
    e.line = row.line;
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<ManifestEntry> ReadManifest(const std::string& path) {
  return ParseManifest(ReadFileToString(path), path);
}

std::string FindManifest(const std::string& data_dir, const std::string& given) {
  namespace fs = std::filesystem;
  if (!given.empty()) return given;
  for (const fs::path& candidate : {fs::path(data_dir) / "manifest.csv", fs::path(data_dir) / ".." / "manifest.csv"})
    if (fs::exists(candidate)) return candidate.string();
  throw OptionError("--manifest", "not given, and there is no manifest.csv in " + data_dir + " or its parent");
}

}  // namespace plcr
