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
};

// Every preset, in the order the comparisons list them. Besides these,
// ReconstructOptionsForMethod takes "plcr_lambda_<v>" (plcr with lambda = v)
// and "default" (DefaultMethodName()).
const std::vector<MethodPreset>& MethodPresets();

// The names of the presets with `compared` set, in the table's order.
std::vector<std::string> ComparedMethodNames();

}  // namespace plcr
