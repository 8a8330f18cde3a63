#include "uavpursuit/policy/residual.h"

#include <algorithm>
#include <cctype>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {

const MethodInfo* ResidualRuleMethod(const std::string& spec) {
  if (spec.empty() || spec.size() > 200) return nullptr;
  for (char ch : spec) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (!(std::isalnum(c) || c == '_' || c == ':' || c == '=' || c == ',' || c == '.' || c == '-' || c == '+'))
      return nullptr;
  }
  const MethodInfo* info = MethodRegistry::Global().Find(spec.substr(0, spec.find(':')));
  return info != nullptr && info->kind == MethodKind::kRule ? info : nullptr;
}

ResidualRule::ResidualRule(const std::string& spec, double scale, const env::Scenario& sc, const std::string& context)
    : spec_(spec), scale_(scale), scale_f_(static_cast<float>(scale)) {
  if (!(scale > 0 && scale <= 10))
    throw InputError(context + ": residual_scale = " + config::Fmt(scale) + ": must be in (0, 10]");
  const std::string rules = MethodRegistry::Global().Names(MethodKind::kRule);
  if (ResidualRuleMethod(spec) == nullptr)
    throw InputError(context + " = '" + spec + "': must be a registered rule with its parameters (" + rules + ")");
  owner_ = MakePolicy(spec, sc, context);
  rule_ = dynamic_cast<const StateRulePolicy*>(owner_.get());
  if (rule_ == nullptr)
    throw InputError(context + " = " + spec + ": must be a rule that reads the envs' states (" + rules + ")");
}

void ResidualRule::Apply(const env::PursuitEnv& env, float* actions) const {
  constexpr int kMax = env::PursuitEnv::kMaxUavs * env::kActionDim;
  float h[kMax];
  const int n = env.num_pursuers() * env::kActionDim;
  if (rule_->guided()) {  // the learner's action guides the rule's decisions; the rule flies
    rule_->ActGuided(env, actions, scale_, h);
    std::copy_n(h, n, actions);
    return;
  }
  rule_->ActState(env, h);
  for (int k = 0; k < n; ++k) actions[k] = std::clamp(h[k] + scale_f_ * actions[k], -1.0f, 1.0f);
}

}  // namespace uavpursuit::policy
