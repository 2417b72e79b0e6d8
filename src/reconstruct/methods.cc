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
  if (!(locality_weight >= 0)) return fail(fmt::format("locality_weight (lambda) must be >= 0, got {}", locality_weight));
  if (!(locality_sigma > 0)) return fail(fmt::format("locality_sigma must be > 0, got {}", locality_sigma));
  if (!(locality_widen >= 0) || !std::isfinite(locality_widen))
    return fail(fmt::format("locality_widen must be finite and >= 0, got {}", locality_widen));
  if (locality_max_distance < 0) return fail(fmt::format("locality_max_distance (d_M) must be >= 0, got {}", locality_max_distance));
  if (!(tolerance >= 0)) return fail(fmt::format("tolerance (tau) must be >= 0, got {}", tolerance));
  if (inner_iterations < 1) return fail(fmt::format("inner_iterations must be >= 1, got {}", inner_iterations));
  if (!(inner_tolerance >= 0)) return fail("inner_tolerance must be >= 0");
  if (!(prior_weight >= 0)) return fail(fmt::format("prior_weight must be >= 0, got {}", prior_weight));
  if (anchor_score == AnchorScore::kMarginalLikelihood && !(prior_weight > 0))
    return fail("the marginal-likelihood anchor score needs prior_weight > 0");
  if (sparse_starts < 1) return fail(fmt::format("sparse_starts must be >= 1, got {}", sparse_starts));
  if (anchor_refine < 0) return fail(fmt::format("anchor_refine must be >= 0, got {}", anchor_refine));
  if (anchor_refine_nodes < 1) return fail(fmt::format("anchor_refine_nodes must be >= 1, got {}", anchor_refine_nodes));
  if (free_starts < 0) return fail(fmt::format("free_starts must be >= 0, got {}", free_starts));
  if (!(bone_weight >= 0)) return fail(fmt::format("bone_weight must be >= 0, got {}", bone_weight));
  if (!(density_weight >= 0)) return fail(fmt::format("density_weight must be >= 0, got {}", density_weight));
  if (max_hypotheses < 0) return fail(fmt::format("max_hypotheses must be >= 0, got {}", max_hypotheses));
  if (body_passes < 0 || body_passes > 5) return fail(fmt::format("body_passes must be in [0, 5], got {}", body_passes));
  if (!body.Check(error)) return false;
  if (anchor_candidates < 1) return fail(fmt::format("anchor_candidates must be >= 1, got {}", anchor_candidates));
  if (warm_anchor_candidates < 0)
    return fail(fmt::format("warm_anchor_candidates must be >= 0 (0 = as anchor_candidates), got {}", warm_anchor_candidates));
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

