// Cooperative encirclement pursuers: the pursuers of one evader converge on it from evenly spread bearings,
// so that fleeing from the nearest pursuer leads toward another. After the target-capturing formation of
// Kim & Sugie, "Cooperative control for target-capturing task based on a cyclic pursuit strategy",
// Automatica 43(8):1426-1431, 2007 (agents on a circle around the target at equal angular spacing, order
// kept), here with a radius that shrinks to zero so the formation closes into a capture.
#pragma once

#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

/// The defaults keep a real encirclement (two pursuers from one side spread > 90 deg apart before the capture,
/// tests/policy/encircle_test.cc). Smaller circles capture sooner on 3v1_triangle (fraction 0.1, cap 400 m:
/// 38.8 s vs 48.4 s, 1000 episodes, seed 20250) but barely spread the pursuers: they tend to the intercept rule.
struct EncircleParams {
  /// Slot radius as a fraction of the pursuer's distance to its evader: R = min(radius_fraction * d,
  /// max_radius_m), so R -> 0 as the pursuer closes in (dimensionless, in [0, 1]).
  double radius_fraction = 0.5;
  double max_radius_m = 1500;  ///< cap on the slot radius (m)
  /// Below this distance to its evader a pursuer flies the intercept rule (m).
  double handover_m = 400;
};

/// Writes num_pursuers * kActionDim encirclement actions for one env, at maximum speed:
/// 1. Assignment: every live pursuer gets a live evader, nearest first (pairs in order of distance, ties by
///    index), at most ceil(pursuers / evaders) per evader so the pursuers are balanced across evaders.
/// 2. Slots: the k pursuers of one evader, in order of their horizontal bearing seen from the evader, get
///    the bearings phi0 + 2 pi s / k (s = 0..k-1), phi0 the circular mean of bearing_s - 2 pi s / k (the
///    rotation closest to where they are; keeping the angular order means no paths cross).
/// 3. Aim: at c + R * (cos slot, sin slot, 0), c the pursuer's constant-velocity intercept point of its
///    evader (InterceptActions' lead point) and R as in EncircleParams. A pursuer alone on its evader, or
///    within handover_m of it, aims at c (the intercept rule).
/// Deterministic; fixed-size arrays only (PursuitEnv::kMaxUavs).
void EncircleActions(const env::PursuitEnv& env, const EncircleParams& params, float* actions);

/// `uavpursuit eval --policy encircle` (default EncircleParams).
class EncirclePolicy : public StateRulePolicy {
 public:
  explicit EncirclePolicy(const EncircleParams& params = {});
  std::unique_ptr<PursuerPolicy> Clone() const override { return std::make_unique<EncirclePolicy>(params_); }
  std::string name() const override { return "encircle"; }
  const EncircleParams& params() const { return params_; }

 private:
  void ActOne(const env::PursuitEnv& env, float* actions) const override {
    EncircleActions(env, params_, actions);
  }
  EncircleParams params_;
};

}  // namespace uavpursuit::policy
