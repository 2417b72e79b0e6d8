// manifest.csv reader: the CSV of util/csv.h (RFC 4180-style, fields trimmed).
// Columns are found by name in the header row (case-insensitive).
#include "io/manifest.h"

#include "util/option_names.h"
#include "util/csv.h"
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

std::string Lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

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
        throw InputError(FileLine(path, header.line), std::string("expected one column '") + kRequired[r] +
                                                          "' in the header, got two (" + std::to_string(column[r] + 1) +
                                                          " and " + std::to_string(c + 1) + ")");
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
                     "expected the header to name the columns category, role, subject, trial; missing " + missing);
  }

  std::vector<ManifestEntry> entries;
  CsvRecord row;
  while (reader.Next(&row)) {
    if (row.fields.size() != header.fields.size()) {
      throw InputError(FileLine(path, row.line), "expected " + std::to_string(header.fields.size()) +
                                                     " fields (as in the header), got " +
                                                     std::to_string(row.fields.size()));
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

std::vector<ManifestEntry> ReadManifest(const std::string& path) { return ParseManifest(ReadFileToString(path), path); }

std::string FindManifest(const std::string& data_dir, const std::string& given) {
  namespace fs = std::filesystem;
  if (!given.empty()) return given;
  for (const fs::path& candidate : {fs::path(data_dir) / "manifest.csv", fs::path(data_dir) / ".." / "manifest.csv"})
    if (fs::exists(candidate)) return candidate.string();
  throw OptionError(OptionName("data.manifest"),
                    "not given, and there is no manifest.csv in " + data_dir + " or its parent");
}

}  // namespace plcr
