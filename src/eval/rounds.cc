#include "internal/rounds.h"

#include "util/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>

namespace plcr {
namespace {

bool IsPaperCategory(const std::string& c) {
  return std::find(EvalCategories().begin(), EvalCategories().end(), c) != EvalCategories().end();
}

std::vector<RoundPlan> PaperRounds(const Dataset& dataset) {
  // Rounds: (category, subject) for the four, one more for climbing.
  std::vector<std::pair<std::string, std::string>> keys;
  std::set<std::pair<std::string, std::string>> seen;
  for (const DatasetTrial& t : dataset.trials) {
    const std::string& c = t.entry.category;
    if (!IsPaperCategory(c)) continue;
    const std::pair<std::string, std::string> key = {c, c == "climbing" ? "" : t.entry.subject};
    if (seen.insert(key).second) keys.push_back(key);
  }
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    const auto ia = std::find(EvalCategories().begin(), EvalCategories().end(), a.first);
    const auto ib = std::find(EvalCategories().begin(), EvalCategories().end(), b.first);
    return ia != ib ? ia < ib : a.second < b.second;
  });
  if (keys.empty()) throw InputError("eval", "the data has no trials of the five categories");
  std::vector<RoundPlan> plans;
  for (const auto& [category, subject] : keys) {
    RoundPlan plan;
    plan.info.category = category;
    plan.info.subject = subject;
    plan.info.name = subject.empty() ? category + " (all)" : category + " " + subject;
    for (const DatasetTrial& t : dataset.trials) {
      const std::string& c = t.entry.category;
      const bool is_test = c == category && (category == "climbing" || t.entry.subject == subject);
      if (is_test)
        plan.test.push_back(&t);
      else if (c != "climbing" && IsPaperCategory(c))
        plan.train.push_back(&t);
    }
    plans.push_back(std::move(plan));
  }
  return plans;
}

std::vector<RoundPlan> LosoRounds(const Dataset& train, const Dataset& test, int folds) {
  std::map<std::string, std::set<std::string>> subjects_of;
  for (const DatasetTrial& t : test.trials) subjects_of[t.entry.category].insert(t.entry.subject);
  std::vector<RoundPlan> plans;
  std::set<std::string> subjects;
  for (const DatasetTrial& t : test.trials)
    if (subjects_of[t.entry.category].size() > 1) subjects.insert(t.entry.subject);
  for (const std::string& subject : subjects) {
    RoundPlan plan;
    plan.info.subject = subject;
    plan.info.name = subject;
    for (const DatasetTrial& t : test.trials)
      if (t.entry.subject == subject && subjects_of[t.entry.category].size() > 1) plan.test.push_back(&t);
    // The subject's trials of every set stay out of training (CMU subjects walk in several sets).
    for (const DatasetTrial& t : train.trials)
      if (t.entry.subject != subject) plan.train.push_back(&t);
    plans.push_back(std::move(plan));
  }
  // A category of one subject: leave-one-subject-out would leave the whole
  // category out, so its trials are held out in folds instead.
  std::vector<std::string> single;
  for (const DatasetTrial& t : test.trials)
    if (subjects_of[t.entry.category].size() == 1 &&
        std::find(single.begin(), single.end(), t.entry.category) == single.end())
      single.push_back(t.entry.category);
  for (const std::string& category : single) {
    std::vector<const DatasetTrial*> trials;
    for (const DatasetTrial& t : test.trials)
      if (t.entry.category == category) trials.push_back(&t);
    const int n = std::min<int>(folds, static_cast<int>(trials.size()));
    for (int f = 0; f < n; ++f) {
      RoundPlan plan;
      plan.info.category = category;
      plan.info.name = fmt::format("{} fold {}/{}", category, f + 1, n);
      std::set<std::string> held_out;
      for (size_t i = static_cast<size_t>(f); i < trials.size(); i += static_cast<size_t>(n)) {
        plan.test.push_back(trials[i]);
        held_out.insert(trials[i]->entry.trial);
      }
      for (const DatasetTrial& t : train.trials)
        if (!held_out.count(t.entry.trial)) plan.train.push_back(&t);
      plans.push_back(std::move(plan));
    }
  }
  return plans;
}

}  // namespace

std::vector<RoundPlan> PlanRounds(const Dataset& train, const Dataset& test, const EvalOptions& options,
                                  std::vector<std::string>* categories) {
  std::vector<RoundPlan> plans;
  if (options.protocol == "paper") {
    *categories = EvalCategories();
    plans = PaperRounds(train);
  } else {
    for (const DatasetTrial& t : test.trials)
      if (std::find(categories->begin(), categories->end(), t.entry.category) == categories->end())
        categories->push_back(t.entry.category);
    if (options.protocol == "loso" || options.protocol == "sequence") {
      plans = LosoRounds(train, test, options.folds);
    } else {
      RoundPlan plan;
      plan.info.name = "cross";
      for (const DatasetTrial& t : test.trials) plan.test.push_back(&t);
      for (const DatasetTrial& t : train.trials) plan.train.push_back(&t);
      plans.push_back(std::move(plan));
    }
  }
  for (const RoundPlan& plan : plans) {
    if (plan.test.empty()) throw InputError("eval", "round " + plan.info.name + " has no test trials");
    if (plan.train.empty())
      throw InputError("eval", "round " + plan.info.name + " has no training trials (every trial is the test's)");
  }
  if (plans.empty()) throw InputError("eval", "the test data gives no rounds");
  return plans;
}

PoseModel TrainRoundModel(const RoundPlan& plan, const EvalOptions& options, int threads, int* train_poses) {
  std::vector<JointPositions> train;
  std::vector<std::string> categories;
  std::vector<int> groups;
  std::vector<std::string> rigs;
  for (const DatasetTrial* t : plan.train) {
    train.insert(train.end(), t->clip.joints_in_world.begin(), t->clip.joints_in_world.end());
    categories.insert(categories.end(), t->clip.joints_in_world.size(), t->entry.category);
    if (options.train.skeleton_per_rig)
      groups.insert(groups.end(), t->clip.joints_in_world.size(), RigGroup(t->clip.rig, &rigs));
  }
  if (train_poses) *train_poses = static_cast<int>(train.size());
  TrainOptions train_options = options.train;
  train_options.threads = threads;
  return TrainModel(train, train_options, nullptr, nullptr, categories, groups);
}

}  // namespace plcr
