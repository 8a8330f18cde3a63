// The experiment runner (the paper's study end to end): trains every (scenario, method, seed), evaluates
// every method -- rules included -- on the same evaluation initial conditions, and writes the report.
// Restartable: finished runs are skipped, interrupted ones resume from their checkpoints; a directory
// holding runs of a different configuration is refused. Layout: study/layout.h.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/common/dir_lock.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::env {
struct Scenario;
}

namespace uavpursuit::study {

/// A scenario a study's policies are also evaluated on, without training there (`transfer:` of a scenario
/// entry): zero-shot transfer to other team sizes, evader speeds, geometries.
struct TransferTarget {
  std::string name;   ///< unique within its entry (default: the file's stem)
  std::string file;   ///< resolved path of the scenario YAML
};

struct ScenarioEntry {
  std::string name;
  std::string file;   ///< resolved path of the scenario YAML
  int episodes = 0;   ///< training budget
  /// A channel for this scenario (`comms:` of the entry, env::ParseCommsOverride text, e.g. "loss: 0.5"),
  /// merged over the file's `comms:` before the command line's --comms; empty: the file's channel.
  std::string comms;
  /// Scenarios every policy trained here (and every rule) is also evaluated on, with the same evaluation
  /// episodes and the entry's channel (`transfer:`; study/layout.h TransferKey). A learned policy whose
  /// per-agent layout does not fit one (MADDPG on another team size) is recorded as refused, with the reason.
  std::vector<TransferTarget> transfer;
};

struct MethodEntry {
  std::string name;
  std::string algo;            ///< a registered method (policy/registry.h): a rule or a learner
  bool learned = false;        ///< trained per seed (else a rule or a policy file, evaluated once)
  /// A policy file evaluated like a rule (`policy: <path>` instead of `algo:`; algo is then "policy_file"):
  /// e.g. the shipped models in a transfer table. Where its networks do not fit a scenario it is refused.
  std::string policy_file;
  std::string policy_as_given;  ///< `policy:` as written (the resolved configuration records this, not the path)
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
  /// Transfer target `t` of entry `s` as evaluated: its file with the entry's and the command line's channel.
  env::Scenario LoadTransferOf(const ScenarioEntry& s, const TransferTarget& t) const;

  /// The resolved configuration as text; two runs of one directory must agree on it (SameResolvedExperiment).
  std::string Resolved(bool six_digit_channels = false) const;  ///< true: channels as written before they were exact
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
  /// When set and true (common/interrupt.h: Ctrl-C), every running training checkpoints at its next episode
  /// boundary and stops, no further run or evaluation starts, and RunExperiment returns "" (a re-run continues).
  const std::atomic<bool>* stop_requested = nullptr;
  /// No training: evaluate the finished runs only and write the report (unfinished runs are listed as
  /// missing and resume on the next full invocation).
  bool partial = false;
  /// Threads of one evaluation (eval::EvalOptions::threads; 0 = every hardware thread). The results do not
  /// depend on it (the evaluator is deterministic whatever the thread count).
  int eval_threads = 0;
  /// Messages for the user that are not progress (e.g. what an interrupted earlier launch left unfinished).
  std::function<void(const std::string&)> notice;
};

// ---- The study's work items: what the single-process runner (RunExperiment) and the MPI scheduler
// (study/experiment_mpi.h) both run, with the same functions, so either gives the same files. ----

/// One unit of work: a training run or an evaluation of one (scenario, method, seed). The report is written
/// last by the launcher itself.
struct WorkItem {
  enum class Kind { kTrain, kEval };
  Kind kind = Kind::kTrain;
  int scenario = 0;      ///< index in ExperimentConfig::scenarios
  int method = 0;        ///< index in ExperimentConfig::methods
  int seed = 0;          ///< training seed (0: a rule's pseudo-seed)
  int episodes = 0;      ///< training budget (kTrain), evaluation episodes (kEval)
  double cost = 0;       ///< scheduling weight: episodes x team size (pursuers + evaders)
  int transfer = -1;     ///< kEval on ScenarioEntry::transfer[transfer] instead of the training scenario (-1)
  int depends_on = -1;   ///< kEval of a learned method: the index of its kTrain item (-1: none)
  std::string label;     ///< "train 3v1_fan/brnn/seed1", "eval 5v2/heuristic/seed0", "eval 3v1_fan->4v1_fan/brnn/seed1"
};

/// Every work item of the study in schedule order: training runs longest first (budget x team size, ties in
/// config order), then evaluations longest first. Pure (reads the scenario files only), so every MPI rank
/// computes the same list and items travel as indices.
std::vector<WorkItem> PlanStudy(const ExperimentConfig& cfg);

/// Holds DIR/.lock (flock) for as long as it lives: one launcher per study directory. The kernel releases
/// the lock when the process dies however it dies, so a killed study never blocks the next. Refuses (InputError,
/// one line naming the holder's pid, host and start time) when another process holds it.
class StudyLock {
 public:
  explicit StudyLock(const std::string& dir);

