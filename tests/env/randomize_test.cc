// Domain randomization (`randomize:` in the scenario, docs/design.md "Domain randomization"): without the
// section nothing changes (no draw, the scenario's evader type, bitwise the same trajectories); a degenerate
// [1, 1] range gives the same trajectories too (the factors have their own stream); draws lie in their ranges,
// depend only on the episode seed (thread count of a VecEnv irrelevant); the speed scale really makes the
// evader faster and the distance scale moves the pursuers; bad input is one message naming file, key and rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/hash.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/evader.h"
#include "uavpursuit/env/observation.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

std::string Path(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/scenarios/" + rel; }

std::string FanText() {
  std::ifstream in(Path("3v1_fan.yaml"));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// 3v1_fan with a `randomize:` section of the given body lines appended.
Scenario FanWith(const std::string& randomize_body) {
  return ParseScenario(FanText() + "randomize:\n" + randomize_body, "fan_dr.yaml");
}

void HashState(const EnvState& st, Fnv1a64* h) {
  for (const sim::UavState& s : st.uav) h->AddValue(s);
  for (Status s : st.status) h->AddValue(s);
}

// Hash of every UAV state, reward and observation along a heuristic episode from `seed`.
uint64_t EpisodeHash(const Scenario& sc, uint64_t seed, int* steps_out = nullptr) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  Fnv1a64 h;
  HashState(env.state(), &h);
  std::vector<float> a(sc.num_pursuers * kActionDim), r(sc.num_pursuers), obs(sc.num_pursuers * env.obs_dim());
  int steps = 0;
  while (!env.done()) {
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
    env.Observe(obs.data());
    ++steps;
    HashState(env.state(), &h);
    h.Add(r.data(), r.size() * sizeof(float));
    h.Add(obs.data(), obs.size() * sizeof(float));
  }
  h.AddValue(env.stats().outcome);
  h.AddValue(env.stats().capture_time_s);
  if (steps_out) *steps_out = steps;
  return h.digest();
}

bool SameBits(const sim::UavType& a, const sim::UavType& b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

TEST(RandomizeTest, AbsentSectionDrawsNothingAndKeepsTheScenariosType) {
  const Scenario sc = LoadScenario(Path("3v1_fan.yaml"));
  EXPECT_FALSE(sc.randomize.enabled);
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  for (uint64_t seed : {1u, 2u, 99u}) {
    env.Reset(seed);
    EXPECT_EQ(env.state().draw.evader_speed_scale, 1.0);
    EXPECT_EQ(env.state().draw.evader_agility_scale, 1.0);
    EXPECT_EQ(env.state().draw.pursuer_distance_scale, 1.0);
    EXPECT_TRUE(SameBits(env.evader_type(), sc.evader_type));
  }
  EXPECT_TRUE(SameBits(ScaledEvaderType(sc, EpisodeDraw{}), sc.evader_type));
}

TEST(RandomizeTest, DegenerateUnitRangesGiveTheSameTrajectoriesAsNoSection) {
  // The factors come from the seed's own stream: with every range [1, 1] the initial condition, every step
  // and the outcome are bitwise those of the file without the section (so the section adds no draw to the
  // initial condition's stream, and a scale of exactly 1 changes no bit).
  const Scenario plain = LoadScenario(Path("3v1_fan.yaml"));
  const Scenario unit = FanWith(
      "  evader_speed_scale: [1, 1]\n  evader_agility_scale: [1, 1]\n  pursuer_distance_scale: [1, 1]\n");
  ASSERT_TRUE(unit.randomize.enabled);
  for (uint64_t seed : {3u, 42u, 777u}) {
    int s1 = 0, s2 = 0;
    EXPECT_EQ(EpisodeHash(plain, seed, &s1), EpisodeHash(unit, seed, &s2)) << "seed " << seed;
    EXPECT_EQ(s1, s2);
    EXPECT_GT(s1, 10);
  }
  // ...while a real range changes them.
  const Scenario fast = LoadScenario(Path("randomized/3v1_fan_speed_x1.3.yaml"));
  EXPECT_NE(EpisodeHash(plain, 42), EpisodeHash(fast, 42));
}

TEST(RandomizeTest, DrawsLieInTheirRangesAndCoverThem) {
  const Scenario sc = LoadScenario(Path("randomized/3v1_fan_all.yaml"));
  ASSERT_TRUE(sc.randomize.enabled);
  const Randomization& r = sc.randomize;
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
  const Range ranges[3] = {r.evader_speed_scale, r.evader_agility_scale, r.pursuer_distance_scale};
  for (uint64_t e = 0; e < 300; ++e) {
    env.Reset(DeriveSeed(5, e));
    const EpisodeDraw& d = env.state().draw;
    const double v[3] = {d.evader_speed_scale, d.evader_agility_scale, d.pursuer_distance_scale};
    for (int q = 0; q < 3; ++q) {
      ASSERT_GE(v[q], ranges[q].first) << "factor " << q << " episode " << e;
      ASSERT_LE(v[q], ranges[q].second) << "factor " << q << " episode " << e;
      lo[q] = std::min(lo[q], v[q]);
      hi[q] = std::max(hi[q], v[q]);
    }
    // The episode's evader type is the scaled one.
    const sim::UavType& t = env.evader_type();
    EXPECT_DOUBLE_EQ(t.max_speed_mps, sc.evader_type.max_speed_mps * d.evader_speed_scale);
    EXPECT_DOUBLE_EQ(t.min_speed_mps, sc.evader_type.min_speed_mps * d.evader_speed_scale);
    EXPECT_DOUBLE_EQ(t.max_nz, sc.evader_type.max_nz * d.evader_agility_scale);
    EXPECT_DOUBLE_EQ(t.max_bank_rate_rps, sc.evader_type.max_bank_rate_rps * d.evader_agility_scale);
    EXPECT_EQ(t.max_gamma_rad, sc.evader_type.max_gamma_rad);
    // Initial evader speed scaled with the type; pursuers at the scaled distance (+ horizontal jitter).
    const sim::UavState& ev = env.state().uav[sc.num_pursuers];
    EXPECT_GE(ev.v_mps, sc.init.evader_speed_mps.first * d.evader_speed_scale);
    EXPECT_LE(ev.v_mps, sc.init.evader_speed_mps.second * d.evader_speed_scale);
    const double slack = sc.init.position_jitter_m * std::sqrt(2.0) + 1e-6;
    for (int i = 0; i < sc.num_pursuers; ++i) {
      const sim::UavState& p = env.state().uav[i];
      const double dh = std::hypot(p.x_m - ev.x_m, p.y_m - ev.y_m);
      EXPECT_GE(dh, sc.init.distance_m.first * d.pursuer_distance_scale - slack);
      EXPECT_LE(dh, sc.init.distance_m.second * d.pursuer_distance_scale + slack);
    }
  }
  for (int q = 0; q < 3; ++q) {  // 300 uniform draws cover most of each range
    const double w = ranges[q].second - ranges[q].first;
    EXPECT_LT(lo[q], ranges[q].first + 0.05 * w) << "factor " << q;
    EXPECT_GT(hi[q], ranges[q].second - 0.05 * w) << "factor " << q;
  }
}

TEST(RandomizeTest, DrawsDependOnlyOnTheEpisodeSeed) {
  const Scenario sc = LoadScenario(Path("randomized/3v1_fan_all.yaml"));
  const RewardConfig reward;
  PursuitEnv a(&sc, &reward), b(&sc, &reward);
  a.Reset(11);
  b.Reset(12);
  b.Reset(11);  // an env's history does not matter
  EXPECT_EQ(a.state().draw.evader_speed_scale, b.state().draw.evader_speed_scale);
  EXPECT_EQ(a.state().draw.evader_agility_scale, b.state().draw.evader_agility_scale);
  EXPECT_EQ(a.state().draw.pursuer_distance_scale, b.state().draw.pursuer_distance_scale);
  b.Reset(12);
  EXPECT_NE(a.state().draw.evader_speed_scale, b.state().draw.evader_speed_scale);
  EXPECT_EQ(EpisodeHash(sc, 11), EpisodeHash(sc, 11));
  // Each factor is drawn whether or not its key is set: adding a key changes no other factor.
  const Scenario speed_only = FanWith("  evader_speed_scale: [1.0, 1.3]\n");
  PursuitEnv c(&speed_only, &reward);
  c.Reset(11);
  EXPECT_EQ(c.state().draw.evader_speed_scale, a.state().draw.evader_speed_scale);
  EXPECT_EQ(c.state().draw.evader_agility_scale, 1.0);
  EXPECT_EQ(c.state().draw.pursuer_distance_scale, 1.0);
}

// Hash of the draws, states and rewards of a VecEnv over `steps` auto-resetting heuristic steps.
uint64_t VecEnvDrawHash(const Scenario& sc, int threads, int* resets) {
  const RewardConfig reward;
  constexpr int kEnvs = 6;
  VecEnv venv(&sc, &reward, kEnvs, 314, threads);
  venv.ResetAll();
  std::vector<float> actions(kEnvs * sc.num_pursuers * kActionDim);
  Fnv1a64 h;
  *resets = 0;
  for (int step = 0; step < 700; ++step) {
    venv.StepWith(actions.data(), [](int, const PursuitEnv& e, float* a) { policy::HeuristicActions(e, a); });
    h.Add(venv.rewards(), sizeof(float) * kEnvs * sc.num_pursuers);
    *resets += venv.ResetDone();
    for (int b = 0; b < kEnvs; ++b) {
      h.AddValue(venv.env(b).state().draw.evader_speed_scale);
      h.AddValue(venv.env(b).state().draw.evader_agility_scale);
      h.AddValue(venv.env(b).state().draw.pursuer_distance_scale);
      HashState(venv.env(b).state(), &h);
    }
  }
  return h.digest();
}

TEST(RandomizeTest, VecEnvThreadCountDoesNotChangeDrawsOrResults) {
  const Scenario sc = LoadScenario(Path("randomized/3v1_fan_all.yaml"));
  int r1 = 0, r2 = 0;
  const uint64_t h1 = VecEnvDrawHash(sc, 1, &r1);
  const uint64_t h2 = VecEnvDrawHash(sc, 2, &r2);
  EXPECT_EQ(h1, h2);
  EXPECT_EQ(r1, r2);
  EXPECT_GT(r1, 0) << "no episode ended: no redraw tested";
}

TEST(RandomizeTest, EvaluateThreadCountDoesNotChangeStats) {
  const Scenario sc = LoadScenario(Path("randomized/3v1_fan_speed.yaml"));
  const RewardConfig reward;
  policy::HeuristicPolicy pol;
  eval::EvalOptions opt;
  opt.episodes = 10;
  opt.seed = 8;
  opt.unit_size = 2;
  opt.threads = 1;
  const eval::EvalRun a = eval::Evaluate(sc, reward, pol, opt);
  opt.threads = 2;
  const eval::EvalRun b = eval::Evaluate(sc, reward, pol, opt);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t e = 0; e < a.episodes.size(); ++e) {
    const EpisodeStats& x = a.episodes[e].stats;
    const EpisodeStats& y = b.episodes[e].stats;
    EXPECT_EQ(x.outcome, y.outcome) << "episode " << e;
    EXPECT_EQ(x.decisions, y.decisions) << "episode " << e;
    EXPECT_EQ(std::memcmp(&x.team_reward, &y.team_reward, sizeof(double)), 0) << "episode " << e;
  }
}

// The evader chased by the heuristic (so it flees at its levels' speeds): its top speed over `decisions`
// decisions and its mean speed over decisions [20, decisions) (after the initial speed has settled to the
// commanded ones); every command's speed is checked to be the level's speed times the episode's scale.
double EvaderSpeeds(const Scenario& sc, uint64_t seed, int decisions, double* mean_settled) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(seed);
  std::vector<float> a(sc.num_pursuers * kActionDim), r(sc.num_pursuers);
  double top = 0, sum = 0;
  int n = 0;
  const int e = sc.num_pursuers;
  for (int k = 0; k < decisions && !env.done(); ++k) {
    int level = -1;
    const double cmd = EvaderCommand(sc, env.state(), e, &level).speed_mps;
    EXPECT_DOUBLE_EQ(cmd, sc.threat_levels[level].speed_mps * env.state().draw.evader_speed_scale);
    policy::HeuristicActions(env, a.data());
    env.Step(a.data(), r.data());
    if (env.state().status[e] != Status::kActive) break;
    const double v = env.state().uav[e].v_mps;
    top = std::max(top, v);
    if (k >= 20) sum += v, ++n;
  }
  *mean_settled = n > 0 ? sum / n : 0;
  return top;
}

