// Learner throughput measurements for `uavpursuit bench` (docs/performance.md): actor inference at a batch
// size, gradient updates at the training batch size, and short training runs.
#pragma once

#include <string>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {

struct InferenceBench {
  double pursuer_decisions_per_s = 0;  ///< batch * N_p actions per forward
  double latency_us = 0;               ///< per forward call
};

/// Deterministic actor forward (no grad) of `algo` on `batch` envs of scenario `sc`, for >= min_seconds.
InferenceBench MeasureInference(const std::string& algo, const env::Scenario& sc, int batch, double min_seconds);

/// How MeasureBrnnInference runs the BRNN-RL actor: the single pass over the team, or decentralized (each
/// pursuer on the messages it holds, ForwardDecentralized) with every held message the sender's current one
/// (a lossless channel), every teammate's message one decision late and the same at every receiver (a fixed
/// latency), the current messages with each link lost with probability 0.2 (i.i.d. loss: the receivers'
/// pictures differ), every teammate's message one to three decisions late, the delay drawn per link (a jittered
/// latency: receivers share a copy only where their delays agree), or every held message an older one that
/// differs per receiver (the worst case: nothing shared; each one its sender sent 1 to N - 1 decisions before).
enum class BrnnInferenceMode { kSinglePass, kDecentralizedCurrent, kDecentralizedLate, kDecentralizedLossy,
                               kDecentralizedJitter, kDecentralizedStale };
/// A short label of a decentralized mode ("current", "late", "20 % loss", "jitter", "stale"; "single pass").
const char* BrnnInferenceModeName(BrnnInferenceMode mode);

/// The BRNN-RL actor (shipped brnn config, untrained) on `batch` envs of `sc`, for >= min_seconds, over a cyclic
/// sequence of 16 decisions (a late copy is what its sender sent that many decisions before). `cached`: the
/// decentralized modes act through an nn::SentMessageCache, as policy files do.
InferenceBench MeasureBrnnInference(const env::Scenario& sc, int batch, BrnnInferenceMode mode, double min_seconds,
                                    bool cached = false);

struct UpdateBench {
  double updates_per_s = 0;
  double ms_per_update = 0;
};

/// Gradient updates (critic + actor + targets) on random replay contents, at `batch` (0: the config's batch size);
/// for an on-policy learner its minibatch updates over rollouts of random observations (`batch` ignored).
UpdateBench MeasureUpdates(const std::string& algo, const env::Scenario& sc, double min_seconds, int batch = 0);

struct TrainBench {
  int episodes = 0;
  double wall_s = 0;
  double episodes_per_s = 0;
  double env_decisions_per_s = 0;  ///< env decision steps (one per env per VecEnv step)
  double updates_per_s = 0;
  double peak_rss_mib = 0;         ///< of this process so far
};

/// Trains `algo` with its shipped config (configs/<algo>.yaml) for `episodes` episodes into a temp dir.
TrainBench MeasureTraining(const std::string& algo, const env::Scenario& sc, int episodes);
/// Same with a given config (no checkpoints inside the measurement).
TrainBench MeasureTraining(TrainConfig cfg, const env::Scenario& sc, int episodes);
/// configs/<algo>.yaml (or the built-in defaults if the file is missing).
TrainConfig ShippedConfig(const std::string& algo);

}  // namespace uavpursuit::rl
