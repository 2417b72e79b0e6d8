// Small statistics of plain numbers.
#pragma once

#include <vector>

namespace plcr {

// The q-quantile (q in [0, 1], linear between the nearest ranks) of values; 0
// for none.
double Quantile(std::vector<double> values, double q);

}  // namespace plcr
