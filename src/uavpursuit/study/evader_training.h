// Training a learned evader (env/learned_evader.h) against a fixed pursuer method by the cross-entropy method
// (Rubinstein 1999; for policies, Szita & Lorincz 2006, "Learning Tetris using the noisy cross-entropy
// method"): a diagonal Gaussian over the net's weights; each generation samples `population` nets, flies each
// against the pursuers on the same `episodes` initial conditions (common random numbers), keeps the `elites`
// best by the evader's score (the mean over a pool of pursuers, when given several) and refits the Gaussian to them, with extra noise decaying to zero over the run.
// The evader's score of an episode: 1 if it was not captured (timeout or pursuers lost), else the capture
// time over the time limit (so being caught later is better), 0 for its own crash. Each generation the mean
// net is scored on fixed validation episodes; the best so far is DIR/evader.json. Every draw is seeded:
// the same options give the same file, whatever the thread count. Restartable (DIR/state.json). With
// gnuplot, DIR/progress.png draws the scores and the pursuers' validation success per generation.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/env/scenario.h"

namespace uavpursuit::study {

struct EvaderTrainingOptions {
  /// What it trains against: --policy specs (rules with parameters, policy files). Several = a pool: every net
  /// flies the same episodes against each, and its score is the mean over the pool (population-based training
  /// against fixed opponents), so it cannot win by exploiting one pursuer's geometry alone.
  std::vector<std::string> pursuers = {"intercept"};
  int generations = 60;
  int population = 32;
  int elites = 8;
  int episodes = 24;              ///< per candidate and generation
  int validation_episodes = 200;  ///< for the mean net, every generation (fixed seeds)
  int hidden = 16;
  double init_std = 0.1;          ///< initial std of every weight (mean: the full-speed fleeing net)
  double extra_std = 0.02;        ///< added to the refitted std, decaying linearly to 0 at the last generation
  uint64_t seed = 1;
  int threads = 0;                ///< 0 = all cores
  std::string out_dir;
  bool resume = false;            ///< continue DIR/state.json (same options)
  int stop_after = 0;             ///< testing: return after this many generations of this call (0 = run on)
  std::string command;            ///< recorded in the evader file
};

/// One generation's numbers (DIR/progress.csv row).
struct EvaderGeneration {
  int generation = 0;              ///< 1-based
  double mean_score = 0;           ///< over the population
  double elite_score = 0;          ///< mean over the elites
  double validation_score = 0;     ///< the mean net on the validation episodes
  double pursuer_success = 0;      ///< the pursuers' success rate on them (mean over the pool)
  double pursuer_capture_s = 0;    ///< their mean capture time (mean over the pool's; NaN if none)
  double mean_std = 0;             ///< mean std of the Gaussian after the refit
  double wall_s = 0;               ///< cumulative
};

struct EvaderTrainingResult {
  int generations_done = 0;
  int best_generation = 0;
  double best_validation_score = -1;
  EvaderGeneration last;
};

/// Trains into opt.out_dir (evader.json, progress.csv, state.json). `sc` is the scenario the evader flies in
/// (its own evader model is replaced by the candidates). InputError for bad options, a pursuer spec that does
/// not resolve, or a state.json from other options.
EvaderTrainingResult TrainEvader(const env::Scenario& sc, const EvaderTrainingOptions& opt,
                                 const std::function<void(const EvaderGeneration&)>& progress = {});

}  // namespace uavpursuit::study
