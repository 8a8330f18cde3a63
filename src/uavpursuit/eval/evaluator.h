// Evaluation: runs episodes with fixed per-episode seeds DeriveSeed(root_seed, episode), so every policy
// evaluated with the same root seed meets the same initial conditions (common random numbers).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::eval {

/// One row of a recorded trajectory (one UAV at one decision time).
struct TrajectoryRow {
  int episode;
  double t_s;
  int uav;  ///< index: pursuers first
  double x_m, y_m, z_m, v_mps;
  env::Status status;
  double gamma_rad = 0, psi_rad = 0, bank_rad = 0;  ///< flight-path angle, heading, current bank
  double target_dist_m = 0;  ///< pursuer: to its nearest live evader; evader: to its nearest live pursuer (m)
  int threat = -1;           ///< evader: Table 1 level index at target_dist_m (-1 for pursuers)
  uint32_t links = 0;        ///< pursuer: bit s = a message of pursuer s reached it this decision (0 for evaders)
};

struct EpisodeResult {
  int episode = 0;
  uint64_t seed = 0;
  uint64_t start = 0;  ///< env::StartFingerprint of its initial condition (0: not recorded, older files)
  env::EpisodeStats stats;
};

/// The most episodes one evaluation takes (their results are held in memory).
inline constexpr int kMaxEvalEpisodes = 10'000'000;

struct EvalOptions {
  int episodes = 1000;
  uint64_t seed = 1;
  int threads = 0;            ///< 0 = all hardware threads
  int record_episodes = 0;    ///< record trajectories of the first K episodes
  int unit_size = 64;         ///< episodes per work unit (one policy batch); fixed so results ignore threads
  std::function<void(int done, int total)> progress;  ///< optional, called from worker threads (serialised)
};

struct EvalSummary {
  int episodes = 0;
  int successes = 0;
  double success_rate = 0;
  double success_ci95[2] = {0, 0};       ///< Wilson
  double mean_capture_time_s = 0;        ///< over successful episodes (NaN if none)
  double capture_time_ci95[2] = {0, 0};  ///< t-interval of the mean over successful episodes
  double median_capture_time_s = 0;
  double collisions_per_episode = 0;
  double crashes_per_episode = 0;
  double mean_team_reward = 0;
  int timeouts = 0;
  int pursuers_lost = 0;
  int numerical_failures = 0;
  int evaders_lost = 0;             ///< episodes ended by evader ground impacts (not captures)
  int failures_with_collision = 0;  ///< failed episodes in which pursuers collided (diagnostic)
};

struct EvalRun {
  std::vector<EpisodeResult> episodes;
  std::vector<TrajectoryRow> trajectory;
  EvalSummary summary;
  double wall_s = 0;
};

/// Runs the evaluation. `policy` is cloned once per thread.
EvalRun Evaluate(const env::Scenario& sc, const env::RewardConfig& reward, const policy::PursuerPolicy& policy,
                 const EvalOptions& opt);

/// Aggregates per-episode results.
EvalSummary Summarize(const std::vector<EpisodeResult>& episodes);

/// What `uavpursuit eval --out` writes: the run's summary as JSON (scenario, policy, counts, rates with their
/// intervals; a non-finite mean is null) and a "timing" object, the only part that depends on the machine.
std::string EvalSummaryJson(const EvalRun& run, const env::Scenario& sc, const std::string& scenario_file,
                            const std::string& policy_name, const std::string& policy_spec, uint64_t seed);

/// Writes the trajectory CSV atomically (header report::kTrajectoryCsvHeader, report/trajectory_csv.h: the nine
/// columns of the first version, then the attitude, the distance to the target, the threat level, the
/// communication links and the scenario name).
void WriteTrajectoryCsv(const std::string& path, const env::Scenario& sc, const std::vector<TrajectoryRow>& rows);
/// The text WriteTrajectoryCsv writes.
std::string TrajectoryCsvText(const env::Scenario& sc, const std::vector<TrajectoryRow>& rows);

/// The recorder of `eval --record`, after a reset or a step of `e`: a row per UAV still active before this call
/// (its final status row when it just ended), `last_status` updated ([N_p + N_e], the statuses at the reset: absent
/// pursuers are never recorded).
void RecordTrajectoryStep(const env::PursuitEnv& e, int episode, std::vector<TrajectoryRow>* rows,
                          std::vector<env::Status>* last_status);

/// Name of UAV index k: PUAV1.. for pursuers, EUAV1.. for evaders.
std::string UavName(const env::Scenario& sc, int k);

}  // namespace uavpursuit::eval
