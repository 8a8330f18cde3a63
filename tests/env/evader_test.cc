// Threat-aware evader (Table 1 in scenarios/3v1_fan.yaml): level selection by distance to the nearest live
// pursuer, and each level's heading rule, vertical rule, speed and overload cap, plus the arena guard.
#include "uavpursuit/env/evader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/policy/heuristic.h"

namespace uavpursuit::env {
namespace {

using policy::HeuristicActions;

constexpr double kPi = 3.14159265358979323846;
constexpr int kE = 3;  // index of the evader in 3v1

sim::UavState At(double x, double y, double z, double psi, double v) {
  sim::UavState s;
  s.x_m = x;
  s.y_m = y;
  s.z_m = z;
  s.psi_rad = psi;
  s.v_mps = v;
  return s;
}

class EvaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sc_ = LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
    env_ = std::make_unique<PursuitEnv>(&sc_, &reward_);
  }

  // Evader at `evader`; pursuer 0 at `nearest`; pursuers 1 and 2 parked 9 km away (never the nearest).
  void Place(const sim::UavState& evader, const sim::UavState& nearest) {
    env_->Reset(1);
    EnvState& st = env_->mutable_state();
    st.uav[kE] = evader;
    st.uav[0] = nearest;
    st.uav[1] = At(evader.x_m - 9000, evader.y_m + 9000, 1500, 0.0, 35);
    st.uav[2] = At(evader.x_m - 9000, evader.y_m - 9000, 1500, 0.0, 35);
    for (int i = 0; i < 3; ++i) env_->NearestEvader(i, &st.target_dist_m[i]);
  }

  // Runs `decisions` decisions (pursuers straight and level at minimum speed unless `chase`), checking after
  // each that the evader's overload stays under its level's cap. Calls `after(decision)` after each step.
  void Run(int decisions, bool chase = false, const std::function<void(int)>& after = nullptr) {
    std::vector<float> a(3 * kActionDim), r(3);
    for (int d = 0; d < decisions; ++d) {
      ASSERT_FALSE(env_->done()) << "decision " << d;
      if (chase) {
        HeuristicActions(*env_, a.data());
      } else {
        for (int i = 0; i < 3; ++i) {
          a[i * 3 + 0] = 0;
          a[i * 3 + 1] = 0;
          a[i * 3 + 2] = -1;
        }
      }
      env_->Step(a.data(), r.data());
      const EnvState& st = env_->state();
      const int l = st.level[kE];
      ASSERT_GE(l, 0);
      ASSERT_LE(st.control[kE].nz, sc_.threat_levels[l].max_nz + 1e-12) << "decision " << d << " level " << l;
      if (after) after(d);
    }
  }

  const sim::UavState& Evader() const { return env_->state().uav[kE]; }
  int Level() const { return env_->state().level[kE]; }

  Scenario sc_;
  RewardConfig reward_;
  std::unique_ptr<PursuitEnv> env_;
};

TEST_F(EvaderTest, ThreatLevelIndexByDistance) {
  ASSERT_EQ(sc_.threat_levels.size(), 4u);
  EXPECT_EQ(ThreatLevelIndex(sc_, 0.0), 0);
  EXPECT_EQ(ThreatLevelIndex(sc_, 249.9), 0);
  EXPECT_EQ(ThreatLevelIndex(sc_, 250.0), 1);  // d < below_m: the boundary belongs to the next level
  EXPECT_EQ(ThreatLevelIndex(sc_, 999.0), 1);
  EXPECT_EQ(ThreatLevelIndex(sc_, 1000.0), 2);
  EXPECT_EQ(ThreatLevelIndex(sc_, 2999.0), 2);
  EXPECT_EQ(ThreatLevelIndex(sc_, 3000.0), 3);
  EXPECT_EQ(ThreatLevelIndex(sc_, 1e300), 3);
}

TEST_F(EvaderTest, EnvReportsTheLevelOfTheNearestPursuer) {
  const double inside[] = {150, 600, 1500, 3000};
  for (int l = 0; l < 4; ++l) {
    Place(At(0, 0, 1500, 0.0, 50), At(-inside[l], 0, 1500, 0.0, 35));
    EXPECT_EQ(ThreatLevelIndex(sc_, inside[l]), l);
    Run(1);
    EXPECT_EQ(Level(), l) << sc_.threat_levels[l].name;
  }
  // Removed pursuers do not count: with the close one crashed, the level is set by the 9 km ones.
  Place(At(0, 0, 1500, 0.0, 50), At(-150, 0, 1500, 0.0, 35));
  env_->mutable_state().status[0] = Status::kCrashed;
  Run(1);
  EXPECT_EQ(Level(), 3);
}

