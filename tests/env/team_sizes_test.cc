// Team sizes drawn per episode (`randomize: pursuers: [...]`, docs/design.md "Team sizes"): an episode that
// drew K pursuers is, bit for bit, the episode the scenario with `teams.pursuers: K` flies from the same seed
// (states of the present UAVs, their rewards and observations, the episode's statistics); the absent ones take
// no part (status kAbsent from the start, held by nobody in ReceivedMessages, never recorded); the draws cover
// the set and depend only on the episode seed; bad input is one line naming file, key and rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/hash.h"
#include "uavpursuit/env/observation.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

std::string Path(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/scenarios/" + rel; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Scenario Multi() { return LoadScenario(Path("teams/2to6v1_fan.yaml")); }
Scenario OfSize(int k) { return LoadScenario(Path(k == 3 ? "3v1_fan.yaml" : "teams/" + std::to_string(k) + "v1_fan.yaml")); }

// Hash of what the present pursuers and the evaders see and do along an intercept episode from `seed`: UAV
// states and statuses, rewards, the observations' own, evader and present-teammate blocks, the statistics.
// `present` is the team flying (the env's own for a fixed team). The absent pursuers must stay absent.
uint64_t EpisodeHash(const Scenario& sc, uint64_t seed, int* present_out) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  const int N = sc.num_pursuers, K = env.present(), M = sc.num_evaders;
  *present_out = K;
  const int D = env.obs_dim(), used = ObservationDim(K, M);  // a K-team's observation is a prefix of each row
  std::vector<float> a(N * kActionDim), r(N), obs(static_cast<size_t>(N) * D);
  Fnv1a64 h;
  auto hash_state = [&] {
    for (int k = 0; k < N + M; ++k) {
      if (k >= K && k < N) {
        EXPECT_EQ(env.state().status[k], Status::kAbsent);
        continue;
      }
      h.AddValue(env.state().uav[k]);
      h.AddValue(env.state().status[k]);
    }
  };
  hash_state();
  while (!env.done()) {
    policy::InterceptActions(env, a.data());
    env.Step(a.data(), r.data());
    env.Observe(obs.data());
    hash_state();
    h.Add(r.data(), K * sizeof(float));
    for (int i = 0; i < K; ++i) {
      h.Add(obs.data() + static_cast<size_t>(i) * D, used * sizeof(float));
      for (int f = used; f < D; ++f) EXPECT_EQ(obs[static_cast<size_t>(i) * D + f], 0.0f) << "absent teammate block";
    }
    for (int i = K; i < N; ++i) EXPECT_EQ(r[i], 0.0f);
  }
  const EpisodeStats& st = env.stats();
  h.AddValue(st.outcome);
  h.AddValue(st.capture_time_s);
  h.AddValue(st.decisions);
  h.AddValue(st.collisions);
  h.AddValue(st.team_reward);
  return h.digest();
}

TEST(TeamSizesTest, AnEpisodeOfADrawnSizeIsThatTeamsScenarioBitForBit) {
  const Scenario multi = Multi();
  ASSERT_EQ(multi.num_pursuers, 6);
  std::map<int, Scenario> fixed;
  std::map<int, int> seen;
  for (uint64_t seed = 1; seed <= 15; ++seed) {
    int k = 0, k_fixed = 0;
    const uint64_t hm = EpisodeHash(multi, seed, &k);
    if (!fixed.count(k)) fixed.emplace(k, OfSize(k));
    EXPECT_EQ(hm, EpisodeHash(fixed.at(k), seed, &k_fixed)) << "seed " << seed << ", " << k << " pursuers";
    EXPECT_EQ(k_fixed, k);
    ++seen[k];
  }
  EXPECT_GE(seen.size(), 3u) << "too few sizes drawn to test";
}

TEST(TeamSizesTest, DrawsCoverTheSetAndDependOnlyOnTheSeed) {
  const Scenario sc = Multi();
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  std::map<int, int> count;
  for (uint64_t seed = 0; seed < 1000; ++seed) {
    env.Reset(seed);
    const int k = env.present();
    ++count[k];
    EXPECT_EQ(env.state().draw.pursuers, k);
    for (int i = 0; i < sc.num_pursuers; ++i)
      EXPECT_EQ(env.state().status[i] == Status::kAbsent, i >= k) << "seed " << seed << " pursuer " << i;
  }
  ASSERT_EQ(count.size(), 5u);
  for (const auto& [k, c] : count) {
    EXPECT_GE(k, 2);
    EXPECT_LE(k, 6);
    EXPECT_GT(c, 140) << k;  // uniform: 200 each
    EXPECT_LT(c, 260) << k;
  }
  // Same seed, same draw, whatever came before; the file without the key flies the whole team.
  PursuitEnv other(&sc, &reward);
  other.Reset(17);
  env.Reset(3);
  env.Reset(17);
  EXPECT_EQ(env.present(), other.present());
  const Scenario six = OfSize(6);
  PursuitEnv full(&six, &reward);
  full.Reset(17);
  EXPECT_EQ(full.present(), 6);
  EXPECT_FALSE(full.team_varies());
  EXPECT_TRUE(env.team_varies());
  EXPECT_TRUE(env.acts_on_messages());
  EXPECT_FALSE(full.acts_on_messages());
}

