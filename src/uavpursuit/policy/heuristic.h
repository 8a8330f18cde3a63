// Rule-based heuristic pursuer (the paper's baseline, its ref. [35]): each pursuer selects the closest live
// evader and flies straight at it (pure pursuit) at maximum speed, turning as hard as its overloads allow.
#pragma once

#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

/// Writes num_pursuers * kActionDim heuristic actions for one env.
void HeuristicActions(const env::PursuitEnv& env, float* actions);
/// Residual actions: actions[k] <- clamp(actions[k] + heuristic[k], -1, 1) for one env's pursuers.
void AddHeuristicActions(const env::PursuitEnv& env, float* actions);

class HeuristicPolicy : public PursuerPolicy {
 public:
  void Act(const env::PursuitEnv* const* envs, int n, const float* obs, float* actions) override;
  std::unique_ptr<PursuerPolicy> Clone() const override { return std::make_unique<HeuristicPolicy>(); }
  std::string name() const override { return "heuristic"; }
  bool needs_observations() const override { return false; }
};

}  // namespace uavpursuit::policy