 private:
  DirectoryLock lock_;  ///< common/dir_lock.h
};

/// Prepares DIR for the launcher (rank 0 or the single process; call with the lock held): refuses a
/// directory of another configuration (InputError, nothing changed), writes experiment.resolved.yaml and
/// study.json, and reports through opt.notice the work items an interrupted earlier launch left in flight
/// (DIR/.inflight, see RecordInFlight).
void PrepareStudyDir(const ExperimentConfig& cfg, const ExperimentOptions& opt);

/// Whether an item's output is already there (a finished run: done.json + policy.pt; an evaluation:
/// its episodes.csv, written last).
bool WorkItemDone(const ExperimentConfig& cfg, const std::string& dir, const WorkItem& item);

/// Writes DIR/.inflight (atomically): one line per item being worked on ("<label>\t<where>"); an empty list
/// removes it. A launch that dies leaves it behind, and the next launch names those items (PrepareStudyDir).
void RecordInFlight(const std::string& dir, const std::vector<std::string>& lines);

struct TrainItemResult {
  int64_t episodes_done = 0;  ///< progress of the run (its budget when it stopped early at its target)
  bool finished = false;      ///< done.json written
};
/// Trains (or resumes) one run and writes its done.json when finished. `progress(episodes_done)` as it goes
/// (on the calling thread). Throws std::runtime_error when training stops on a non-finite value.
TrainItemResult RunTrainItem(const ExperimentConfig& cfg, const ExperimentOptions& opt, const WorkItem& item,
                             const std::function<void(int64_t)>& progress = {});
/// Evaluates one (scenario, method, seed) into DIR/eval/ (skipped when done or when its run is unfinished).
void RunEvalItem(const ExperimentConfig& cfg, const ExperimentOptions& opt, const WorkItem& item);

/// The progress and ETA display over the items (both runners): training episodes at the rates measured here
/// (EstimateEtaSeconds), evaluations at the mean measured seconds of an evaluation item.
class StudyProgressTracker {
 public:
  StudyProgressTracker(const ExperimentConfig& cfg, const std::vector<WorkItem>& items, int lanes);
  /// Training item `i` reported `episodes` done (the first report is the item's baseline here).
  void Train(int i, int64_t episodes);
  /// Item `i` is over: a training item with its last progress and whether it finished; an evaluation with
  /// the seconds it took (0 = skipped, not measured).
  void TrainOver(int i, int64_t episodes, bool finished);
  void EvalOver(int i, double seconds);
  ExperimentProgress Snapshot(const std::string& stage) const;

 private:
  const std::vector<WorkItem>& items_;
  int lanes_;
  std::vector<RunProgress> runs_;       // per item (training items only are used)
  std::vector<int64_t> base_episodes_;  // -1: no report yet
  std::vector<double> base_time_s_;
  int runs_done_ = 0, runs_total_ = 0, evals_left_ = 0;
  double eval_seconds_ = 0;
  int evals_measured_ = 0;
};

/// Runs the whole study in this process (training runs `cfg.parallel_runs` at a time); returns the report
/// path ("" when --stop-after interrupted it on purpose). Holds DIR/.lock while it runs.
std::string RunExperiment(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                          const std::function<void(const ExperimentProgress&)>& progress = {});

}  // namespace uavpursuit::study