TEST_F(EvaderTest, KeepHoldsHeading) {
  ASSERT_EQ(sc_.threat_levels[3].heading, HeadingRule::kKeep);
  Place(At(0, 0, 1500, 0.7, 50), At(-3000, 0, 1500, 0.0, 35));
  Run(12, false, [&](int) { ASSERT_EQ(Level(), 3); });
  EXPECT_NEAR(Evader().psi_rad, 0.7, 1e-9);
  EXPECT_NEAR(Evader().gamma_rad, 0.0, 1e-9);  // vertical: level
  EXPECT_NEAR(Evader().z_m, 1500, 1e-6);
}

TEST_F(EvaderTest, FleeTurnsVelocityAwayFromPursuer) {
  for (int l : {1, 2}) {
    ASSERT_EQ(sc_.threat_levels[l].heading, HeadingRule::kFlee);
    const double d = l == 1 ? 600 : 1500;
    // Pursuer to the right (south) of an evader flying east: "away" is north (+y).
    Place(At(0, 0, 1500, 0.0, 50), At(0, -d, 1500, 0.0, 35));
    double prev_dot = 0;
    int increases = 0;
    Run(12, false, [&](int) {
      ASSERT_EQ(Level(), l);
      const sim::UavState& e = Evader();
      const sim::UavState& p = env_->state().uav[0];
      const double ax = e.x_m - p.x_m, ay = e.y_m - p.y_m, an = std::hypot(ax, ay);
      const double dot = (std::cos(e.psi_rad) * ax + std::sin(e.psi_rad) * ay) / an;
      increases += dot > prev_dot;
      prev_dot = dot;
    });
    EXPECT_GE(increases, 10) << sc_.threat_levels[l].name;
    EXPECT_GT(prev_dot, 0.5) << sc_.threat_levels[l].name;
    EXPECT_GT(Evader().psi_rad, 0.5) << "turned left, toward north";
  }
}

TEST_F(EvaderTest, BreakTurnsPerpendicularToLineOfSight) {
  ASSERT_EQ(sc_.threat_levels[0].heading, HeadingRule::kBreak);
  ASSERT_DOUBLE_EQ(sc_.threat_levels[0].break_offset_deg, 90);
  for (double side : {+1.0, -1.0}) {
    // Pursuer 150 m behind and slightly to one side: the evader breaks toward the other side's perpendicular
    // only if that is the smaller turn; either way |cos(velocity, LOS)| must fall from ~1 toward 0.
    Place(At(0, 0, 1500, 0.0, 50), At(-150, side * 10, 1500, 0.0, 35));
    auto los_cos = [&] {
      const sim::UavState& e = Evader();
      const sim::UavState& p = env_->state().uav[0];
      const double lx = e.x_m - p.x_m, ly = e.y_m - p.y_m, ln = std::hypot(lx, ly);
      return std::fabs(std::cos(e.psi_rad) * lx + std::sin(e.psi_rad) * ly) / ln;
    };
    const double c0 = los_cos();
    EXPECT_GT(c0, 0.99);
    Run(6, false, [&](int) { ASSERT_EQ(Level(), 0); });
    EXPECT_LT(los_cos(), c0 - 0.3) << "side " << side;
    EXPECT_GT(std::fabs(Evader().psi_rad), 0.4);
  }
}

TEST_F(EvaderTest, AwayDivesWhenPursuerAboveClimbsWhenBelow) {
  for (int l : {0, 1}) {
    ASSERT_EQ(sc_.threat_levels[l].vertical, VerticalRule::kAway);
    const double d = l == 0 ? 150 : 600;
    const double gamma_cmd = sc_.threat_levels[l].gamma_deg * kPi / 180;
    for (double dz : {+100.0, -100.0}) {
      Place(At(0, 0, 1500, 0.0, 50), At(-d, 0, 1500 + dz, 0.0, 35));
      Run(4, false, [&](int) { ASSERT_EQ(Level(), l); });
      if (dz > 0) {
        EXPECT_LT(Evader().gamma_rad, -0.3 * gamma_cmd) << sc_.threat_levels[l].name << " pursuer above";
        EXPECT_LT(Evader().z_m, 1500);
      } else {
        EXPECT_GT(Evader().gamma_rad, 0.3 * gamma_cmd) << sc_.threat_levels[l].name << " pursuer below";
        EXPECT_GT(Evader().z_m, 1500);
      }
      EXPECT_LE(std::fabs(Evader().gamma_rad), gamma_cmd + 1e-3);
    }
  }
}

