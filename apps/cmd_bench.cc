// `uavpursuit bench`: throughput table (simulator now; inference and training where LibTorch is built).
#include <cstdio>

#include "apps/commands.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/eval/sim_throughput.h"

namespace uavpursuit::apps {

void RegisterBench(CLI::App& app) {
  struct Flags {
    std::string scenario = std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml";
    int envs = 256;
    double seconds = 2.0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand(
      "bench", "Measure throughput: simulator UAV-substeps/s with 1 and 2 threads (full env steps with heuristic\n"
               "pursuers, threat-aware evaders, capture checks and observations). See docs/performance.md.");
  c->add_option("--scenario", f->scenario, "Scenario YAML")->capture_default_str();
  c->add_option("--envs", f->envs, "Envs in the batch")->capture_default_str();
  c->add_option("--seconds", f->seconds, "Minimum seconds per measurement")->capture_default_str();
  c->callback([f] {
    if (f->envs < 1) throw InputError("--envs: must be >= 1");
    if (!(f->seconds > 0)) throw InputError("--seconds: must be > 0");
    const env::Scenario sc = env::LoadScenario(f->scenario);
    std::printf("%-44s %16s %14s\n", "benchmark", "UAV-substeps/s", "decisions/s");
    double one = 0;
    for (int threads : {1, 2}) {
      const eval::SimThroughput r = eval::MeasureSimThroughput(sc, f->envs, threads, f->seconds);
      if (threads == 1) one = r.uav_substeps_per_s;
      char name[128];
      std::snprintf(name, sizeof name, "sim %s, %d envs, %d thread%s", sc.name.c_str(), f->envs, threads,
                    threads == 1 ? "" : "s");
      std::printf("%-44s %16.3e %14.3e", name, r.uav_substeps_per_s, r.decisions_per_s);
      if (threads > 1) std::printf("   (x%.2f)", r.uav_substeps_per_s / one);
      std::printf("\n");
    }
  });
}

}  // namespace uavpursuit::apps
