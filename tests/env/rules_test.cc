// Episode rules: capture (inside/outside the radius, closest approach within a substep, multi-evader),
// pursuer-pursuer collisions (onset counting, removal), ground impact, timeout, numerical failure, rewards.
// Each test resets an env, then places the UAVs by hand through mutable_state().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string ScenarioPath(const std::string& name) {
  return std::string(UAVP_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

// The scenario text with each (from, to) replacement applied once (`from` must occur).
Scenario ScenarioWith(const std::string& name, const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = ReadFile(ScenarioPath(name));
  for (const auto& [from, to] : edits) {
    const size_t pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
  }
  return ParseScenario(text, name + "_modified.yaml");
}
Scenario ScenarioWith(const std::string& name, const std::string& from, const std::string& to) {
  return ScenarioWith(name, {{from, to}});
}

// Level flight at (x, y, z) with heading psi (rad) and speed v.
sim::UavState At(double x, double y, double z, double psi, double v) {
  sim::UavState s;
  s.x_m = x;
  s.y_m = y;
  s.z_m = z;
  s.psi_rad = psi;
  s.v_mps = v;
  return s;
}

// After moving UAVs by hand: refresh each pursuer's distance to its target, which the approach reward
// differences against (Reset computed it for the old positions).
void Refresh(PursuitEnv& env) {
  for (int i = 0; i < env.num_pursuers(); ++i) env.NearestEvader(i, &env.mutable_state().target_dist_m[i]);
}

// Resets and moves every UAV far from every other (pursuers on a 3 km ring at altitude 1500, evaders near
// the origin 2 km apart), all level, heading +x.
void ResetSpread(PursuitEnv& env, uint64_t seed = 1) {
  env.Reset(seed);
  EnvState& st = env.mutable_state();
  const int n_p = env.num_pursuers();
  for (int i = 0; i < n_p; ++i) {
    const double a = 2 * kPi * i / n_p + 0.3;
    st.uav[i] = At(3000 * std::cos(a) - 3000, 3000 * std::sin(a), 1500, 0.0, 60);
  }
  for (int j = 0; j < env.num_evaders(); ++j) st.uav[n_p + j] = At(2000, 2000.0 * j, 1500, 0.0, 50);
  Refresh(env);
}

std::vector<float> Zeros(const PursuitEnv& env) { return std::vector<float>(env.num_pursuers() * kActionDim, 0.f); }

class RulesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fan_ = LoadScenario(ScenarioPath("3v1_fan"));
    five_ = LoadScenario(ScenarioPath("5v2"));
  }
  Scenario fan_, five_;
  RewardConfig reward_;
};

// ---------------------------------------------------------------- capture

TEST_F(RulesTest, EvaderInsideCaptureRadiusIsCaptured) {
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[0] = At(2000 - (fan_.capture_radius_m - 1), 0, 1500, 0.0, 60);  // 49 m behind the evader, closing
  Refresh(env);
  std::vector<float> a = Zeros(env), r(3);
  const StepOutcome out = env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[3], Status::kCaptured);
  EXPECT_EQ(env.stats().captures, 1);
  EXPECT_EQ(env.stats().outcome, Outcome::kSuccess);
  EXPECT_TRUE(out.terminated);
  EXPECT_FALSE(out.truncated);
  EXPECT_GE(env.stats().capture_time_s, 0.0);
  EXPECT_LE(env.stats().capture_time_s, fan_.decision_interval_s);
  // Captured in the first substep: it was inside at its start.
  EXPECT_LE(env.stats().capture_time_s, fan_.dt_s);
  // The episode ends at the substep of the capture.
  EXPECT_NEAR(env.state().t_s, fan_.dt_s, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(env.state().status[i], Status::kActive);
}

