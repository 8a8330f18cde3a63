// Google Benchmark: batched env throughput (UAV-substeps/s), 256 envs of 3v1 fan with heuristic pursuers.
#include <benchmark/benchmark.h>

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
  for (auto _ : state) {
    for (int b = 0; b < envs; ++b)
      uavpursuit::policy::HeuristicActions(
          venv.env(b), actions.data() + static_cast<size_t>(b) * sc.num_pursuers * uavpursuit::env::kActionDim);
    venv.Step(actions.data());
    venv.ResetDone();
  }
  state.counters["uav_substeps_per_s"] =
      benchmark::Counter(static_cast<double>(venv.uav_substeps() - start), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VecEnvStep)->Args({256, 1})->Args({256, 2})->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
