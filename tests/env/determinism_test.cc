// Determinism: same seed -> bitwise-identical trajectories, other seed -> different, thread count never
// changes results (VecEnv, Evaluate), and a golden hash pins the dynamics + scenario + rules.
#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/hash.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

Scenario Load(const std::string& name) {
  return LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

void HashUavs(const EnvState& st, Fnv1a64* h) {
  for (const sim::UavState& s : st.uav) h->AddValue(s);  // 7 doubles, no padding
  for (Status s : st.status) h->AddValue(s);
}

// Hash of the raw bytes of every UavState after every step of a heuristic episode (at most max_steps).
uint64_t TrajectoryHash(const Scenario& sc, uint64_t seed, int max_steps, int* steps_out = nullptr) {
  static_assert(sizeof(sim::UavState) == 7 * sizeof(double), "UavState must have no padding to hash it");
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  Fnv1a64 h;
  HashUavs(env.state(), &h);
  std::vector<float> a(sc.num_pursuers * kActionDim), r(sc.num_pursuers);
  int steps = 0;
  while (!env.done() && steps < max_steps) {
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
    ++steps;
    HashUavs(env.state(), &h);
    h.Add(r.data(), r.size() * sizeof(float));
  }
  if (steps_out) *steps_out = steps;
  return h.digest();
}

TEST(DeterminismTest, SameSeedBitwiseIdenticalFullEpisode) {
  const Scenario sc = Load("3v1_fan");
  int steps1 = 0, steps2 = 0;
  const uint64_t h1 = TrajectoryHash(sc, 42, 1 << 30, &steps1);
  const uint64_t h2 = TrajectoryHash(sc, 42, 1 << 30, &steps2);
  EXPECT_EQ(h1, h2);
  EXPECT_EQ(steps1, steps2);
  EXPECT_GT(steps1, 10);
  // Cloning an env mid-episode and stepping both copies gives the same states.
  const RewardConfig reward;
  PursuitEnv a(&sc, &reward);
  a.Reset(7);
  std::vector<float> act(3 * kActionDim), r(3);
  for (int k = 0; k < 20; ++k) {
    policy::HeuristicActions(a, act.data());
    a.Step(act.data(), r.data());
  }
  PursuitEnv b = a;
  for (int k = 0; k < 50 && !a.done(); ++k) {
    policy::HeuristicActions(a, act.data());
    a.Step(act.data(), r.data());
    policy::HeuristicActions(b, act.data());
    b.Step(act.data(), r.data());
  }
  Fnv1a64 ha, hb;
  HashUavs(a.state(), &ha);
  HashUavs(b.state(), &hb);
  EXPECT_EQ(ha.digest(), hb.digest());
}

TEST(DeterminismTest, OtherSeedDifferentTrajectory) {
  const Scenario sc = Load("3v1_fan");
  const uint64_t h42 = TrajectoryHash(sc, 42, 200);
  EXPECT_NE(h42, TrajectoryHash(sc, 43, 200));
  EXPECT_NE(h42, TrajectoryHash(sc, DeriveSeed(42, 0), 200));
}

TEST(DeterminismTest, GoldenHash3v1FanSeed42) {
  // Pins dynamics + autopilot + evader + rules + scenarios/3v1_fan.yaml. Changes only in a commit that
  // deliberately changes one of them; update the constant in that commit (the failure prints the new one).
  constexpr uint64_t kGolden = 0x0EDD730113C346FBULL;
  const Scenario sc = Load("3v1_fan");
  int steps = 0;
  const uint64_t h = TrajectoryHash(sc, 42, 200, &steps);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "0x%016" PRIX64 "ULL", h);
  EXPECT_EQ(h, kGolden) << "golden hash changed: new value " << buf << " after " << steps << " decisions";
}