TEST_F(RulesTest, EvaderJustOutsideCaptureRadiusEscapes) {
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  // 51 m away and separating (pursuer flies +x, evader behind it flies -x).
  st.uav[3] = At(0, 0, 1500, kPi, 50);
  st.uav[0] = At(fan_.capture_radius_m + 1, 0, 1500, 0.0, 60);
  std::vector<float> a = Zeros(env), r(3);
  const StepOutcome out = env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[3], Status::kActive);
  EXPECT_EQ(env.stats().captures, 0);
  EXPECT_EQ(env.stats().outcome, Outcome::kRunning);
  EXPECT_FALSE(out.terminated || out.truncated);
}

TEST_F(RulesTest, CaptureAtClosestApproachWithinSubstep) {
  // Coarse steps (0.25 s) and a 10 m capture radius: a head-on pass 1 m off the line is inside the sphere
  // only between the substep endpoints. The closest-approach check must still see it.
  const Scenario sc = ScenarioWith("3v1_fan", {{"dt_s: 0.05", "dt_s: 0.25"},
                                               {"decision_interval_s: 0.25", "decision_interval_s: 0.5"},
                                               {"capture_radius_m: 60", "capture_radius_m: 10"}});
  ASSERT_EQ(sc.substeps(), 2);
  PursuitEnv env(&sc, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[3] = At(2000, 0, 1500, kPi, 60);
  // Gap 25 m ahead, closing at 160 m/s: -15 m after the first substep. Both endpoints are outside 10 m.
  st.uav[0] = At(2000 - 25, 1.0, 1500, 0.0, 100);
  Refresh(env);
  std::vector<float> a = Zeros(env), r(3);
  a[2] = 1;  // hold max speed
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[3], Status::kCaptured);
  EXPECT_EQ(env.stats().outcome, Outcome::kSuccess);
  // Capture time interpolated inside the first substep (about 25/160 s).
  EXPECT_NEAR(env.stats().capture_time_s, 25.0 / 160.0, 0.03);
  EXPECT_NEAR(env.state().t_s, 0.25, 1e-12) << "ends after the first substep";
}

TEST_F(RulesTest, CapturedEvaderLeavesTheGameSuccessNeedsAll) {
  PursuitEnv env(&five_, &reward_);
  ResetSpread(env);
  const int n_p = 5, e0 = 5, e1 = 6;
  EnvState& st = env.mutable_state();
  st.uav[0] = At(2000 - 40, 0, 1500, 0.0, 60);  // pursuer 0 right behind evader 0
  std::vector<float> a(n_p * kActionDim), r(n_p);
  policy::HeuristicActions(env, a.data());
  StepOutcome out = env.Step(a.data(), r.data());
  ASSERT_EQ(env.state().status[e0], Status::kCaptured);
  EXPECT_EQ(env.state().status[e1], Status::kActive);
  EXPECT_EQ(env.stats().captures, 1);
  EXPECT_EQ(env.stats().outcome, Outcome::kRunning);
  EXPECT_FALSE(out.terminated || out.truncated);
  const double first_capture = env.stats().capture_time_s;
  EXPECT_GE(first_capture, 0.0);
  EXPECT_LE(first_capture, five_.decision_interval_s);

  // The game goes on against evader 1; evader 0 is frozen and invisible.
  const sim::UavState frozen = env.state().uav[e0];
  for (int k = 0; k < 8; ++k) {
    policy::HeuristicActions(env, a.data());
    out = env.Step(a.data(), r.data());
    ASSERT_FALSE(env.done());
  }
  EXPECT_EQ(std::memcmp(&frozen, &env.state().uav[e0], sizeof(frozen)), 0);
  double d;
  for (int i = 0; i < n_p; ++i) EXPECT_EQ(env.NearestEvader(i, &d), 1);
  std::vector<float> obs(n_p * env.obs_dim());
  env.Observe(obs.data());
  for (int i = 0; i < n_p; ++i) {
    const float* block0 = obs.data() + i * env.obs_dim() + kOwnFeatures;
    const float* block1 = block0 + kEvaderFeatures;
    for (int f = 0; f < kEvaderFeatures; ++f) EXPECT_EQ(block0[f], 0.0f) << "pursuer " << i << " feature " << f;
    EXPECT_EQ(block1[kEvaderFeatures - 1], 1.0f) << "live evader flagged present";
  }

  // Capture the second one: success, capture time = the last capture.
  const double t_before = env.state().t_s;
  env.mutable_state().uav[1] = At(env.state().uav[e1].x_m - 40, env.state().uav[e1].y_m, env.state().uav[e1].z_m,
                                  env.state().uav[e1].psi_rad, 60);
  policy::HeuristicActions(env, a.data());
  out = env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[e1], Status::kCaptured);
  EXPECT_EQ(env.stats().captures, 2);
  EXPECT_EQ(env.stats().outcome, Outcome::kSuccess);
  EXPECT_TRUE(out.terminated);
  EXPECT_GT(env.stats().capture_time_s, first_capture);
  EXPECT_GE(env.stats().capture_time_s, t_before);
  EXPECT_LE(env.stats().capture_time_s, env.state().t_s + 1e-12);
}

