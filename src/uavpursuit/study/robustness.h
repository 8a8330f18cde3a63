// Robustness of pursuer methods to the communication channel (`uavpursuit robustness`): every method of a
// config is evaluated on every scenario over a grid of channels, one axis at a time from the perfect channel,
// on the common initial conditions of one evaluation seed, and the drop from the perfect channel is tested.
//
// Config (strict keys; InputError "<file>: <key.path> = <value>: <rule>"):
//   scenarios: [{name: 3v1_fan, file: scenarios/3v1_fan.yaml}, ...]
//   methods:   [{name: heuristic, policy: heuristic}, {name: brnn, policy: models/{scenario}/brnn/policy.pt}]
//              policy: anything policy::MakePolicy accepts (a rule or a policy file); "{scenario}" is replaced
//              by the scenario's name; a relative path is found as given, beside the config, in the source tree
//   eval:      {episodes: 1000, seed: 777}
//   grid:
//     base: {fallback: none}                  optional comms map every point applies over (default: none)
//     loss: [0, 0.1, 0.2, 0.3, 0.5]           i.i.d. loss
//     burst: [{p_good_bad: 0.05, p_bad_good: 0.25, loss_good: 0, loss_bad: 0.9}]   Gilbert-Elliott
//     latency_s: [0, 0.25, 0.5, 1]
//     range_m: [.inf, 2000, 1000, 500]
// Every axis is optional (at least one point overall). A grid point's channel is the perfect channel with
// `base` and the one axis value applied (env::CommsConfig, enabled); the reference point "perfect" is the
// implicit channel of the paper (no `comms:`), whatever `base` says. A scenario's own `comms:` is replaced.
//
// Directory DIR:
//   DIR/cells/<scenario>/<method>/<axis>_<k>.json   one evaluated cell: its inputs and its result (atomic)
//   DIR/robustness.csv, DIR/robustness.json, DIR/report.md
//   DIR/figures/<scenario>_<axis>.png                success rate and capture time vs the axis (gnuplot)
// Restartable: a cell whose file holds the same inputs (scenario file and policy file contents, policy spec,
// channel, episodes, seed) is not evaluated again. The outputs do not depend on the thread count (nor on
// which cells were reused); timings go to the cells and the progress lines only.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "uavpursuit/env/comms.h"

namespace uavpursuit::study {

struct RobustnessScenario {
  std::string name;
  std::string file;  ///< resolved path
};

struct RobustnessMethod {
  std::string name;
  std::string policy;  ///< as written (may hold "{scenario}")
  /// The MakePolicy spec for a scenario: the rule's name, or the resolved policy-file path.
  std::string SpecFor(const std::string& scenario) const;
  bool rule = false;
  std::string config_dir;  ///< the config file (relative policy paths are also looked for beside it)
};

/// One channel of the grid.
struct GridPoint {
  std::string axis;   ///< "perfect", "loss", "burst", "latency_s", "range_m"
  std::string value;  ///< as printed in tables ("0.2", "inf", "gb0.05/bg0.25/l0-0.9")
  int index = 0;      ///< position on its axis
  env::CommsConfig comms;
};

struct RobustnessConfig {
  std::string source_path;
  std::vector<RobustnessScenario> scenarios;
  std::vector<RobustnessMethod> methods;
  int episodes = 1000;
  uint64_t seed = 777;
  env::CommsConfig base;          ///< perfect + grid.base (enabled only if base given)
  std::vector<GridPoint> points;  ///< "perfect" first, then the axes in the order loss, burst, latency_s, range_m
  /// Axes present, in order (without "perfect").
  std::vector<std::string> Axes() const;
};

/// Loads and validates a robustness config (every scenario loaded, every policy spec checked to exist).
RobustnessConfig LoadRobustnessConfig(const std::string& path);

struct RobustnessOptions {
  std::string out_dir;
  std::optional<int> episodes;   ///< overrides eval.episodes
  std::optional<uint64_t> seed;  ///< overrides eval.seed
  int threads = 0;               ///< evaluation threads (0 = all cores); results do not depend on it
  bool figures = true;           ///< figures need gnuplot; without it they are skipped (noted in the report)
};

/// One (scenario, method, grid point).
struct RobustnessCell {
  std::string scenario, method, axis, value, comms_yaml, comms_text;
  int index = 0;
  int episodes = 0, successes = 0;
  double success_rate = 0, success_lo = 0, success_hi = 0;   ///< Wilson 95 %
  double capture_mean_s = 0, capture_lo_s = 0, capture_hi_s = 0;  ///< t 95 % over successes (NaN if none)
  double mean_duration_s = 0;
  // Against the perfect channel of the same scenario and method (NaN for the reference itself).
  double delta = 0;     ///< success rate here minus at the perfect channel
  double p_fisher = 0;  ///< Fisher exact, two-sided
  double p_holm = 0;    ///< Holm-adjusted over the grid points of this scenario and method
  double wall_s = 0;    ///< evaluation time (not in the outputs; progress and the cell file only)
  bool reused = false;  ///< not evaluated here: read back from DIR/cells, or the same inputs as an earlier cell
  bool twin = false;    ///< reused from an earlier cell of this run with the same inputs (e.g. loss 0 = latency 0)
};

struct RobustnessProgress {
  int done = 0, total = 0;  ///< cells finished (evaluated or reused) / all cells
  int evaluated = 0, reused = 0;
  const RobustnessCell* cell = nullptr;  ///< the cell just finished
  double eta_s = 0;                      ///< estimated seconds left (0 while nothing was evaluated)
};

struct RobustnessResult {
  std::vector<RobustnessCell> cells;  ///< scenario-major, then method, then grid point
  std::string csv_path, json_path, report_path;
  std::vector<std::string> figures;
  std::string figures_note;  ///< why figures are missing ("" if drawn or not asked for)
  int evaluated = 0, reused = 0;
};

/// Evaluates the whole grid into opt.out_dir and writes the outputs.
RobustnessResult RunRobustness(const RobustnessConfig& cfg, const RobustnessOptions& opt,
                               const std::function<void(const RobustnessProgress&)>& progress = {});

}  // namespace uavpursuit::study
