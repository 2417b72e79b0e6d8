// Comparing a clustering with the truth (the LRR and spectral tests).
#pragma once

#include <algorithm>
#include <numeric>
#include <vector>

namespace plcr::test {

// Best accuracy over all label permutations.
inline double ClusteringAccuracy(const std::vector<int>& labels, const std::vector<int>& truth, int k) {
  std::vector<int> perm(k);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 0;
  do {
    int hits = 0;
    for (size_t i = 0; i < labels.size(); ++i) hits += perm[labels[i]] == truth[i];
    best = std::max(best, static_cast<double>(hits) / labels.size());
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace plcr::test