// ---------------------------------------------------------------- collisions

// Pursuers 0 and 1 side by side 1 m apart, same speed and heading: with identical actions they stay 1 m apart.
void PlaceWingmen(PursuitEnv& env) {
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[0] = At(-3000, 500, 1500, 0.0, 60);
  st.uav[1] = At(-3000, 501, 1500, 0.0, 60);
  Refresh(env);
}

TEST_F(RulesTest, CollisionRemovesBothAndCountsOnce) {
  ASSERT_TRUE(fan_.remove_collided);
  PursuitEnv env(&fan_, &reward_);
  PlaceWingmen(env);
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[0], Status::kCollided);
  EXPECT_EQ(env.state().status[1], Status::kCollided);
  EXPECT_EQ(env.state().status[2], Status::kActive);
  EXPECT_EQ(env.stats().collisions, 1);
  EXPECT_EQ(env.stats().outcome, Outcome::kRunning);
  // Both pay the collision penalty (and the time cost), nothing else.
  EXPECT_FLOAT_EQ(r[0], static_cast<float>(-reward_.collision - reward_.time));
  EXPECT_FLOAT_EQ(r[1], static_cast<float>(-reward_.collision - reward_.time));
  EXPECT_GT(r[2], -reward_.collision / 2);
  // Removed pursuers stay out and earn nothing afterwards.
  for (int k = 0; k < 5; ++k) {
    env.Step(a.data(), r.data());
    EXPECT_EQ(r[0], 0.0f);
    EXPECT_EQ(r[1], 0.0f);
  }
  EXPECT_EQ(env.stats().collisions, 1);
  // The last pursuer colliding with nobody, losing both leaves one: still running.
  EXPECT_EQ(env.stats().outcome, Outcome::kRunning);
}

TEST_F(RulesTest, LosingEveryPursuerEndsTheEpisode) {
  Scenario sc = ScenarioWith("3v1_fan", "teams: {pursuers: 3", "teams: {pursuers: 2");
  PursuitEnv env(&sc, &reward_);
  PlaceWingmen(env);
  std::vector<float> a = Zeros(env), r(2);
  const StepOutcome out = env.Step(a.data(), r.data());
  EXPECT_EQ(env.stats().outcome, Outcome::kPursuersLost);
  EXPECT_TRUE(out.terminated);
  EXPECT_FALSE(out.truncated);
}

