// Simulator throughput: a VecEnv of heuristic pursuers vs threat-aware evaders, full decision steps
// (decisions, autopilot, RK4 substeps, capture/collision checks, rewards and observations), auto-reset.
#pragma once

#include <cstdint>

#include "uavpursuit/env/scenario.h"

namespace uavpursuit::eval {

struct SimThroughput {
  double uav_substeps_per_s = 0;
  double decisions_per_s = 0;  ///< env decision steps per second
  uint64_t uav_substeps = 0;
  double wall_s = 0;
};

/// Steps `num_envs` envs for at least `min_seconds` on `threads` threads.
SimThroughput MeasureSimThroughput(const env::Scenario& sc, int num_envs, int threads, double min_seconds,
                                   uint64_t seed = 7);

}  // namespace uavpursuit::eval