TEST(RandomizeTest, SpeedScaleMakesTheEvaderFaster) {
  const Scenario plain = LoadScenario(Path("3v1_fan.yaml"));
  const Scenario fast = LoadScenario(Path("randomized/3v1_fan_speed_x1.5.yaml"));
  ASSERT_EQ(fast.randomize.evader_speed_scale, Range(1.5, 1.5));
  const RewardConfig reward;
  PursuitEnv p(&plain, &reward), f(&fast, &reward);
  double top_plain = 0, top_fast = 0;
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    p.Reset(seed);
    f.Reset(seed);
    // Same initial draws (the factors' stream is separate), evader speed times 1.5.
    EXPECT_DOUBLE_EQ(f.state().uav[3].v_mps, 1.5 * p.state().uav[3].v_mps);
    EXPECT_EQ(f.state().uav[3].x_m, p.state().uav[3].x_m);
    EXPECT_EQ(f.state().uav[0].x_m, p.state().uav[0].x_m);
    double mean_plain = 0, mean_fast = 0;
    top_plain = std::max(top_plain, EvaderSpeeds(plain, seed, 120, &mean_plain));
    top_fast = std::max(top_fast, EvaderSpeeds(fast, seed, 120, &mean_fast));
    // Settled on the commanded speeds: about 1.5 times as fast (not just a faster start).
    EXPECT_GT(mean_fast, 1.3 * mean_plain) << "seed " << seed;
  }
  // The unscaled evader never exceeds its type's 65 m/s; the scaled one flees well above it (its high level
  // commands 65 * 1.5 = 97.5 m/s) and stays within its scaled type.
  EXPECT_LE(top_plain, plain.evader_type.max_speed_mps + 1e-9);
  EXPECT_GT(top_fast, plain.evader_type.max_speed_mps + 10);
  EXPECT_LE(top_fast, 1.5 * plain.evader_type.max_speed_mps + 1e-9);
  // The heuristic captures less often against the faster evader (common seeds).
  const eval::EvalOptions opt = [] {
    eval::EvalOptions o;
    o.episodes = 40;
    o.seed = 77;
    o.threads = 1;
    return o;
  }();
  policy::HeuristicPolicy pol;
  const int s_plain = eval::Evaluate(plain, reward, pol, opt).summary.successes;
  const int s_fast = eval::Evaluate(fast, reward, pol, opt).summary.successes;
  EXPECT_LT(s_fast, s_plain);
}

