// `uavpursuit bench`: throughput table (simulator now; inference and training where LibTorch is built).
#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "apps/commands.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/eval/sim_throughput.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/sim/dynamics.h"
#ifdef UAVP_HAVE_TORCH
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/bench.h"
#endif

namespace uavpursuit::apps {
namespace {

struct BenchFlags {
  std::string scenario = "scenarios/3v1_fan.yaml";
  int envs = 256;
  double seconds = 2.0;
  bool sim_only = false;
  std::vector<std::string> only;  // empty: every section
  bool full = false;
  int train_episodes = 600;
};

const char* const kSections[] = {"sim", "inference", "updates", "batch", "training"};

// Simulator rows: full env steps with heuristic pursuers, 1 and 2 threads.
void BenchSim(const env::Scenario& sc, const BenchFlags& f) {
  std::printf("simulator kernels: %s (chosen for this CPU; every kernel gives the same trajectories)\n",
              sim::StepKernelName(sim::StepKernel::kAuto));
  std::printf("%-44s %16s %14s\n", "benchmark", "UAV-substeps/s", "decisions/s");
  double one = 0;
  for (int threads : {1, 2}) {
    const eval::SimThroughput r = eval::MeasureSimThroughput(sc, f.envs, threads, f.seconds);
    if (threads == 1) one = r.uav_substeps_per_s;
    char name[128];
    std::snprintf(name, sizeof name, "sim %s, %d envs, %d thread%s", sc.name.c_str(), f.envs, threads,
                  threads == 1 ? "" : "s");
    std::printf("%-44s %16.3e %14.3e", name, r.uav_substeps_per_s, r.decisions_per_s);
    if (threads > 1) std::printf("   (x%.2f)", r.uav_substeps_per_s / one);
    std::printf("\n");
  }
}

#ifdef UAVP_HAVE_TORCH
std::vector<std::string> Learners() {
  std::vector<std::string> out;
  for (const policy::MethodInfo* m : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned))
    out.push_back(m->name);
  return out;
}

void BenchInference(const env::Scenario& sc, const BenchFlags& f) {
  std::printf("\n%-44s %16s %14s\n", "inference (1 thread)", "decisions/s", "latency us");
  for (const std::string& algo : Learners()) {
    for (int batch : {1, 64, 256, 1024}) {
      const rl::InferenceBench r = rl::MeasureInference(algo, sc, batch, f.seconds / 2);
      char name[128];
      std::snprintf(name, sizeof name, "%s actor, %s, batch %d", algo.c_str(), sc.name.c_str(), batch);
      std::printf("%-44s %16.3e %14.1f\n", name, r.pursuer_decisions_per_s, r.latency_us);
    }
  }
  // Decentralized execution over a channel (docs/design.md "Communication"): each pursuer on the messages it
  // holds (rl/bench.h BrnnInferenceMode: lossless, one decision late, 20 % loss, one to three decisions late
  // per link, every copy older and different).
  using Mode = rl::BrnnInferenceMode;
  for (const Mode mode : {Mode::kDecentralizedCurrent, Mode::kDecentralizedLate, Mode::kDecentralizedLossy,
                          Mode::kDecentralizedJitter, Mode::kDecentralizedStale}) {
    for (int batch : {1, 64, 256}) {
      const rl::InferenceBench r = rl::MeasureBrnnInference(sc, batch, mode, f.seconds / 2);
      char name[128];
      std::snprintf(name, sizeof name, "brnn decentralized (%s), %s, batch %d", rl::BrnnInferenceModeName(mode),
                    sc.name.c_str(), batch);
      std::printf("%-44s %16.3e %14.1f\n", name, r.pursuer_decisions_per_s, r.latency_us);
    }
  }
}

void BenchUpdates(const std::vector<const env::Scenario*>& scenarios, const BenchFlags& f) {
  std::printf("\n%-44s %16s %14s\n", "gradient updates (batch from config)", "updates/s", "ms/update");
  for (const std::string& algo : Learners()) {
    for (const env::Scenario* s : scenarios) {
      const rl::UpdateBench r = rl::MeasureUpdates(algo, *s, f.seconds);
      char name[128];
      std::snprintf(name, sizeof name, "%s update, %s", algo.c_str(), s->name.c_str());
      std::printf("%-44s %16.1f %14.2f\n", name, r.updates_per_s, r.ms_per_update);
    }
  }
}

// Cost of one update of the paper's method against its batch size and intra-op threads: what the
// update-to-data ratio (batch_size, steps_per_update) and --threads buy.
void BenchBatch(const env::Scenario& sc, const BenchFlags& f) {
  const std::string algo = "brnn";
  std::printf("\n%-44s %16s %14s\n", (algo + " update vs batch size (" + sc.name + ")").c_str(), "samples/s",
              "ms/update");
  for (int threads : {1, 2}) {
    nn::SetComputeThreadsHere(threads);
    for (int batch : {256, 1024, 4096}) {
      const rl::UpdateBench r = rl::MeasureUpdates(algo, sc, f.seconds / 2, batch);
      char name[128];
      std::snprintf(name, sizeof name, "%s update, batch %d, %d thread%s", algo.c_str(), batch, threads,
                    threads == 1 ? "" : "s");
      std::printf("%-44s %16.3e %14.2f\n", name, r.updates_per_s * batch, r.ms_per_update);
    }
  }
  nn::SetComputeThreadsHere(1);
}

void PrintTrainRow(const char* name, const rl::TrainBench& r) {
  std::printf("%-44s %12.1f %12.0f %12.1f %10.0f\n", name, r.episodes_per_s, r.env_decisions_per_s, r.updates_per_s,
              r.peak_rss_mib);
}

// Short training runs with the shipped configs, then with the paper study's settings (one update per 8
// VecEnv steps), sequential and with the update blocks overlapped with env stepping on the second core.
void BenchTraining(const env::Scenario& sc, const env::Scenario& s5, const BenchFlags& f) {
  std::printf("\n%-44s %12s %12s %12s %10s\n", "training (shipped configs, 1 thread)", "episodes/s", "env dec/s",
              "updates/s", "RSS MiB");
  for (const std::string& algo : Learners()) {
    for (const env::Scenario* s : {&sc, &s5}) {
      const rl::TrainBench r = rl::MeasureTraining(algo, *s, f.train_episodes);
      char name[128];
      std::snprintf(name, sizeof name, "%s train, %s, %d episodes", algo.c_str(), s->name.c_str(), r.episodes);
      PrintTrainRow(name, r);
    }
  }
  auto paper = [](const std::string& algo, bool overlap) {
    rl::TrainConfig c = rl::ShippedConfig(algo);
    c.steps_per_update = 8;
    c.overlap_updates = overlap;
    return c;
  };
  std::printf("\n%-44s %12s %12s %12s %10s\n", "training (steps_per_update 8)", "episodes/s", "env dec/s",
              "updates/s", "RSS MiB");
  struct Row {
    std::string algo;
    const env::Scenario* s;
    bool overlap;
  };
  std::vector<Row> rows{{"brnn", &sc, false}};
  for (const std::string& algo : Learners()) {
    if (rl::IsOnPolicy(algo)) continue;  // rollouts, no update blocks to space out or overlap (shipped rows above)
    rows.push_back({algo, &sc, true});
    rows.push_back({algo, &s5, true});
  }
  for (const Row& row : rows) {
    const rl::TrainBench r = rl::MeasureTraining(paper(row.algo, row.overlap), *row.s, f.train_episodes);
    char name[128];
    std::snprintf(name, sizeof name, "%s train, %s%s", row.algo.c_str(), row.s->name.c_str(),
                  row.overlap ? ", overlapped" : "");
    PrintTrainRow(name, r);
    if (row.overlap && !f.full) {
      const int budget = row.s == &s5 ? 50000 : 30000;
      std::printf("  -> extrapolated: %d episodes of %s in %.1f min (from a %d-episode run; early episodes are "
                  "longer than trained ones, so this overestimates)\n",
                  budget, row.s->name.c_str(), budget / r.episodes_per_s / 60, r.episodes);
    }
  }
  if (f.full) {
    const rl::TrainBench r = rl::MeasureTraining(paper("brnn", true), sc, 30000);
    std::printf("%-44s %12.1f   wall %.1f min, peak RSS %.0f MiB\n",
                "brnn train, 30,000 episodes, overlapped (--full)", r.episodes_per_s, r.wall_s / 60, r.peak_rss_mib);
  }
}
#endif

void RunBench(BenchFlags f) {
  // Bounds a user cannot mean otherwise: 65536 envs are ~0.3 GB of state (1e8 ran out of memory after 17 s);
  // a measurement of more than a day is a typo (inf never ended).
  if (f.envs < 1 || f.envs > 65536) throw InputError("--envs " + std::to_string(f.envs) + ": must be in [1, 65536]");
  if (!(f.seconds > 0 && f.seconds <= 86400)) throw InputError("--seconds: must be in (0, 86400]");
  for (const std::string& x : f.only) {
    if (std::find(std::begin(kSections), std::end(kSections), x) == std::end(kSections))
      throw InputError("--only " + x + ": must be one of sim, inference, updates, batch, training");
  }
  if (f.sim_only) f.only = {"sim"};
  const auto want = [&f](const char* section) {
    return f.only.empty() || std::find(f.only.begin(), f.only.end(), section) != f.only.end();
  };
  const env::Scenario sc = env::LoadScenario(FindDataPath(f.scenario));
  if (want("sim")) BenchSim(sc, f);
#ifdef UAVP_HAVE_TORCH
  if (f.train_episodes < 1) throw InputError("--train-episodes: must be >= 1");
  nn::SetComputeThreadsHere(1);
  const env::Scenario s5 = env::LoadScenario(FindDataPath("scenarios/5v2.yaml"));
  if (want("inference")) BenchInference(sc, f);
  if (want("updates")) BenchUpdates({&sc, &s5}, f);
  if (want("batch")) BenchBatch(sc, f);
  if (want("training")) BenchTraining(sc, s5, f);
#endif
}

}  // namespace

