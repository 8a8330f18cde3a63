// `uavpursuit experiment` (train + evaluate + report a whole study) and `uavpursuit report` (rebuild the
// report of an experiment directory from its files).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "apps/commands.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/interrupt.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/study/study_report.h"
#ifdef UAVP_HAVE_TORCH
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/study/experiment.h"
#include "uavpursuit/study/experiment_mpi.h"
#endif

namespace uavpursuit::apps {

namespace {

#ifdef UAVP_HAVE_TORCH
// Threads of one evaluation on an MPI worker rank: --rank-threads, else SLURM_CPUS_PER_TASK, else 1.
int RankThreads(int flag) {
  if (flag > 0) return flag;
  if (const char* v = std::getenv("SLURM_CPUS_PER_TASK")) {
    const int n = std::atoi(v);
    if (n > 0) return n;
  }
  return 1;
}

std::string RunExperimentHere(const std::string& config, const std::string& out, double budget_scale, bool figures,
                              const std::string& command, int stop_after, bool partial, int parallel_runs,
                              const std::vector<std::string>& sets, const std::string& seeds,
                              const std::string& comms, int rank_threads, const study::MpiLaunch& mpi) {
  if (mpi.size >= 1 && !study::MpiAvailable())
    throw InputError("experiment: started by an MPI launcher (" + mpi.how +
                     "), but this build has no MPI (scripts/setup.sh installs libopenmpi-dev; rebuild), or run "
                     "without mpirun");
  if (mpi.size == 1)
    throw InputError("experiment under an MPI launcher with 1 rank (" + mpi.how +
                     "): rank 0 only schedules, so use mpirun -np K with K >= 2 (K-1 workers), or run without "
                     "mpirun for one process");
  study::ExperimentConfig cfg = study::LoadExperimentConfig(config, {sets, seeds});
  cfg.comms = comms;
  for (const auto& s : cfg.scenarios) cfg.LoadScenarioOf(s);  // a bad --comms: one line before anything runs
  if (!(budget_scale > 0 && budget_scale <= 1))
    throw InputError("--budget-scale " + std::to_string(budget_scale) + ": must be in (0, 1]");
  cfg.budget_scale = budget_scale;
  if (parallel_runs < 0 || parallel_runs > 64)
    throw InputError("--parallel-runs " + std::to_string(parallel_runs) + ": must be in [0, 64] (0 = the config's)");
  if (rank_threads < 0 || rank_threads > kMaxThreads)
    throw InputError("--rank-threads " + std::to_string(rank_threads) + ": must be in [0, " + std::to_string(kMaxThreads) +
                     "] (0 = automatic)");
  if (parallel_runs > 0) cfg.parallel_runs = parallel_runs;  // not part of the resolved config: any rerun may change it
  nn::SetComputeThreadsHere(1);  // one core per training run; runs go in parallel (parallel_runs, or MPI ranks)
  study::ExperimentOptions opt;
  opt.out_dir = out;
  opt.figures = figures;
  opt.command = command;
  opt.stop_after_episodes = stop_after;
  opt.partial = partial;
  opt.notice = [](const std::string& text) {
    Progress("", true);
    std::fprintf(stderr, "note: %s\n", text.c_str());
  };
  auto show = [](const study::ExperimentProgress& p) {
    char line[200];
    std::snprintf(line, sizeof line, "experiment [%s] runs %d/%d  episodes %lld/%lld  ETA %s", p.stage.c_str(),
                  p.runs_done, p.runs_total, static_cast<long long>(p.episodes_done),
                  static_cast<long long>(p.episodes_total), Hms(p.eta_s).c_str());
    Progress(line);
  };
  std::string report;
  if (mpi.size >= 2) {
    opt.eval_threads = RankThreads(rank_threads);
    report = study::RunExperimentMpi(cfg, opt, show);
  } else {
    InstallStopOnSignal();  // Ctrl-C: the runs checkpoint at their next episode boundary, then the process exits
    opt.stop_requested = &StopRequested();
    report = study::RunExperiment(cfg, opt, show);
    if (report.empty() && StopRequested()) {  // (a signal during the report's writing lets it finish)
      Progress("", true);
      std::fprintf(stderr, "interrupted: the running trainings wrote a checkpoint and the finished evaluations are "
                   "kept; the same command continues the study in %s\n", out.c_str());
      std::exit(128 + StopSignal());
    }
  }
  if (mpi.rank == 0) Progress("", true);
  return report;
}
#endif

}  // namespace

std::string RunExperimentCommand(const std::string& config, const std::string& out, double budget_scale,
                                 bool figures, const std::string& command, int stop_after, bool partial,
                                 int parallel_runs, const std::vector<std::string>& sets,
                                 const std::string& seeds, const std::string& comms, int rank_threads) {
#ifdef UAVP_HAVE_TORCH
  // Under mpirun/srun every rank runs this; rank 0 speaks for the job: one error line and its exit code. A
  // worker refused by rank 0 (MpiQuietExit) leaves quietly with 0. A worker's own bad input (before MPI
  // starts) is nearly always rank 0's too: it waits, so that rank 0 prints and exits first (mpirun then ends
  // the job, this rank included); if rank 0 did not fail (a node that sees other files), it prints its own
  // line and exits 2, which makes mpirun end the job rather than leave rank 0 waiting for it.
  const study::MpiLaunch mpi = study::DetectMpiLaunch();
  try {
    return RunExperimentHere(config, out, budget_scale, figures, command, stop_after, partial, parallel_runs, sets,
                             seeds, comms, rank_threads, mpi);
  } catch (const study::MpiQuietExit&) {
    std::fflush(stdout);
    std::exit(0);
  } catch (const InputError& e) {
    if (mpi.rank == 0) throw;
    std::this_thread::sleep_for(std::chrono::seconds(10));
    std::fprintf(stderr, "\nerror (rank %d): %s\n", mpi.rank, e.what());
    std::exit(kExitBadInput);
  }
#else
  (void)config, (void)out, (void)budget_scale, (void)figures, (void)command, (void)stop_after, (void)partial,
      (void)parallel_runs, (void)sets, (void)seeds, (void)comms, (void)rank_threads;
  throw InputError("experiment: this build has no LibTorch (run scripts/setup.sh, then rebuild)");
#endif
}

void RegisterExperiment(CLI::App& app) {
  struct Flags {
    std::string config = "configs/paper.yaml";
    std::string out;
    double budget_scale = 1.0;
    bool figures = true;
    int stop_after = 0;
    bool partial = false;
    int parallel_runs = 0;
    std::vector<std::string> sets;
    std::string seeds;
    std::string comms;
    int rank_threads = 0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand(
      "experiment",
      "Run a whole study: train every (scenario, method, seed) of --config, evaluate every method (rules\n"
      "included) on the same evaluation initial conditions, and write DIR/report.md with tables, significance\n"
      "tests and figures. Restartable: rerunning skips finished runs and resumes interrupted ones; a directory\n"
      "holding runs of a different config is refused (--set and --seeds are part of the config); one launcher\n"
      "per directory (DIR/.lock). On a cluster, under MPI (rank 0 schedules the runs and evaluations, ranks\n"
      "1..K-1 run them; the same files as one process): mpirun -np K uavpursuit experiment ... (README).\n"
      "A scenario entry's transfer: list evaluates every policy also on other scenarios (a table and a heat\n"
      "map in the report); a method may be a policy file (policy: PATH) instead of algo: (configs/transfer.yaml).\n"
      "  uavpursuit experiment --config configs/quick.yaml --out out/quick_s3 --seeds 3 \\\n"
      "      --set eval.episodes=200 --set methods.brnn.overrides.replay_capacity=400000");
  c->add_option("--config", f->config, "Experiment YAML (scenarios, methods, seeds, budgets, evaluation)")
      ->capture_default_str()->check(kNotEmpty);
  c->add_option("--out", f->out, "Experiment directory")->required()->check(kNotEmpty);
  c->add_option("--budget-scale", f->budget_scale, "Scale every training budget (0, 1] for a quicker look")
      ->capture_default_str();
  c->add_option("--seeds", f->seeds, "Training seeds, comma-separated (e.g. 1,2); replace the config's seeds:")
      ->check(kNotEmpty);
  c->add_option("--set", f->sets,
                "Change a key of the experiment config (repeatable, applied in order after extends:): KEY=VALUE\n"
                "with dotted keys, list entries by name, YAML values: --set eval.episodes=200 --set title=x\n"
                "--set methods.brnn.overrides.replay_capacity=100000 --set scenarios.5v2.episodes=3000");
  c->add_option("--comms", f->comms,
                std::string(kCommsHelp) + "\nApplies to every scenario (training and evaluation) and is part of the\n"
                "resolved configuration: a directory of runs with another channel refuses it")
      ->check(kNotEmpty);
  AddNoFiguresFlag(c, &f->figures);
  c->add_option("--stop-after", f->stop_after, "Testing: stop every run after N episodes (simulated interruption)")
      ->group("");
  c->add_option("--parallel-runs", f->parallel_runs,
                "Training runs at once, one core each (0 = the config's parallel_runs); a rerun may use another value.\n"
                "Under MPI each worker rank runs one item at a time (launch one rank per core)")
      ->capture_default_str();
  c->add_option("--rank-threads", f->rank_threads,
                "Under MPI: threads of an evaluation on a worker rank (0 = SLURM_CPUS_PER_TASK, else 1); training\n"
                "runs use one core each whatever it is (results do not depend on it)")
      ->capture_default_str();
  c->add_flag("--report-partial", f->partial,
              "No training: evaluate the finished runs, report them (unfinished ones show as missing); a later\n"
              "run without this flag resumes the unfinished runs");
  c->callback([f] {
    std::string cmd = "uavpursuit experiment --config " + f->config + " --out " + f->out +
                      (f->budget_scale != 1.0 ? " --budget-scale " + std::to_string(f->budget_scale) : "") +
                      (f->seeds.empty() ? "" : " --seeds " + f->seeds) +
                      (f->comms.empty() ? "" : " --comms '" + f->comms + "'") +
                      (f->partial ? " --report-partial" : "");
    for (const std::string& s : f->sets) cmd += " --set " + s;
    RefuseConfigAmongOutputs(FindDataPath(f->config), f->out, {"report.md", "study.json", "experiment.resolved.yaml"});
    RefuseAnotherCommandsDirectory(f->out, "experiment");
    // Not inside another study (`--out STUDY/runs`): its directories are that study's.
    {
      namespace fs = std::filesystem;
      std::error_code ec;
      fs::path p = fs::weakly_canonical(fs::absolute(f->out), ec);
      for (fs::path up = p.parent_path(); !ec && !up.empty() && up != up.parent_path(); up = up.parent_path())
        if (fs::exists(up / "experiment.resolved.yaml", ec))
          throw InputError("--out " + f->out + ": inside the study " + up.string() +
                           " (its experiment.resolved.yaml): its folders are that study's; pick a directory outside it");
    }
    const std::string report =
        RunExperimentCommand(FindDataPath(f->config), f->out, f->budget_scale, f->figures, cmd, f->stop_after, f->partial,
                             f->parallel_runs, f->sets, f->seeds, f->comms, f->rank_threads);
    if (!report.empty()) std::printf("wrote %s\n", report.c_str());
  });

  auto dir = std::make_shared<std::string>();
  auto figs = std::make_shared<bool>(true);
  CLI::App* r = app.add_subcommand("report", "Rebuild DIR/report.md and DIR/figures from an experiment directory");
  r->add_option("dir", *dir, "Experiment directory (written by `uavpursuit experiment`)")->required();
  AddNoFiguresFlag(r, figs.get());
  r->callback([dir, figs] { std::printf("wrote %s\n", study::WriteStudyReport(*dir, *figs).c_str()); });
}

}  // namespace uavpursuit::apps
