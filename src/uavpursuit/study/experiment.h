// The experiment runner (the paper's study end to end): trains every (scenario, method, seed), evaluates
// every method -- rules included -- on the same evaluation initial conditions, and writes the report.
// Restartable: finished runs are skipped, interrupted ones resume from their checkpoints; a directory
// holding runs of a different configuration is refused. Layout: study/layout.h.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::env {
struct Scenario;
}

namespace uavpursuit::study {

struct ScenarioEntry {
  std::string name;
  std::string file;   ///< resolved path of the scenario YAML
  int episodes = 0;   ///< training budget
};

struct MethodEntry {
  std::string name;
  std::string algo;            ///< a registered method (policy/registry.h): a rule or a learner
  bool learned = false;        ///< trained per seed (else a rule, evaluated once)
  rl::TrainConfig config;      ///< resolved (config file + overrides); unused for rules
};

struct ExperimentConfig {
  std::string source_path;
  std::string title = "uavpursuit study";
  std::vector<ScenarioEntry> scenarios;
  std::vector<MethodEntry> methods;
  std::string reference;       ///< method compared with every other (default: the first learned method)
  std::vector<int> seeds{1, 2, 3, 4, 5};
  int eval_episodes = 1000;
  uint64_t eval_seed = 777;
  int parallel_runs = 2;       ///< training runs at once (one core each)
  /// Scales every training budget (tests and quick looks; 1 = the file's budgets).
  double budget_scale = 1.0;
  /// A channel override (`--comms`, env::ParseCommsOverride text) merged over every scenario's `comms:`;
  /// "" = none. Part of the resolved configuration (each scenario's resulting channel, where it differs from
  /// the file's).
  std::string comms;

  /// A scenario of the study as trained and evaluated: its file with `comms` applied. InputError
  /// "--comms: comms.<key>: <rule>" for a bad override.
  env::Scenario LoadScenarioOf(const ScenarioEntry& s) const;

  /// The resolved configuration as text; two runs of one directory must agree on it (SameResolvedExperiment).
  std::string Resolved() const;
};

/// Whether two resolved texts (ExperimentConfig::Resolved, e.g. one read back from a directory) describe the same
/// experiment: equal as YAML with every method's training config compared canonically
/// (rl::CanonicalTrainConfigYaml), so a directory written before a config key existed still matches when the
/// key is at its default. `label_a` names the file `a` came from in errors (InputError if it is not valid).
bool SameResolvedExperiment(const std::string& a, const std::string& label_a, const std::string& b);

/// One training run as the progress display sees it: its budget, how far it is, and what this process has
/// measured of it (episodes trained here and the seconds they took; 0/0 if it has not run here yet).
struct RunProgress {
  std::string scenario, method;
  int64_t episodes_total = 0, episodes_done = 0;
  int64_t measured_episodes = 0;
  double measured_s = 0;
};

/// Estimated seconds until every run is done with `lanes` runs at a time. A run's remaining episodes go at
/// the rate measured on runs of its (scenario, method) in this process, else of its scenario, else of all
/// runs (episodes per second per run); the total is spread over the lanes, but is never less than the
/// longest single run's remaining time. 0 when nothing has been measured.
/// Per-group rates matter: a 5v2 episode costs several 3v1 ones, and the episodes a resumed run already had
/// are not progress made here.
double EstimateEtaSeconds(const std::vector<RunProgress>& runs, int lanes);

/// Command-line changes to an experiment file (`uavpursuit experiment --set ... --seeds ...`), applied after the
/// file's extends: chain is merged and before validation, so they are part of the resolved configuration.
struct ExperimentOverrides {
  /// "KEY=VALUE": KEY is a dotted path into the experiment YAML, list entries addressed by name
  /// ("eval.episodes=200", "title=x", "methods.brnn.overrides.replay_capacity=100000",
  /// "scenarios.5v2.episodes=100"); VALUE is YAML ("seeds=[1, 2]"). Applied in order.
  std::vector<std::string> sets;
  /// "1,2": replaces seeds: (after `sets`); empty = the file's seeds.
  std::string seeds;
};

/// Loads and validates an experiment file. Errors name the file, the entry and the rule (InputError).
///
/// `extends: <path>` (resolved like the file's other paths: as given, beside the file, in the source tree)
/// names a base experiment file, which may extend another (a cycle is an error naming the files). The file's
/// keys are merged over the base's: maps key by key, scalars and lists replace -- except `methods:`, merged
/// by method name: an entry whose name is a base method's merges over it (key by key, so `overrides:` adds to
/// or changes the base's overrides), a new name is appended, and `{name: X, drop: true}` removes the base's
/// method X (drop and re-add it to replace it whole or to move it to the end). Relative paths in a base
/// (scenario files, method configs) resolve beside the base. Errors name the file (or --set / --seeds entry)
/// a key came from; a map merged from several sources is named "<file> (after extends: <base>)".
ExperimentConfig LoadExperimentConfig(const std::string& path, const ExperimentOverrides& overrides = {});

struct ExperimentProgress {
  int runs_done = 0, runs_total = 0;
  int64_t episodes_done = 0, episodes_total = 0;
  double eta_s = 0;
  std::string stage;  ///< "train", "eval", "report"
};

struct ExperimentOptions {
  std::string out_dir;
  std::string command;  ///< recorded in the report
  bool figures = true;
  /// Test hook: stop every training run after this many episodes (simulates an interruption); 0 = off.
  int stop_after_episodes = 0;
  /// No training: evaluate the finished runs only and write the report (unfinished runs are listed as
  /// missing and resume on the next full invocation).
  bool partial = false;
};

/// Runs the whole study; returns the report path.
std::string RunExperiment(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                          const std::function<void(const ExperimentProgress&)>& progress = {});

}  // namespace uavpursuit::study
