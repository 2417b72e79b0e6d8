#include "eval/shard.h"

#include "util/option_names.h"
#include "util/error.h"

#include <fmt/format.h>

#include <set>

namespace plcr {
namespace {

using nlohmann::json;

// Where two JSON values first differ: the dotted path of the innermost field
// ("options.seed", "methods[1]") and both values as JSON text ("none" where
// one has no such field).
struct Difference {
  std::string field, first, here;
};
Difference FirstDifference(const json& first, const json& here, const std::string& field) {
  auto text = [](const json& v) { return v.is_null() ? std::string("none") : v.dump(); };
  if (first.is_object() && here.is_object()) {
    for (auto it = here.begin(); it != here.end(); ++it) {
      const std::string key = field.empty() ? it.key() : field + "." + it.key();
      if (!first.contains(it.key())) return {key, "none", text(it.value())};
      if (first.at(it.key()) != it.value()) return FirstDifference(first.at(it.key()), it.value(), key);
    }
    for (auto it = first.begin(); it != first.end(); ++it)
      if (!here.contains(it.key()))
        return {field.empty() ? it.key() : field + "." + it.key(), text(it.value()), "none"};
  }
  if (first.is_array() && here.is_array() && first.size() == here.size()) {
    for (size_t i = 0; i < first.size(); ++i)
      if (first[i] != here[i]) return FirstDifference(first[i], here[i], fmt::format("{}[{}]", field, i));
  }
  return {field, text(first), text(here)};
}

json SumsToJson(const ErrorSums& s) {
  return json::array({s.error_sum, s.mean_joint_sum, s.pa_mpjpe_sum, s.hits, s.poses, s.failures});
}

ErrorSums SumsFromJson(const json& j) {
  ErrorSums s;
  s.error_sum = j.at(0).get<double>();
  s.mean_joint_sum = j.at(1).get<double>();
  s.pa_mpjpe_sum = j.at(2).get<double>();
  s.hits = j.at(3).get<int>();
  s.poses = j.at(4).get<int>();
  s.failures = j.at(5).get<int>();
  return s;
}

json CountsToJson(const std::map<int, int>& counts) {
  json j = json::object();
  for (const auto& [d, c] : counts) j[std::to_string(d)] = c;
  return j;
}

// What every shard of one run shares: the protocol, options, methods, cells.
json Identity(const json& shard) {
  json protocol = shard.at("protocol");
  for (const char* k : {"rounds", "wall_seconds", "test_poses"}) protocol.erase(k);
  return {{"protocol", protocol},
          {"options", shard.at("shard").at("options")},
          {"methods", shard.at("shard").at("methods")},
          {"noise_methods", shard.at("shard").at("noise_methods")},
          {"count", shard.at("shard").at("count")},
          {"planned_rounds", shard.at("shard").at("planned_rounds")},
          {"anchor_method", shard.at("anchor_method")}};
}

}  // namespace

json ShardToJson(const EvalReport& report) {
  json j = ToJson(report);
  const EvalOptions& o = report.options;
  json s;
  s["index"] = o.shard_index;
  s["count"] = o.shard_count;
  s["planned_rounds"] = report.planned_rounds;
  s["round_indices"] = json::array();
  for (const EvalRound& r : report.rounds) s["round_indices"].push_back(r.index);
  s["options"] = {{"protocol", o.protocol},
                  {"folds", o.folds},
                  {"pose_rate", o.pose_rate},
                  {"stride", o.stride},
                  {"seed", o.seed},
                  {"noise", o.noise},
                  {"max_poses_per_round", o.max_poses_per_round},
                  {"subject_height_px", o.subject_height_px},
                  {"threshold", o.threshold}};
  s["methods"] = report.methods;
  s["noise_methods"] = report.noise_methods;
  for (const auto& [m, cells] : report.by_round)
    for (const ErrorSums& e : cells) s["by_round"][m].push_back(SumsToJson(e));
  for (const auto& [m, levels] : report.noise_by_round)
    for (const auto& [k, cells] : levels)
      for (const ErrorSums& e : cells) s["noise_by_round"][m][k].push_back(SumsToJson(e));
  for (const auto& [m, joints] : report.per_joint_sum) s["per_joint_sum"][m] = joints;
  for (const auto& [m, t] : report.timing_us) s["timing_us"][m] = t;
  s["anchor_depth_count"] = CountsToJson(report.anchor_depth_count);
  s["node_path_distance_count"] = CountsToJson(report.node_path_distance_count);
  s["total_seconds"] = report.total_seconds;
  j["shard"] = s;
  return j;
}

json MergedEval::ToJson() const {
  json j = plcr::ToJson(report);
  j["protocol"]["train_options"] = train_options;
  return j;
}

namespace {

// The first shard fixes the run: its options, methods, cells and training options.
void ReadRunFromFirstShard(const json& j, const json& s, MergedEval* merged) {
  EvalReport& report = merged->report;
  const json& o = s.at("options");
  EvalOptions& opt = report.options;
  opt.protocol = o.at("protocol").get<std::string>();
  opt.folds = o.at("folds").get<int>();
  opt.pose_rate = o.at("pose_rate").get<double>();
  opt.stride = o.at("stride").get<int>();
  opt.seed = o.at("seed").get<uint64_t>();
  opt.noise = o.at("noise").get<std::vector<double>>();
  opt.max_poses_per_round = o.at("max_poses_per_round").get<int>();
  opt.subject_height_px = o.at("subject_height_px").get<double>();
  opt.threshold = o.at("threshold").get<double>();
  report.methods = s.at("methods").get<std::vector<std::string>>();
  report.noise_methods = s.at("noise_methods").get<std::vector<std::string>>();
  report.planned_rounds = s.at("planned_rounds").get<int>();
  report.categories = j.at("protocol").at("categories").get<std::vector<std::string>>();
  for (const json& c : j.at("protocol").at("cells"))
    report.cells.push_back({c.at("round").get<int>(), c.at("category").get<std::string>()});
  report.anchor_method = j.at("anchor_method").get<std::string>();
  merged->train_options = j.at("protocol").at("train_options");
  for (const std::string& m : report.methods) {
    report.by_round[m].assign(report.cells.size(), ErrorSums{});
    report.per_joint_sum[m].fill(0.0);
  }
}

// A shard's rounds into *rounds (each round in one shard only).
void ReadShardRounds(const json& j, const json& s, const std::string& path, int planned_rounds,
                     std::map<int, EvalRound>* rounds) {
  const json& round_list = j.at("protocol").at("rounds");
  const json& indices = s.at("round_indices");
  if (round_list.size() != indices.size())
    throw InputError(path, "field 'shard.round_indices': not one per protocol.rounds entry");
  for (size_t i = 0; i < indices.size(); ++i) {
    EvalRound r;
    r.index = indices[i].get<int>();
    const json& rj = round_list[i];
    r.category = rj.at("category").get<std::string>();
    r.subject = rj.at("subject").get<std::string>();
    r.name = rj.at("name").get<std::string>();
    r.train_poses = rj.at("train_poses").get<int>();
    r.test_poses = rj.at("test_poses").get<int>();
    r.train_seconds = rj.at("train_seconds").get<double>();
    if (r.index < 0 || r.index >= planned_rounds || !rounds->emplace(r.index, r).second)
      throw InputError(path,
                       fmt::format("field 'shard.round_indices': round {} is out of range or in two shards", r.index));
  }
}

// A shard's sums added to the report: errors per cell and joint, noise
// cells, timings, anchor depths and path distances, seconds.
void AddShardSums(const json& s, const std::string& path, EvalReport* report) {
  for (const std::string& m : report->methods) {
    const json& cells = s.at("by_round").at(m);
    if (cells.size() != report->cells.size())
      throw InputError(
          path, fmt::format("field 'shard.by_round.{}': {} cells, expected {}", m, cells.size(), report->cells.size()));
    for (size_t c = 0; c < cells.size(); ++c) report->by_round[m][c].Add(SumsFromJson(cells[c]));
    const json& joints = s.at("per_joint_sum").at(m);
    for (int l = 0; l < kNumJoints; ++l) report->per_joint_sum[m][static_cast<size_t>(l)] += joints.at(l).get<double>();
  }
  if (s.contains("noise_by_round"))
    for (auto mt = s["noise_by_round"].begin(); mt != s["noise_by_round"].end(); ++mt)
      for (auto kt = mt.value().begin(); kt != mt.value().end(); ++kt) {
        std::vector<ErrorSums>& into = report->noise_by_round[mt.key()][kt.key()];
        into.resize(report->cells.size());
        if (kt.value().size() != report->cells.size())
          throw InputError(path,
                           fmt::format("field 'shard.noise_by_round.{}.{}': wrong cell count", mt.key(), kt.key()));
        for (size_t c = 0; c < report->cells.size(); ++c) into[c].Add(SumsFromJson(kt.value()[c]));
      }
  if (s.contains("timing_us"))
    for (auto it = s["timing_us"].begin(); it != s["timing_us"].end(); ++it) {
      std::vector<double>& t = report->timing_us[it.key()];
      for (const json& v : it.value()) t.push_back(v.get<double>());
    }
  for (auto it = s.at("anchor_depth_count").begin(); it != s.at("anchor_depth_count").end(); ++it)
    report->anchor_depth_count[std::stoi(it.key())] += it.value().get<int>();
  for (auto it = s.at("node_path_distance_count").begin(); it != s.at("node_path_distance_count").end(); ++it)
    report->node_path_distance_count[std::stoi(it.key())] += it.value().get<int>();
  report->total_seconds += s.at("total_seconds").get<double>();
}

// Every shard and every round present once: the rounds into the report in index order.
void FinishMerge(const json& identity, const std::set<int>& shard_indices, const std::map<int, EvalRound>& rounds,
                 const std::vector<std::string>& paths, EvalReport* report) {
  const int count = identity.at("count").get<int>();
  for (int i = 0; i < count; ++i)
    if (!shard_indices.count(i))
      throw InputError(paths[0], fmt::format("shard {}/{} is missing from {}", i, count, OptionName("eval.merge")));
  if (static_cast<int>(rounds.size()) != report->planned_rounds)
    throw InputError(
        paths[0], fmt::format("the shards have {} of the protocol's {} rounds", rounds.size(), report->planned_rounds));
  for (const auto& [index, r] : rounds) {
    report->rounds.push_back(r);
    report->test_poses += r.test_poses;
  }
}

}  // namespace

MergedEval MergeShards(const std::vector<json>& shards, const std::vector<std::string>& paths) {
  if (shards.empty()) throw OptionError(OptionName("eval.merge"), "no shard files given");
  MergedEval merged;
  EvalReport& report = merged.report;
  json identity;
  std::set<int> shard_indices;
  std::map<int, EvalRound> rounds;  // index -> round
  for (size_t f = 0; f < shards.size(); ++f) {
    const json& j = shards[f];
    const std::string& path = paths.at(f);
    try {
      if (!j.is_object() || !j.contains("shard"))
        throw InputError(path, fmt::format("field 'shard': missing (not the {} of a sharded evaluation: {})",
                                           OptionName("eval.json"), OptionName("eval.shard")));
      const json& s = j.at("shard");
      const json id = Identity(j);
      if (f == 0) {
        identity = id;
        ReadRunFromFirstShard(j, s, &merged);
      } else if (id != identity) {
        const Difference d = FirstDifference(identity, id, "");
        throw InputError(path, fmt::format("field '{}': {} here, {} in {} (shards of different runs)", d.field, d.here,
                                           d.first, paths[0]));
      }
      const int index = s.at("index").get<int>();
      if (!shard_indices.insert(index).second)
        throw InputError(path, fmt::format("field 'shard.index': shard {} is given twice", index));
      ReadShardRounds(j, s, path, report.planned_rounds, &rounds);
      AddShardSums(s, path, &report);
    } catch (const json::exception& e) {
      throw InputError(path, std::string("not a plcr eval shard: ") + e.what());
    }
  }
  FinishMerge(identity, shard_indices, rounds, paths, &report);
  return merged;
}

}  // namespace plcr
