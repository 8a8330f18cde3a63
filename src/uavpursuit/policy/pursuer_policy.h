// The pursuer-policy interface: one batched call per decision for a whole batch of envs.
#pragma once

#include <memory>
#include <string>

#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::policy {

class PursuerPolicy {
 public:
  virtual ~PursuerPolicy() = default;
  /// Actions for `n` envs: envs[b] is live (not done); obs is [n, N_p, obs_dim] (already observed);
  /// actions receives [n, N_p, kActionDim] values in [-1, 1]. Deterministic given its inputs.
  virtual void Act(const env::PursuitEnv* const* envs, int n, const float* obs, float* actions) = 0;
  /// An independent copy for another thread.
  virtual std::unique_ptr<PursuerPolicy> Clone() const = 0;
  virtual std::string name() const = 0;
  /// Whether Act reads `obs` (the heuristic reads the state instead, so observing can be skipped).
  virtual bool needs_observations() const { return true; }
};

/// A rule that reads each env's state, not observations, and decides each env on its own: Act runs
/// ActOne over the batch.
class StateRulePolicy : public PursuerPolicy {
 public:
  void Act(const env::PursuitEnv* const* envs, int n, const float*, float* actions) final {
    for (int b = 0; b < n; ++b)
      ActOne(*envs[b], actions + static_cast<size_t>(b) * envs[b]->num_pursuers() * env::kActionDim);
  }
  bool needs_observations() const final { return false; }
  /// One env's actions (num_pursuers * kActionDim), from a const rule: safe from several threads at once.
  void ActState(const env::PursuitEnv& env, float* actions) const { ActOne(env, actions); }
  /// Whether the rule takes a learner's action as a guide of its own decisions (ActGuided) instead of a
  /// correction added to its actions (policy/residual.h).
  virtual bool guided() const { return false; }
  /// With guided(): one env's actions given guide (num_pursuers * kActionDim in [-1, 1]) and its scale; a zero
  /// guide gives ActState's actions bit for bit.
  virtual void ActGuided(const env::PursuitEnv& env, const float* guide, double scale, float* actions) const {
    (void)guide, (void)scale;
    ActOne(env, actions);
  }

 protected:
  /// Writes num_pursuers * kActionDim actions for one env.
  virtual void ActOne(const env::PursuitEnv& env, float* actions) const = 0;
};

}  // namespace uavpursuit::policy
