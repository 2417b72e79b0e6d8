#include "util/stats.h"

#include <algorithm>
#include <cmath>

namespace plcr {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const double rank = q * static_cast<double>(v.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(rank));
  std::nth_element(v.begin(), v.begin() + below, v.end());
  const double low = v[below];
  if (below + 1 >= v.size()) return low;
  const double high = *std::min_element(v.begin() + below + 1, v.end());
  return low + (rank - static_cast<double>(below)) * (high - low);
}

}  // namespace plcr