// Draws, episode ends and redraws of a VecEnv are those of its envs' seeds: 1 or 2 threads, the same.
uint64_t VecEnvHash(const Scenario& sc, int threads, int* resets) {
  const RewardConfig reward;
  constexpr int kEnvs = 5;
  VecEnv venv(&sc, &reward, kEnvs, 99, threads);
  venv.ResetAll();
  std::vector<float> actions(kEnvs * sc.num_pursuers * kActionDim);
  Fnv1a64 h;
  *resets = 0;
  for (int step = 0; step < 500; ++step) {
    venv.StepWith(actions.data(), [](int, const PursuitEnv& e, float* a) { policy::InterceptActions(e, a); });
    h.Add(venv.rewards(), sizeof(float) * kEnvs * sc.num_pursuers);
    *resets += venv.ResetDone();
    for (int b = 0; b < kEnvs; ++b) {
      h.AddValue(venv.env(b).present());
      for (const sim::UavState& s : venv.env(b).state().uav) h.AddValue(s);
    }
  }
  return h.digest();
}

TEST(TeamSizesTest, VecEnvThreadCountDoesNotChangeDrawsOrResults) {
  const Scenario sc = Multi();
  int r1 = 0, r2 = 0;
  EXPECT_EQ(VecEnvHash(sc, 1, &r1), VecEnvHash(sc, 2, &r2));
  EXPECT_EQ(r1, r2);
  EXPECT_GT(r1, 5) << "too few episodes ended: redraws not tested";
}

TEST(TeamSizesTest, AbsentPursuersAreHeldByNobodyAndNeverRecorded) {
  const Scenario sc = Multi();
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  uint64_t seed = 0;
  do env.Reset(++seed);
  while (env.present() != 3);
  const int N = sc.num_pursuers, L = LocalObservationDim(sc.num_evaders);
  std::vector<float> msgs(static_cast<size_t>(N) * N * L), mask(N * N);
  env.ReceivedMessages(msgs.data(), mask.data());
  for (int r = 0; r < N; ++r)
    for (int s = 0; s < N; ++s) EXPECT_EQ(mask[r * N + s], (r == s || (r < 3 && s < 3)) ? 1.0f : 0.0f) << r << "," << s;
  // Recorded trajectories hold the present pursuers and the evader only.
  eval::EvalOptions opt;
  opt.episodes = 1;
  opt.seed = 0;
  opt.record_episodes = 1;
  opt.threads = 1;
  policy::InterceptPolicy intercept;
  Scenario one = sc;
  one.randomize.pursuers = {4};
  const eval::EvalRun run = eval::Evaluate(one, reward, intercept, opt);
  std::vector<int> ids;
  for (const eval::TrajectoryRow& row : run.trajectory) {
    EXPECT_NE(row.status, Status::kAbsent);
    if (std::find(ids.begin(), ids.end(), row.uav) == ids.end()) ids.push_back(row.uav);
  }
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, 3, 6}));
}

void ExpectRejected(const std::string& body, const std::vector<std::string>& parts) {
  std::string text = ReadText(Path("teams/2to6v1_fan.yaml"));
  text = text.substr(0, text.rfind("\nrandomize:")) + "\nrandomize:\n" + body;
  try {
    ParseScenario(text, "bad.yaml");
    ADD_FAILURE() << "accepted: " << body;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

TEST(TeamSizesBadInputTest, SizesTheScenarioCannotPlace) {
  ExpectRejected("  pursuers: [2, 7]\n", {"randomize.pursuers", "[1, teams.pursuers = 6]"});
  ExpectRejected("  pursuers: [0, 3]\n", {"randomize.pursuers", "integer in [1"});
  ExpectRejected("  pursuers: [2.5]\n", {"randomize.pursuers", "integer"});
  ExpectRejected("  pursuers: [3, 3]\n", {"randomize.pursuers", "distinct"});
  ExpectRejected("  pursuers: four\n", {"randomize.pursuers"});
  ExpectRejected("  pursuers: []\n", {"randomize.pursuers"});
}

}  // namespace
}  // namespace uavpursuit::env
