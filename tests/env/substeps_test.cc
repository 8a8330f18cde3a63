// A decision's substeps integrated ahead in chunks (sim::StepCartesianSubstepsMany, then the rules substep by
// substep on the trajectory) and the rule pass skipped over chunks where no rule fires
// (PursuitEnv::QuietChunk) change nothing: bitwise the same states, rewards, observations and statistics as
// integrating and applying the rules one substep at a time, on episodes full of captures, ground impacts,
// collisions with and without removal, and a decision of 10 substeps (chunks of 8 + 2).
#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavpursuit/common/hash.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

Scenario Load(const std::string& name) {
  return LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

struct Events {
  int captures = 0, crashes = 0, collisions = 0, decisions = 0;
};

// Hash of everything an env exposes after every decision of `episodes` episodes, the pursuers flying the
// heuristic with noise (half the episodes: uniform random actions), with the given chunking.
uint64_t EpisodesHash(const Scenario& sc, int chunk, bool skip_quiet, int episodes, Events* events) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.SetSubstepChunking(chunk, skip_quiet);
  const int n_p = sc.num_pursuers;
  std::vector<float> a(n_p * kActionDim), r(n_p), obs(n_p * env.obs_dim());
  Fnv1a64 h;
  for (int ep = 0; ep < episodes; ++ep) {
    env.Reset(1000 + ep);
    Rng rng(77 + ep);
    const bool random = ep % 2 == 1;
    while (!env.done()) {
      policy::HeuristicActions(env, a.data());
      for (int k = 0; k < n_p * kActionDim; ++k) {
        // Random episodes lean toward diving (action 1 is the flight-path angle) so that some reach the floor.
        const bool dive = k % kActionDim == kActionFlightPathAngle;
        a[k] = random ? static_cast<float>(rng.Uniform(-1, dive ? 0.3 : 1)) : a[k] + static_cast<float>(rng.Uniform(-0.3, 0.3));
      }
      const StepOutcome out = env.Step(a.data(), r.data());
      const EnvState& st = env.state();
      for (const sim::UavState& u : st.uav) h.AddValue(u);
      for (Status s : st.status) h.AddValue(s);
      h.Add(st.contact.data(), st.contact.size());
      h.AddValue(st.t_s);
      const EpisodeStats& es = st.stats;
      h.AddValue(es.outcome);
      h.AddValue(es.capture_time_s);
      h.AddValue(es.captures);
      h.AddValue(es.collisions);
      h.AddValue(es.crashes);
      h.AddValue(es.team_reward);
      h.Add(r.data(), r.size() * sizeof(float));
      h.AddValue(out.terminated);
      h.AddValue(out.truncated);
      env.Observe(obs.data());
      h.Add(obs.data(), obs.size() * sizeof(float));
    }
    events->captures += env.stats().captures;
    events->crashes += env.stats().crashes;
    events->collisions += env.stats().collisions;
    events->decisions += env.stats().decisions;
  }
  return h.digest();
}

TEST(SubstepChunkingTest, ChunksAndTheQuietSkipChangeNothing) {
  struct Variant {
    std::string name;
    Scenario sc;
  };
  std::vector<Variant> variants;
  variants.push_back({"3v1_fan", Load("3v1_fan")});
  Scenario low = Load("3v1_fan");  // ground impacts, collisions kept in contact (onset bookkeeping)
  low.altitude_floor_m = 1250;
  low.collision_radius_m = 150;
  low.capture_radius_m = 150;
  low.remove_collided = false;
  variants.push_back({"3v1_fan low floor, wide contact", low});
  Scenario ten = Load("3v1_fan");  // 10 substeps: chunks of 8 + 2 (and 3 + 3 + 3 + 1)
  ten.decision_interval_s = 0.5;
  ten.collision_radius_m = 150;
  ten.altitude_floor_m = 1200;
  ten.capture_radius_m = 120;
  variants.push_back({"3v1_fan 10 substeps", ten});
  Scenario five = Load("5v2");
  five.collision_radius_m = 120;
  variants.push_back({"5v2 wide collisions", five});
  variants.push_back({"hard 8v3", Load("hard/8v3")});
  // Coarse substeps with hard manoeuvres: the quiet skip's motion bound (dt (v_max + dt |a|_max) per
  // substep) where a substep moves a UAV far and its stages differ most.
  Scenario coarse = Load("3v1_fan");
  coarse.dt_s = 0.25;
  coarse.decision_interval_s = 1.0;
  coarse.pursuer_type.max_nz = 12;
  coarse.capture_radius_m = 100;
  coarse.collision_radius_m = 60;
  variants.push_back({"3v1_fan dt 0.25 s, n_z 12", coarse});
  // The evader's type drawn per episode (speeds up to x1.5): the bound takes the episode's type.
  variants.push_back({"randomized evader speed", Load("randomized/3v1_fan_speed_wide")});
  Events total;
  for (const Variant& v : variants) {
    Events ref_events;
    const uint64_t ref = EpisodesHash(v.sc, 1, false, 6, &ref_events);  // substep by substep
    for (const auto& [chunk, skip] : std::vector<std::pair<int, bool>>{{1, true}, {3, true}, {3, false},
                                                                        {sim::kMaxSubsteps, false},
                                                                        {sim::kMaxSubsteps, true}}) {
      Events ev;
      EXPECT_EQ(EpisodesHash(v.sc, chunk, skip, 6, &ev), ref) << v.name << ": chunk " << chunk << " skip " << skip;
      EXPECT_EQ(ev.decisions, ref_events.decisions) << v.name;
    }
    total.captures += ref_events.captures;
    total.crashes += ref_events.crashes;
    total.collisions += ref_events.collisions;
  }
  // The episodes exercised every rule a chunk can cross.
  EXPECT_GE(total.captures, 5);
  EXPECT_GE(total.crashes, 5);
  EXPECT_GE(total.collisions, 5);
  std::printf("captures %d, crashes %d, collisions %d\n", total.captures, total.crashes, total.collisions);
}

TEST(SubstepChunkingTest, ChunkOutsideItsRangeIsRefused) {
  const Scenario sc = Load("3v1_fan");
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  EXPECT_THROW(env.SetSubstepChunking(0, true), std::logic_error);
  EXPECT_THROW(env.SetSubstepChunking(sim::kMaxSubsteps + 1, true), std::logic_error);
}

}  // namespace
}  // namespace uavpursuit::env