TEST_F(RulesTest, CollisionWithoutRemovalCountedOncePerContact) {
  Scenario sc = ScenarioWith("3v1_fan", "remove_collided: true", "remove_collided: false");
  ASSERT_FALSE(sc.remove_collided);
  PursuitEnv env(&sc, &reward_);
  PlaceWingmen(env);
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.stats().collisions, 1);
  EXPECT_LT(r[0], -reward_.collision / 2) << "penalty at the onset";
  // Ten more decisions (50 substeps) in contact: not counted again, no further penalty.
  for (int k = 0; k < 10; ++k) {
    env.Step(a.data(), r.data());
    EXPECT_GT(r[0], -reward_.collision / 2) << "decision " << k;
  }
  EXPECT_EQ(env.stats().collisions, 1);
  EXPECT_EQ(env.state().status[0], Status::kActive);
  EXPECT_EQ(env.state().status[1], Status::kActive);
  EXPECT_NEAR(std::hypot(env.state().uav[0].y_m - env.state().uav[1].y_m,
                         env.state().uav[0].x_m - env.state().uav[1].x_m),
              1.0, 1e-6);
  // Separate, then touch again: a new onset.
  env.mutable_state().uav[1].y_m += 200;
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.stats().collisions, 1);
  env.mutable_state().uav[1] = env.state().uav[0];
  env.mutable_state().uav[1].y_m += 1;
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.stats().collisions, 2);
}

// ---------------------------------------------------------------- ground

TEST_F(RulesTest, PursuerDivingIntoGroundCrashes) {
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[0].z_m = fan_.altitude_floor_m + 0.5;
  st.uav[0].gamma_rad = -0.3;
  std::vector<float> a = Zeros(env), r(3);
  a[1] = -1;  // keep diving
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[0], Status::kCrashed);
  EXPECT_EQ(env.stats().crashes, 1);
  EXPECT_EQ(env.state().status[1], Status::kActive);
  EXPECT_EQ(env.stats().outcome, Outcome::kRunning);
  EXPECT_LT(r[0], -reward_.crash / 2);
  // A pursuer that clears the floor is not crashed.
  PursuitEnv env2(&fan_, &reward_);
  ResetSpread(env2);
  env2.mutable_state().uav[0].z_m = fan_.altitude_floor_m + 30;
  std::vector<float> a2 = Zeros(env2);
  env2.Step(a2.data(), r.data());
  EXPECT_EQ(env2.state().status[0], Status::kActive);
  EXPECT_EQ(env2.stats().crashes, 0);
}

TEST_F(RulesTest, EvaderGroundImpactIsNotACapture) {
  // An evader that hits the ground is out of the game, but nobody captured it: the episode must not be
  // reported as a success with capture_time_s = 0 (that would bias the mean capture time).
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[3].z_m = fan_.altitude_floor_m + 0.5;
  st.uav[3].gamma_rad = -0.5;
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  EXPECT_EQ(env.state().status[3], Status::kCrashed);
  EXPECT_EQ(env.stats().crashes, 1);
  EXPECT_EQ(env.stats().captures, 0);
  EXPECT_TRUE(env.done());
  EXPECT_NE(env.stats().outcome, Outcome::kSuccess)
      << "success reported with " << env.stats().captures << " captures, capture_time_s = "
      << env.stats().capture_time_s;
}

// ---------------------------------------------------------------- timeout

TEST_F(RulesTest, TimeLimitGivesTimeoutTruncatedNotTerminated) {
  for (const char* limit : {"1", "1.1"}) {
    SCOPED_TRACE(limit);
    Scenario sc = ScenarioWith("3v1_fan", "time_limit_s: 120", std::string("time_limit_s: ") + limit);
    const int expected_steps = std::string(limit) == "1" ? 4 : 5;
    PursuitEnv env(&sc, &reward_);
    env.Reset(9);
    std::vector<float> a(3 * kActionDim), r(3);
    StepOutcome out;
    int steps = 0;
    while (!env.done()) {
      policy::HeuristicActions(env, a.data());
      out = env.Step(a.data(), r.data());
      ++steps;
      if (!env.done()) {
        EXPECT_FALSE(out.terminated || out.truncated);
      }
      ASSERT_LE(steps, sc.max_decisions() + 1);
    }
    EXPECT_EQ(steps, expected_steps);
    EXPECT_EQ(env.stats().outcome, Outcome::kTimeout);
    EXPECT_TRUE(out.truncated);
    EXPECT_FALSE(out.terminated);
    EXPECT_EQ(env.stats().decisions, expected_steps);
    EXPECT_NEAR(env.stats().duration_s, expected_steps * sc.decision_interval_s, 1e-9);
  }
}