// Bytes of obs and rewards of a VecEnv over 200 steps with heuristic actions and auto-reset.
// step_with: the heuristic runs inside VecEnv::StepWith (on the stepping threads) instead of before Step.
uint64_t VecEnvHash(const Scenario& sc, int threads, int* episodes_done, bool step_with = false) {
  const RewardConfig reward;
  VecEnv venv(&sc, &reward, 6, 99, threads);
  venv.ResetAll();
  const int n_p = sc.num_pursuers;
  std::vector<float> actions(6 * n_p * kActionDim);
  Fnv1a64 h;
  *episodes_done = 0;
  for (int step = 0; step < 200; ++step) {
    if (step_with) {
      venv.StepWith(actions.data(), [](int, const PursuitEnv& e, float* a) { policy::HeuristicActions(e, a); });
    } else {
      for (int b = 0; b < 6; ++b) policy::HeuristicActions(venv.env(b), actions.data() + b * n_p * kActionDim);
      venv.Step(actions.data());
    }
    h.Add(venv.obs(), sizeof(float) * 6 * n_p * venv.obs_dim());
    h.Add(venv.rewards(), sizeof(float) * 6 * n_p);
    h.Add(venv.terminated(), 6);
    h.Add(venv.truncated(), 6);
    *episodes_done += static_cast<int>(venv.completed().size());
    venv.ResetDone();
    h.Add(venv.obs(), sizeof(float) * 6 * n_p * venv.obs_dim());
  }
  return h.digest();
}

TEST(DeterminismTest, VecEnvThreadCountDoesNotChangeResults) {
  // 3v1_triangle with a shortened horizon would be nicer, but 3v1_fan episodes already end inside 200 steps
  // often enough for auto-reset to be exercised.
  const Scenario sc = Load("3v1_fan");
  int done1 = 0, done2 = 0;
  const uint64_t h1 = VecEnvHash(sc, 1, &done1);
  const uint64_t h2 = VecEnvHash(sc, 2, &done2);
  EXPECT_EQ(h1, h2);
  EXPECT_EQ(done1, done2);
  EXPECT_GT(done1, 0) << "no episode ended: auto-reset untested";
  int done3 = 0;
  EXPECT_EQ(VecEnvHash(sc, 2, &done3, /*step_with=*/true), h1) << "StepWith differs from actions + Step";
}

// ResetDone visits only the chunks whose envs the last step left done (counted by the stepping threads):
// the same episodes end and are reset at every thread count, and an env made done from outside (env(b), as a
// checkpoint's restore may) is still found.
TEST(DeterminismTest, VecEnvResetDoneFindsEveryDoneEnvAtEveryThreadCount) {
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  const int B = 7;
  std::vector<std::vector<int>> ended_by_threads;
  for (int threads : {1, 2, 3}) {
    VecEnv venv(&sc, &reward, B, 5, threads);
    venv.ResetAll();
    std::vector<float> actions(B * sc.num_pursuers * kActionDim);
    std::vector<int> ended;
    for (int step = 0; step < 400; ++step) {
      venv.StepWith(actions.data(), [](int, const PursuitEnv& e, float* a) { policy::HeuristicActions(e, a); });
      for (const CompletedEpisode& c : venv.completed()) ended.push_back(step * B + c.env_index);
      ASSERT_EQ(venv.ResetDone(), static_cast<int>(venv.completed().size())) << "step " << step;
      for (int b = 0; b < B; ++b) ASSERT_FALSE(std::as_const(venv).env(b).done()) << "step " << step << " env " << b;
    }
    for (int b : {0, B - 1}) {  // the caller's chunk and the last thread's
      venv.env(b).mutable_state().stats.outcome = Outcome::kTimeout;
      EXPECT_EQ(venv.ResetDone(), 1) << threads << " threads, env " << b;
      EXPECT_FALSE(std::as_const(venv).env(b).done());
    }
    ended_by_threads.push_back(ended);
  }
  EXPECT_GT(ended_by_threads[0].size(), 5u) << "too few episodes ended: ResetDone untested";
  EXPECT_EQ(ended_by_threads[1], ended_by_threads[0]);
  EXPECT_EQ(ended_by_threads[2], ended_by_threads[0]);
}

