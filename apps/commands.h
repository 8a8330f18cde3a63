// Subcommands of the one `uavpursuit` binary. Each Register* adds a CLI11 subcommand whose callback
// validates its flags, calls the library and prints. apps/ is the only place that prints.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace uavpursuit::env {
struct Scenario;
}

namespace uavpursuit::apps {

void RegisterEval(CLI::App& app);
void RegisterPlot(CLI::App& app);
void RegisterReplay(CLI::App& app);  // apps/cmd_replay.cc
void RegisterTrain(CLI::App& app);   // apps/cmd_train.cc (LibTorch builds; otherwise explains)
void RegisterBench(CLI::App& app);
void RegisterDemo(CLI::App& app);
void RegisterExperiment(CLI::App& app);  // experiment + report
void RegisterRobustness(CLI::App& app);  // apps/cmd_robustness.cc
void RegisterTrainEvader(CLI::App& app); // apps/cmd_train_evader.cc
void RegisterCompare(CLI::App& app);     // apps/cmd_compare.cc
/// Runs an experiment config into `out` (LibTorch builds); returns the report path. `sets` ("KEY=VALUE") and
/// `seeds` ("1,2", "" = the file's) change the config as study::ExperimentOverrides describes; `comms` (a
/// --comms value, "" = none) overrides every scenario's channel and is part of the resolved configuration.
/// Under an MPI launcher (mpirun/srun, K >= 2 ranks) the study runs over the ranks (study/experiment_mpi.h;
/// `rank_threads`: an evaluation's threads per worker rank, 0 = SLURM_CPUS_PER_TASK or 1); workers return "".
std::string RunExperimentCommand(const std::string& config, const std::string& out, double budget_scale,
                                 bool figures, const std::string& command, int stop_after = 0,
                                 bool partial = false, int parallel_runs = 0,
                                 const std::vector<std::string>& sets = {}, const std::string& seeds = "",
                                 const std::string& comms = "", int rank_threads = 0);

/// The help text of --comms (eval, train, experiment).
extern const char* const kCommsHelp;
/// Applies a --comms value over a scenario's channel (no-op for ""); InputError "--comms: comms.<key>: <rule>".
void ApplyCommsFlag(const std::string& text, env::Scenario* sc);

/// The help text of --evader (eval), and its application: "threat_table", "gap_seeking" or an evader file
/// (train-evader's evader.json) replaces the scenario's evader model (no-op for ""); InputError naming --evader.
extern const char* const kEvaderHelp;
void ApplyEvaderFlag(const std::string& value, env::Scenario* sc);
/// "threat_table", "gap_seeking" or "learned (<file>)".
std::string DescribeEvader(const env::Scenario& sc);

/// Seconds as H:MM:SS (ETAs and wall times).
std::string Hms(double s);

/// Progress line on stderr ("\r..."), only when stderr is a terminal or UAVP_PROGRESS=1.
void Progress(const std::string& line, bool final = false);
/// Whether the last Progress line is still open (redrawn in place, no newline yet): an error message then
/// starts on a line of its own.
bool ProgressLineOpen();

/// --seed: a whole number in [0, 2^64 - 1] (CLI11 alone wraps "-1" to 2^64 - 1 and saturates larger values).
extern const CLI::Validator kSeedCheck;
/// An output flag's file that is also one of the command's inputs (`inputs`: flag and path; paths that do not
/// exist are skipped) would be overwritten: InputError "<out_flag> <out>: the same file as <flag> (an input ...)".
/// Hard links and symbolic links count as the same file.
void RefuseOutputOverInput(const std::string& out_flag, const std::string& out,
                           const std::vector<std::pair<std::string, std::string>>& inputs);

/// A directory command's --config that is one of the files it writes at the top of --out (`files`): refused,
/// as RefuseOutputOverInput (`experiment --config D/report.md --out D` replaced the file it read).
void RefuseConfigAmongOutputs(const std::string& config, const std::string& out, const std::vector<std::string>& files);

/// A directory command's --out that holds another directory command's work (an experiment's study.json, a
/// robustness study's robustness.json or cells/, a training run's checkpoint.pt, an evader training's
/// state.json, a demo's demo.json): refused, since both write report.md or other files of one name there. `command` is this
/// command's name as the table in common.cc spells it ("experiment", "robustness", "train", "train-evader",
/// "demo").
void RefuseAnotherCommandsDirectory(const std::string& out, const std::string& command);

/// An output file a command will write once its work is done, checked before the work (nothing is created):
/// a directory at the path, or a path whose nearest existing directory cannot be written to, is refused now;
/// the command makes the missing directories when it writes (MakeDirs of the parent). An existing
/// regular file is replaced only when it is this output's own kind (`is_own_kind` of its first 64 KiB: a
/// re-run replacing what it wrote); another file (an episodes CSV given as --out, a figure as --record) is
/// refused, naming `kind`. Devices (/dev/null, /dev/full) are left to the write.
void PrepareOutputFile(const std::string& flag, const std::string& path, const std::string& kind,
                       const std::function<bool(const std::string& head)>& is_own_kind);
/// An `is_own_kind` test for a command's JSON: `head` is a JSON object naming every one of `keys` (another
/// command's JSON -- study.json, demo.json, an evader -- does not).
bool JsonObjectWithKeys(const std::string& head, std::initializer_list<const char*> keys);

/// --no-figures: sets *figures to false (figures are on by default; the help shows no default value).
void AddNoFiguresFlag(CLI::App* c, bool* figures, const std::string& help = "Skip figures");

/// An input path as `demo` and the experiment configs take one: relative to the working directory, else to
/// the checkout (FindDataPath), so `eval --scenario scenarios/3v1_fan.yaml` works from any directory. A value
/// that names no file anywhere (a rule such as `pn:nav_constant=4`) is left as it is. Use with ->transform().
extern const CLI::Validator kDataPath;

/// --threads: a whole number in [0, kMaxThreads] (common/parallel.h).
extern const CLI::Validator kThreadsCheck;
/// Refuses "" (e.g. `--comms ""`), which would otherwise read as the option left out.
extern const CLI::Validator kNotEmpty;

}  // namespace uavpursuit::apps
