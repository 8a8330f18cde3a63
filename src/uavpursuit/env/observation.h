// A pursuer's observation block by block (the layout and its scaling are env/spaces.h). PursuitEnv::Observe
// (defined in observation.cc) derives an ObservationContext once per call and writes every block with the
// functions here.
#pragma once

#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::env {

/// One UAV's kinematics as observers use it: heading sine and cosine, world-frame velocity (m/s). No default
/// initializers: ObservationContext fills the entries of the env's UAVs and leaves the rest of its array alone.
struct UavKinematics {
  double sin_psi, cos_psi;
  double v_W[3];
};

/// The kinematics of n UAVs, their sines and cosines in one batched call (sim::FastSinCosMany; VecEnv gives
/// it the UAVs of several envs at once).
void KinematicsMany(int n, const sim::UavState* const* uavs, UavKinematics* out);

/// What one Observe call derives once from the scenario and the state (each UAV appears in several
/// pursuers' observations). Holds references: valid while `sc` and `state` are unchanged.
struct ObservationContext {
  ObservationContext(const Scenario& sc, const EnvState& state);
  /// With the kinematics of state.uav given (KinematicsMany of them), not computed again.
  ObservationContext(const Scenario& sc, const EnvState& state, const UavKinematics* kinematics);

  const Scenario& sc;
  const EnvState& state;
  double time_fraction;       ///< t / time_limit_s
  double speed_scale_mps;     ///< pursuer max_speed_mps
  double distance_scale_m;    ///< 2 * init.distance_m.max
  double evader_proximity_m;  ///< 10 * capture_radius_m
  double mate_proximity_m;    ///< 20 * max(collision_radius_m, 5 m)
  UavKinematics kin[PursuitEnv::kMaxUavs];  ///< per UAV in state.uav
};

/// Pursuer i's own block: kOwnFeatures floats; all zero but kOwnTime when i is not active.
void OwnFeatures(const ObservationContext& ctx, int i, float* out);

/// Evader j (0-based among the evaders) as pursuer i sees it: kEvaderFeatures floats, all zero when the evader
/// is not active. Pursuer i must be active.
void EvaderFeatures(const ObservationContext& ctx, int i, int j, float* out);

/// What pursuer `receiver` knows of teammate `sender` (both pursuer indices, receiver active): kMateFeatures
/// floats, all zero when nothing is known. The only way teammate information enters an observation, so the
/// seam where a communication model (packet loss, latency, range) will act. Today communication is perfect:
/// every live teammate's true current state, and zeros for a lost one.
void TeammateFeatures(const ObservationContext& ctx, int receiver, int sender, float* out);

}  // namespace uavpursuit::env
