// ReconstructOptions::Check, the named methods (presets) and their
// "name:key=value" overrides (reconstruct.h, methods.h).
#include "reconstruct/methods.h"

#include <algorithm>
#include "reconstruct/reconstruct.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace plcr {

bool ReconstructOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (max_bases < 1) return fail(fmt::format("max_bases (E) must be >= 1, got {}", max_bases));
  if (!(locality_weight >= 0))
    return fail(fmt::format("locality_weight (lambda) must be >= 0, got {}", locality_weight));
  if (!(locality_sigma > 0)) return fail(fmt::format("locality_sigma must be > 0, got {}", locality_sigma));
  if (!(locality_widen >= 0) || !std::isfinite(locality_widen))
    return fail(fmt::format("locality_widen must be finite and >= 0, got {}", locality_widen));
  if (locality_max_distance < 0)
    return fail(fmt::format("locality_max_distance (d_M) must be >= 0, got {}", locality_max_distance));
  if (!(tolerance >= 0)) return fail(fmt::format("tolerance (tau) must be >= 0, got {}", tolerance));
  if (inner_iterations < 1) return fail(fmt::format("inner_iterations must be >= 1, got {}", inner_iterations));
  if (!(inner_tolerance >= 0)) return fail("inner_tolerance must be >= 0");
  if (!(prior_weight >= 0)) return fail(fmt::format("prior_weight must be >= 0, got {}", prior_weight));
  if (!(basis_penalty >= 0 && basis_penalty <= 100))
    return fail(fmt::format("basis_penalty must be in [0, 100], got {}", basis_penalty));
  if (anchor_score == AnchorScore::kMarginalLikelihood && !(prior_weight > 0))
    return fail("the marginal-likelihood anchor score needs prior_weight > 0");
  if (sparse_starts < 1) return fail(fmt::format("sparse_starts must be >= 1, got {}", sparse_starts));
  if (anchor_refine < 0) return fail(fmt::format("anchor_refine must be >= 0, got {}", anchor_refine));
  if (anchor_refine_nodes < 1)
    return fail(fmt::format("anchor_refine_nodes must be >= 1, got {}", anchor_refine_nodes));
  if (free_starts < 0) return fail(fmt::format("free_starts must be >= 0, got {}", free_starts));
  if (!(bone_weight >= 0)) return fail(fmt::format("bone_weight must be >= 0, got {}", bone_weight));
  if (!(density_weight >= 0)) return fail(fmt::format("density_weight must be >= 0, got {}", density_weight));
  if (max_hypotheses < 0) return fail(fmt::format("max_hypotheses must be >= 0, got {}", max_hypotheses));
  if (body_passes < 0 || body_passes > 5)
    return fail(fmt::format("body_passes must be in [0, 5], got {}", body_passes));
  if (!body.Check(error)) return false;
  if (anchor_candidates < 1) return fail(fmt::format("anchor_candidates must be >= 1, got {}", anchor_candidates));
  if (warm_anchor_candidates < 0)
    return fail(
        fmt::format("warm_anchor_candidates must be >= 0 (0 = as anchor_candidates), got {}", warm_anchor_candidates));
  if (warm_free_starts < -1)
    return fail(fmt::format("warm_free_starts must be >= -1 (-1 = as free_starts), got {}", warm_free_starts));
  if (std::isnan(warm_fallback)) return fail("warm_fallback must be a number or infinity");
  if (warm_other_anchors < 0 || warm_other_free < 0)
    return fail(fmt::format("warm_other_anchors and warm_other_free must be >= 0, got {} and {}", warm_other_anchors,
                            warm_other_free));
  if (min_observed_joints < 3 || min_observed_joints > kNumJoints)
    return fail(fmt::format("min_observed_joints must be in [3, {}], got {}", kNumJoints, min_observed_joints));
  return true;
}

std::vector<std::string> KnownMethodNames() {
  std::vector<std::string> names;
  for (const MethodPreset& m : MethodPresets()) names.push_back(m.name);
  names.push_back("plcr_lambda_<v>");
  names.push_back("default");
  return names;
}