// ---------------------------------------------------------------- numerical failure

TEST_F(RulesTest, NonFiniteStateEndsAsNumericalFailure) {
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  env.mutable_state().uav[0].v_mps = std::numeric_limits<double>::quiet_NaN();
  std::vector<float> a = Zeros(env), r(3);
  const StepOutcome out = env.Step(a.data(), r.data());
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.stats().outcome, Outcome::kNumericalFailure);
  EXPECT_TRUE(out.truncated);
  EXPECT_FALSE(out.terminated);
  EXPECT_EQ(env.stats().decisions, 1);
  // It ends at the failing substep, and is counted as such (not as a timeout) by the evaluator summary.
  EXPECT_NEAR(env.state().t_s, fan_.dt_s, 1e-12);
  eval::EpisodeResult res;
  res.stats = env.stats();
  const eval::EvalSummary s = eval::Summarize({res});
  EXPECT_EQ(s.numerical_failures, 1);
  EXPECT_EQ(s.timeouts, 0);
  EXPECT_EQ(s.successes, 0);
}

TEST_F(RulesTest, NumericalFailureDoesNotLeakNanIntoRewardsOrObservations) {
  // The convention: a non-finite state ends the episode, it never propagates silently. Rewards and the final
  // observation (which a learner bootstraps from on truncation) must stay finite.
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[0] = At(1500, 0, 1500, 0.0, 60);  // two pursuers within encircle range of the evader at x=2000
  st.uav[1] = At(2000, 500, 1500, 0.0, 60);
  st.uav[0].v_mps = std::numeric_limits<double>::quiet_NaN();
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  ASSERT_EQ(env.stats().outcome, Outcome::kNumericalFailure);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isfinite(r[i])) << "reward " << i << " = " << r[i];
  EXPECT_TRUE(std::isfinite(env.stats().team_reward)) << env.stats().team_reward;
  std::vector<float> obs(3 * env.obs_dim());
  env.Observe(obs.data());
  int bad = 0;
  for (float o : obs) bad += !std::isfinite(o);
  EXPECT_EQ(bad, 0) << "non-finite observation entries after a numerical failure";
}

// ---------------------------------------------------------------- rewards

TEST_F(RulesTest, CaptureRewardGoesToCapturer) {
  RewardConfig rc;
  rc.time = 0;
  rc.success = 0;
  PursuitEnv env(&fan_, &rc);
  ResetSpread(env);
  env.mutable_state().uav[1] = At(2000 - 40, 0, 1500, 0.0, 60);  // pursuer 1 captures
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  ASSERT_EQ(env.stats().outcome, Outcome::kSuccess);
  EXPECT_FLOAT_EQ(r[1], static_cast<float>(rc.capture_team + rc.capture_own));
  EXPECT_FLOAT_EQ(r[0], static_cast<float>(rc.capture_team));
  EXPECT_FLOAT_EQ(r[2], static_cast<float>(rc.capture_team));
}

TEST_F(RulesTest, SuccessBonusScalesWithRemainingTime) {
  PursuitEnv env(&fan_, &reward_);
  ResetSpread(env);
  env.mutable_state().uav[0] = At(2000 - 40, 0, 1500, 0.0, 60);
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  ASSERT_EQ(env.stats().outcome, Outcome::kSuccess);
  const double remaining = 1.0 - env.state().t_s / fan_.time_limit_s;
  const double team = -reward_.time + reward_.capture_team + reward_.success * (1 + remaining);
  EXPECT_FLOAT_EQ(r[0], static_cast<float>(team + reward_.capture_own));
  EXPECT_FLOAT_EQ(r[1], static_cast<float>(team));
  EXPECT_NEAR(env.stats().team_reward, (3 * team + reward_.capture_own) / 3, 1e-5);
}

