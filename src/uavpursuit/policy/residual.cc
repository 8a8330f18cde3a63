#include "uavpursuit/policy/residual.h"

#include <algorithm>
#include <cctype>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::policy {

bool IsResidualSpecText(const std::string& spec) {
  if (spec.empty() || spec.size() > 200) return false;
  for (char ch : spec) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (!(std::isalnum(c) || c == '_' || c == ':' || c == '=' || c == ',' || c == '.' || c == '-' || c == '+'))
      return false;
  }
  return true;
}

ResidualRule::ResidualRule(const std::string& spec, double scale, const env::Scenario& sc, const std::string& context)
    : spec_(spec), scale_(scale), scale_f_(static_cast<float>(scale)) {
  if (!(scale > 0 && scale <= 10))
    throw InputError(context + ": residual_scale = " + config::Fmt(scale) + ": must be in (0, 10]");
  const MethodRegistry& reg = MethodRegistry::Global();
  const std::string rules = reg.Names(MethodKind::kRule);
  if (!IsResidualSpecText(spec))
    throw InputError(context + " = '" + spec + "': must be a registered rule with its parameters (" + rules + ")");
  const MethodInfo* info = reg.Find(spec.substr(0, spec.find(':')));
  if (info == nullptr || info->kind != MethodKind::kRule)
    throw InputError(context + " = " + spec + ": must be a registered rule (" + rules + ")");
  owner_ = MakePolicy(spec, sc, context);
  rule_ = dynamic_cast<const StateRulePolicy*>(owner_.get());
  if (rule_ == nullptr)
    throw InputError(context + " = " + spec + ": must be a rule that reads the envs' states (" + rules + ")");
}

void ResidualRule::Apply(const env::PursuitEnv& env, float* actions) const {
  constexpr int kMax = env::PursuitEnv::kMaxUavs * env::kActionDim;
  float h[kMax];
  rule_->ActState(env, h);
  const int n = env.num_pursuers() * env::kActionDim;
  for (int k = 0; k < n; ++k) actions[k] = std::clamp(h[k] + scale_f_ * actions[k], -1.0f, 1.0f);
}

}  // namespace uavpursuit::policy