// "key=value" overrides after the preset name: "plcr_prior:E=12:sigma=2".
// One "key=value" of a method spec; false with *error saying why.
bool ApplyOverride(const std::string& item, ReconstructOptions* o, std::string* error) {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  const size_t eq = item.find('=');
  if (eq == std::string::npos) return fail(fmt::format("'{}' is not key=value", item));
  const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  const bool numeric = !value.empty() && *end == '\0' && std::isfinite(number);
  // Integer keys take whole numbers only (E=2.7 is refused, not cut to 2).
  auto integer = [&](int* field) {
    if (!numeric || number != std::floor(number) || std::abs(number) > 1e6)
      return fail(fmt::format("{}={}: expected a whole number", key, value));
    *field = static_cast<int>(number);
    return true;
  };
  auto real = [&](double* field) {
    if (!numeric) return fail(fmt::format("{}={}: expected a number", key, value));
    *field = number;
    return true;
  };
  auto flag = [&](bool* field) {
    if (!numeric || (number != 0 && number != 1)) return fail(fmt::format("{}={}: expected 0 or 1", key, value));
    *field = number != 0;
    return true;
  };
  auto choice = [&](const char* a, const char* b) -> int {
    if (value == a) return 0;
    if (value == b) return 1;
    fail(fmt::format("{}={}: expected {} or {}", key, value, a, b));
    return -1;
  };
  if (key == "E") return integer(&o->max_bases);
  if (key == "lambda") return real(&o->locality_weight);
  if (key == "sigma") return real(&o->locality_sigma);
  if (key == "widen") return real(&o->locality_widen);
  if (key == "dM") return integer(&o->locality_max_distance);
  if (key == "tau") return real(&o->tolerance);
  if (key == "inner") return integer(&o->inner_iterations);
  if (key == "inner_tol") return real(&o->inner_tolerance);
  if (key == "beta") return real(&o->prior_weight);
  if (key == "cams") {
    int cams = 0;
    if (!integer(&cams)) return false;
    if (cams != 1 && cams != 2) return fail(fmt::format("cams={}: expected 1 or 2", value));
    o->two_candidate_camera = cams == 2;
    return true;
  }
  if (key == "freeze_scale") return flag(&o->freeze_scale);
  if (key == "limb") return flag(&o->limb_constraint);
  if (key == "min_joints") return integer(&o->min_observed_joints);
  if (key == "anchors") return integer(&o->anchor_candidates);
  if (key == "starts") return integer(&o->sparse_starts);
  if (key == "free") return integer(&o->free_starts);
  if (key == "joint") return flag(&o->joint_anchors);
  if (key == "refine") return integer(&o->anchor_refine);
  if (key == "refine_nodes") return integer(&o->anchor_refine_nodes);
  if (key == "bone_w") return real(&o->bone_weight);
  if (key == "density_w") return real(&o->density_weight);
  if (key == "hypotheses") return integer(&o->max_hypotheses);
  if (key == "body") return integer(&o->body_passes);
  if (key == "body_prior") return real(&o->body.prior);
  if (key == "warm_anchors") return integer(&o->warm_anchor_candidates);
  if (key == "warm_free") return integer(&o->warm_free_starts);
  if (key == "warm_other_anchors") return integer(&o->warm_other_anchors);
  if (key == "warm_other_free") return integer(&o->warm_other_free);
  if (key == "warm_both") return flag(&o->warm_both_torso_cameras);
  if (key == "warm_fallback") {
    if (value == "inf") {
      o->warm_fallback = std::numeric_limits<double>::infinity();
      return true;
    }
    return real(&o->warm_fallback);
  }
  if (key == "select") {
    const int c = choice("objective", "plausible");
    if (c < 0) return false;
    o->run_selection = c == 1 ? RunSelection::kPlausible : RunSelection::kObjective;
    return true;
  }
  if (key == "anchor") {
    const int c = choice("topdown", "all");
    if (c < 0) return false;
    o->anchor_search = c == 1 ? AnchorSearch::kAllNodes : AnchorSearch::kTopDown;
    return true;
  }
  if (key == "score") {
    const int c = choice("reprojection", "ml");
    if (c < 0) return false;
    o->anchor_score = c == 1 ? AnchorScore::kMarginalLikelihood : AnchorScore::kReprojection;
    return true;
  }
  return fail(fmt::format("unknown key '{}' (keys: E, lambda, sigma, dM, widen, tau, inner, inner_tol, beta, cams, "
                          "freeze_scale, limb, min_joints, anchors, starts, free, refine, refine_nodes, joint, anchor, "
                          "score, select, bone_w, density_w, hypotheses, body, body_prior, warm_anchors, warm_free, "
                          "warm_fallback, warm_other_anchors, warm_other_free, warm_both)",
                          key));
}

bool PresetOptions(const std::string& name, ReconstructOptions* o);

}  // namespace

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

void ApplySparseHybrid(ReconstructOptions* o) {  // plcr_hybrid without locality: as many runs, all anchor-free, the same selection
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
      {"plcr_hybrid", "plcr_multi plus 8 anchor-free runs, picked by plausibility (the default)", ApplyPlcrHybrid, true},
  };
  return presets;
}

}  // namespace plcr
