// Residual actions on a rule: the pursuers fly clamp(rule action + scale x learned action) to the action box,
// so a learner starts from the rule (a zero output flies the rule) and learns a correction to it. Any
// registered rule that reads the envs' states can be the base (`residual_on: voronoi`, `pn:nav_constant=4`,
// ...); the training config and the policy file record the rule's spec and the scale, so evaluation flies the
// same sum. The older keys residual_on_heuristic / residual_on_intercept are "heuristic" / "intercept" at
// scale 1 (the same bits: 1.0f * a == a and float addition commutes). A rule that takes the learner's action as
// a guide of its own decisions (StateRulePolicy::guided(): `voronoi:guide=assign`, the learner biasing which
// evader each pursuer is assigned to) flies its guided actions instead of the sum.
#pragma once

#include <memory>
#include <string>

#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

struct MethodInfo;

/// The registered rule a residual spec names, or nullptr: a spec is a rule's name with its key=value
/// parameters, in characters that need no escaping when a config writes it back quoted (names, digits and
/// `:=,.+-_`). Parameter values are checked when the rule is built (ResidualRule).
const MethodInfo* ResidualRuleMethod(const std::string& spec);

class ResidualRule {
 public:
  /// `spec`: a registered rule reading the envs' states, with parameters (MakePolicy's form); `context` names
  /// the key in errors (e.g. "config.yaml: residual_on"). InputError on an unknown method, a learned method,
  /// a policy file, a rule that reads observations, or bad parameters; scale must be in (0, 10].
  ResidualRule(const std::string& spec, double scale, const env::Scenario& sc, const std::string& context);

  /// actions (the learner's, num_pursuers * kActionDim in [-1, 1]) -> clamp(rule + scale * actions, -1, 1), or a
  /// guided rule's actions given them.
  /// Const and stateless: envs may be stepped on several threads.
  void Apply(const env::PursuitEnv& env, float* actions) const;

  const std::string& spec() const { return spec_; }
  double scale() const { return scale_; }

 private:
  std::string spec_;
  double scale_;
  float scale_f_;
  std::unique_ptr<PursuerPolicy> owner_;
  const StateRulePolicy* rule_ = nullptr;
};

}  // namespace uavpursuit::policy
