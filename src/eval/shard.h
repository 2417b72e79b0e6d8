// `plcr eval --shard I/N` and `plcr eval --merge`: a shard runs every N-th round
// of the protocol (RunEvaluation with EvalOptions::shard_index/shard_count) and
// its JSON carries, under "shard", the exact sums of its rounds; merging the
// shards' JSON gives the EvalReport of the whole protocol, whose tables
// (FormatMarkdown, ToJson) are those of an unsharded run but for the timings.
#pragma once

#include "eval/protocol.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace plcr {

// ToJson(report) plus "shard": {index, count, planned_rounds, round_indices,
// options, the raw sums per method and cell, per joint, anchor counts, timings}.
nlohmann::json ShardToJson(const EvalReport& report);

struct MergedEval {
  EvalReport report;
  nlohmann::json train_options;  // the shards' protocol.train_options (ToJson writes report.options.train)
  // ToJson(report) with the shards' training options.
  nlohmann::json ToJson() const;
};

// Merges the JSON of shards 0..N-1 (each a ShardToJson; paths name them in
// errors). Throws InputError naming the file and field when one is not a shard,
// the shards are of different protocols or options, or a round is missing or twice.
MergedEval MergeShards(const std::vector<nlohmann::json>& shards, const std::vector<std::string>& paths);

}  // namespace plcr
