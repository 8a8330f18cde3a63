// metrics.csv, the training log: one row per finished training episode, written by rl::Train (and held in its
// checkpoints) and read back by the training-curve figures (report::PlotCurves). The one definition of its
// header, row format and strict reader.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace uavpursuit::report {

/// The header line of metrics.csv (without the newline).
inline constexpr const char* kTrainingLogHeader = "episode,reward,success,capture_time_s,steps,collisions,env_steps";
/// The header of files written before the env_steps column (still read; env_steps = -1).
inline constexpr const char* kTrainingLogHeaderV1 = "episode,reward,success,capture_time_s,steps,collisions";

struct TrainingLogRow {
  int episode = 0;            ///< 1-based in training runs; strictly increasing in a file
  double reward = 0;          ///< team reward of the episode (unscaled)
  bool success = false;       ///< every evader captured
  double capture_time_s = 0;  ///< s; written only for successes (NaN when read from an empty or "nan" cell)
  int steps = 0;              ///< decisions
  int collisions = 0;
  /// Environment steps of the whole run when the episode ended: decisions of one env summed over the training
  /// VecEnv's envs (VecEnv steps x num_envs). -1: not recorded (a file from before the column).
  int64_t env_steps = -1;
};

/// One row with its newline: "episode,%.6g reward,success,%.2f capture (empty unless success),steps,collisions,
/// env_steps (empty if -1)".
std::string FormatTrainingLogRow(const TrainingLogRow& r);
/// The whole file: header line, then one line per row.
std::string FormatTrainingLog(const std::vector<TrainingLogRow>& rows);

/// Parses a whole file (header first, kTrainingLogHeader or kTrainingLogHeaderV1; blank lines skipped; zero rows
/// allowed). Throws InputError
/// "<label>:<line>: <rule>" on a wrong header, column count, number, success flag, negative capture time or
/// an episode number that does not increase.
std::vector<TrainingLogRow> ParseTrainingLog(const std::string& text, const std::string& label);
/// ParseTrainingLog of a file (InputError naming the path if it cannot be read).
std::vector<TrainingLogRow> ReadTrainingLog(const std::string& path);

/// validation.csv: one row per validation of a training run (rl::Train with `validation:`), the policy's
/// noise-free successes on the fixed validation episodes and whether it became the kept (best) policy.
inline constexpr const char* kValidationLogHeader = "episode,successes,episodes,mean_capture_time_s,best";

struct ValidationLogRow {
  int episode = 0;           ///< training episodes finished at the validation (strictly increasing)
  int successes = 0;         ///< of `episodes` (0 <= successes <= episodes)
  int episodes = 0;
  double capture_s = 0;      ///< mean capture time of the captured episodes (0 if none)
  bool best = false;         ///< kept as policy_best.pt at that point
};

/// Parses a whole validation.csv (header exactly kValidationLogHeader; blank lines skipped). InputError
/// "<label>:<line>: <rule>" otherwise.
std::vector<ValidationLogRow> ParseValidationLog(const std::string& text, const std::string& label);
std::vector<ValidationLogRow> ReadValidationLog(const std::string& path);

}  // namespace uavpursuit::report
