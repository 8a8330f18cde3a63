// The training loop, the same for every learner (rl/learner.h): a VecEnv of cfg.num_envs envs steps in
// lockstep, one batched exploring Act of the learner per decision, the transitions go to the learner
// (Observe), and the update work the learner says is due runs sequentially or, with overlap_updates, on a
// learner thread. The phased-optimisation schedules (noise and lr decay, distance curriculum) are in
// rl/schedules.h; for the DDPG-style learners, critic warm-up and delayed actor updates are in the learner.
//
// Outputs in opt.out_dir: config.yaml (resolved config), metrics.csv (eval/training_log.h: one row per
// finished episode, episodes of one VecEnv step ordered by env index), checkpoint.pt (rl/checkpoint.h; every
// checkpoint_every_episodes and at the end), policy.pt (final actor), wall_time.csv (episode,wall_s: the run's
// wall time when each episode ended, across resumes; the one output that is not reproducible, so it is kept
// apart from metrics.csv, whose env_steps column gives the sample axis), and with validation.until_success
// target.json (where the target was reached; the run stops there). Checkpoints are taken at VecEnv-step
// boundaries and hold every piece of state (the learner's whole state, env states and observations, episode
// counters, counters, metrics), so resuming reproduces an uninterrupted run exactly (same seed, same --threads).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {

struct TrainOptions {
  int episodes = 1000;      ///< total episode budget (a resumed run continues up to it)
  uint64_t seed = 1;
  std::string out_dir;
  bool resume = false;      ///< continue from out_dir/checkpoint.pt (InputError if missing)
  int env_threads = 1;      ///< the learner's update threads, and VecEnv stepping threads from 128 envs (StepThreads)
  /// Test hook: stop (after checkpointing) once this many episodes are done; 0 = off. Simulates a kill.
  int stop_after_episodes = 0;
  /// When set and true (common/interrupt.h StopRequested: Ctrl-C), stop at the next episode boundary after
  /// checkpointing, as stop_after_episodes does; TrainResult::interrupted says so.
  const std::atomic<bool>* stop_requested = nullptr;
  /// The command named when another process holds out_dir's lock ("train"; a study's runs: "experiment").
  std::string lock_command = "train";
  /// Files (path, content) written once the lock is held, before the first episode of a fresh run (`train
  /// --comms` writes channel.yaml so): a refused second writer must not write them either.
  std::vector<std::pair<std::string, std::string>> files_when_locked;
};

/// Progress snapshot passed to the callback after every VecEnv step that finished episodes.
struct TrainProgress {
  int episodes_done = 0, episodes_total = 0;
  double episodes_per_s = 0;   ///< since the (re)start of this process
  double eta_s = 0;
  double avg_reward_1000 = 0;  ///< mean team reward over the last <= 1000 episodes
  double success_1000 = 0;     ///< success rate over the last <= 1000 episodes
  int64_t updates = 0;
  double noise = 0;
};

struct TrainResult {
  int episodes_done = 0;
  int64_t updates = 0;
  int64_t env_steps = 0;
  double wall_s = 0;           ///< this process (since start or resume)
  /// The whole run across resumes (from the checkpoint's record); -1 if a checkpoint from before that record
  /// was resumed. Time between the last checkpoint and an interruption is not counted (that work is redone).
  double wall_total_s = 0;
  double episodes_per_s = 0;
  int episodes_at_start = 0;  ///< episodes done when this process started (a resumed run's checkpoint)
  bool interrupted = false;    ///< stopped (after checkpointing) because TrainOptions::stop_requested was set
  bool non_finite = false;     ///< stopped on a NaN/inf loss (checkpoint of the state before it was saved)
  std::string message;         ///< the non-finite loss message
  double success_1000 = 0;
  double avg_reward_1000 = 0;
  /// With validation: the episode whose policy was kept (policy.pt), its validation successes (-1: none).
  int best_episode = -1;
  int best_successes = -1;
  double best_capture_s = 0;
  /// Stop when good (cfg.validation.until_success): whether a validation reached the target, and where (the
  /// episode, environment steps = VecEnv steps x num_envs, wall time of the whole run; also in target.json).
  bool reached_target = false;
  int target_episode = -1;
  int64_t target_env_steps = -1;
  double target_wall_s = -1;
  /// Start replay (cfg.start_replay): training episodes started from a kept failed start, over the whole run.
  int64_t start_replays = 0;
  /// Where the wall time went (s): actor forward for acting (+ noise), env steps, replay inserts and
  /// minibatch sampling, updates (sequential: running them; overlapped: waiting for the learner thread),
  /// checkpoint/metrics/policy writes.
  struct Split {
    double act_s = 0, env_s = 0, replay_s = 0, update_s = 0, io_s = 0;
  } split;
  /// This process's CPU time over the run (user + system, every thread, getrusage) and the part of it spent
  /// spinning for work (SpinNanoseconds, common/parallel.h): cpu_s - spin_s is the useful work; divided by the
  /// wall time and the thread count, how busy the cores were.
  double cpu_s = 0, spin_s = 0;
};

/// Runs (or resumes) training. Throws InputError on bad input (including --resume without a checkpoint or a
/// checkpoint that disagrees with the scenario/config/seed).
TrainResult Train(const env::Scenario& scenario, const TrainConfig& cfg, const TrainOptions& opt,
                  const std::function<void(const TrainProgress&)>& progress = {});

}  // namespace uavpursuit::rl
