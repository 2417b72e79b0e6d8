// manifest.csv of the CMU data: category, role, subject, trial (+ optional
// columns). Header required; columns found by name, in any order.
#pragma once

#include <string>
#include <vector>

namespace plcr {

struct ManifestEntry {
  std::string category;  // walking, running, jumping, boxing, climbing
  std::string role;      // main, opt
  std::string subject;   // "02"
  std::string trial;     // "02_01" (file <trial>.bvh)
  int line = 0;          // line in the manifest, for messages
};

std::vector<ManifestEntry> ReadManifest(const std::string& path);

// `given` if not empty, else data_dir/manifest.csv or data_dir/../manifest.csv;
// throws OptionError("--manifest") when there is none.
std::string FindManifest(const std::string& data_dir, const std::string& given);
std::vector<ManifestEntry> ParseManifest(const std::string& text, const std::string& path);

}  // namespace plcr
