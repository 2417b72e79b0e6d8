// The named reconstruction methods: one table of presets, used by
// ReconstructOptionsForMethod (reconstruct.h), the CLI's --method help, the
// eval and bench method lists and the tests. Eigen only.
#pragma once

#include <string>
#include <vector>

namespace plcr {

struct ReconstructOptions;

struct MethodPreset {
  const char* name;
  const char* description;
  void (*apply)(ReconstructOptions* options);  // from ReconstructOptions{}
  bool compared;  // in the method comparisons (plcr eval's Table 2 methods, plcr bench's default list)
  // > 0: plcr eval runs it at every noise level by default (Table 5), in
  // this order after "default".
  int noise_row = 0;
};

// Every preset, in the order the comparisons list them. Besides these,
// ReconstructOptionsForMethod takes "plcr_lambda_<v>" (plcr with lambda = v)
// and "default" (DefaultMethodName()).
const std::vector<MethodPreset>& MethodPresets();

// The names of the presets with `compared` set, in the table's order.
std::vector<std::string> ComparedMethodNames();

// ComparedMethodNames with the default's under the name "default", last:
// plcr eval's default method rows.
std::vector<std::string> ComparedMethodRows();

// plcr eval's default noise methods: "default", then the presets with a
// noise_row, in its order.
std::vector<std::string> NoiseMethodNames();

// A "key=value" override of a method spec ("plcr_prior:E=12:sigma=2"):
// the key, a value it takes, and the ReconstructOptions field it sets.
struct MethodOverrideKey {
  const char* key;
  const char* example;
  const char* field;
};

// Every override key ReconstructOptionsForMethod takes, from the one table
// its parser is made from (methods.cc).
std::vector<MethodOverrideKey> MethodOverrideKeys();

// "E, lambda, sigma, ...": the keys joined, for help texts and messages.
std::string MethodOverrideKeyList();

// "a, b, c": names joined for a --help text.
std::string JoinMethodNames(const std::vector<std::string>& names);

}  // namespace plcr
