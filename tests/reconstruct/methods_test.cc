// The methods table (reconstruct/methods.h): the lists drawn from it name
// only methods that ReconstructOptionsForMethod takes, each once.
#include "reconstruct/methods.h"

#include "reconstruct/reconstruct.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace plcr {
namespace {

void ExpectKnownAndDistinct(const std::vector<std::string>& names, const std::string& list) {
  std::set<std::string> seen;
  for (const std::string& name : names) {
    ReconstructOptions options;
    EXPECT_TRUE(ReconstructOptionsForMethod(name, &options)) << list << ": " << name;
    EXPECT_TRUE(seen.insert(name).second) << list << ": " << name << " twice";
  }
  EXPECT_FALSE(names.empty()) << list;
}

TEST(Methods, ListsFromTheTableNameKnownMethodsOnce) {
  ExpectKnownAndDistinct(ComparedMethodNames(), "compared");
  ExpectKnownAndDistinct(ComparedMethodRows(), "compared rows");
  ExpectKnownAndDistinct(NoiseMethodNames(), "noise");
  // The default is compared under its alias, last; the noise rows start with it.
  const std::vector<std::string> rows = ComparedMethodRows();
  EXPECT_EQ(rows.back(), "default");
  for (const std::string& r : rows) EXPECT_NE(r, DefaultMethodName());
  EXPECT_EQ(NoiseMethodNames().front(), "default");
  EXPECT_EQ(NoiseMethodNames(), (std::vector<std::string>{"default", "sparse_hybrid", "ramakrishna"}))
      << "the Table 5 rows of docs/results.md";
  EXPECT_EQ(JoinMethodNames({"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(JoinMethodNames({}), "");
}

}  // namespace
}  // namespace plcr
