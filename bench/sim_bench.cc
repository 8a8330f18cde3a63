// Google Benchmark: batched env throughput (UAV-substeps/s), 3v1 fan with heuristic pursuers: 256 envs (the
// simulator's figure) and 16-128 (where a second stepping thread starts to pay: rl/trainer.cc StepThreads).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/policy/heuristic.h"

namespace {

void BM_VecEnvStep(benchmark::State& state) {
  const auto sc = uavpursuit::env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const uavpursuit::env::RewardConfig reward;
  const int envs = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  uavpursuit::env::VecEnv venv(&sc, &reward, envs, 7, threads);
  venv.ResetAll();
  std::vector<float> actions(static_cast<size_t>(envs) * sc.num_pursuers * uavpursuit::env::kActionDim);
  const uint64_t start = venv.uav_substeps();
  const uavpursuit::env::VecEnv::ActionFn heuristic = [](int, const uavpursuit::env::PursuitEnv& e, float* a) {
    uavpursuit::policy::HeuristicActions(e, a);
  };
  for (auto _ : state) {
    venv.StepWith(actions.data(), heuristic);
    venv.ResetDone();
  }
  state.counters["uav_substeps_per_s"] =
      benchmark::Counter(static_cast<double>(venv.uav_substeps() - start), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VecEnvStep)
    ->ArgsProduct({{16, 32, 64, 128, 256}, {1, 2}})
    ->ArgNames({"envs", "threads"})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

// `sim_bench --fixed N [SCENARIO]`: run exactly N decisions of 256 envs of SCENARIO (default
// scenarios/3v1_fan.yaml) on one thread and print the UAV-substeps done (a fixed workload for `perf stat`,
// `perf record` or valgrind --tool=callgrind).
int main(int argc, char** argv) {
  if ((argc == 3 || argc == 4) && std::string(argv[1]) == "--fixed") {
    const auto sc = uavpursuit::env::LoadScenario(
        argc == 4 ? std::string(argv[3]) : std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
    const uavpursuit::env::RewardConfig reward;
    uavpursuit::env::VecEnv venv(&sc, &reward, 256, 7, 1);
    venv.ResetAll();
    std::vector<float> actions(256 * sc.num_pursuers * uavpursuit::env::kActionDim);
    const int n = std::atoi(argv[2]);
    for (int k = 0; k < n; ++k) {
      for (int b = 0; b < 256; ++b)
        uavpursuit::policy::HeuristicActions(venv.env(b), actions.data() + b * sc.num_pursuers * 3);
      venv.Step(actions.data());
      venv.ResetDone();
    }
    std::printf("uav_substeps %llu\n", static_cast<unsigned long long>(venv.uav_substeps()));
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
