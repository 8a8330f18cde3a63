// `uavpursuit demo`: the main job (study/demo.h): every rule and every shipped policy on the paper's
// scenarios, a table on stdout and a report under --out; `--train` runs the full training study instead.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "apps/commands.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/study/demo.h"

namespace uavpursuit::apps {
namespace {

namespace fs = std::filesystem;

struct DemoFlags {
  study::DemoOptions demo;
  bool train = false;
  std::string train_config = "configs/paper.yaml";
  std::vector<CLI::Option*> evaluation_options;  ///< what --train does not use (the study's config decides)
};

void RunDemo(DemoFlags f) {
  if (f.train) {
    for (const CLI::Option* o : f.evaluation_options)
      if (o->count() > 0)
        throw InputError(o->get_name() + ": not used with --train (the study's scenarios, budgets, seeds and "
                         "evaluation are --train-config's, " + f.train_config + "; edit a copy of it, or run "
                         "`experiment --config ... --set ...`)");
    // The full study instead of the shipped policies: train, evaluate, report (restartable).
    const std::string config = FindDataPath(f.train_config);
    RefuseAnotherCommandsDirectory(f.demo.out + "/study", "experiment");
    const std::string report = RunExperimentCommand(config, f.demo.out + "/study", 1.0, f.demo.figures,
                                                    "uavpursuit demo --train --train-config " + f.train_config);
    std::printf("wrote %s\n", report.c_str());
    return;
  }
  RefuseAnotherCommandsDirectory(f.demo.out, "demo");
  f.demo.models = FindDataPath(f.demo.models);
  f.demo.scenarios_dir = FindDataPath(f.demo.scenarios_dir);
  if (!std::filesystem::is_directory(f.demo.models))
    throw InputError("--models " + f.demo.models + ": no such directory (the shipped policies, <scenario>/<algo>/policy.pt)");
  study::DemoCallbacks cb;
  cb.note = [](const std::string& s) { std::printf("note: %s\n", s.c_str()); };
  cb.progress = [](const std::string& what, int done, int total) {
    Progress("demo " + what + ": " + std::to_string(done) + "/" + std::to_string(total));
  };
  cb.row = [](const study::DemoRow& r) {
    Progress("", true);
    char paper[64] = "";
    if (r.has_paper) {
      std::snprintf(paper, sizeof paper, "  (paper %.1f %% / %.1f s)", r.paper_success_pct, r.paper_capture_s);
    }
    char capture[32] = "  n/a";  // no episode captured: no capture time
    if (std::isfinite(r.summary.mean_capture_time_s))
      std::snprintf(capture, sizeof capture, "%5.1f", r.summary.mean_capture_time_s);
    std::printf("%-13s %-10s success %5.1f %%  capture %s s%s\n", r.scenario.c_str(), r.method.c_str(),
                100 * r.summary.success_rate, capture, paper);
    std::fflush(stdout);
  };
  std::printf("wrote %s\n", study::RunDemo(f.demo, cb).c_str());
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto f = std::make_shared<DemoFlags>();
  CLI::App* c = app.add_subcommand(
      "demo", "The main job: evaluate every rule and the shipped policies (models/) on 3v1_fan, 3v1_triangle\n"
              "and 5v2 with common initial conditions, and write a report with tables (beside the paper's\n"
              "numbers), trajectory figures and training curves. Relative paths: the working directory, else\n"
              "the checkout the binary was built in.");
  c->add_option("--out", f->demo.out, "Output directory")->capture_default_str()->check(kNotEmpty);
  f->evaluation_options = {
      c->add_option("--episodes", f->demo.episodes, "Evaluation episodes per scenario and method")->capture_default_str(),
      c->add_option("--seed", f->demo.seed, "Root seed of the evaluation initial conditions")
          ->check(kSeedCheck)->capture_default_str(),
      c->add_option("--threads", f->demo.threads, "Worker threads (0 = all cores)")->capture_default_str()->check(kThreadsCheck),
      c->add_option("--models", f->demo.models, "Directory of shipped policies (<scenario name>/<algo>/policy.pt)")
          ->capture_default_str(),
      c->add_option("--scenarios", f->demo.scenarios, "Scenario files in --scenarios-dir (<file>.yaml), labelled by\n"
                    "their name: field")->capture_default_str(),
      c->add_option("--scenarios-dir", f->demo.scenarios_dir, "Directory holding <file>.yaml")->capture_default_str()};
  AddNoFiguresFlag(c, &f->demo.figures, "Skip figures (tables only)");
  c->add_flag("--train", f->train, "Run the full training study (--train-config, the paper's budgets: 30 runs, several\n"
                                   "hours on two cores; docs/results.md \"The runs\") instead of evaluating the shipped policies; writes\n"
                                   "<out>/study (restartable: Ctrl-C checkpoints, the same command continues)");
  c->add_option("--train-config", f->train_config, "Experiment config used by --train")->capture_default_str();
  c->callback([f] { RunDemo(*f); });
}

}  // namespace uavpursuit::apps
