// One pursuit-evasion episode (docs/design.md "Episode rules", "Observation", "Action").
// Pursuers act through a bounded action a in [-1, 1]^3 (heading offset, flight-path angle, speed) that the
// shared autopilot turns into overloads; evaders fly an EvaderModel (env/evader.h; by default the scenario's
// threat table). The action and observation layout is env/spaces.h.
// State is a plain copyable struct: copying a PursuitEnv clones the episode.
#pragma once

#include <cstdint>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/env/reward.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/spaces.h"
#include "uavpursuit/sim/autopilot.h"
#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::env {

/// What became of a UAV.
/// kAbsent: a pursuer that sits this episode out (the scenario's `randomize: pursuers:` drew a smaller team);
/// like a lost one it takes no part in anything, from the start.
enum class Status : uint8_t { kActive = 0, kCaptured = 1, kCrashed = 2, kCollided = 3, kAbsent = 4 };
const char* ToString(Status s);

/// Why an episode ended. kEvadersLost: no evader left but not all captured (an evader hit the ground).
enum class Outcome : uint8_t { kRunning = 0, kSuccess, kPursuersLost, kTimeout, kNumericalFailure, kEvadersLost };
const char* ToString(Outcome o);

/// Episode statistics, valid once Outcome != kRunning.
struct EpisodeStats {
  Outcome outcome = Outcome::kRunning;
  double capture_time_s = 0;   ///< time of the last capture (success only)
  double duration_s = 0;
  int decisions = 0;
  int captures = 0;
  int collisions = 0;          ///< pursuer-pursuer collision events (contact onsets)
  int crashes = 0;             ///< ground impacts (any UAV)
  double team_reward = 0;      ///< sum over decisions of the mean pursuer reward
  bool success() const { return outcome == Outcome::kSuccess; }
};

/// The plain-value state of an episode.
struct EnvState {
  std::vector<sim::UavState> uav;   ///< pursuers [0, N) then evaders [N, N+M)
  std::vector<sim::Control> control;
  std::vector<Status> status;
  std::vector<int> level;           ///< evaders: current threat level index (-1 for pursuers)
  std::vector<double> target_dist_m;  ///< pursuers: distance to their nearest live evader after the last step
  std::vector<uint8_t> contact;      ///< pursuer pairs (a*N+b, a<b) in contact in the last substep
  double t_s = 0;
  int fan_placement = 0;            ///< index into init.fan_placements used this episode
  uint64_t seed = 0;
  EpisodeDraw draw;                 ///< this episode's scale factors (`randomize:`; all 1 without it)
  EpisodeStats stats;
  CommState comm;                   ///< the channel's state (empty for the perfect channel, env/comms.h)
};

/// A 64-bit fingerprint (FNV-1a) of an episode's initial condition, taken right after Reset: every UAV's
/// state (position, speed, angles, bank), its status (team-size draws leave pursuers absent), the fan
/// placement and the episode's randomization draws. Two evaluations met the same starts iff their episodes'
/// fingerprints agree; the channel and the evaders' model do not enter it (they change what follows, not
/// where it starts). Never 0 (0 means "not recorded" in files from before it).
uint64_t StartFingerprint(const EnvState& s);

/// Result of one decision step, per pursuer where applicable.
struct StepOutcome {
  bool terminated = false;  ///< success or all pursuers lost: do not bootstrap
  bool truncated = false;   ///< time limit or numerical failure: bootstrap from the final observation
};

class EvaderModel;
struct UavKinematics;  // env/observation.h

class PursuitEnv {
 public:
  static constexpr int kMaxUavs = 32;  ///< pursuers + evaders per env
  /// `scenario`, `reward` and `evader` must outlive the env. `evader` flies every evader: the place a learned
  /// or scripted evader plugs in; nullptr selects the scenario's threat table (ThreatAwareEvader).
  PursuitEnv(const Scenario* scenario, const RewardConfig* reward, const EvaderModel* evader = nullptr);

