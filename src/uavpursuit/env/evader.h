// Evader models: what flies the evaders of a PursuitEnv. EvaderModel is the interface (a learned or scripted
// evader implements it and is passed to the PursuitEnv constructor); ThreatAwareEvader, the paper's target
// strategy and the default, is built from the free functions below (the project's Table 1 lives in the
// scenario file): each evader finds its nearest live pursuer, picks the threat level by that distance d, and
// flies the level's heading rule, vertical rule, speed and overload cap through the shared autopilot.
#pragma once

#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::env {

/// Decides each evader's autopilot command once per decision. Called by PursuitEnv::BeginStep for every live
/// evader, possibly from several threads at once (one env per thread) and shared by copies of an env: an
/// implementation must be a deterministic function of its arguments without mutable state, and should not
/// allocate (it runs in the env step).
class EvaderModel {
 public:
  virtual ~EvaderModel() = default;
  /// Command of evader `k` (an index into state.uav, k >= num_pursuers, active) for the coming decision;
  /// writes its threat level index into *level (EnvState::level; -1 for a model without levels).
  virtual sim::AutopilotCommand Command(const Scenario& sc, const EnvState& state, int k, int* level) const = 0;
};

/// The scenario's threat table (EvaderCommand); what a PursuitEnv uses unless given another model.
class ThreatAwareEvader final : public EvaderModel {
 public:
  sim::AutopilotCommand Command(const Scenario& sc, const EnvState& state, int k, int* level) const override;
};

/// Flees into the widest gap in the pursuers' reach (docs/design.md "Evader models"): of 72 headings it flies
/// the one that maximises the earliest time any live pursuer within evader_gap_radius_m, at the pursuers' top
/// speed, could meet it flying straight at the level's speed (an Apollonius-circle test), capped by the time
/// to the arena's wall margin -- so it heads between threats and toward open space rather than merely away
/// from the nearest. At `flee` levels only; `keep` and `break` levels fly the threat table; speed, vertical
/// rule, overload cap and the wall handling are the table's.
class GapSeekingEvader final : public EvaderModel {
 public:
  sim::AutopilotCommand Command(const Scenario& sc, const EnvState& state, int k, int* level) const override;
};

/// The shared ThreatAwareEvader instance (stateless, so one serves every env).
const EvaderModel& DefaultEvaderModel();
/// The model the scenario names (evader_policy.model); what a PursuitEnv uses unless given another.
const EvaderModel& ScenarioEvaderModel(const Scenario& sc);

/// What evader `k` (an index into state.uav) asks its autopilot for under the threat table; writes the chosen
/// threat level into *level.
sim::AutopilotCommand EvaderCommand(const Scenario& sc, const EnvState& state, int k, int* level);

/// Control for UAV `k` (an evader index into state.uav): the autopilot flying EvaderCommand.
sim::Control EvaderControl(const Scenario& sc, const sim::AutopilotGains& gains, const EnvState& state, int k,
                           int* level);

/// The scripted models' arena handling: within evader_wall_margin_m of a wall the unit horizontal direction
/// (hx, hy) is blended toward the centre (renormalized); near the floor / ceiling the flight-path angle is
/// pulled up / down. Shared by every evader model.
void BlendInsideArena(const Scenario& sc, const sim::UavState& s, double* hx, double* hy);
double LimitGammaNearFloorAndCeiling(const Scenario& sc, const sim::UavState& s, double gamma);

/// Index of the threat level for distance d_m (first level with d_m < below_m).
int ThreatLevelIndex(const Scenario& sc, double d_m);

}  // namespace uavpursuit::env
