// Proportional navigation (PN) pursuers in 3D, the classic homing-guidance law (Zarchan, "Tactical and
// Strategic Missile Guidance", AIAA, 6th ed. 2012, ch. 2; Shneydor, "Missile Guidance and Pursuit",
// Horwood 1998, ch. 5 "pure" vs "true" PN).
#pragma once

#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::policy {

/// Default navigation constant N (the usual range is 3-5).
inline constexpr double kDefaultNavigationConstant = 3.0;

/// Which PN law. With Omega = (r x v_r) / |r|^2 the LOS rate (rad/s; r = p_e - p_p, v_r = v_e - v_p, world):
enum class PnVariant {
  /// Pure PN: a = N * V_p * (Omega x v_hat_p), perpendicular to the pursuer's velocity (a turn-rate command
  /// N * LOS rate). The default: it keeps turning when the range rate is near zero.
  kPure,
  /// True PN: a = N * V_c * (Omega x r_hat), V_c = -(r . v_r) / |r| the closing speed, perpendicular to the
  /// LOS; its part along the pursuer's velocity is dropped. Vanishes as V_c -> 0, so against the
  /// threat-aware evaders a pursuer can end up circling alongside at constant range (5v2: 76 % success).
  kTrue,
};

/// Writes num_pursuers * kActionDim PN actions for one env, at maximum speed. Each live pursuer targets its
/// nearest live evader and computes the PN acceleration a_perp (perpendicular to its velocity, m/s^2) of
/// `variant`, i.e. a turn rate w = |a_perp| / V. The autopilot turns at turn_gain_ps per rad of direction
/// error, so the commanded direction is the velocity direction rotated by w / turn_gain_ps (<= 90 deg)
/// toward a_perp (heading offset and flight-path angle through PointAlong, as the other rules).
/// PN needs closure: when the range is opening (V_c <= 0) or the look angle between velocity and LOS exceeds
/// 60 deg the pursuer points along the LOS instead (pure pursuit, the heuristic's action).
/// `nav_constant` must be > 0 (3-5 in practice).
void PnActions(const env::PursuitEnv& env, double nav_constant, PnVariant variant, float* actions);

/// `uavpursuit eval --policy pn` (pure PN, N = 3). N and the variant are constructor parameters; reading them
/// from a config is a later extension (a rule's factory only gets the scenario).
class PnPolicy : public StateRulePolicy {
 public:
  explicit PnPolicy(double nav_constant = kDefaultNavigationConstant, PnVariant variant = PnVariant::kPure);
  std::unique_ptr<PursuerPolicy> Clone() const override {
    return std::make_unique<PnPolicy>(nav_constant_, variant_);
  }
  std::string name() const override { return "pn"; }
  double nav_constant() const { return nav_constant_; }
  PnVariant variant() const { return variant_; }

 private:
  void ActOne(const env::PursuitEnv& env, float* actions) const override {
    PnActions(env, nav_constant_, variant_, actions);
  }
  double nav_constant_;
  PnVariant variant_;
};

}  // namespace uavpursuit::policy