  /// Draws the initial condition from `seed` (the only randomness of an episode); with the scenario's
  /// `randomize:` also the episode's scale factors (EnvState::draw), from the seed's own stream.
  void Reset(uint64_t seed);
  /// Advances one decision interval. `actions` holds num_pursuers * kActionDim values in [-1, 1] (clamped);
  /// `rewards` receives num_pursuers values. Must not be called once done().
  StepOutcome Step(const float* actions, float* rewards);
  /// Step() in phases, for batching the integration across envs (VecEnv): BeginStep(actions); then per
  /// chunk of c = min(substep_chunk(), substeps left) substeps while !done(): CollectSubsteps lists the live
  /// UAVs to integrate (returns how many, <= kMaxUavs) with their start states, the caller runs
  /// sim::StepCartesianSubstepsMany on them for c substeps (alone or together with other envs' UAVs: this
  /// env's at indices [first, first + how many) of the call), and FinishSubsteps(c, trajectories, first)
  /// applies the rules substep by substep on that trajectory until the env is done (a UAV captured, crashed or collided at a
  /// substep keeps that substep's state, as if it had stopped there: the UAVs are independent within a
  /// decision, so integrating them ahead changes nothing); EndStep(rewards) closes the decision. Bitwise the
  /// same as Step().
  /// BeginStep and EndStep are themselves phases around batched sim calls, so that a caller can run each call
  /// for several envs at once: BeginStep(actions) is CollectCommands(actions, ...) (this decision's autopilot
  /// inputs of the live UAVs, returns how many, <= kMaxUavs), sim::AutopilotMany on them with
  /// autopilot_gains() and the scenario's decision interval, ApplyControls(their controls, ...) (stores them
  /// and lists the moving UAVs' inputs and outputs of sim::PrepareAndConvertMany, returns how many), then
  /// that call; EndStep is CollectEnd(...) (the UAVs to convert back from Cartesian form, how many),
  /// sim::FromCartesianClampedMany on them, then FinishEnd(rewards).
  void BeginStep(const float* actions);
  int CollectCommands(const float* actions, const sim::UavType** types, const sim::UavState** states,
                      sim::AutopilotCommand* cmds);
  int ApplyControls(const sim::Control* commanded, const sim::UavType** types, const sim::UavState** states,
                    sim::Control* controls, double* sin_max_gamma, sim::CartesianState** carts,
                    sim::PreparedControl** prepared);
  int CollectSubsteps(const sim::UavType** types, const sim::CartesianState** starts,
                      const sim::PreparedControl** controls);
  void FinishSubsteps(int count, const sim::SubstepTrajectories& trajectories, int first);
  StepOutcome EndStep(float* rewards);
  int CollectEnd(const sim::UavType** types, const sim::CartesianState** carts, double* mu_rad,
                 sim::UavState** outs);
  StepOutcome FinishEnd(float* rewards);
  const sim::AutopilotGains& autopilot_gains() const { return gains_; }
  /// How many substeps one integration covers, c in [1, sim::kMaxSubsteps] (default sim::kMaxSubsteps; a
  /// StepBatched group takes its first env's), and whether FinishSubsteps skips the substep-by-substep rule pass
  /// over a chunk in which no rule fires (default on). Results do not depend on either (SubstepChunkingTest
  /// sets 1 without the skip, the integration and the rules substep by substep, against the defaults).
  void SetSubstepChunking(int chunk, bool skip_quiet);
  int substep_chunk() const { return substep_chunk_; }
  /// Writes the observation of every pursuer: num_pursuers * obs_dim() floats.
  void Observe(float* obs) const;
  /// The same with the kinematics of every UAV of state().uav given (env::KinematicsMany of them; VecEnv
  /// computes them for several envs in one call).
  void Observe(float* obs, const UavKinematics* kinematics) const;
  /// The messages each pursuer holds now (env/comms.h), as a decentralized actor consumes them:
  /// msgs [N, N, L] (receiver, sender, L = LocalObservationDim) and mask [N, N], 1 where the receiver holds a
  /// usable message of the sender. Row r, column r is r's own current local observation (mask 1). With the
  /// perfect channel every pursuer holds every pursuer's current local observation (mask all 1: the input of
  /// the single-pass actor, lost pursuers included, whose local block is zero but for the time). An absent
  /// pursuer (Status::kAbsent) is held by nobody and holds nobody (mask 0 off the diagonal): the actor runs
  /// as on the scenario with only the present pursuers.
  void ReceivedMessages(float* msgs, float* mask) const;
  /// What `receiver` holds of teammate `sender`: the sender's state at sending and the message's age in
  /// decisions, or false when nothing usable is held. Perfect channel: the true current state (age 0) of a
  /// live teammate. For cooperative rules (their picture of the team).
  bool TeammateState(int receiver, int sender, sim::UavState* state, int* age) const;
  bool perfect_channel() const { return !scenario_->comms.enabled; }
  /// Whether the team size is drawn per episode (`randomize: pursuers:`): pursuers [present(), N) are absent.
  bool team_varies() const { return !scenario_->randomize.pursuers.empty(); }
  /// Pursuers present this episode (the first ones; the rest are absent): num_pursuers() unless team_varies().
  int present() const { return state_.draw.pursuers > 0 ? state_.draw.pursuers : n_p_; }
  /// Whether a decentralized actor must act on ReceivedMessages rather than one pass over the whole team: a
  /// channel that is not perfect, or a team whose size varies (absent pursuers are left out of the pass).
  bool acts_on_messages() const { return !perfect_channel() || team_varies(); }