TEST_F(RulesTest, ApproachRewardSignFollowsClosingRate) {
  RewardConfig rc;
  rc.time = 0;
  PursuitEnv env(&fan_, &rc);
  ResetSpread(env);
  EnvState& st = env.mutable_state();
  st.uav[0] = At(0, 0, 1500, 0.0, 60);       // flies at the evader (x = 2000)
  st.uav[1] = At(0, 100, 1500, kPi, 60);     // flies away from it
  Refresh(env);
  std::vector<float> a = Zeros(env), r(3);
  env.Step(a.data(), r.data());
  const double norm = fan_.pursuer_type.max_speed_mps * fan_.decision_interval_s;
  EXPECT_GT(r[0], 0.0f);
  EXPECT_LT(r[1], 0.0f);
  // Closing at about (60 - 50) m/s over 0.25 s, normalised by 100 m/s * 0.25 s.
  EXPECT_NEAR(r[0], rc.approach * 10 * 0.25 / norm, 0.05);
}

TEST_F(RulesTest, VerticalPenaltyGrowsWithFlightPathAngle) {
  RewardConfig off, on;
  off.time = on.time = 0;
  on.vertical = 2.0;
  std::vector<float> r_off(3), r_on(3);
  for (RewardConfig* rc : {&off, &on}) {
    PursuitEnv env(&fan_, rc);
    ResetSpread(env);
    EnvState& st = env.mutable_state();
    st.uav[0] = At(0, 0, 1500, 0.0, 60);
    st.uav[0].gamma_rad = 0.3;  // climbing
    st.uav[1] = At(0, 400, 1500, 0.0, 60);  // level
    Refresh(env);
    std::vector<float> a = Zeros(env);
    env.Step(a.data(), (rc == &off ? r_off : r_on).data());
  }
  // The penalty uses the post-step flight-path angle; the climber pays more than the level flyer.
  EXPECT_LT(r_on[0], r_off[0] - 0.01f);
  EXPECT_LE(r_on[1], r_off[1]);
  EXPECT_GT(r_off[0] - r_on[0], r_off[1] - r_on[1]);
  EXPECT_LE(r_off[0] - r_on[0], static_cast<float>(on.vertical) + 1e-6f);  // sin^2 <= 1
}

// Sums per pursuer of (reward with the encirclement term) - (reward without it) over heuristic episodes of
// the 3v1 fan scenario (the reward does not change the flight, so both runs fly the same trajectories).
std::vector<double> EncircleTermSums(const Scenario& sc, EncircleShaping shaping, int episodes, int* decisions_near,
                                     double* max_step_abs) {
  RewardConfig with, without;
  with.encircle_shaping = shaping;
  without.encircle = 0;
  PursuitEnv a(&sc, &with), b(&sc, &without);
  const int n_p = sc.num_pursuers;
  std::vector<double> sums(n_p, 0.0);
  std::vector<float> act(n_p * kActionDim), ra(n_p), rb(n_p);
  *decisions_near = 0;
  *max_step_abs = 0;
  for (int e = 0; e < episodes; ++e) {
    a.Reset(100 + e);
    b.Reset(100 + e);
    while (!a.done()) {
      policy::HeuristicActions(a, act.data());
      a.Step(act.data(), ra.data());
      b.Step(act.data(), rb.data());
      for (int i = 0; i < n_p; ++i) {
        sums[i] += static_cast<double>(ra[i]) - rb[i];
        *max_step_abs = std::max(*max_step_abs, std::abs(static_cast<double>(ra[i]) - rb[i]));
      }
      *decisions_near += a.state().target_dist_m[0] <= with.encircle_range_m;
    }
    EXPECT_TRUE(b.done());
  }
  return sums;
}

