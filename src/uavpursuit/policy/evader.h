// Threat-aware evader (the paper's target strategy; the project's Table 1 lives in the scenario file).
// Each evader finds its nearest live pursuer, picks the threat level by that distance d, and flies the
// level's heading rule, vertical rule, speed and overload cap through the shared autopilot.
#pragma once

#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::policy {

/// What evader `k` (an index into state.uav) asks its autopilot for under the threat table; writes the chosen
/// threat level into *level.
sim::AutopilotCommand EvaderCommand(const env::Scenario& sc, const env::EnvState& state, int k, int* level);

/// Control for UAV `k` (an evader index into state.uav): the autopilot flying EvaderCommand.
sim::Control EvaderControl(const env::Scenario& sc, const sim::AutopilotGains& gains, const env::EnvState& state,
                           int k, int* level);

/// Index of the threat level for distance d_m (first level with d_m < below_m).
int ThreatLevelIndex(const env::Scenario& sc, double d_m);

}  // namespace uavpursuit::policy
