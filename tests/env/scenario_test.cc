// Scenario files: every shipped scenario loads and passes the env conformance run (finite, bounded,
// constant-shape observations; finite rewards; episodes end; limits hold; statuses are absorbing), and every
// kind of bad input is rejected with an InputError naming the file, the key and the broken rule.
#include "uavpursuit/env/scenario.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string ScenarioDir() { return std::string(UAVP_SOURCE_DIR) + "/scenarios"; }

std::vector<std::string> ScenarioFiles() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(ScenarioDir()))
    if (e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ScenarioTest, ShippedScenariosArePresent) {
  const auto files = ScenarioFiles();
  ASSERT_GE(files.size(), 3u);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(LoadScenario(f).name);
  for (const char* want : {"3v1_fan", "3v1_triangle", "5v2"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
}

TEST(ScenarioTest, FanScenarioValuesParsed) {
  const Scenario s = LoadScenario(ScenarioDir() + "/3v1_fan.yaml");
  EXPECT_EQ(s.num_pursuers, 3);
  EXPECT_EQ(s.num_evaders, 1);
  EXPECT_DOUBLE_EQ(s.dt_s, 0.05);
  EXPECT_EQ(s.substeps(), 5);
  EXPECT_EQ(s.max_decisions(), 480);
  EXPECT_DOUBLE_EQ(s.capture_radius_m, 60);
  EXPECT_DOUBLE_EQ(s.pursuer_type.max_speed_mps, 100);
  EXPECT_NEAR(s.pursuer_type.max_bank_rad, 75 * kPi / 180, 1e-12);
  ASSERT_EQ(s.threat_levels.size(), 4u);
  EXPECT_EQ(s.threat_levels[0].name, "critical");
  EXPECT_EQ(s.threat_levels[0].heading, HeadingRule::kBreak);
  EXPECT_EQ(s.threat_levels[0].vertical, VerticalRule::kAway);
  EXPECT_DOUBLE_EQ(s.threat_levels[1].below_m, 1000);
  EXPECT_DOUBLE_EQ(s.threat_levels[1].break_offset_deg, 90);  // default
  EXPECT_TRUE(std::isinf(s.threat_levels[3].below_m));
  EXPECT_EQ(s.init.formation, Formation::kFan);
  EXPECT_EQ(s.init.fan_placements.size(), 2u);
  EXPECT_DOUBLE_EQ(s.init.distance_m.first, 1200);
  EXPECT_DOUBLE_EQ(s.init.distance_m.second, 2200);
}

// ---------------------------------------------------------------- conformance

enum class Driver { kRandom, kHeuristic };

void CheckLimits(const Scenario& sc, const EnvState& st, int step, const std::string& where) {
  const int n_p = sc.num_pursuers;
  for (size_t k = 0; k < st.uav.size(); ++k) {
    if (st.status[k] != Status::kActive) continue;
    const sim::UavType& t = static_cast<int>(k) < n_p ? sc.pursuer_type : sc.evader_type;
    const sim::UavState& s = st.uav[k];
    ASSERT_TRUE(sim::IsFinite(s)) << where << " step " << step << " uav " << k;
    ASSERT_GE(s.v_mps, t.min_speed_mps) << where << " step " << step << " uav " << k << " below by "
                                        << t.min_speed_mps - s.v_mps;
    ASSERT_LE(s.v_mps, t.max_speed_mps) << where << " step " << step << " uav " << k << " above by "
                                        << s.v_mps - t.max_speed_mps;
    ASSERT_LE(std::fabs(s.gamma_rad), t.max_gamma_rad) << where << " step " << step << " uav " << k
                                                       << " above by " << std::fabs(s.gamma_rad) - t.max_gamma_rad;
    ASSERT_LE(std::fabs(s.mu_rad), t.max_bank_rad) << where << " step " << step << " uav " << k;
    ASSERT_GT(s.psi_rad, -kPi) << where << " step " << step << " uav " << k;
    ASSERT_LE(s.psi_rad, kPi) << where << " step " << step << " uav " << k;
    // Evaders never exceed their current threat level's overload cap.
    if (static_cast<int>(k) >= n_p && st.level[k] >= 0) {
      ASSERT_LE(st.control[k].nz, sc.threat_levels[st.level[k]].max_nz + 1e-12) << where << " step " << step;
    }
  }
}

void RunConformance(const Scenario& sc, Driver driver, uint64_t seed) {
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  const int n_p = sc.num_pursuers, n = sc.num_pursuers + sc.num_evaders;
  const int D = env.obs_dim();
  ASSERT_EQ(D, ObservationDim(sc.num_pursuers, sc.num_evaders));
  Rng rng(seed);
  std::vector<float> actions(n_p * kActionDim), rewards(n_p), obs(n_p * D);
  int outcomes[5] = {0};
  for (int ep = 0; ep < 20; ++ep) {
    const std::string where = sc.name + (driver == Driver::kRandom ? " random" : " heuristic") + " ep " +
                              std::to_string(ep);
    env.Reset(DeriveSeed(seed, ep));
    ASSERT_FALSE(env.done());
    ASSERT_EQ(env.obs_dim(), D);
    std::vector<Status> prev_status = env.state().status;
    std::vector<sim::UavState> prev_uav = env.state().uav;
    for (Status s : prev_status) ASSERT_EQ(s, Status::kActive);
    int steps = 0;
    while (!env.done()) {
      // Observation: constant size (sentinel past the end untouched), finite, bounded.
      std::vector<float> big(obs.size() + 4, 12345.0f);
      env.Observe(big.data());
      for (int k = 0; k < 4; ++k) ASSERT_EQ(big[obs.size() + k], 12345.0f) << where << ": obs overflow";
      for (size_t q = 0; q < obs.size(); ++q) {
        ASSERT_TRUE(std::isfinite(big[q])) << where << " step " << steps << " obs[" << q << "]";
        ASSERT_LE(std::fabs(big[q]), 10.0f) << where << " step " << steps << " obs[" << q << "]";
      }
      if (driver == Driver::kRandom) {
        for (auto& a : actions) a = static_cast<float>(rng.Uniform(-1, 1));
      } else {
        policy::HeuristicActions(env, actions.data());
      }
      std::fill(rewards.begin(), rewards.end(), std::nanf(""));
      const StepOutcome out = env.Step(actions.data(), rewards.data());
      ++steps;
      for (int i = 0; i < n_p; ++i) ASSERT_TRUE(std::isfinite(rewards[i])) << where << " step " << steps;
      ASSERT_FALSE(out.terminated && out.truncated);
      ASSERT_EQ(out.terminated || out.truncated, env.done()) << where << " step " << steps;
      ASSERT_LE(steps, sc.max_decisions() + 1) << where << ": episode did not end";
      const EnvState& st = env.state();
      ASSERT_NO_FATAL_FAILURE(CheckLimits(sc, st, steps, where));
      for (int k = 0; k < n; ++k) {
        // Statuses are absorbing: once out, a UAV never comes back, and its state is frozen.
        if (prev_status[k] != Status::kActive) {
          ASSERT_EQ(st.status[k], prev_status[k]) << where << " step " << steps << " uav " << k;
          ASSERT_EQ(std::memcmp(&st.uav[k], &prev_uav[k], sizeof(sim::UavState)), 0) << where << " uav " << k;
        }
      }
      prev_status = st.status;
      prev_uav = st.uav;
    }
    const EpisodeStats& stats = env.stats();
    ASSERT_NE(stats.outcome, Outcome::kRunning);
    ASSERT_NE(stats.outcome, Outcome::kNumericalFailure) << where;
    EXPECT_EQ(stats.decisions, steps);
    EXPECT_NEAR(stats.duration_s, env.state().t_s, 1e-12);
    EXPECT_LE(stats.duration_s, sc.time_limit_s + sc.decision_interval_s + 1e-9);
    EXPECT_TRUE(std::isfinite(stats.team_reward));
    if (stats.outcome == Outcome::kSuccess) {
      EXPECT_EQ(stats.captures, sc.num_evaders) << where;
      EXPECT_GE(stats.capture_time_s, 0);
      EXPECT_LE(stats.capture_time_s, stats.duration_s + 1e-9);
    }
    if (stats.outcome == Outcome::kTimeout) {
      EXPECT_GE(stats.duration_s, sc.time_limit_s - 1e-9);
    }
    ++outcomes[static_cast<int>(stats.outcome)];
  }
  // The heuristic pursuers actually catch something in every shipped scenario (or the run is vacuous).
  if (driver == Driver::kHeuristic) {
    EXPECT_GT(outcomes[static_cast<int>(Outcome::kSuccess)], 0) << sc.name;
  }
}

TEST(ScenarioConformanceTest, EveryScenarioRandomActions) {
  for (const auto& f : ScenarioFiles()) {
    SCOPED_TRACE(f);
    const Scenario sc = LoadScenario(f);
    RunConformance(sc, Driver::kRandom, 1001);
  }
}

TEST(ScenarioConformanceTest, EveryScenarioHeuristicActions) {
  for (const auto& f : ScenarioFiles()) {
    SCOPED_TRACE(f);
    const Scenario sc = LoadScenario(f);
    RunConformance(sc, Driver::kHeuristic, 2002);
  }
}

// ---------------------------------------------------------------- bad input

std::string FanText() { return ReadFile(ScenarioDir() + "/3v1_fan.yaml"); }

// `text` with the first line starting (after indentation) with `line_prefix` replaced by `replacement`.
std::string ReplaceIn(std::string text, const std::string& line_prefix, const std::string& replacement) {
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end - pos);
    const size_t first = line.find_first_not_of(' ');
    if (first != std::string::npos && line.compare(first, line_prefix.size(), line_prefix) == 0) {
      text.replace(pos, line.size(), replacement);
      return text;
    }
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  ADD_FAILURE() << "no line starts with '" << line_prefix << "'";
  return text;
}

// 3v1_fan.yaml with that line replaced.
std::string Replace(const std::string& line_prefix, const std::string& replacement) {
  return ReplaceIn(FanText(), line_prefix, replacement);
}

// Parses `text` as "bad.yaml" and expects an InputError whose message contains every one of `parts`.
void ExpectRejected(const std::string& text, const std::vector<std::string>& parts) {
  try {
    ParseScenario(text, "bad.yaml");
    ADD_FAILURE() << "accepted; expected an error containing '" << parts.back() << "'";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.yaml", 0), 0u) << "message must start with the file label: " << msg;
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

TEST(ScenarioBadInputTest, OriginalTextParses) {
  const Scenario s = ParseScenario(FanText(), "bad.yaml");
  EXPECT_EQ(s.name, "3v1_fan");
  EXPECT_EQ(s.source_path, "bad.yaml");
}

TEST(ScenarioBadInputTest, MissingFile) {
  const std::string path = ScenarioDir() + "/does_not_exist.yaml";
  try {
    LoadScenario(path);
    ADD_FAILURE() << "missing file accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
  }
}

TEST(ScenarioBadInputTest, MalformedYaml) {
  ExpectRejected(Replace("teams:", "teams: {pursuers: 3, evaders: 1"), {"bad.yaml", "malformed YAML"});
  ExpectRejected("", {"bad.yaml", "empty"});
  ExpectRejected("- just\n- a list\n", {"bad.yaml", "must be a map"});
}

TEST(ScenarioBadInputTest, UnknownKeyTopLevel) {
  ExpectRejected(Replace("name:", "name: 3v1_fan\ncolour: blue"), {"bad.yaml", "colour", "unknown key"});
}

TEST(ScenarioBadInputTest, UnknownKeyNested) {
  ExpectRejected(Replace("max_speed_mps: 100", "  max_speed_mps: 100\n  max_speed_mpss: 100"),
                 {"bad.yaml", "pursuer_type.max_speed_mpss", "unknown key"});
  ExpectRejected(Replace("- {name: high", "    - {name: high, below_m: 1000, heading: flee, vertical: away, "
                                          "gamma_deg: 10, speed_mps: 65, max_nz: 4, speeed: 3}"),
                 {"bad.yaml", "evader_policy.levels[1].speeed", "unknown key"});
}

TEST(ScenarioBadInputTest, MisspelledRequiredKeyNamesTheTypo) {
  // Replacing the line (not adding one) makes max_speed_mps missing too; the typo is what gets reported.
  ExpectRejected(Replace("max_speed_mps: 100", "  max_speed_mpss: 100"),
                 {"bad.yaml", "pursuer_type.max_speed_mpss", "unknown key", "max_speed_mps'"});
}

TEST(ScenarioBadInputTest, MissingRequiredKey) {
  ExpectRejected(Replace("capture_radius_m:", ""), {"bad.yaml", "rules.capture_radius_m", "required key is missing"});
}

TEST(ScenarioBadInputTest, WrongType) {
  ExpectRejected(Replace("capture_radius_m:", "  capture_radius_m: abc"),
                 {"bad.yaml", "rules.capture_radius_m", "abc", "must be a number"});
  ExpectRejected(Replace("remove_collided:", "  remove_collided: maybe"),
                 {"bad.yaml", "rules.remove_collided", "must be true or false"});
  ExpectRejected(Replace("teams:", "teams: {pursuers: 2.5, evaders: 1}"),
                 {"bad.yaml", "teams.pursuers", "must be an integer"});
}

TEST(ScenarioBadInputTest, NegativeSpeed) {
  ExpectRejected(Replace("min_speed_mps: 35", "  min_speed_mps: -3"),
                 {"bad.yaml", "pursuer_type.min_speed_mps", "-3", "must be a finite number > 0"});
}

TEST(ScenarioBadInputTest, MinSpeedAboveMaxSpeed) {
  ExpectRejected(Replace("min_speed_mps: 30", "  min_speed_mps: 80"),
                 {"bad.yaml", "evader_type.max_speed_mps", "must be > min_speed_mps (80)"});
}

TEST(ScenarioBadInputTest, ZeroPursuers) {
  ExpectRejected(Replace("teams:", "teams: {pursuers: 0, evaders: 1}"),
                 {"bad.yaml", "teams.pursuers", "= 0", "must be in [1, 16]"});
}

TEST(ScenarioBadInputTest, DtNotBelowDecisionInterval) {
  ExpectRejected(Replace("dt_s:", "  dt_s: 0.25"),
                 {"bad.yaml", "time.decision_interval_s", "must be > dt_s (0.25)"});
  ExpectRejected(Replace("dt_s:", "  dt_s: 0.5"), {"bad.yaml", "time.decision_interval_s", "must be > dt_s"});
}

TEST(ScenarioBadInputTest, DecisionIntervalNotMultipleOfDt) {
  ExpectRejected(Replace("decision_interval_s:", "  decision_interval_s: 0.12"),
                 {"bad.yaml", "time.decision_interval_s", "0.12", "integer multiple of dt_s"});
}

TEST(ScenarioBadInputTest, LastThreatLevelNotInfinite) {
  ExpectRejected(Replace("- {name: low", "    - {name: low, below_m: 5000, heading: keep, vertical: level, "
                                         "gamma_deg: 0, speed_mps: 45, max_nz: 1.5}"),
                 {"bad.yaml", "evader_policy.levels[3].below_m", "5000", "last level must have below_m: .inf"});
}

TEST(ScenarioBadInputTest, ThreatLevelsNotAscending) {
  ExpectRejected(Replace("- {name: high", "    - {name: high, below_m: 200, heading: flee, vertical: away, "
                                          "gamma_deg: 10, speed_mps: 65, max_nz: 4}"),
                 {"bad.yaml", "evader_policy.levels[1].below_m", "200", "previous level's below_m (250)"});
}

TEST(ScenarioBadInputTest, RangeMinAboveMax) {
  ExpectRejected(Replace("distance_m:", "    distance_m: [3000, 2000]"),
                 {"bad.yaml", "initial.pursuers.distance_m", "min must be <= max"});
  ExpectRejected(Replace("heading_deg:", "    heading_deg: [-400, 180]"),
                 {"bad.yaml", "initial.evaders.heading_deg", "must lie within [-360, 360]"});
}

TEST(ScenarioBadInputTest, UnknownEnum) {
  ExpectRejected(Replace("- {name: critical", "    - {name: critical, below_m: 250, heading: sideways, "
                                              "vertical: away, gamma_deg: 20, speed_mps: 40, max_nz: 5}"),
                 {"bad.yaml", "evader_policy.levels[0].heading", "sideways", "must be one of {keep, flee, break}"});
  ExpectRejected(Replace("formation:", "    formation: wedge"),
                 {"bad.yaml", "initial.pursuers.formation", "wedge", "must be one of {fan, polygon}"});
}

TEST(ScenarioBadInputTest, ValueOutOfRange) {
  ExpectRejected(Replace("max_bank_deg: 75", "  max_bank_deg: 95"),
                 {"bad.yaml", "pursuer_type.max_bank_deg", "95", "must be in [1, 89]"});
  ExpectRejected(Replace("- {name: medium", "    - {name: medium, below_m: 2000, heading: flee, vertical: level, "
                                            "gamma_deg: 0, speed_mps: 55, max_nz: 9}"),
                 {"bad.yaml", "evader_policy.levels[2].max_nz", "must be in [1, 5]"});
}

// Every start the geometry can draw lies inside the arena (a pursuer 200 km outside a 6 km arena was accepted).
TEST(ScenarioBadInputTest, StartsOutsideTheArena) {
  ExpectRejected(Replace("distance_m:", "    distance_m: [1200, 200000]"),
                 {"bad.yaml", "initial.pursuers.distance_m", "200000", "up to 200400 m", "inside the arena",
                  "arena.half_width_m = 6000"});
  // 300 (jitter) + 5600 + 100 (position jitter) = 6000: on the wall is outside.
  ExpectRejected(Replace("distance_m:", "    distance_m: [1200, 5600]"), {"initial.pursuers.distance_m", "up to 6000 m"});
  EXPECT_NO_THROW(ParseScenario(Replace("distance_m:", "    distance_m: [1200, 5599]"), "ok.yaml"));
  ExpectRejected(Replace("altitude_offset_m:", "    altitude_offset_m: [-150, 5000]"),
                 {"initial.pursuers.altitude_offset_m", "1200 to 6650 m", "strictly between arena.altitude_floor_m (0) "
                  "and arena.ceiling_m (4000)"});
  ExpectRejected(Replace("altitude_offset_m:", "    altitude_offset_m: [-1350, 0]"),
                 {"initial.pursuers.altitude_offset_m", "0 to 1650 m"});
  // An arena too low to keep starts 50 m from its floor and ceiling.
  ExpectRejected(Replace("arena:", "arena: {half_width_m: 6000, altitude_floor_m: 0, ceiling_m: 40}"),
                 {"arena.ceiling_m", "= 40", "must be >= altitude_floor_m + 100"});
  // Two evaders 12 km apart around a centre jittered 300 m: the outer one can start 6300 m out.
  std::string two = Replace("spacing_m:", "    spacing_m: 12000");
  two.replace(two.find("evaders: 1}"), 11, "evaders: 2}");
  ExpectRejected(two, {"initial.evaders.spacing_m", "12000", "up to 6300 m", "inside the arena"});
  // The randomized distance scale counts: 2200 x 2.5 + 400 = 5900 fits, x 3 does not.
  EXPECT_NO_THROW(ParseScenario(FanText() + "randomize: {pursuer_distance_scale: [1, 2.5]}\n", "ok.yaml"));
  ExpectRejected(FanText() + "randomize: {pursuer_distance_scale: [1, 3]}\n",
                 {"initial.pursuers.distance_m", "x randomize.pursuer_distance_scale", "up to 7000 m"});
}

// The bound is the formation's: evaders 3500 m east heading west (170-190 deg) with the fan ahead of them
// puts the pursuers at bearings 130-230 deg, inside the arena, although 3500 + 300 + 2200 + 100 = 6100 m
// exceeds it along +x; with the fan behind them too, it does not fit. What the check accepts, the draws keep.
TEST(ScenarioBadInputTest, ArenaBoundFollowsTheHeadingsAndTheFan) {
  std::string west = ReplaceIn(Replace("center_m:", "    center_m: [3500, 0, 1500]"), "heading_deg:",
                               "    heading_deg: [170, 190]");
  const std::string ahead = ReplaceIn(west, "fan_placements:", "    fan_placements: [ahead]");
  const Scenario sc = ParseScenario(ahead, "west.yaml");
  ExpectRejected(west, {"initial.pursuers.distance_m", "up to 6100 m", "inside the arena"});
  // Two evaders 3000 m apart around a centre 4300 m east, flying west (170-190 deg): side by side along y,
  // along x by at most 1500 x sin(10 deg) each side -- inside; flying north (85-95 deg) the outer one
  // reaches 4300 + 300 + 1500 m along x.
  std::string two = ReplaceIn(Replace("center_m:", "    center_m: [4300, 0, 1500]"), "spacing_m:",
                              "    spacing_m: 3000");
  two.replace(two.find("evaders: 1}"), 11, "evaders: 2}");
  two = ReplaceIn(two, "distance_m:", "    distance_m: [1200, 1300]");
  two = ReplaceIn(two, "fan_placements:", "    fan_placements: [ahead]");
  EXPECT_NO_THROW(ParseScenario(ReplaceIn(two, "heading_deg:", "    heading_deg: [170, 190]"), "ew.yaml"));
  ExpectRejected(ReplaceIn(two, "heading_deg:", "    heading_deg: [85, 95]"),
                 {"initial.evaders.spacing_m", "up to 6100 m"});
  // Bearings pointing away from a wall bound the starts at distance 0 there, not at distance_m's min: the
  // training curriculum shortens the distances (start_fraction), so a start 1500 m jittered toward the wall
  // from 5000 m out is refused although every distance of the file points away from it.
  ExpectRejected(ReplaceIn(ReplaceIn(ahead, "center_m:", "    center_m: [5000, 0, 1500]"), "position_jitter_m:",
                           "    position_jitter_m: 1500"),
                 {"initial.pursuers.distance_m", "up to 6800 m"});
  // A team of one has no fan spread: its pursuer flies at the placement's bearing.
  std::string one = ReplaceIn(ReplaceIn(ahead, "center_m:", "    center_m: [4000, 0, 1500]"), "fan_spread_deg:",
                              "    fan_spread_deg: 300");
  one.replace(one.find("pursuers: 3"), 11, "pursuers: 1");
  EXPECT_NO_THROW(ParseScenario(one, "one.yaml"));
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  for (uint64_t seed = 1; seed <= 3000; ++seed) {
    env.Reset(seed);
    for (const sim::UavState& u : env.state().uav) {
      ASSERT_LT(std::fabs(u.x_m), sc.arena_half_width_m) << "seed " << seed;
      ASSERT_LT(std::fabs(u.y_m), sc.arena_half_width_m) << "seed " << seed;
    }
  }
}

// A digest of another version (or none) is not checkable; only one of this version that differs is an edit.
TEST(ScenarioTest, SameContentChecksOnlyDigestsOfThisVersion) {
  const std::string now = ParseScenario(FanText(), "a.yaml").content_digest;
  EXPECT_EQ(now.rfind(kContentDigestVersion, 0), 0u);
  EXPECT_TRUE(SameContent(now, now));
  EXPECT_TRUE(SameContent("", now));
  EXPECT_TRUE(SameContent("0123abcd", now));  // a digest without a version: from before
  EXPECT_FALSE(SameContent(std::string(kContentDigestVersion) + "0123", now));
}

// What the file says, not how: comments, spacing, quoting and key order leave the digest; a value does not.
TEST(ScenarioTest, ContentDigestIsTheContent) {
  const Scenario base = ParseScenario(FanText(), "a.yaml");
  ASSERT_EQ(base.content_digest.size(), 3u + 64u);  // "c1-" and the SHA-256
  const std::string reformatted = "# a comment\n" + Replace("capture_radius_m:", "  capture_radius_m:   60   # m");
  EXPECT_EQ(ParseScenario(reformatted, "b.yaml").content_digest, base.content_digest);
  // collision_radius_m moved above capture_radius_m (the original line removed).
  std::string once = Replace("capture_radius_m:", "  collision_radius_m: 3\n  capture_radius_m: 60");
  const size_t second = once.find("  collision_radius_m: 3", once.find("capture_radius_m: 60"));
  ASSERT_NE(second, std::string::npos);
  once.erase(second, once.find('\n', second) - second + 1);
  EXPECT_EQ(ParseScenario(once, "c.yaml").content_digest, base.content_digest);
  // One number or boolean in another spelling is the same value, as the readers take it.
  for (const char* same : {"60.0", "6e1", "0x3C", "\"60\""})
    EXPECT_EQ(ParseScenario(Replace("capture_radius_m:", std::string("  capture_radius_m: ") + same), "s.yaml").content_digest,
              base.content_digest) << same;
  EXPECT_EQ(ParseScenario(Replace("remove_collided:", "  remove_collided: True"), "t.yaml").content_digest,
            base.content_digest);
  EXPECT_NE(ParseScenario(Replace("remove_collided:", "  remove_collided: false"), "f.yaml").content_digest,
            base.content_digest);
  EXPECT_NE(ParseScenario(Replace("capture_radius_m:", "  capture_radius_m: 61"), "d.yaml").content_digest,
            base.content_digest);
  EXPECT_NE(ParseScenario(Replace("description:", "description: another"), "e.yaml").content_digest,
            base.content_digest);
}

}  // namespace
}  // namespace uavpursuit::env