TEST_F(EvaderTest, CommandedSpeedApproached) {
  // Low: 45 m/s, from 50. Pursuer far behind, straight.
  Place(At(0, 0, 1500, 0.0, 50), At(-4000, 0, 1500, 0.0, 35));
  Run(40, false, [&](int) { ASSERT_EQ(Level(), 3); });
  EXPECT_NEAR(Evader().v_mps, sc_.threat_levels[3].speed_mps, 0.5);
  // Medium: 55 m/s, from 50, with a pursuer chasing from 1900 m (closing, so the level holds).
  Place(At(0, 0, 1500, 0.0, 50), At(-1900, 0, 1500, 0.0, 60));
  Run(40, true, [&](int) { ASSERT_EQ(Level(), 2); });
  EXPECT_NEAR(Evader().v_mps, sc_.threat_levels[2].speed_mps, 0.5);
}

TEST_F(EvaderTest, WallGuardTurnsEvaderBackInside) {
  const double A = sc_.arena_half_width_m;
  Place(At(A - 500, 0, 1500, 0.0, 50), At(A - 5000, 0, 1500, kPi, 35));
  double max_x = 0;
  bool turned_back = false;
  Run(120, false, [&](int) {
    ASSERT_EQ(Level(), 3);
    max_x = std::max(max_x, Evader().x_m);
    turned_back |= std::cos(Evader().psi_rad) < -0.5;
  });
  EXPECT_TRUE(turned_back);
  EXPECT_LT(max_x, A) << "evader left the arena";
  EXPECT_LT(Evader().x_m, A - 500);
  // Without the wall the same 'keep' level flies straight on (the turn came from the guard).
  Place(At(0, 0, 1500, 0.0, 50), At(-4500, 0, 1500, kPi, 35));
  Run(8);
  EXPECT_NEAR(Evader().psi_rad, 0.0, 1e-9);
}

TEST_F(EvaderTest, FloorAndCeilingGuardsPullBackInside) {
  Place(At(0, 0, sc_.altitude_floor_m + 200, 0.0, 50), At(-4000, 0, 1500, 0.0, 35));
  Run(8);
  EXPECT_GT(Evader().gamma_rad, 0.1);
  Place(At(0, 0, sc_.arena_ceiling_m - 200, 0.0, 50), At(-4000, 0, 1500, 0.0, 35));
  Run(8);
  EXPECT_LT(Evader().gamma_rad, -0.1);
}

// A scripted model: level flight due north at 40 m/s, no threat levels.
class NorthEvader final : public EvaderModel {
 public:
  sim::AutopilotCommand Command(const Scenario&, const EnvState&, int, int* level) const override {
    *level = -1;
    sim::AutopilotCommand c;
    c.dx = 0;
    c.dy = 1;
    c.dz = 0;
    c.speed_mps = 40;
    c.max_nz = 3;
    return c;
  }
};

TEST_F(EvaderTest, PluggedInModelFliesTheEvaders) {
  const NorthEvader north;
  PursuitEnv plugged(&sc_, &reward_, &north);
  PursuitEnv threat_aware(&sc_, &reward_, &DefaultEvaderModel());
  EXPECT_EQ(&env_->evader_model(), &DefaultEvaderModel()) << "nullptr selects the threat table";
  env_->Reset(7);
  plugged.Reset(7);
  threat_aware.Reset(7);
  std::vector<float> a(3 * kActionDim), r(3);
  for (int d = 0; d < 40 && !env_->done() && !plugged.done(); ++d) {
    HeuristicActions(*env_, a.data());
    env_->Step(a.data(), r.data());
    threat_aware.Step(a.data(), r.data());
    HeuristicActions(plugged, a.data());
    plugged.Step(a.data(), r.data());
    ASSERT_EQ(plugged.state().level[kE], -1);
    ASSERT_EQ(std::memcmp(&env_->state().uav[kE], &threat_aware.state().uav[kE], sizeof(sim::UavState)), 0);
  }
  EXPECT_NEAR(plugged.state().uav[kE].psi_rad, kPi / 2, 0.05);
  EXPECT_NEAR(plugged.state().uav[kE].v_mps, 40, 1.0);
}

}  // namespace
}  // namespace uavpursuit::env