// ForEach hands every env to fn once, as env(b), whatever the thread count.
TEST(DeterminismTest, VecEnvForEachVisitsEveryEnvOnce) {
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  for (int threads : {1, 2, 3}) {
    const VecEnv venv(&sc, &reward, 7, 5, threads);
    std::vector<int> hits(7, 0);
    std::vector<const PursuitEnv*> seen(7, nullptr);
    venv.ForEach([&](int b, const PursuitEnv& e) {
      hits[b] += 1;
      seen[b] = &e;
    });
    for (int b = 0; b < 7; ++b) {
      EXPECT_EQ(hits[b], 1) << threads << " threads, env " << b;
      EXPECT_EQ(seen[b], &venv.env(b));
    }
  }
}

TEST(DeterminismTest, VecEnvEnvsUseDistinctSeeds) {
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  VecEnv venv(&sc, &reward, 3, 5, 1);
  venv.ResetAll();
  EXPECT_EQ(venv.env(0).state().seed, DeriveSeed(DeriveSeed(5, 0), 0));
  EXPECT_EQ(venv.env(2).state().seed, DeriveSeed(DeriveSeed(5, 2), 0));
  EXPECT_NE(venv.env(0).state().uav[0].x_m, venv.env(1).state().uav[0].x_m);
}

TEST(DeterminismTest, VecEnvLeavesEndedEnvsFrozenWithoutReset) {
  // Without ResetDone an ended env is not stepped: state, observation and flags kept, rewards 0, reported in
  // completed() once; the others go on exactly as they would alone.
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  VecEnv venv(&sc, &reward, 4, 21, 2);
  venv.ResetAll();
  const int n_p = sc.num_pursuers, D = venv.obs_dim();
  std::vector<float> actions(4 * n_p * kActionDim);
  std::vector<PursuitEnv> alone;
  for (int b = 0; b < 4; ++b) alone.push_back(venv.env(b));
  std::vector<int> reported(4, 0);
  std::vector<float> r(n_p);
  for (int step = 0; step < sc.max_decisions(); ++step) {
    std::vector<EnvState> before;
    std::vector<float> obs_before(venv.obs(), venv.obs() + 4 * n_p * D);
    for (int b = 0; b < 4; ++b) before.push_back(venv.env(b).state());
    venv.StepWith(actions.data(), [](int, const PursuitEnv& e, float* a) { policy::HeuristicActions(e, a); });
    for (const CompletedEpisode& c : venv.completed()) ++reported[c.env_index];
    for (int b = 0; b < 4; ++b) {
      if (before[b].stats.outcome != Outcome::kRunning) {
        EXPECT_EQ(venv.env(b).state().t_s, before[b].t_s);
        for (int i = 0; i < n_p * D; ++i) ASSERT_EQ(venv.obs()[b * n_p * D + i], obs_before[b * n_p * D + i]);
        for (int i = 0; i < n_p; ++i) EXPECT_EQ(venv.rewards()[b * n_p + i], 0.0f);
        EXPECT_TRUE(venv.terminated()[b] || venv.truncated()[b]);
      } else {
        alone[b].Step(actions.data() + b * n_p * kActionDim, r.data());
        EXPECT_EQ(alone[b].state().t_s, venv.env(b).state().t_s);
        EXPECT_EQ(alone[b].state().uav[0].x_m, venv.env(b).state().uav[0].x_m);
        for (int i = 0; i < n_p; ++i) EXPECT_EQ(r[i], venv.rewards()[b * n_p + i]);
      }
    }
    bool all_done = true;
    for (int b = 0; b < 4; ++b) all_done = all_done && venv.env(b).done();
    if (all_done) break;
  }
  EXPECT_EQ(reported, std::vector<int>(4, 1));
}

