// plcr eval --shard I/N + --merge: the merged shards give the tables of the
// unsharded run (but for the timings), on a synthetic leave-one-subject-out set.
#include "eval/protocol.h"
#include "eval/shard.h"
#include "skeleton/synthetic.h"
#include "util/error.h"
#include "../common/synthetic_eval.h"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

namespace plcr {
namespace {

// The Markdown without its timing lines (median/p95 and wall time).
std::string WithoutTimings(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line, out;
  bool timing = false;
  while (std::getline(in, line)) {
    if (line.rfind("Timing per reconstruction", 0) == 0) timing = true;
    if (line.rfind("Eval wall time", 0) == 0) continue;
    if (!timing) out += line + "\n";
  }
  return out;
}

TEST(EvalShard, MergedShardsEqualTheUnshardedRun) {
  const Dataset data = test::SyntheticEvalSet();
  const EvalReport full = RunEvaluation(data, data, test::SmallEvalOptions());
  ASSERT_EQ(full.rounds.size(), 3u);
  std::vector<nlohmann::json> shards;
  std::vector<std::string> names;
  for (int i = 0; i < 2; ++i) {
    EvalOptions o = test::SmallEvalOptions();
    o.shard_index = i;
    o.shard_count = 2;
    const EvalReport part = RunEvaluation(data, data, o);
    EXPECT_EQ(part.rounds.size(), i == 0 ? 2u : 1u);  // rounds 0, 2 and round 1
    // Through text, as the files go.
    shards.push_back(nlohmann::json::parse(ShardToJson(part).dump()));
    names.push_back("shard" + std::to_string(i) + ".json");
  }
  // In any order.
  std::swap(shards[0], shards[1]);
  std::swap(names[0], names[1]);
  const MergedEval merged = MergeShards(shards, names);
  const std::string a = WithoutTimings(FormatMarkdown(full)), b = WithoutTimings(FormatMarkdown(merged.report));
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find("rec_rate"), std::string::npos);
  // JSON: every count equal, every figure equal to 1e-12 (sums of one round
  // are added in another order when the threads merge them).
  nlohmann::json ja = ToJson(full), jb = merged.ToJson();
  for (nlohmann::json* j : {&ja, &jb}) {
    j->erase("timing");
    (*j)["protocol"].erase("wall_seconds");
    for (auto& r : (*j)["protocol"]["rounds"]) r.erase("train_seconds");
  }
  const nlohmann::json patch = nlohmann::json::diff(ja, jb);
  for (const nlohmann::json& op : patch) {
    ASSERT_EQ(op["op"], "replace") << op.dump();
    const double x = ja.at(nlohmann::json::json_pointer(op["path"].get<std::string>())).get<double>();
    const double y = op["value"].get<double>();
    EXPECT_NEAR(x, y, 1e-12 * std::max(1.0, std::abs(x))) << op["path"];
  }
  EXPECT_EQ(ja["protocol"]["rounds"], jb["protocol"]["rounds"]);
  EXPECT_EQ(ja["methods"]["default"]["all"]["poses"], jb["methods"]["default"]["all"]["poses"]);
}

TEST(EvalShard, AMissingOrRepeatedShardIsRefused) {
  const Dataset data = test::SyntheticEvalSet();
  EvalOptions o = test::SmallEvalOptions();
  o.methods = {"sparse"};
  o.noise = {0};
  o.shard_count = 2;
  const nlohmann::json s0 = ShardToJson(RunEvaluation(data, data, o));
  try {
    MergeShards({s0}, {"s0.json"});
    FAIL() << "a missing shard was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("shard 1/2 is missing"), std::string::npos) << e.what();
  }
  try {
    MergeShards({s0, s0}, {"a.json", "b.json"});
    FAIL() << "a repeated shard was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.json"), std::string::npos) << e.what();
  }
  nlohmann::json other = s0;
  other["shard"]["index"] = 1;
  other["shard"]["options"]["seed"] = 2;
  try {
    MergeShards({s0, other}, {"a.json", "b.json"});
    FAIL() << "shards of different seeds were merged";
  } catch (const InputError& e) {
    // The option by name, with both values (not only "options differ").
    const std::string expected =
        "b.json: field 'options.seed': 2 here, " + s0["shard"]["options"]["seed"].dump() + " in a.json";
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  EvalOptions bad = test::SmallEvalOptions();
  bad.shard_index = 2;
  bad.shard_count = 2;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("eval.shard"), std::string::npos);
}

}  // namespace
}  // namespace plcr
