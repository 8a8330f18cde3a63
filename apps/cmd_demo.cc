// `uavpursuit demo`: the main job. Evaluates the heuristic and every shipped policy (models/<scenario>/
// <algo>/policy.pt) on the three paper scenarios with the same initial conditions, and writes a report
// (tables beside the paper's numbers, trajectory figures of one common episode, training curves of the
// shipped models) under --out.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "apps/commands.h"
#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/report/paper_reference.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/report/stats.h"

namespace uavpursuit::apps {
namespace {

namespace fs = std::filesystem;

struct DemoFlags {
  std::string out = "out/demo";
  std::string models = std::string(UAVP_SOURCE_DIR) + "/models";
  std::string scenarios_dir = std::string(UAVP_SOURCE_DIR) + "/scenarios";
  std::vector<std::string> scenarios{"3v1_fan", "3v1_triangle", "5v2"};
  int episodes = 1000;
  uint64_t seed = 20250;
  int threads = 0;
  bool figures = true;
  bool train = false;
  std::string train_config = std::string(UAVP_SOURCE_DIR) + "/configs/paper.yaml";
};

std::string F1(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

void RunDemo(const DemoFlags& f) {
  if (f.train) {
    // The full study instead of the shipped policies: train, evaluate, report (restartable).
    const std::string out = f.out + "/study";
    const std::string report = RunExperimentCommand(f.train_config, out, 1.0, f.figures,
                                                    "uavpursuit demo --train --train-config " + f.train_config);
    std::printf("wrote %s\n", report.c_str());
    return;
  }
  if (f.episodes < 1) throw InputError("--episodes " + std::to_string(f.episodes) + ": must be >= 1");
  MakeDirs(f.out);
  std::ostringstream md;
  md << "# uavpursuit demo report\n\n"
     << "Every method is evaluated on the same " << f.episodes << " initial conditions per scenario (episode i "
     << "starts from seed DeriveSeed(" << f.seed << ", i)). Success: 95 % Wilson interval; capture time: mean over "
     << "successful episodes with a 95 % t-interval. Paper columns: the published Tables 2-4.\n\n"
     << "Regenerate: `build/uavpursuit demo --episodes " << f.episodes << " --seed " << f.seed << " --out " << f.out
     << "`\n\n";
  for (const std::string& name : f.scenarios) {
    const std::string sc_path = f.scenarios_dir + "/" + name + ".yaml";
    const env::Scenario sc = env::LoadScenario(sc_path);
    const env::RewardConfig reward;
    // The paper's pure pursuit, a lead-pursuit reference (not in the paper), then the shipped learners.
    std::vector<std::pair<std::string, std::string>> methods{{"heuristic", "heuristic"}, {"intercept", "intercept"}};
    for (const char* algo : {"maddpg", "brnn"}) {
      const std::string p = f.models + "/" + name + "/" + algo + "/policy.pt";
      if (fs::exists(p)) methods.emplace_back(algo, p);
      else std::printf("note: no shipped %s policy for %s (%s)\n", algo, name.c_str(), p.c_str());
    }
    md << "## " << name << "\n\n"
       << "| method | success % [95 % CI] | paper success % | capture time s [95 % CI] | paper capture s | "
          "collisions/episode | timeouts |\n|---|---|---|---|---|---|---|\n";
    std::vector<std::string> traj_files;
    for (const auto& [method, spec] : methods) {
      auto pol = MakePolicy(spec, sc);
      eval::EvalOptions opt;
      opt.episodes = f.episodes;
      opt.seed = f.seed;
      opt.threads = f.threads;
      opt.record_episodes = f.figures ? 1 : 0;
      opt.progress = [&](int done, int total) {
        Progress("demo " + name + " " + method + ": " + std::to_string(done) + "/" + std::to_string(total));
      };
      const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, opt);
      const eval::EvalSummary& s = run.summary;
      report::PaperFigure paper{NAN, NAN};
      report::PaperReference(name, method, &paper);
      md << "| " << method << " | " << F1(100 * s.success_rate) << " [" << F1(100 * s.success_ci95[0]) << ", "
         << F1(100 * s.success_ci95[1]) << "] | " << F1(paper.success_pct) << " | " << F1(s.mean_capture_time_s)
         << " [" << F1(s.capture_time_ci95[0]) << ", " << F1(s.capture_time_ci95[1]) << "] | "
         << F1(paper.capture_time_s) << " | " << F1(s.collisions_per_episode) << " | " << s.timeouts << " |\n";
      std::printf("%-13s %-10s success %5.1f %%  capture %5.1f s  (paper %s %% / %s s)\n", name.c_str(),
                  method.c_str(), 100 * s.success_rate, s.mean_capture_time_s, F1(paper.success_pct).c_str(),
                  F1(paper.capture_time_s).c_str());
      if (f.figures) {
        const std::string csv = f.out + "/" + name + "_" + method + "_episode0.csv";
        eval::WriteTrajectoryCsv(csv, sc, run.trajectory);
        traj_files.push_back(csv);
      }
    }
    Progress("", true);
    md << "\n";
    if (f.figures) {
      for (size_t k = 0; k < traj_files.size(); ++k) {
        const std::string png = traj_files[k].substr(0, traj_files[k].size() - 4) + ".png";
        report::TrajectoryPlotOptions o;
        o.title = name + ", " + methods[k].first + ", evaluation episode 0 (same initial condition for every method)";
        report::PlotTrajectory(traj_files[k], png, o);
        md << "![" << name << " " << methods[k].first << "](" << fs::path(png).filename().string() << ")\n\n";
      }
      // Training curves of the shipped models, if their logs are shipped.
      std::vector<report::CurveSeries> curves;
      for (size_t k = 0; k < methods.size(); ++k) {
        if (!fs::exists(methods[k].second)) continue;  // a rule-based policy: no training log
        const std::string m = fs::path(methods[k].second).parent_path().string() + "/metrics.csv";
        if (fs::exists(m)) curves.push_back({methods[k].first, {m}});
      }
      if (!curves.empty()) {
        const std::string png = f.out + "/" + name + "_curves.png";
        report::CurvePlotOptions o;
        o.title = name + ": training curves of the shipped policies";
        report::PlotCurves(curves, png, o);
        md << "![" << name << " curves](" << fs::path(png).filename().string() << ")\n\n";
      }
    }
  }
  WriteFileAtomic(f.out + "/report.md", md.str());
  std::printf("wrote %s/report.md\n", f.out.c_str());
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto f = std::make_shared<DemoFlags>();
  CLI::App* c = app.add_subcommand(
      "demo", "The main job: evaluate the heuristic and the shipped policies (models/) on 3v1_fan, 3v1_triangle\n"
              "and 5v2 with common initial conditions, and write a report with tables (beside the paper's\n"
              "numbers), trajectory figures and training curves.");
  c->add_option("--out", f->out, "Output directory")->capture_default_str();
  c->add_option("--episodes", f->episodes, "Evaluation episodes per scenario and method")->capture_default_str();
  c->add_option("--seed", f->seed, "Root seed of the evaluation initial conditions")->capture_default_str();
  c->add_option("--threads", f->threads, "Worker threads (0 = all cores)")->capture_default_str();
  c->add_option("--models", f->models, "Directory of shipped policies (<scenario>/<algo>/policy.pt)")
      ->capture_default_str();
  c->add_option("--scenarios", f->scenarios, "Scenario names (files in --scenarios-dir)")->capture_default_str();
  c->add_option("--scenarios-dir", f->scenarios_dir, "Directory holding <name>.yaml")->capture_default_str();
  c->add_flag("!--no-figures", f->figures, "Skip figures (tables only)");
  c->add_flag("--train", f->train, "Run the full training study (--train-config, the paper's budgets) instead of\n"
                                   "evaluating the shipped policies; writes <out>/study (restartable)");
  c->add_option("--train-config", f->train_config, "Experiment config used by --train")->capture_default_str();
  c->callback([f] { RunDemo(*f); });
}

}  // namespace uavpursuit::apps
