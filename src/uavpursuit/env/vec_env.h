// A batch of independent PursuitEnvs stepped together (one decision for all of them per Step), with
// per-env seed streams derived from one root seed, auto-reset on demand and flat output buffers that a
// learner can wrap as tensors without copying: obs [B, N_p, D], rewards [B, N_p], flags [B].
// With threads > 1 the envs are split into one contiguous chunk per thread; a thread makes, steps and resets
// its own chunk (ThreadPool::RunOwned), so an env's state stays in one core's caches and heap.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "uavpursuit/common/parallel.h"
#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::env {

struct CompletedEpisode {
  int env_index;
  EpisodeStats stats;
};

/// Advances envs[0..n) (none done; one scenario) one decision each, bitwise as envs[k]->Step(actions[k],
/// rewards[k]) (then Observe(obs[k]) unless `obs` is null), with the sim calls batched across the envs' UAVs
/// (VecEnv's step, also for callers that keep their own envs, e.g. the evaluator). outcomes[k]: env k's.
void StepBatched(int n, PursuitEnv* const* envs, const float* const* actions, float* const* rewards,
                 StepOutcome* outcomes, float* const* obs = nullptr);

class VecEnv {
 public:
  /// Env b's k-th episode starts from seed DeriveSeed(DeriveSeed(root_seed, b), k).
  VecEnv(const Scenario* scenario, const RewardConfig* reward, int num_envs, uint64_t root_seed, int threads = 1);

  /// Resets every env to its next episode and observes.
  void ResetAll();
  /// One decision for every env. `actions` is [B, N_p, kActionDim]. An env that is already done is not
  /// stepped (its observation and flags stay, its rewards are 0: a learner resets it with ResetDone, the
  /// Python API without auto-reset leaves it frozen). Afterwards obs() holds the post-step observation (the
  /// final one for envs that just ended).
  void Step(const float* actions);
  /// Per-env actions from a rule (called for env b on the thread that steps it, just before its step),
  /// written into `actions` [B, N_p, kActionDim]; then the same as Step(actions). The rule must only
  /// read env b and write its own slice.
  using ActionFn = std::function<void(int b, const PursuitEnv& env, float* actions_b)>;
  void StepWith(float* actions, const ActionFn& policy);
  /// Resets the envs that ended in the last Step and overwrites their observation; returns how many.
  int ResetDone();
  /// fn(b, env b) for every env, each on the thread that steps it (fn must only write env b's own slots of
  /// its outputs): reading every env's state from the calling thread would pull the other threads' cache
  /// lines across (the Python module's per-step copies: docs/performance.md "Python API").
  using EnvFn = std::function<void(int b, const PursuitEnv& env)>;
  void ForEach(const EnvFn& fn) const;
  /// Stats of the episodes that ended in the last Step (cleared by the next Step).
  const std::vector<CompletedEpisode>& completed() const { return completed_; }

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_pursuers() const { return n_p_; }
  int obs_dim() const { return obs_dim_; }
  const float* obs() const { return obs_.data(); }
  float* mutable_obs() { return obs_.data(); }
  const float* rewards() const { return rewards_.data(); }
  const uint8_t* terminated() const { return terminated_.data(); }
  const uint8_t* truncated() const { return truncated_.data(); }
  /// Env b, to change (the next ResetDone then checks every env for done ones).
  PursuitEnv& env(int b) {
    done_known_ = false;
    return *envs_[b];
  }
  const PursuitEnv& env(int b) const { return *envs_[b]; }
  /// Episode counters per env (for checkpoints: restoring them and the env states resumes exactly).
  std::vector<uint64_t>& episode_counters() { return episode_counter_; }
  /// The seed env b's current episode started from (Reset(seed); part of its state, so a checkpoint keeps it).
  uint64_t episode_seed(int b) const { return envs_[b]->state().seed; }
  /// Env b's next reset starts from `seed` instead of its stream's next one (whose counter does not advance):
  /// a learner replays a start it failed on (rl/trainer.h, start_replay). One-shot.
  void SetNextSeed(int b, uint64_t seed) {
    next_seed_[b] = seed;
    has_next_seed_[b] = 1;
  }
  /// UAV-substeps integrated so far (live UAVs x substeps), for throughput measurement.
  uint64_t uav_substeps() const;
  /// Skips observation writing (benchmarks of the pure simulator); default true.
  void set_observe(bool on) { observe_ = on; }

 private:
  static constexpr int kChunkMax = 256;  ///< envs per StepBatched call (a thread's chunk in pieces)
  void ResetOne(int b);
  /// The envs split into one contiguous chunk per thread: how many, and chunk c's [lo, hi).
  int num_chunks() const { return std::min(num_envs(), threads_); }
  std::pair<int, int> ChunkRange(int c) const;
  /// fn(c, lo, hi) for every chunk, each on its own thread (ThreadPool::RunOwned; -1: never taken by another).
  void RunChunks(const std::function<void(int c, int lo, int hi)>& fn,
                 int steal_after_us = ThreadPool::kDefaultStealAfterUs) const;
  void StepImpl(const float* actions, float* write_actions, const ActionFn* policy);
  std::vector<std::unique_ptr<PursuitEnv>> envs_;
  std::vector<uint64_t> stream_seed_, episode_counter_;
  std::vector<uint64_t> next_seed_;
  std::vector<uint8_t> has_next_seed_;
  std::vector<uint64_t> substeps_per_env_;
  int n_p_, obs_dim_, threads_;
  bool observe_ = true;
  std::vector<float> obs_, rewards_;
  std::vector<uint8_t> terminated_, truncated_;
  std::vector<uint8_t> skipped_;  ///< per env: done before the current Step (not stepped)
  std::vector<CompletedEpisode> completed_;
  std::vector<std::vector<CompletedEpisode>> chunk_completed_;  ///< per chunk of a step: its ended episodes
  std::vector<int> chunk_resets_;                               ///< per chunk of ResetDone: envs reset
  std::vector<int> chunk_done_;  ///< per chunk: its done envs after the last Step (valid while done_known_)
  bool done_known_ = false;      ///< false once an env was handed out to change (env(b)) since the last Step
  std::unique_ptr<ThreadPool> pool_;  ///< persistent workers when threads > 1
};

}  // namespace uavpursuit::env
