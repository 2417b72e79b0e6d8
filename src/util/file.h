// Whole-file reads with clear errors, and atomic writes (temporary name, then
// rename), so a failed run never leaves something that looks complete.
#pragma once

#include <string>

namespace plcr {

// Throws InputError naming the path: missing, a directory, unreadable.
std::string ReadFileToString(const std::string& path);
// Writes path + ".tmp-<pid>" then renames it over path; throws InputError on failure.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace plcr