namespace uavpursuit::env {
namespace {

// The gap-seeking evader (evader_policy.model: gap_seeking): heads where no pursuer can reach it soonest.
class GapSeekingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sc_ = LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
    sc_.evader_model = EvaderModelKind::kGapSeeking;
    env_ = std::make_unique<PursuitEnv>(&sc_, &reward_);
    env_->Reset(1);
  }
  // Horizontal heading (rad) the evader asks for with pursuers at `p` (3 states) and the evader at `e`.
  double Heading(const sim::UavState& e, const sim::UavState* p) {
    EnvState& st = env_->mutable_state();
    st.uav[3] = e;
    for (int i = 0; i < 3; ++i) st.uav[i] = p[i];
    int level;
    const sim::AutopilotCommand c = env_->evader_model().Command(sc_, st, 3, &level);
    EXPECT_EQ(sc_.threat_levels[level].heading, HeadingRule::kFlee);
    return std::atan2(c.dy, c.dx);
  }
  static sim::UavState S(double x, double y) {
    sim::UavState s;
    s.x_m = x, s.y_m = y, s.z_m = 1500, s.psi_rad = 0, s.v_mps = 60;
    return s;
  }
  Scenario sc_;
  RewardConfig reward_;
  std::unique_ptr<PursuitEnv> env_;
};

TEST_F(GapSeekingTest, ScenarioSelectsTheModel) {
  EXPECT_EQ(&env_->evader_model(), &ScenarioEvaderModel(sc_));
  EXPECT_NE(&env_->evader_model(), &DefaultEvaderModel());
}

TEST_F(GapSeekingTest, OneThreatBehindMeansStraightAway) {
  const sim::UavState p[3] = {S(-800, 0), S(-9000, 9000), S(-9000, -9000)};  // only pursuer 0 within 4 km
  EXPECT_NEAR(Heading(S(0, 0), p), 0.0, 0.1);
}

TEST_F(GapSeekingTest, FliesBetweenTwoThreatsAheadNotAwayFromTheNearest) {
  // Pursuers ahead-left (nearest) and ahead-right and one far behind: fleeing the nearest alone would turn
  // toward the right-hand one; the gap lies behind.
  const sim::UavState p[3] = {S(900, 700), S(1200, -900), S(-3500, 0)};
  const double h = Heading(S(0, 0), p);
  EXPECT_GT(std::fabs(h), 2.0) << h;  // roughly back toward -x, between the two threats' reach
  // The threat table would flee straight away from the nearest (pursuer 0): bearing of (-900, -700).
  int level;
  const sim::AutopilotCommand c = EvaderCommand(sc_, env_->state(), 3, &level);
  EXPECT_GT(std::fabs(std::atan2(c.dy, c.dx) - h), 0.2);
}

TEST_F(GapSeekingTest, DoesNotRunIntoTheWall) {
  // Pursuer west of an evader near the east wall: straight away is into the wall; it turns along it.
  const double A = sc_.arena_half_width_m;
  const sim::UavState p[3] = {S(A - 1600, 0), S(-9000, 9000), S(-9000, -9000)};
  const double h = Heading(S(A - 900, 0), p);
  EXPECT_GT(std::fabs(h), 0.6) << h;
}

TEST(GapSeekingScenarioTest, ModelKeyIsValidated) {
  std::ifstream in(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "evader_policy:\n";
  const size_t at = text.find(key) + key.size();
  std::string good = text, bad = text;
  good.insert(at, "  model: gap_seeking\n");
  bad.insert(at, "  model: clever\n");
  EXPECT_EQ(ParseScenario(good, "g.yaml").evader_model, EvaderModelKind::kGapSeeking);
  EXPECT_EQ(ParseScenario(text, "t.yaml").evader_model, EvaderModelKind::kThreatTable);
  try {
    ParseScenario(bad, "b.yaml");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("b.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("evader_policy.model"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace uavpursuit::env
