// The study report (the paper's Tables 2-4 with intervals and significance tests, Figs. 7-12), built only
// from files in an experiment directory, so `uavpursuit report DIR` regenerates it without rerunning
// anything. Layout it reads (written by the experiment runner, src/uavpursuit/study/):
//   DIR/study.json                          scenarios, methods (name, algo), seeds, reference method
//   DIR/eval/<scenario>/<method>/seed<s>.episodes.csv   per-episode evaluation results
//   DIR/eval/<scenario>/<method>/seed<s>.trajectory.csv evaluation episode 0 (figures)
//   DIR/runs/<scenario>/<method>/seed<s>/metrics.csv     training curves
//   DIR/runs/<scenario>/<method>/seed<s>/done.json       a finished run: episodes, updates, speed, revisions
//                                                        (the binaries that trained it, from revisions.txt)
#pragma once

#include <string>
#include <vector>

#include "uavpursuit/eval/evaluator.h"

namespace uavpursuit::report {

/// One method of a study (the heuristic is a method with algo "heuristic" and one pseudo-seed 0).
struct StudyMethod {
  std::string name;
  std::string algo;  ///< brnn | maddpg | heuristic
  std::vector<int> seeds;
};

struct StudyIndex {
  std::string title;
  std::vector<std::string> scenarios;
  std::vector<StudyMethod> methods;
  std::string reference;  ///< method compared against every other (BRNN-RL)
  int eval_episodes = 0;
  uint64_t eval_seed = 0;
  std::string command;    ///< the command that produced the study (for the report header)
};

/// Writes / reads DIR/study.json.
void WriteStudyIndex(const std::string& dir, const StudyIndex& index);
StudyIndex ReadStudyIndex(const std::string& dir);

/// Per-episode results file: header `episode,seed,outcome,success,capture_time_s,collisions,crashes,team_reward`.
void WriteEpisodesCsv(const std::string& path, const std::vector<eval::EpisodeResult>& episodes);
std::vector<eval::EpisodeResult> ReadEpisodesCsv(const std::string& path);

/// Paths inside a study directory.
std::string EvalPath(const std::string& dir, const std::string& scenario, const std::string& method, int seed,
                     const std::string& suffix);
std::string RunDir(const std::string& dir, const std::string& scenario, const std::string& method, int seed);

/// Builds DIR/report.md and DIR/figures/*.png. Returns the report path. Missing evaluations are reported as
/// such in the tables (a partial study still gets a report); figures need gnuplot.
std::string WriteStudyReport(const std::string& dir, bool figures = true);

}  // namespace uavpursuit::report
