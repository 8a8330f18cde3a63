// Multi-stage pursuit reward (docs/design.md "Reward"). Every coefficient is a config value; the reward is
// computed by the env from the state before and after a decision step.
#pragma once

#include <string>

namespace uavpursuit::config {
class MapReader;
}

namespace uavpursuit::env {

/// How the encirclement spread enters the reward (docs/design.md "Reward").
enum class EncircleShaping {
  /// encircle * spread(s') every decision inside encircle_range_m: a per-decision income that also pays for
  /// circling the target without capturing it (measured: 5v2 reward rose while success fell).
  kLevel,
  /// encircle * (Phi_i(s') - Phi_i(s)), Phi_i = spread around i's nearest live evader when within
  /// encircle_range_m, else 0, and Phi = 0 once the pursuer or episode is done: potential-based shaping
  /// (Ng et al. 1999), whose sum over an episode telescopes, so it cannot be farmed by loitering.
  kPotential,
};

/// Which distance the approach stages' closing rate compares (docs/design.md "Reward").
enum class ClosingTarget {
  /// The distance to the nearest live evader before the step against the nearest after it, which may be another
  /// evader: with several evaders, capturing one turns the pursuers near it toward the next, and their nearest
  /// distance jumps up, so the step of the capture pays back, as a negative closing rate, all they earned
  /// closing in on the captured evader (on 5v2 tens of reward units, more than the capture bonuses).
  kNearest,
  /// The distance to the evader that was the nearest before the step, before and after it; no closing reward
  /// on the step that evader is captured (the capture bonuses pay for it), so a capture takes nothing back.
  kSameTarget,
};

struct RewardConfig {
  // Approach stage (d > encircle_range_m): closing rate toward the pursuer's nearest live evader, normalised
  // by the pursuer's max speed: r = approach * (d_prev - d) / (v_max * decision_interval).
  double approach = 1.0;
  // Encirclement stage (d <= encircle_range_m): team angular spread around the target in [0, 1]
  // (1 - |mean of unit vectors target->pursuers|), r = encircle * spread; plus approach_close * closing rate.
  double encircle = 0.5;
  double approach_close = 1.0;
  double encircle_range_m = 800;
  /// `encircle_shaping: level | potential` (default level, which the earlier documented results used).
  EncircleShaping encircle_shaping = EncircleShaping::kLevel;
  /// `closing: nearest | same_target` (default nearest, which every documented result used; the two agree with
  /// one evader).
  ClosingTarget closing = ClosingTarget::kNearest;
  // Capture stage: bonus to every pursuer when any evader is captured, extra to the capturer.
  double capture_team = 10.0;
  double capture_own = 5.0;
  // Success bonus to every pursuer, scaled by (1 + remaining time fraction): faster capture pays more.
  double success = 10.0;
  // Penalties.
  double collision = 10.0;   ///< per pursuer involved in a pursuer-pursuer collision
  double crash = 10.0;       ///< ground impact
  double time = 0.01;        ///< per decision per pursuer
  double proximity = 0.0;    ///< per decision when a teammate is closer than proximity_range_m (anti-clustering)
  double proximity_range_m = 100;
  /// Per decision: vertical * sin^2(gamma) of the pursuer's flight-path angle (vertical speed over airspeed,
  /// squared): discourages porpoising climbs that trade speed for nothing. 0 = off (the default).
  double vertical = 0.0;

  /// On failure writes "<key> = <value>: <rule>" into *error.
  bool IsValid(std::string* error) const;
};

/// Reads a `reward:` map (unknown keys rejected); absent keys keep their defaults.
RewardConfig ReadRewardConfig(const config::MapReader& m);

}  // namespace uavpursuit::env
