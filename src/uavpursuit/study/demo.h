// The main job (`uavpursuit demo`): every registered rule and every shipped policy (models/<scenario>/
// <method>/policy.pt) on the paper's scenarios with common initial conditions, and a markdown report beside
// the paper's numbers with trajectory figures of one common episode and the shipped models' training curves.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "uavpursuit/eval/evaluator.h"

namespace uavpursuit::study {

struct DemoOptions {
  std::string out = "out/demo";
  std::string models = "models";          ///< <scenario>/<method>/policy.pt
  std::string scenarios_dir = "scenarios";  ///< <name>.yaml
  std::vector<std::string> scenarios{"3v1_fan", "3v1_triangle", "5v2"};
  int episodes = 1000;
  uint64_t seed = 20250;
  int threads = 0;
  bool figures = true;
};

/// One evaluated (scenario, method).
struct DemoRow {
  std::string scenario, method;
  eval::EvalSummary summary;
  bool has_paper = false;  ///< the paper reports this method on this scenario
  double paper_success_pct = 0, paper_capture_s = 0;
};

struct DemoCallbacks {
  std::function<void(const DemoRow&)> row;                    ///< after each evaluation
  std::function<void(const std::string&)> note;               ///< e.g. a learned method without a shipped policy
  std::function<void(const std::string& what, int done, int total)> progress;
};

/// Runs the demo; writes `opt.out`/report.md (and figures) and returns its path.
std::string RunDemo(const DemoOptions& opt, const DemoCallbacks& cb = {});

}  // namespace uavpursuit::study