void RegisterBench(CLI::App& app) {
  auto f = std::make_shared<BenchFlags>();
  CLI::App* c = app.add_subcommand(
      "bench", "Measure throughput: simulator UAV-substeps/s with 1 and 2 threads (full env steps with heuristic\n"
               "pursuers, threat-aware evaders, capture checks and observations), actor inference, gradient\n"
               "updates and short training runs of every learned method. See docs/performance.md.");
  c->add_option("--scenario", f->scenario, "Scenario YAML (relative paths: the working directory, else the checkout)")
      ->capture_default_str();
  c->add_option("--envs", f->envs, "Envs in the batch")->capture_default_str();
  c->add_option("--seconds", f->seconds, "Minimum seconds per measurement")->capture_default_str();
  c->add_flag("--sim-only", f->sim_only, "Only the simulator rows (= --only sim)");
  c->add_option("--only", f->only,
                "Comma-separated sections to run: sim, inference, updates, batch (update cost vs batch size and\n"
                "threads), training (short runs, and --full). Default: all")
      ->delimiter(',');
  c->add_flag("--full", f->full, "End to end: train BRNN-RL on 3v1_fan for the paper's 30,000 episodes with the\n"
                                 "study's settings, overlapped (else --train-episodes runs, extrapolated, labelled so)");
  c->add_option("--train-episodes", f->train_episodes, "Episodes of the short training runs")->capture_default_str();
  c->callback([f] { RunBench(*f); });
}

}  // namespace uavpursuit::apps
