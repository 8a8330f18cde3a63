#include "uavpursuit/eval/sim_throughput.h"

#include <chrono>
#include <vector>

#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::eval {

SimThroughput MeasureSimThroughput(const env::Scenario& sc, int num_envs, int threads, double min_seconds,
                                   uint64_t seed) {
  const env::RewardConfig reward;
  env::VecEnv venv(&sc, &reward, num_envs, seed, threads);
  venv.ResetAll();
  const int n_p = sc.num_pursuers;
  std::vector<float> actions(static_cast<size_t>(num_envs) * n_p * env::kActionDim);
  const env::VecEnv::ActionFn heuristic = [](int, const env::PursuitEnv& e, float* a) { policy::HeuristicActions(e, a); };
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  uint64_t decisions = 0;
  double wall = 0;
  do {
    for (int rep = 0; rep < 20; ++rep) {
      // The heuristic runs on the thread that steps its env (a full decision per env, all in parallel).
      venv.StepWith(actions.data(), heuristic);
      venv.ResetDone();
      decisions += num_envs;
    }
    wall = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (wall < min_seconds);
  SimThroughput r;
  r.uav_substeps = venv.uav_substeps();
  r.wall_s = wall;
  r.uav_substeps_per_s = r.uav_substeps / wall;
  r.decisions_per_s = decisions / wall;
  return r;
}

}  // namespace uavpursuit::eval