TEST_F(RulesTest, PotentialEncirclementTelescopesLevelPaysForLoitering) {
  // Episodes start 2-3 km out (Phi = 0) and end with Phi = 0, so the potential term sums to ~0 however long
  // the pursuers spend around the evader; the level term pays every decision spent there.
  int near_level = 0, near_potential = 0;
  double step_level = 0, step_potential = 0;
  const std::vector<double> level = EncircleTermSums(fan_, EncircleShaping::kLevel, 3, &near_level, &step_level);
  const std::vector<double> potential =
      EncircleTermSums(fan_, EncircleShaping::kPotential, 3, &near_potential, &step_potential);
  EXPECT_GT(step_potential, 1e-3) << "the potential term pays (or charges) changes of the spread";
  EXPECT_EQ(near_level, near_potential);
  ASSERT_GT(near_level, 10) << "the heuristic episodes must reach the encirclement range";
  for (size_t i = 0; i < level.size(); ++i) {
    EXPECT_NEAR(potential[i], 0.0, 1e-3) << "pursuer " << i;
    EXPECT_GT(level[i], 0.5) << "pursuer " << i;
  }
}

// closing: nearest compares the nearest live evader's distance before and after a step, so on 5v2 the step
// that captures the first evader pays back, for the pursuers whose nearest it was, what they earned closing in
// on it (their nearest jumps to the other evader); same_target measures toward the evader that was the nearest
// and pays no closing on its capture. With one evader the two are the same reward bit for bit.
TEST_F(RulesTest, SameTargetClosingTakesNothingBackAtACapture) {
  RewardConfig nearest, same;
  same.closing = ClosingTarget::kSameTarget;
  PursuitEnv a(&five_, &nearest), b(&five_, &same);
  const int n_p = five_.num_pursuers, n_e = five_.num_evaders;
  std::vector<float> act(n_p * kActionDim), ra(n_p), rb(n_p);
  bool first_capture_seen = false;
  for (int e = 0; e < 5 && !first_capture_seen; ++e) {
    a.Reset(300 + e);
    b.Reset(300 + e);
    while (!a.done()) {
      int live_before = 0;
      for (int j = 0; j < n_e; ++j) live_before += a.state().status[n_p + j] == Status::kActive;
      policy::HeuristicActions(a, act.data());
      a.Step(act.data(), ra.data());
      b.Step(act.data(), rb.data());
      int live_after = 0;
      for (int j = 0; j < n_e; ++j) live_after += a.state().status[n_p + j] == Status::kActive;
      if (live_before == n_e && live_after == n_e - 1 && !a.done()) {
        first_capture_seen = true;
        // Someone's nearest was the captured evader and now is the other one, kilometres away: a large negative
        // closing under `nearest`, none under `same_target`.
        double worst_gap = 0;
        for (int i = 0; i < n_p; ++i) {
          EXPECT_GE(rb[i] + 1e-4f, ra[i]) << "pursuer " << i;
          worst_gap = std::max(worst_gap, static_cast<double>(rb[i]) - ra[i]);
        }
        EXPECT_GT(worst_gap, 10.0) << "the take-back of the approach reward at the first capture";
        break;
      }
    }
  }
  ASSERT_TRUE(first_capture_seen) << "heuristic 5v2 episodes must capture one evader before the end";
  // One evader: identical rewards.
  PursuitEnv c(&fan_, &nearest), d(&fan_, &same);
  std::vector<float> act3(fan_.num_pursuers * kActionDim), rc(fan_.num_pursuers), rd(fan_.num_pursuers);
  c.Reset(7);
  d.Reset(7);
  while (!c.done()) {
    policy::HeuristicActions(c, act3.data());
    c.Step(act3.data(), rc.data());
    d.Step(act3.data(), rd.data());
    ASSERT_EQ(rc, rd);
  }
}

}  // namespace
}  // namespace uavpursuit::env