std::vector<std::string> ComparedMethodNames() {
  std::vector<std::string> names;
  for (const MethodPreset& m : MethodPresets())
    if (m.compared) names.push_back(m.name);
  return names;
}

std::vector<std::string> ComparedMethodRows() {
  std::vector<std::string> rows;
  for (const std::string& name : ComparedMethodNames())
    if (name != DefaultMethodName()) rows.push_back(name);
  rows.push_back("default");
  return rows;
}

std::vector<std::string> NoiseMethodNames() {
  std::vector<const MethodPreset*> rows;
  for (const MethodPreset& m : MethodPresets())
    if (m.noise_row > 0) rows.push_back(&m);
  std::stable_sort(rows.begin(), rows.end(),
                   [](const MethodPreset* a, const MethodPreset* b) { return a->noise_row < b->noise_row; });
  std::vector<std::string> names = {"default"};
  for (const MethodPreset* m : rows) names.push_back(m->name);
  return names;
}

std::string JoinMethodNames(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

std::string DefaultMethodName() { return "plcr_hybrid"; }

namespace {

// One "key=value" of a method spec, read as the kind its key takes; each
// reader returns false with *error saying why.
struct OverrideValue {
  std::string key, value;
  double number = 0;
  bool numeric = false;
  std::string* error = nullptr;

  bool Fail(const std::string& what) const {
    if (error) *error = what;
    return false;
  }
  // Integer keys take whole numbers only (E=2.7 is refused, not cut to 2).
  bool Integer(int* field) const {
    if (!numeric || number != std::floor(number) || std::abs(number) > 1e6)
      return Fail(fmt::format("{}={}: expected a whole number", key, value));
    *field = static_cast<int>(number);
    return true;
  }
  bool Real(double* field) const {
    if (!numeric) return Fail(fmt::format("{}={}: expected a number", key, value));
    *field = number;
    return true;
  }
  bool Flag(bool* field) const {
    if (!numeric || (number != 0 && number != 1)) return Fail(fmt::format("{}={}: expected 0 or 1", key, value));
    *field = number != 0;
    return true;
  }
  // 0 for a, 1 for b, -1 (and *error) for anything else.
  int Choice(const char* a, const char* b) const {
    if (value == a) return 0;
    if (value == b) return 1;
    Fail(fmt::format("{}={}: expected {} or {}", key, value, a, b));
    return -1;
  }
};

struct OverrideEntry {
  MethodOverrideKey key;
  bool (*apply)(const OverrideValue& v, ReconstructOptions* o);
};

using V = const OverrideValue&;
using O = ReconstructOptions*;

// Every override key: the parser (ApplyOverride), the "unknown key" list and
// MethodOverrideKeys() are made from this table.
const std::vector<OverrideEntry>& OverrideTable() {
  static const std::vector<OverrideEntry> table = {
      {{"E", "12", "max_bases"}, [](V v, O o) { return v.Integer(&o->max_bases); }},
      {{"lambda", "0.2", "locality_weight"}, [](V v, O o) { return v.Real(&o->locality_weight); }},
      {{"sigma", "2", "locality_sigma"}, [](V v, O o) { return v.Real(&o->locality_sigma); }},
      {{"dM", "3", "locality_max_distance"}, [](V v, O o) { return v.Integer(&o->locality_max_distance); }},
      {{"widen", "1", "locality_widen"}, [](V v, O o) { return v.Real(&o->locality_widen); }},
      {{"tau", "0.01", "tolerance"}, [](V v, O o) { return v.Real(&o->tolerance); }},
      {{"inner", "5", "inner_iterations"}, [](V v, O o) { return v.Integer(&o->inner_iterations); }},
      {{"inner_tol", "1e-3", "inner_tolerance"}, [](V v, O o) { return v.Real(&o->inner_tolerance); }},
      {{"beta", "0.5", "prior_weight"}, [](V v, O o) { return v.Real(&o->prior_weight); }},
      {{"cp", "2", "basis_penalty"}, [](V v, O o) { return v.Real(&o->basis_penalty); }},
      {{"cams", "2", "two_candidate_camera (1 or 2)"},
       [](V v, O o) {
         int cams = 0;
         if (!v.Integer(&cams)) return false;
         if (cams != 1 && cams != 2) return v.Fail(fmt::format("cams={}: expected 1 or 2", v.value));
         o->two_candidate_camera = cams == 2;
         return true;
       }},
      {{"freeze_scale", "1", "freeze_scale"}, [](V v, O o) { return v.Flag(&o->freeze_scale); }},
      {{"limb", "1", "limb_constraint"}, [](V v, O o) { return v.Flag(&o->limb_constraint); }},
      {{"min_joints", "5", "min_observed_joints"}, [](V v, O o) { return v.Integer(&o->min_observed_joints); }},
      {{"anchors", "3", "anchor_candidates"}, [](V v, O o) { return v.Integer(&o->anchor_candidates); }},
      {{"starts", "2", "sparse_starts"}, [](V v, O o) { return v.Integer(&o->sparse_starts); }},
      {{"free", "1", "free_starts"}, [](V v, O o) { return v.Integer(&o->free_starts); }},
      {{"refine", "2", "anchor_refine"}, [](V v, O o) { return v.Integer(&o->anchor_refine); }},
      {{"refine_nodes", "10", "anchor_refine_nodes"}, [](V v, O o) { return v.Integer(&o->anchor_refine_nodes); }},
      {{"joint", "1", "joint_anchors"}, [](V v, O o) { return v.Flag(&o->joint_anchors); }},
      {{"anchor", "all", "anchor_search (topdown or all)"},
       [](V v, O o) {
         const int c = v.Choice("topdown", "all");
         if (c < 0) return false;
         o->anchor_search = c == 1 ? AnchorSearch::kAllNodes : AnchorSearch::kTopDown;
         return true;
       }},
      {{"score", "reprojection", "anchor_score (reprojection or ml)"},
       [](V v, O o) {
         const int c = v.Choice("reprojection", "ml");
         if (c < 0) return false;
         o->anchor_score = c == 1 ? AnchorScore::kMarginalLikelihood : AnchorScore::kReprojection;
         return true;
       }},
      {{"select", "plausible", "run_selection (objective or plausible)"},
       [](V v, O o) {
         const int c = v.Choice("objective", "plausible");
         if (c < 0) return false;
         o->run_selection = c == 1 ? RunSelection::kPlausible : RunSelection::kObjective;
         return true;
       }},
      {{"bone_w", "0.1", "bone_weight"}, [](V v, O o) { return v.Real(&o->bone_weight); }},
      {{"density_w", "0.1", "density_weight"}, [](V v, O o) { return v.Real(&o->density_weight); }},
      {{"hypotheses", "3", "max_hypotheses"}, [](V v, O o) { return v.Integer(&o->max_hypotheses); }},
      {{"body", "1", "body_passes"}, [](V v, O o) { return v.Integer(&o->body_passes); }},
      {{"body_prior", "2", "body.prior"}, [](V v, O o) { return v.Real(&o->body.prior); }},
      {{"warm_anchors", "4", "warm_anchor_candidates"}, [](V v, O o) { return v.Integer(&o->warm_anchor_candidates); }},
      {{"warm_free", "1", "warm_free_starts"}, [](V v, O o) { return v.Integer(&o->warm_free_starts); }},
      {{"warm_fallback", "inf", "warm_fallback (a number or inf)"},
       [](V v, O o) {
         if (v.value == "inf") {
           o->warm_fallback = std::numeric_limits<double>::infinity();
           return true;
         }
         return v.Real(&o->warm_fallback);
       }},
      {{"warm_other_anchors", "2", "warm_other_anchors"}, [](V v, O o) { return v.Integer(&o->warm_other_anchors); }},
      {{"warm_other_free", "1", "warm_other_free"}, [](V v, O o) { return v.Integer(&o->warm_other_free); }},
      {{"warm_both", "1", "warm_both_torso_cameras"}, [](V v, O o) { return v.Flag(&o->warm_both_torso_cameras); }},
  };
  return table;
}

// "key=value" overrides after the preset name: "plcr_prior:E=12:sigma=2".
// One "key=value" of a method spec; false with *error saying why.
bool ApplyOverride(const std::string& item, ReconstructOptions* o, std::string* error) {
  OverrideValue v;
  v.error = error;
  const size_t eq = item.find('=');
  if (eq == std::string::npos) return v.Fail(fmt::format("'{}' is not key=value", item));
  v.key = item.substr(0, eq);
  v.value = item.substr(eq + 1);
  char* end = nullptr;
  v.number = std::strtod(v.value.c_str(), &end);
  v.numeric = !v.value.empty() && *end == '\0' && std::isfinite(v.number);
  for (const OverrideEntry& entry : OverrideTable())
    if (v.key == entry.key.key) return entry.apply(v, o);
  return v.Fail(fmt::format("unknown key '{}' (keys: {})", v.key, MethodOverrideKeyList()));
}

bool PresetOptions(const std::string& name, ReconstructOptions* o);

}  // namespace

std::vector<MethodOverrideKey> MethodOverrideKeys() {
  std::vector<MethodOverrideKey> keys;
  for (const auto& entry : OverrideTable()) keys.push_back(entry.key);
  return keys;
}

std::string MethodOverrideKeyList() {
  std::string text;
  for (const MethodOverrideKey& k : MethodOverrideKeys()) text += (text.empty() ? "" : ", ") + std::string(k.key);
  return text;
}

bool ReconstructOptionsForMethod(const std::string& spec, ReconstructOptions* o, std::string* error) {
  const size_t colon = spec.find(':');
  const std::string name = spec.substr(0, colon);
  if (!PresetOptions(name, o)) {
    if (error) {
      std::string known;
      for (const std::string& m : KnownMethodNames()) known += (known.empty() ? "" : ", ") + m;
      *error = fmt::format("unknown method '{}' (methods: {})", name, known);
    }
    return false;
  }
  size_t at = colon;
  while (at != std::string::npos) {
    const size_t next = spec.find(':', at + 1);
    std::string why;
    if (!ApplyOverride(spec.substr(at + 1, next == std::string::npos ? std::string::npos : next - at - 1), o, &why)) {
      if (error) *error = fmt::format("'{}': {}", spec, why);
      return false;
    }
    at = next;
  }
  std::string why;
  if (!o->Check(&why)) {
    if (error) *error = fmt::format("'{}': {}", spec, why);
    return false;
  }
  return true;
}

namespace {

void ApplyPlcr(ReconstructOptions*) {}  // the paper as plcr-spec.md reads it

void ApplySparse(ReconstructOptions* o) {
  o->method = ReconstructMethod::kSparse;
  o->locality_weight = 0;
}

void ApplyRamakrishna(ReconstructOptions* o) {
  o->method = ReconstructMethod::kRamakrishna;
  o->max_bases = 15;
  o->limb_constraint = true;
  o->freeze_scale = false;
  // Inner stop of the paper: 2D change <= ~1 px^2 (relative to a 300 px figure) or 30 iterations.
  o->inner_iterations = 30;
  o->inner_tolerance = 2e-3;
}

void ApplyRamakrishna2Cam(ReconstructOptions* o) {
  ApplyRamakrishna(o);
  o->two_candidate_camera = true;
}

// The second round of plcr-spec.md: coefficient prior, two-candidate camera.
void ApplySparsePrior(ReconstructOptions* o) {
  o->method = ReconstructMethod::kSparse;
  o->locality_weight = 0;
  o->prior_weight = 30;
  o->two_candidate_camera = true;
  o->freeze_scale = false;
}

void ApplySparseMulti(ReconstructOptions* o) {  // plcr_multi without locality: the same prior and as many PMP runs
  ApplySparsePrior(o);
  o->prior_weight = 20;
  o->sparse_starts = 8;
}

void ApplyPlcrPrior(ReconstructOptions* o) {
  o->prior_weight = 30;
  o->two_candidate_camera = true;
  o->freeze_scale = false;
  o->anchor_search = AnchorSearch::kAllNodes;
  o->anchor_score = AnchorScore::kMarginalLikelihood;
  o->locality_sigma = 3;
  o->locality_max_distance = 3;
}

void ApplyPlcrMulti(ReconstructOptions* o) {
  ApplyPlcrPrior(o);
  o->prior_weight = 20;
  o->locality_sigma = 6;
  o->locality_max_distance = 6;
  o->anchor_candidates = 8;
}

void ApplySparseHybrid(
    ReconstructOptions* o) {  // plcr_hybrid without locality: as many runs, all anchor-free, the same selection
  ApplySparseMulti(o);
  o->sparse_starts = 16;
  o->run_selection = RunSelection::kPlausible;
}

// plcr_multi's anchored runs and as many anchor-free ones, the result
// picked by plausibility (docs/method.md "Reconstruction methods").
void ApplyPlcrHybrid(ReconstructOptions* o) {
  ApplyPlcrMulti(o);
  o->free_starts = 8;
  o->run_selection = RunSelection::kPlausible;
  // Its warm search (docs/results.md "Warm start and smoothing, measured"):
  // the previous camera with 3 + 3 runs and each torso camera with 2 + 2,
  // the cold search too when the score rises by more than 1.
  o->warm_anchor_candidates = 3;
  o->warm_free_starts = 3;
  o->warm_other_anchors = 2;
  o->warm_other_free = 2;
  o->warm_both_torso_cameras = true;
  o->warm_fallback = 1;
}

bool PresetOptions(const std::string& name, ReconstructOptions* o) {
  *o = ReconstructOptions{};
  if (name == "default") return ReconstructOptionsForMethod(DefaultMethodName(), o);
  if (name.rfind("plcr_lambda_", 0) == 0) {
    const std::string value = name.substr(12);
    char* end = nullptr;
    const double lambda = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !(lambda >= 0)) return false;
    o->locality_weight = lambda;
    return true;
  }
  for (const MethodPreset& m : MethodPresets())
    if (name == m.name) {
      m.apply(o);
      return true;
    }
  return false;
}

}  // namespace

