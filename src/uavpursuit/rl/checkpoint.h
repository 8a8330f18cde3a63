// The training checkpoint (checkpoint.pt, a torch archive; version 1). Root keys:
//   meta              json string: version, algo, scenario, num_pursuers, num_evaders, obs_dim, seed, config
//                     (the resolved training config as YAML), wall_s_total (s, the whole run so far),
//                     scenario_digest, validation_digest, channel (CheckpointMeta; absent in older checkpoints)
//   <learner keys>    written by Learner::Save (the off-policy learners: learner, replay, rng_replay, rng_noise)
//   env_states        uint8 blob: raw bytes of every env's plain state structs, env by env
//   episode_counters  int64 [B]: each env's episode counter (its next reset seed)
//   start_replay      int64 [K]: the failed starts kept for replay, oldest first (TrainConfig::start_replay)
//   start_replays     int64 [1]: training episodes started from a kept start so far
//   vec_obs           float [B, N, D]: the observations the next step acts on
//   counters          int64 [4]: episodes done, VecEnv steps, critic updates, actor updates
//   metrics           string: the metrics.csv rows (eval/training_log.h) without the header
//   validation        string (with validation only): the validation.csv rows without the header
//   validation_best   double [3] (with validation only): best episode, its successes, its mean capture time
// A checkpoint is taken at a VecEnv-step boundary with no update in flight, so resuming from it reproduces
// the uninterrupted run exactly. Keys may be added; none may be removed or renamed (old checkpoints resume).
// The archive is followed by a checksum footer over all of it (common/integrity.h), verified before anything is
// read: a learner's keys are covered without the learner doing anything.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/report/training_log.h"
#include "uavpursuit/rl/learner.h"

namespace uavpursuit::rl {

/// The run a checkpoint belongs to; a resume must be the same run.
struct CheckpointMeta {
  std::string algo;
  std::string scenario;
  int num_pursuers = 0, num_evaders = 0, obs_dim = 0;
  uint64_t seed = 0;
  std::string config_yaml;  ///< TrainConfigToYaml of the run's config
  /// What the run trains on, checked on resume when the checkpoint records it (checkpoints from before do not):
  /// the scenario's and the validation scenario's content digests (env::Scenario::content_digest) and the
  /// channel the envs use (env::CommsToYaml: the file's, or --comms / channel.yaml).
  std::string scenario_digest, validation_digest, channel;
  std::string scenario_file, validation_file;  ///< for messages only (not recorded)
};

/// The training loop's state between VecEnv steps (the learner holds its own).
struct LoopState {
  int episodes_done = 0;
  int64_t env_steps = 0;
  UpdateCounts updates;  ///< updates scheduled so far (all applied at a checkpoint)
  std::vector<report::TrainingLogRow> metrics;
  /// Validation (cfg.validation): validation.csv rows "episode,successes,episodes,mean_capture_time_s,best"
  /// and the best validated policy so far (-1: none yet).
  std::vector<std::string> validation_rows;
  int best_episode = -1;
  int best_successes = -1;
  double best_capture_s = std::numeric_limits<double>::infinity();
  /// SHA-256 of policy_best.pt as this run wrote it ("" unknown: none yet, or a checkpoint older than the record),
  /// so the run's end copies its own validated best into policy.pt and not a file put there since.
  std::string best_sha256;
  /// learner.csv: the header and one row per update work whose learner logs statistics (UpdateWork::diagnostics;
  /// MAPPO: one per rollout). Empty for the learners that log none.
  std::string learner_log_header;
  std::vector<std::string> learner_log_rows;
  /// Start replay (TrainConfig::start_replay): the reset seeds of the training episodes that failed and have not
  /// been captured on a replay since, oldest first.
  std::vector<uint64_t> start_replay;
  int64_t start_replays = 0;  ///< training episodes started from a kept start so far
};

/// Everything of a VecEnv's state a checkpoint holds.
struct EnvSnapshot {
  std::string states;                      ///< the env_states blob
  std::vector<uint64_t> episode_counters;  ///< [B]
  std::vector<float> obs;                  ///< [B, N, D]
};

/// Writes a checkpoint atomically, streamed to the file (the replay can be 1 GB, so it is not assembled in
/// memory first). `wall_s_total` is the run's wall time so far (-1: unknown).
void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, double wall_s_total, const Learner& learner,
                    env::VecEnv& venv, const LoopState& state, bool with_validation);

/// What LoadCheckpoint returns besides the learner's state (loaded into the learner).
struct LoadedCheckpoint {
  double wall_s_total = -1;  ///< -1 for checkpoints from before the record
  LoopState state;
  EnvSnapshot envs;          ///< apply with RestoreEnvs once the envs are reset under the checkpoint's curriculum
};

/// Reads the checkpoint at `path` made for the run `expect`. Throws InputError (one line, naming the file) if it
/// is missing, not a checkpoint, corrupted (checksum mismatch), or from another algo, scenario, seed or config. A
/// checkpoint from before checksums loads with a one-line warning.
LoadedCheckpoint LoadCheckpoint(const std::string& path, const CheckpointMeta& expect, bool with_validation,
                                Learner& learner);

/// Overwrites the states, episode counters and observations of `venv` (reset first, which sizes its per-env
/// state) from a snapshot. Throws InputError naming `what` if the snapshot is for another shape.
void RestoreEnvs(const EnvSnapshot& snapshot, env::VecEnv& venv, const std::string& what);

/// Encoding helpers for the learners' keys: an Rng's 256-bit state as int64 [4], and back.
torch::Tensor RngToTensor(const Rng& rng);
void RngFromTensor(const torch::Tensor& t, Rng* rng);
/// A fresh tensor read from `archive` (InputArchive::read into a defined tensor fails across sizes).
torch::Tensor ReadTensor(torch::serialize::InputArchive& archive, const char* key);

/// Refuses, before torch parses it, a torch archive whose TorchScript type records (code/*.py) are not the plain
/// module declarations an OutputArchive writes (`class Module(Module):`, `__parameters__`/`__buffers__` lists,
/// `name : Type` lines, the types acyclic): LibTorch 1.13's type parser crashes (SIGSEGV) on some malformed ones
/// (fuzz/regressions/fuzz_policy_file/); whose zip directory declares a record larger than the archive can hold
/// (torch allocates the declared size); or whose pickle records (*.pkl) break the rules of checkpoint.cc
/// `CheckPickle` (lengths, memo indices, stack effects). `read(pos, buf, n)` reads the archive's bytes, `size` is
/// its size. Throws InputError "`path`: corrupt `what` (<record> line <k>: ...)".
void CheckArchiveTypes(const std::function<size_t(uint64_t pos, void* buf, size_t n)>& read, uint64_t size,
                       const std::string& path, const std::string& what);
/// The same for an archive held in memory.
void CheckArchiveTypes(const std::string& bytes, const std::string& path, const std::string& what);

}  // namespace uavpursuit::rl