TEST(RandomizeTest, AgilityScaleCapsTheEvadersOverload) {
  const Scenario sc = FanWith("  evader_agility_scale: [0.7, 0.7]\n");
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(9);
  EXPECT_DOUBLE_EQ(env.evader_type().max_nz, 0.7 * sc.evader_type.max_nz);
  std::vector<float> a(sc.num_pursuers * kActionDim), r(sc.num_pursuers);
  for (int k = 0; k < 300 && !env.done(); ++k) {
    policy::HeuristicActions(env, a.data());
    int level = -1;
    const sim::AutopilotCommand c = EvaderCommand(sc, env.state(), sc.num_pursuers, &level);
    EXPECT_DOUBLE_EQ(c.max_nz, 0.7 * sc.threat_levels[level].max_nz);
    env.Step(a.data(), r.data());
    if (env.state().status[sc.num_pursuers] == Status::kActive) {
      ASSERT_LE(env.state().control[sc.num_pursuers].nz, 0.7 * sc.evader_type.max_nz + 1e-9) << "decision " << k;
    }
  }
}

TEST(RandomizeTest, ObservationLayoutUnchangedAndBounded) {
  // The scales do not enter the observation (same layout and size, so shipped policies load); evader speeds
  // are normalised by the pursuers' top speed, so a 1.5x evader still observes below ~1.
  const Scenario plain = LoadScenario(Path("3v1_fan.yaml"));
  const Scenario fast = LoadScenario(Path("randomized/3v1_fan_all.yaml"));
  const RewardConfig reward;
  PursuitEnv p(&plain, &reward), f(&fast, &reward);
  ASSERT_EQ(p.obs_dim(), f.obs_dim());
  std::vector<float> obs(fast.num_pursuers * f.obs_dim()), a(fast.num_pursuers * kActionDim), r(fast.num_pursuers);
  for (uint64_t seed = 0; seed < 4; ++seed) {
    f.Reset(seed);
    for (int k = 0; k < 200 && !f.done(); ++k) {
      f.Observe(obs.data());
      for (float v : obs) ASSERT_TRUE(std::isfinite(v) && std::fabs(v) <= 3.0f) << v;
      policy::HeuristicActions(f, a.data());
      f.Step(a.data(), r.data());
    }
  }
}