const std::vector<MethodPreset>& MethodPresets() {
  static const std::vector<MethodPreset> presets = {
      {"plcr", "the paper's PLCR: top-down anchor, locality adaptor (lambda 0.2, sigma 1, d_M 2)", ApplyPlcr, false},
      {"sparse", "the same dictionary without locality (plain sparse PMP)", ApplySparse, true},
      {"ramakrishna", "Ramakrishna et al. 2012: per-category PCA, limb-length constraint", ApplyRamakrishna, true,
       /*noise_row=*/2},
      {"ramakrishna_2cam", "ramakrishna from both torso cameras", ApplyRamakrishna2Cam, true},
      {"sparse_prior", "sparse with a coefficient prior and both torso cameras", ApplySparsePrior, true},
      {"sparse_multi", "sparse_prior with 8 starts", ApplySparseMulti, true},
      {"plcr_prior", "plcr with the prior, both torso cameras, the anchor by marginal likelihood over all nodes",
       ApplyPlcrPrior, true},
      {"plcr_multi", "plcr_prior around the 8 best anchors, wider locality", ApplyPlcrMulti, true},
      {"sparse_hybrid", "sparse_multi with 16 starts, picked by plausibility", ApplySparseHybrid, true,
       /*noise_row=*/1},
      {"plcr_hybrid", "plcr_multi plus 8 anchor-free runs, picked by plausibility (the default)", ApplyPlcrHybrid,
       true},
  };
  return presets;
}

}  // namespace plcr