TEST(DeterminismTest, VecEnvBatchesAcrossEnvsAsEachEnvAlone) {
  // VecEnv runs the decision's batched sim calls over the UAVs of several envs (up to 64 per call, the
  // groups cut where the next env would not fit, also where UAVs have stopped): 40 envs of 5v2 (7 UAVs each,
  // captured evaders stop moving) and of 3v1_fan, on 1 and 2 threads, with auto-reset, give every env's
  // observation, rewards and state bit for bit as a PursuitEnv stepped alone.
  for (const char* name : {"5v2", "3v1_fan"}) {
    const Scenario sc = Load(name);
    const RewardConfig reward;
    constexpr int kEnvs = 40;
    for (int threads : {1, 2}) {
      VecEnv venv(&sc, &reward, kEnvs, 8, threads);
      venv.ResetAll();
      const int n_p = sc.num_pursuers, D = venv.obs_dim();
      std::vector<PursuitEnv> alone;
      for (int b = 0; b < kEnvs; ++b) alone.push_back(venv.env(b));
      std::vector<float> actions(kEnvs * n_p * kActionDim), r(n_p), obs(n_p * D);
      int ended = 0;
      for (int step = 0; step < 260; ++step) {
        for (int b = 0; b < kEnvs; ++b)
          policy::HeuristicActions(venv.env(b), actions.data() + b * n_p * kActionDim);
        venv.Step(actions.data());
        for (int b = 0; b < kEnvs; ++b) {
          alone[b].Step(actions.data() + b * n_p * kActionDim, r.data());
          alone[b].Observe(obs.data());
          ASSERT_EQ(std::memcmp(obs.data(), venv.obs() + b * n_p * D, obs.size() * sizeof(float)), 0)
              << name << " threads " << threads << " step " << step << " env " << b;
          ASSERT_EQ(std::memcmp(r.data(), venv.rewards() + b * n_p, r.size() * sizeof(float)), 0);
          for (size_t k = 0; k < alone[b].state().uav.size(); ++k)
            ASSERT_EQ(std::memcmp(&alone[b].state().uav[k], &venv.env(b).state().uav[k], sizeof(sim::UavState)), 0);
        }
        ended += static_cast<int>(venv.completed().size());
        venv.ResetDone();
        for (int b = 0; b < kEnvs; ++b)
          if (alone[b].done()) alone[b] = venv.env(b);  // the same reset, taken from the VecEnv
      }
      EXPECT_GT(ended, 0) << name;
    }
  }
}

TEST(DeterminismTest, EvaluateThreadCountDoesNotChangeStats) {
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  policy::HeuristicPolicy pol;
  eval::EvalOptions opt;
  opt.episodes = 12;
  opt.seed = 2024;
  opt.unit_size = 2;
  opt.threads = 1;
  const eval::EvalRun a = eval::Evaluate(sc, reward, pol, opt);
  opt.threads = 2;
  const eval::EvalRun b = eval::Evaluate(sc, reward, pol, opt);
  opt.threads = 1;
  opt.unit_size = 64;  // batching does not change results either
  const eval::EvalRun c = eval::Evaluate(sc, reward, pol, opt);
  ASSERT_EQ(a.episodes.size(), 12u);
  for (const eval::EvalRun* other : {&b, &c}) {
    ASSERT_EQ(other->episodes.size(), a.episodes.size());
    for (size_t e = 0; e < a.episodes.size(); ++e) {
      const EpisodeStats& x = a.episodes[e].stats;
      const EpisodeStats& y = other->episodes[e].stats;
      EXPECT_EQ(a.episodes[e].episode, other->episodes[e].episode);
      EXPECT_EQ(a.episodes[e].seed, other->episodes[e].seed);
      EXPECT_EQ(a.episodes[e].seed, DeriveSeed(opt.seed, e));
      EXPECT_EQ(x.outcome, y.outcome) << "episode " << e;
      EXPECT_EQ(x.decisions, y.decisions) << "episode " << e;
      EXPECT_EQ(x.captures, y.captures) << "episode " << e;
      EXPECT_EQ(x.collisions, y.collisions) << "episode " << e;
      EXPECT_EQ(x.crashes, y.crashes) << "episode " << e;
      EXPECT_EQ(std::memcmp(&x.capture_time_s, &y.capture_time_s, sizeof(double)), 0) << "episode " << e;
      EXPECT_EQ(std::memcmp(&x.duration_s, &y.duration_s, sizeof(double)), 0) << "episode " << e;
      EXPECT_EQ(std::memcmp(&x.team_reward, &y.team_reward, sizeof(double)), 0) << "episode " << e;
    }
    EXPECT_EQ(a.summary.successes, other->summary.successes);
  }
  EXPECT_GT(a.summary.successes, 0);
}

}  // namespace
}  // namespace uavpursuit::env