TEST(RandomizeTest, ShippedRandomizedScenariosLoad) {
  for (const char* f : {"3v1_fan_speed", "3v1_fan_speed_wide", "3v1_fan_all", "3v1_fan_speed_x1.0",
                        "3v1_fan_speed_x1.1", "3v1_fan_speed_x1.2", "3v1_fan_speed_x1.3", "3v1_fan_speed_x1.4",
                        "3v1_fan_speed_x1.5"}) {
    const Scenario sc = LoadScenario(Path(std::string("randomized/") + f + ".yaml"));
    EXPECT_TRUE(sc.randomize.enabled) << f;
    EXPECT_EQ(sc.name, f);
  }
  // The fixed-scale copies are 3v1_fan but for the scale: x1.0 reproduces it bitwise.
  EXPECT_EQ(EpisodeHash(LoadScenario(Path("3v1_fan.yaml")), 5),
            EpisodeHash(LoadScenario(Path("randomized/3v1_fan_speed_x1.0.yaml")), 5));
}

// Parses 3v1_fan + `randomize:` `body` as "bad.yaml" and expects one InputError line holding every part.
void ExpectRejected(const std::string& body, const std::vector<std::string>& parts) {
  try {
    ParseScenario(FanText() + "randomize:" + body, "bad.yaml");
    ADD_FAILURE() << "accepted: " << body;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

TEST(RandomizeBadInputTest, UnknownKey) {
  ExpectRejected("\n  evader_speed_scal: [1, 1.3]\n", {"randomize.evader_speed_scal", "unknown key"});
  ExpectRejected("\n  evader_speed_scale: [1, 1.3]\n  colour: blue\n", {"randomize.colour", "unknown key"});
}

TEST(RandomizeBadInputTest, MinAboveMax) {
  ExpectRejected("\n  evader_speed_scale: [1.3, 1.0]\n", {"randomize.evader_speed_scale", "min must be <= max"});
  ExpectRejected("\n  pursuer_distance_scale: [2, 1]\n", {"randomize.pursuer_distance_scale", "min must be <= max"});
}

TEST(RandomizeBadInputTest, NonPositiveScale) {
  ExpectRejected("\n  evader_speed_scale: [0, 1.3]\n", {"randomize.evader_speed_scale", "must be > 0"});
  ExpectRejected("\n  evader_agility_scale: [-1, 1]\n", {"randomize.evader_agility_scale", "must be > 0"});
  ExpectRejected("\n  pursuer_distance_scale: [0, 0]\n", {"randomize.pursuer_distance_scale", "must be > 0"});
}

TEST(RandomizeTest, SingleNumberIsAFixedScale) {
  // As for every range of a scenario, one number means that fixed value.
  const Scenario sc = FanWith("  evader_speed_scale: 1.2\n");
  EXPECT_EQ(sc.randomize.evader_speed_scale, Range(1.2, 1.2));
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(4);
  EXPECT_EQ(env.state().draw.evader_speed_scale, 1.2);
}

TEST(RandomizeBadInputTest, NotARangeOrNotAMapOrEmpty) {
  ExpectRejected("\n  evader_speed_scale: fast\n", {"randomize.evader_speed_scale"});
  ExpectRejected("\n  evader_speed_scale: [1, 1.2, 1.3]\n", {"randomize.evader_speed_scale"});
  ExpectRejected("\n  evader_speed_scale: [1, .nan]\n", {"randomize.evader_speed_scale", "must be a number"});
  ExpectRejected("\n  evader_speed_scale: -1.2\n", {"randomize.evader_speed_scale", "must be > 0"});
  ExpectRejected(" 1.5\n", {"randomize", "map"});
  ExpectRejected(" {}\n", {"randomize", "at least one of"});
}

TEST(RandomizeBadInputTest, ScaledScenarioInvalid) {
  // max_nz 5 * 0.15 = 0.75 g: not a flyable evader type.
  ExpectRejected("\n  evader_agility_scale: [0.15, 1]\n",
                 {"randomize.evader_agility_scale", "at scale 0.15", "evader_type.max_nz"});
  // The lowest level cap (1.5 g) times 0.6 cannot hold level flight.
  ExpectRejected("\n  evader_agility_scale: [0.6, 1]\n", {"randomize.evader_agility_scale", "level flight"});
  // 65 m/s * 20 > the 1000 m/s speed bound of a type.
  ExpectRejected("\n  evader_speed_scale: [1, 20]\n", {"randomize.evader_speed_scale", "max_speed_mps"});
  ExpectRejected("\n  evader_speed_scale: [1, 200]\n", {"randomize.evader_speed_scale", "must be <= 100"});
  // 1200 m * 0.04 = 48 m: inside the 60 m capture radius.
  ExpectRejected("\n  pursuer_distance_scale: [0.04, 1]\n",
                 {"randomize.pursuer_distance_scale", "rules.capture_radius_m"});
}

}  // namespace
}  // namespace uavpursuit::env