  bool done() const { return state_.stats.outcome != Outcome::kRunning; }
  int num_pursuers() const { return n_p_; }
  int num_evaders() const { return n_e_; }
  int obs_dim() const { return ObservationDim(n_p_, n_e_); }
  const Scenario& scenario() const { return *scenario_; }
  const EvaderModel& evader_model() const { return *evader_; }
  /// The evader type this episode flies: the scenario's, scaled by EnvState::draw (ScaledEvaderType).
  const sim::UavType& evader_type() const { return evader_type_; }
  const EnvState& state() const { return state_; }
  EnvState& mutable_state() { return state_; }
  const EpisodeStats& stats() const { return state_.stats; }

  /// Index of the nearest live evader to pursuer i (or -1), and its distance.
  int NearestEvader(int pursuer, double* dist_m) const;

 private:
  void PlaceInitial(Rng& rng);
  /// The rules after substep s of the current chunk (this env's UAV k at index first + chunk_index_[k] of
  /// `traj`; the positions before it those of substep s - 1 or, for s = 0, cart_): ground impacts, captures
  /// along the substep, collisions, termination.
  void FinishSubstep(int s, const sim::SubstepTrajectories& traj, int first);
  /// Whether no rule fires at any substep of the chunk (every state finite, nothing below the floor, every
  /// pursuer-evader pair beyond FinishSubstep's capture reach, no pursuer pair touching or in contact): then
  /// FinishSubsteps skips the substep-by-substep pass, whose only effects would be the clock and the positions.
  bool QuietChunk(int count, const sim::SubstepTrajectories& traj, int first) const;
  /// The channel's exchange of this decision (after Reset and every EndStep; no-op for the perfect channel).
  void ExchangeMessages();
  /// Angular spread of the live pursuers within encircle_range_m around each live evader, in [0, 1]
  /// (1 - resultant length of their unit vectors; 0 with fewer than two), from the current state.
  void EncircleSpread(double* spread, const bool* needed = nullptr) const;  ///< `needed`: only these evaders' (others 0)
  /// Pursuer i's encirclement potential in the current state: spread around its nearest live evader when
  /// within encircle_range_m and active, else 0.
  double EncirclePotential(int pursuer, const double* spread) const;
  /// The same for an active pursuer whose nearest live evader (or -1) and its distance are known.
  double EncirclePotential(int nearest, double dist_m, const double* spread) const;
  void ComputeRewards(const std::vector<double>& prev_dist, const std::vector<int>& captured_by,
                      const std::vector<int>& newly_lost, float* rewards) const;

  const Scenario* scenario_;
  const RewardConfig* reward_;
  const EvaderModel* evader_;
  int n_p_, n_e_;
  sim::AutopilotGains gains_;
  int command_uav_[kMaxUavs];  ///< between CollectCommands and ApplyControls: the UAV of each command
  int commands_ = 0;           ///< how many CollectCommands returned
  sim::UavType evader_type_;  ///< this episode's evader type (the scenario's without randomization)
  EnvState state_;
  // Per-step scratch (kept to avoid allocation in the hot loop).
  std::vector<double> prev_dist_;
  std::vector<int> prev_target_;  ///< per pursuer: its nearest live evader before this decision (closing: same_target)
  double prev_potential_[kMaxUavs];  ///< per pursuer: EncirclePotential before this decision (potential shaping)
  std::vector<int> captured_by_;   ///< per evader: pursuer that captured it this step, else -1
  std::vector<int> lost_flag_;     ///< per pursuer: 1 collided, 2 crashed this step
  std::vector<sim::PreparedControl> prepared_;  ///< per UAV: this decision's clamped control
  std::vector<sim::CartesianState> cart_;       ///< per UAV: integrator state during a decision
  std::vector<uint8_t> moving_;                 ///< per UAV: active at the start of this decision
  int substep_chunk_ = sim::kMaxSubsteps;
  bool skip_quiet_ = true;
  int chunk_index_[kMaxUavs];  ///< per UAV integrated in the current chunk of substeps: its index among them
};

}  // namespace uavpursuit::env
