// The communication channel (env/comms.h): configuration and its errors, and what receivers hold under loss,
// bursts, latency, range and the two fallbacks; a lossless channel equals the perfect one; draws come from the
// episode seed only.
#include "uavpursuit/env/comms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

Scenario Fan() { return LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml"); }
Scenario FiveTwo() { return LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/5v2.yaml"); }

CommsConfig Parse(const std::string& text) { return ParseCommsOverride(text, CommsConfig{}, "--comms"); }

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CommsConfigTest, ReadsEveryKeyAndRoundTrips) {
  const CommsConfig c = Parse("loss: 0.2, latency_s: [0.25, 0.75], range_m: 1000, fallback: none, max_age_s: 1");
  EXPECT_TRUE(c.enabled);
  EXPECT_DOUBLE_EQ(c.loss, 0.2);
  EXPECT_FALSE(c.bursty);
  EXPECT_DOUBLE_EQ(c.latency_s.first, 0.25);
  EXPECT_DOUBLE_EQ(c.latency_s.second, 0.75);
  EXPECT_EQ(c.MinLatency(0.25), 1);
  EXPECT_EQ(c.MaxLatency(0.25), 3);
  EXPECT_DOUBLE_EQ(c.range_m, 1000);
  EXPECT_EQ(c.fallback, CommsFallback::kNone);
  const CommsConfig back = Parse(CommsToYaml(c));
  EXPECT_EQ(CommsToYaml(back), CommsToYaml(c));
  const CommsConfig b = Parse("{burst: {p_good_bad: 0.05, p_bad_good: 0.25, loss_bad: 0.9}}");
  EXPECT_TRUE(b.bursty);
  EXPECT_DOUBLE_EQ(b.loss_bad, 0.9);
  EXPECT_DOUBLE_EQ(b.loss_good, 0);
  EXPECT_EQ(CommsToYaml(Parse(CommsToYaml(b))), CommsToYaml(b));
  EXPECT_FALSE(Parse("perfect").enabled);
  EXPECT_EQ(CommsToYaml(CommsConfig{}), "perfect");
  // An override merges over its base key by key.
  const CommsConfig merged = ParseCommsOverride("latency_s: 0.5", c, "--comms");
  EXPECT_DOUBLE_EQ(merged.loss, 0.2);
  EXPECT_DOUBLE_EQ(merged.latency_s.first, 0.5);
  EXPECT_DOUBLE_EQ(merged.latency_s.second, 0.5);
}

// A channel.yaml as a user may leave it: a flow map with or without braces, a block map (indented or not), comments
// before, on and after the map, a byte-order mark; and numbers written exactly (0.2499996 is not 0.25).
TEST(CommsConfigTest, ParsesEverySpellingOfAChannel) {
  const std::string want = CommsToYaml(Parse("{loss: 0.2, latency_s: [0, 0.5]}"));
  for (const std::string text : {std::string("loss: 0.2, latency_s: [0, 0.5]"), std::string("loss: 0.2\nlatency_s: [0, 0.5]\n"),
                                 std::string("  loss: 0.2\n  latency_s: [0, 0.5]\n"),
                                 std::string("# the channel\n{loss: 0.2, latency_s: [0, 0.5]}  # trailing\n"),
                                 std::string("loss: 0.2  # twenty percent\nlatency_s: [0, 0.5]"),
                                 std::string("\xEF\xBB\xBF{loss: 2e-1, latency_s: [0, 0.5]}")})
    EXPECT_EQ(CommsToYaml(Parse(text)), want) << text;
  EXPECT_EQ(CommsToYaml(Parse("loss: 0.5, max_age_s: 0.2499996")).find("max_age_s: 0.2499996") != std::string::npos, true);
  EXPECT_EQ(CommsToYaml(Parse("loss: 0.5, max_age_s: 0.2499996"), /*exact=*/false).find("max_age_s: 0.25}"), 
            CommsToYaml(Parse("loss: 0.5, max_age_s: 0.2499996"), false).size() - std::string("max_age_s: 0.25}").size());
  const CommsConfig back = Parse(CommsToYaml(Parse("loss: 0.2000004, range_m: 1234567")));
  EXPECT_EQ(back.loss, 0.2000004);
  EXPECT_EQ(back.range_m, 1234567);
}

TEST(CommsConfigTest, BadValuesNameTheKeyAndTheRule) {
  EXPECT_NE(ErrorOf("loss: 1.5").find("comms.loss"), std::string::npos) << ErrorOf("loss: 1.5");
  EXPECT_NE(ErrorOf("loss: 1.5").find("[0, 1]"), std::string::npos);
  EXPECT_NE(ErrorOf("loss: -0.1").find("comms.loss"), std::string::npos);
  EXPECT_NE(ErrorOf("latency_s: -1").find("comms.latency_s"), std::string::npos);
  EXPECT_NE(ErrorOf("latency_s: [1, 0.5]").find("comms.latency_s"), std::string::npos);
  EXPECT_NE(ErrorOf("range_m: -5").find("comms.range_m"), std::string::npos);
  EXPECT_NE(ErrorOf("los: 0.1").find("comms.los"), std::string::npos);
  EXPECT_NE(ErrorOf("los: 0.1").find("unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf("fallback: maybe").find("comms.fallback"), std::string::npos);
  EXPECT_NE(ErrorOf("burst: {p_good_bad: 2}").find("comms.burst.p_good_bad"), std::string::npos);
  EXPECT_NE(ErrorOf("loss: 0.1, burst: {p_good_bad: 0.1}").find("not both"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("comms"), std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2").find("--comms"), std::string::npos);
  // In a scenario file the message names the file.
  std::ifstream in(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(ParseScenario(text + "comms: {loss: 0.2}\n", "my.yaml").comms.enabled);
  EXPECT_FALSE(ParseScenario(text, "my.yaml").comms.enabled);
  try {
    ParseScenario(text + "comms: {loss: 2}\n", "my.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("my.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("comms.loss"), std::string::npos) << m;
  }
}

// Runs one episode of the heuristic with `sc` from `seed` and returns every decision's observations.
std::vector<std::vector<float>> Trace(const Scenario& sc, uint64_t seed, int decisions,
                                      std::vector<std::vector<float>>* masks = nullptr) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  const int N = sc.num_pursuers, L = LocalObservationDim(sc.num_evaders);
  std::vector<float> a(N * kActionDim), r(N), obs(N * env.obs_dim()), msgs(N * N * L), mask(N * N);
  std::vector<std::vector<float>> out;
  for (int d = 0; d < decisions && !env.done(); ++d) {
    env.Observe(obs.data());
    out.push_back(obs);
    if (masks != nullptr) {
      env.ReceivedMessages(msgs.data(), mask.data());
      masks->push_back(mask);
    }
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
  }
  return out;
}

TEST(CommsChannelTest, LosslessChannelEqualsThePerfectOne) {
  const Scenario perfect = Fan();
  Scenario lossless = perfect;
  lossless.comms = Parse("loss: 0");
  const auto a = Trace(perfect, 11, 200), b = Trace(lossless, 11, 200);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 50u);
  for (size_t d = 0; d < a.size(); ++d) ASSERT_EQ(a[d], b[d]) << "decision " << d;
}

TEST(CommsChannelTest, TotalLossLeavesOnlyOwnAndEvaderSensing) {
  Scenario sc = Fan();
  const Scenario perfect = sc;
  sc.comms = Parse("loss: 1");
  std::vector<std::vector<float>> masks;
  const auto a = Trace(perfect, 5, 60), b = Trace(sc, 5, 60, &masks);
  const int N = sc.num_pursuers, D = ObservationDim(N, sc.num_evaders), L = LocalObservationDim(sc.num_evaders);
  ASSERT_EQ(a.size(), b.size());
  for (size_t d = 0; d < a.size(); ++d) {
    for (int i = 0; i < N; ++i) {
      for (int f = 0; f < D; ++f) {
        const float v = b[d][i * D + f];
        if (f < L) {
          ASSERT_EQ(v, a[d][i * D + f]);  // own and evader blocks: sensing, not communication
        } else {
          ASSERT_EQ(v, 0.0f);
        }
      }
      for (int s = 0; s < N; ++s) ASSERT_EQ(masks[d][i * N + s], s == i ? 1.0f : 0.0f);
    }
  }
}

TEST(CommsChannelTest, LatencyDeliversTheStateOfKDecisionsAgo) {
  Scenario sc = Fan();
  sc.comms = Parse("latency_s: 0.5");  // 2 decisions at 0.25 s
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(9);
  const int N = sc.num_pursuers;
  std::vector<float> a(N * kActionDim), r(N);
  std::vector<std::vector<sim::UavState>> history;
  for (int d = 0; d < 12; ++d) {
    history.push_back(env.state().uav);
    sim::UavState held;
    int age = -1;
    const bool has = env.TeammateState(0, 1, &held, &age);
    if (d < 2) {
      EXPECT_FALSE(has) << "decision " << d;  // nothing has arrived yet
    } else {
      ASSERT_TRUE(has);
      EXPECT_EQ(age, 2);
      EXPECT_EQ(held.x_m, history[d - 2][1].x_m);
      EXPECT_EQ(held.psi_rad, history[d - 2][1].psi_rad);
    }
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
  }
  // The teammate block carries the age: kRelPresent = 1 / (1 + 0.5 s).
  std::vector<float> obs(N * env.obs_dim());
  env.Observe(obs.data());
  EXPECT_FLOAT_EQ(obs[MateOffset(sc.num_evaders, MateSlot(0, 1)) + kRelPresent], 1.0f / 1.5f);
}

TEST(CommsChannelTest, IidLossRateAndFallbacks) {
  Scenario sc = FiveTwo();
  sc.comms = Parse("loss: 0.3, fallback: none");
  Scenario last = sc;
  last.comms = Parse("loss: 0.3, fallback: last, max_age_s: 100");
  std::vector<std::vector<float>> none_masks, last_masks;
  int held = 0, links = 0, last_held = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    none_masks.clear();
    last_masks.clear();
    Trace(sc, seed, 40, &none_masks);
    Trace(last, seed, 40, &last_masks);
    const int N = sc.num_pursuers;
    for (size_t d = 0; d < none_masks.size(); ++d) {
      for (int r = 0; r < N; ++r) {
        for (int s = 0; s < N; ++s) {
          if (r == s) continue;
          ++links;
          held += none_masks[d][r * N + s] > 0;
          // The same draws: whatever arrived this decision is held under `last` too; `last` holds more.
          if (none_masks[d][r * N + s] > 0) {
            ASSERT_GT(last_masks[d][r * N + s], 0);
          }
          last_held += last_masks[d][r * N + s] > 0;
        }
      }
    }
  }
  const double rate = static_cast<double>(held) / links;
  EXPECT_GT(last_held, held + links / 10) << "`last` keeps the previous message when one is lost";
  // 4,800 link-decisions (early ones: every pursuer alive): 0.7 +- 4 standard errors.
  EXPECT_NEAR(rate, 0.7, 4 * std::sqrt(0.21 / links)) << held << "/" << links;
}

TEST(CommsChannelTest, GilbertElliottLossesComeInBursts) {
  Scenario sc = Fan();
  sc.comms = Parse("burst: {p_good_bad: 0.1, p_bad_good: 0.2, loss_good: 0, loss_bad: 1}, fallback: none");
  int lost = 0, total = 0, lost_after_lost = 0, after_lost = 0;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    std::vector<std::vector<float>> masks;
    Trace(sc, seed, 60, &masks);
    for (size_t d = 0; d < masks.size(); ++d) {
      const bool l = masks[d][0 * 3 + 1] == 0;  // link 1 -> 0
      lost += l;
      ++total;
      if (d > 0 && masks[d - 1][1] == 0) {
        ++after_lost;
        lost_after_lost += l;
      }
    }
  }
  // Stationary loss p_gb / (p_gb + p_bg) = 1/3 (the chain starts good: fewer early); after a loss, the
  // chain stays bad with 0.8.
  EXPECT_GT(static_cast<double>(lost) / total, 0.15);
  EXPECT_LT(static_cast<double>(lost) / total, 0.45);
  EXPECT_GT(static_cast<double>(lost_after_lost) / after_lost, 0.65);
}

TEST(CommsChannelTest, RangeCutsLinksBeyondIt) {
  Scenario sc = Fan();
  sc.comms = Parse("range_m: 300, fallback: none");
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  const int N = sc.num_pursuers;
  std::vector<float> a(N * kActionDim), r(N);
  int checked = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    env.Reset(seed);
    for (int d = 0; d < 80 && !env.done(); ++d) {
      const EnvState& st = env.state();
      for (int s = 1; s < N; ++s) {
        if (st.status[0] != Status::kActive || st.status[s] != Status::kActive) continue;
        const double dx = st.uav[0].x_m - st.uav[s].x_m, dy = st.uav[0].y_m - st.uav[s].y_m,
                     dz = st.uav[0].z_m - st.uav[s].z_m;
        sim::UavState held;
        int age;
        EXPECT_EQ(env.TeammateState(0, s, &held, &age), dx * dx + dy * dy + dz * dz <= 300.0 * 300.0);
        ++checked;
      }
      policy::HeuristicActions(env, a.data());
      env.Step(a.data(), r.data());
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(CommsChannelTest, DrawsDependOnTheSeedOnlyAndTheInitialConditionNotAtAll) {
  Scenario sc = FiveTwo();
  sc.comms = Parse("loss: 0.4, latency_s: [0, 0.5]");
  std::vector<std::vector<float>> m1, m2, m3;
  const auto a = Trace(sc, 21, 50, &m1), b = Trace(sc, 21, 50, &m2);
  Trace(sc, 22, 50, &m3);
  EXPECT_EQ(a, b);
  EXPECT_EQ(m1, m2);
  EXPECT_NE(m1, m3);
  // The channel has its own stream: the initial state is the perfect channel's.
  const Scenario perfect = FiveTwo();
  const RewardConfig reward;
  PursuitEnv e1(&sc, &reward), e2(&perfect, &reward);
  e1.Reset(21);
  e2.Reset(21);
  for (size_t k = 0; k < e1.state().uav.size(); ++k) EXPECT_EQ(e1.state().uav[k].x_m, e2.state().uav[k].x_m);
  // A copied env continues identically (the channel state is part of the state).
  std::vector<float> act(sc.num_pursuers * kActionDim), rew(sc.num_pursuers);
  for (int d = 0; d < 10; ++d) {
    policy::HeuristicActions(e1, act.data());
    e1.Step(act.data(), rew.data());
  }
  PursuitEnv copy = e1;
  const int L = LocalObservationDim(sc.num_evaders), N = sc.num_pursuers;
  std::vector<float> ma(N * N * L), ka(N * N), mb(N * N * L), kb(N * N);
  for (int d = 0; d < 10; ++d) {
    policy::HeuristicActions(e1, act.data());
    e1.Step(act.data(), rew.data());
    copy.Step(act.data(), rew.data());
    e1.ReceivedMessages(ma.data(), ka.data());
    copy.ReceivedMessages(mb.data(), kb.data());
    ASSERT_EQ(ma, mb);
    ASSERT_EQ(ka, kb);
  }
}

TEST(CommsChannelTest, PerfectChannelMessagesAreEveryonesLocalObservation) {
  const Scenario sc = FiveTwo();
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(4);
  const int N = sc.num_pursuers, D = env.obs_dim(), L = LocalObservationDim(sc.num_evaders);
  std::vector<float> obs(N * D), msgs(N * N * L), mask(N * N);
  env.mutable_state().status[2] = Status::kCrashed;
  env.Observe(obs.data());
  env.ReceivedMessages(msgs.data(), mask.data());
  for (int r = 0; r < N; ++r) {
    for (int s = 0; s < N; ++s) {
      EXPECT_EQ(mask[r * N + s], 1.0f);
      for (int f = 0; f < L; ++f) ASSERT_EQ(msgs[(r * N + s) * L + f], obs[s * D + f]);
    }
  }
}

}  // namespace
}  // namespace uavpursuit::env
