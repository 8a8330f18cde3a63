// learner.csv, a learner's update statistics: one row per finished update (MAPPO: one per rollout; the replay
// learners: one per rl::kReplayStatsEvery updates, that update's),
// written by rl::Train (and held in its checkpoints) and read back by `plot learner`. Header: the key columns
// `episode,env_steps,updates`, then one column per statistic the learner reports (rl::UpdateWork::diagnostics,
// e.g. policy_loss, approx_kl, clip_frac, entropy, std_speed, explained_variance). The one definition of the key
// columns and the strict reader.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace uavpursuit::report {

/// The key columns that start every learner.csv header (without a trailing comma).
inline constexpr const char* kLearnerLogKeyColumns = "episode,env_steps,updates";

struct LearnerLog {
  std::vector<std::string> columns;           ///< the statistics' names, in file order (after the key columns)
  std::vector<int64_t> episode;               ///< training episodes finished when the update finished (non-decreasing)
  std::vector<int64_t> env_steps;             ///< environment steps of the run then (non-decreasing)
  std::vector<int64_t> updates;               ///< the learner's update count then (strictly increasing)
  std::vector<std::vector<double>> values;    ///< values[row][column]; NaN where the cell reads "nan"

  /// Index of statistic `name` in `columns`, or -1.
  int Column(const std::string& name) const;
};

/// Parses a whole file: the header (kLearnerLogKeyColumns, then >= 1 distinct statistic names of letters, digits
/// and '_'), then rows of as many cells (key columns non-negative integers, statistics finite numbers or "nan";
/// blank lines skipped; zero rows allowed). Throws InputError "<label>:<line>: <rule>".
LearnerLog ParseLearnerLog(const std::string& text, const std::string& label);
/// ParseLearnerLog of a file (InputError naming the path if it cannot be read).
LearnerLog ReadLearnerLog(const std::string& path);

/// One training run for PlotLearnerLogs: its directory (learner.csv, and metrics.csv / validation.csv for the
/// `success` / `validation` panels) and its label in the key.
struct LearnerPlotInput {
  std::string label;
  std::string dir;
};

struct LearnerPlotOptions {
  /// One panel per name: a learner.csv statistic, `success` (training success rate from metrics.csv, moving
  /// average over `success_window` episodes) or `validation` (validation.csv: success on the validation
  /// episodes). Empty: those of kDefaultLearnerPlotStats that every run has.
  std::vector<std::string> stats;
  bool x_env_steps = false;  ///< x axis: environment steps instead of training episodes
  int window = 1;            ///< moving average over this many learner.csv rows (>= 1)
  int success_window = 500;  ///< episodes (>= 1)
  std::string title;
  int width_px = 1400;
};

/// The panels of `plot learner` without --stats (those every run has): MAPPO's, then the replay learners'.
inline const std::vector<std::string> kDefaultLearnerPlotStats = {
    "success",  "validation",  "std_speed",        "std_heading",       "approx_kl", "explained_variance",
    "q_mean",   "target_mean", "critic_grad_norm", "action_saturation"};

/// Stacked panels of the runs' update statistics against episodes (or env steps), one line per run. A run
/// without learner.csv (trained by a revision before its learner logged one), an unknown statistic, a
/// `validation` panel for a run without validation.csv or a malformed file: InputError naming the file and
/// the rule.
void PlotLearnerLogs(const std::vector<LearnerPlotInput>& runs, const std::string& png_path,
                     const LearnerPlotOptions& opt);

}  // namespace uavpursuit::report
