// The experiment directory: where the runner (study/experiment.h) writes and the report (study/study_report.h)
// reads. Everything below DIR:
//   DIR/study.json                          scenarios, methods (name, algo, kind), seeds, reference method
//   DIR/experiment.resolved.yaml            the resolved configuration (a rerun must match it)
//   DIR/eval/<scenario>/<method>/seed<s>.episodes.csv   per-episode evaluation results
//   DIR/eval/<scenario>/<method>/seed<s>.trajectory.csv evaluation episode 0 (figures)
//   DIR/eval/<scenario>/transfer/<target>/<method>/seed<s>.episodes.csv   the same on a transfer target
//                                                        (`transfer:`), or .refused.txt: why the policy cannot run there
//   DIR/runs/<scenario>/<method>/seed<s>/metrics.csv     training curves (learned methods)
//   DIR/runs/<scenario>/<method>/seed<s>/done.json       a finished run: episodes, updates, speed, revisions
//                                                        (the binaries that trained it, from revisions.txt)
//   DIR/.lock                               held (flock) by the running launcher: one per directory
//   DIR/.inflight                           the work items being run (a launch that died leaves it)
//   DIR/mpi_schedule.json                   under MPI: which rank ran which item, for how long
// study.json and done.json carry their own checksum (common/json_file.h); policy.pt and checkpoint.pt a
// checksum footer (common/integrity.h). Every read verifies them.
// A rule method has no runs and one pseudo-seed 0.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace uavpursuit::study {

/// One method of a study.
struct StudyMethod {
  std::string name;
  std::string algo;  ///< the registered method it runs (policy/registry.h)
  std::vector<int> seeds;
  bool learned = true;  ///< trained runs (else a rule: no runs, pseudo-seed 0)
};

struct StudyIndex {
  std::string title;
  std::vector<std::string> scenarios;
  std::vector<StudyMethod> methods;
  std::string reference;  ///< method compared against every other (BRNN-RL)
  int eval_episodes = 0;
  uint64_t eval_seed = 0;
  std::string command;    ///< the command that produced the study (for the report header)
  /// Per scenario (by name) its transfer targets' names, in config order (absent: none).
  std::map<std::string, std::vector<std::string>> transfer;
};

/// Writes / reads DIR/study.json (with its checksum, common/json_file.h; a mismatch is an InputError "corrupted",
/// an older file without one is read with a warning). A study.json written before methods recorded their kind
/// takes it from the registry (an unregistered algo counts as learned).
void WriteStudyIndex(const std::string& dir, const StudyIndex& index);
StudyIndex ReadStudyIndex(const std::string& dir);

/// Whether `name` can name a folder of a study directory (a scenario, method or transfer target): non-empty,
/// not "." or "..", UTF-8 without '/', '\\', spaces, ',', '"' or control characters (NameProblem of
/// common/names.h, spaces refused). The configs' readers reject any other name with kFolderNameRule, so no name
/// reaches outside --out.
bool IsFolderName(const std::string& name);
inline constexpr const char* kFolderNameRule =
    "must be a non-empty UTF-8 name without '/', '\\', spaces, ',', '\"' or control characters, not '.' or '..' (it "
    "names a folder)";

/// Paths inside a study directory.
std::string EvalPath(const std::string& dir, const std::string& scenario, const std::string& method, int seed,
                     const std::string& suffix);

/// The evaluation key of transfer target `target` of `scenario`: "<scenario>/transfer/<target>", used in
/// place of the scenario name in EvalPath.
std::string TransferKey(const std::string& scenario, const std::string& target);
std::string RunDir(const std::string& dir, const std::string& scenario, const std::string& method, int seed);

}  // namespace uavpursuit::study
