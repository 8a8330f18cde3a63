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

}  // namespace uavpursuit::policy
