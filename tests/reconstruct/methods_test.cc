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

// The override keys come from one table: each parses with its example value,
// refuses a value of no kind, and the "unknown key" message lists them all.
TEST(Methods, EveryOverrideKeyOfTheTableParses) {
  const std::vector<MethodOverrideKey> keys = MethodOverrideKeys();
  std::set<std::string> seen;
  for (const MethodOverrideKey& k : keys) {
    EXPECT_TRUE(seen.insert(k.key).second) << k.key << " twice";
    ReconstructOptions options;
    std::string why;
    const std::string spec = std::string("plcr:") + k.key + "=" + k.example;
    EXPECT_TRUE(ReconstructOptionsForMethod(spec, &options, &why)) << spec << ": " << why;
    const std::string bad = std::string("plcr:") + k.key + "=not_a_value";
    EXPECT_FALSE(ReconstructOptionsForMethod(bad, &options, &why)) << bad;
    EXPECT_NE(why.find(k.key), std::string::npos) << why;
  }
  for (const char* key : {"E", "lambda", "warm_other_anchors", "warm_other_free", "warm_both"})
    EXPECT_TRUE(seen.count(key)) << key;
  ReconstructOptions options;
  std::string why;
  EXPECT_FALSE(ReconstructOptionsForMethod("plcr:nokey=1", &options, &why));
  EXPECT_NE(why.find("unknown key 'nokey'"), std::string::npos) << why;
  EXPECT_NE(why.find(MethodOverrideKeyList()), std::string::npos) << why;
}

// An override sets its field: the warm keys the old documented list missed.
TEST(Methods, WarmOtherOverridesSetTheirFields) {
  ReconstructOptions options;
  ASSERT_TRUE(ReconstructOptionsForMethod("plcr:warm_other_anchors=2:warm_other_free=3:warm_both=1", &options));
  EXPECT_EQ(options.warm_other_anchors, 2);
  EXPECT_EQ(options.warm_other_free, 3);
  EXPECT_TRUE(options.warm_both_torso_cameras);
}

}  // namespace
}  // namespace plcr
