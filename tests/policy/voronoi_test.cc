// Cooperative Voronoi pursuit (policy/voronoi.h): the cell geometry, the commanded headings, the handover,
// parameters, determinism and the channel.
#include "uavpursuit/policy/voronoi.h"

#include <gtest/gtest.h>

#include "rule_test_util.h"

#include <cmath>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/policy/pn.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/policy/residual.h"

namespace uavpursuit::policy {
namespace {

using test::kPi;

sim::UavState At(double x, double y, double z, double psi, double v = 100) { return test::UavAt(x, y, z, psi, v); }

double Area(const double (*v)[2], int n) {
  double a = 0;
  for (int k = 0; k < n; ++k) a += v[k][0] * v[(k + 1) % n][1] - v[(k + 1) % n][0] * v[k][1];
  return 0.5 * a;
}

TEST(VoronoiTest, CellOfOnePursuerIsTheHalfSquareOnTheEvadersSide) {
  const double e[2] = {0, 0};
  const double p[1][2] = {{-2000, 0}};
  double v[8][2];
  int label[8];
  const int n = VoronoiCell(e, p, 1, 6000, v, label);
  ASSERT_EQ(n, 4);
  // x >= -1000: area 7000 * 12000, counter-clockwise (positive signed area).
  EXPECT_NEAR(Area(v, n), 7000.0 * 12000.0, 1e-3);
  int bisector = 0;
  for (int k = 0; k < n; ++k) {
    EXPECT_GE(v[k][0], -1000 - 1e-9);
    if (label[k] == 0) {
      ++bisector;
      EXPECT_NEAR(v[k][0], -1000, 1e-9);
      EXPECT_NEAR(v[(k + 1) % n][0], -1000, 1e-9);
    } else {
      EXPECT_EQ(label[k], -1);
    }
  }
  EXPECT_EQ(bisector, 1);
}

TEST(VoronoiTest, CellPointsAreCloserToTheEvaderAndSurroundedCellIsSmall) {
  const double e[2] = {300, -200};
  const double p[4][2] = {{1300, -200}, {300, 800}, {-700, -200}, {300, -1200}};
  double v[8][2];
  int label[8];
  const int n = VoronoiCell(e, p, 4, 6000, v, label);
  ASSERT_EQ(n, 4);
  EXPECT_NEAR(Area(v, n), 1000.0 * 1000.0, 1e-3);  // the 1 km square around the evader
  for (int k = 0; k < n; ++k) {
    EXPECT_GE(label[k], 0);  // no wall edge: the evader is surrounded
    const double de = std::hypot(v[k][0] - e[0], v[k][1] - e[1]);
    for (const auto& q : p) EXPECT_LE(de, std::hypot(v[k][0] - q[0], v[k][1] - q[1]) + 1e-6);
  }
  // A pursuer hidden behind another has no edge.
  const double p2[2][2] = {{-1000, 0}, {-3000, 0}};
  const double e2[2] = {0, 0};
  const int n2 = VoronoiCell(e2, p2, 2, 6000, v, label);
  for (int k = 0; k < n2; ++k) EXPECT_NE(label[k], 1);
}

TEST(VoronoiTest, PursuersAimAtTheirEdgeMidpointsNotAtTheEvader) {
  const env::Scenario sc = test::LoadShipped("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim), b(3 * env::kActionDim);
  env.Reset(5);
  env::EnvState& st = env.mutable_state();
  // Evader at the origin; pursuers 2 km west (heading east), 2 km north-west and 2 km south-west.
  st.uav[0] = At(-2000, 0, 1500, 0.0);
  st.uav[1] = At(-1414, 1414, 1500, 0.0);
  st.uav[2] = At(-1414, -1414, 1500, 0.0);
  st.uav[3] = At(0, 0, 1500, 0.0, 60.0);
  VoronoiActions(env, VoronoiParams{}, a.data());
  // The western pursuer's edge is the vertical bisector segment x = -1000 between its neighbours'
  // bisectors: symmetric about y = 0, so it flies straight ahead (no heading offset).
  EXPECT_NEAR(a[0], 0.0f, 1e-6);
  // The flanking pursuers aim at their edges' midpoints, which lie beyond the evader's flank: the northern
  // one turns right less than pure pursuit would (pure pursuit: -45 deg), mirrored for the southern.
  HeuristicActions(env, b.data());
  EXPECT_NEAR(a[3], -a[6], 1e-5);
  EXPECT_GT(a[3], b[3] + 0.05f);  // less of a right turn than straight at the evader
  EXPECT_LT(a[6], b[6] - 0.05f);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a[3 * i + 2], 1.0f);  // maximum speed
  // Deterministic and in bounds.
  VoronoiActions(env, VoronoiParams{}, b.data());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k], b[k]);
    EXPECT_GE(a[k], -1.0f);
    EXPECT_LE(a[k], 1.0f);
  }
  // Within the handover distance a pursuer flies the endgame: PN by default, intercept on request; the
  // others keep their edges.
  st.uav[0] = At(-600, 0, 1500, 0.1);
  st.uav[3].psi_rad = 1.0;  // evader crossing: PN and the lead point differ from pure pursuit
  VoronoiActions(env, VoronoiParams{}, a.data());
  PnActions(env, 3.0, PnVariant::kPure, b.data());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-6) << k;
  VoronoiParams ip;
  ip.endgame_pn = false;
  VoronoiActions(env, ip, a.data());
  InterceptActions(env, b.data());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-6) << k;
  EXPECT_GT(std::fabs(a[3] - b[3]), 0.05f);  // the flanking pursuer is not on the intercept rule
}

TEST(VoronoiTest, ClimbsOrDivesToTheEvadersAltitude) {
  const env::Scenario sc = test::LoadShipped("3v1_fan");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(3 * env::kActionDim);
  env.Reset(5);
  env::EnvState& st = env.mutable_state();
  st.uav[0] = At(-2000, 0, 1000, 0.0);  // 500 m below
  st.uav[1] = At(-1414, 1414, 2000, 0.0);  // 500 m above
  st.uav[2] = At(-1414, -1414, 1500, 0.0);
  st.uav[3] = At(0, 0, 1500, 0.0, 60.0);
  VoronoiActions(env, VoronoiParams{}, a.data());
  EXPECT_GT(a[1], 0.1f);
  EXPECT_LT(a[4], -0.1f);
  EXPECT_NEAR(a[7], 0.0f, 1e-6);
}

TEST(VoronoiTest, PursuersSplitAcrossEvadersAndPlanPerEvader) {
  // 5 pursuers, 2 evaders: at most ceil(5 / 2) = 3 per evader, nearest first. Pursuers in a line west of
  // evader A at (-1000, 0): the three nearest A (indices 4, 3, 2) take A; 0 and 1 take B at (3000, 2000),
  // and plan against B alone: their actions equal the plan of an env where A is already captured and 2-4
  // are out of the game (they then also go to B, as the only live evader).
  const env::Scenario sc = test::LoadShipped("5v2");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  std::vector<float> a(5 * env::kActionDim), b(5 * env::kActionDim);
  env.Reset(3);
  env::EnvState& st = env.mutable_state();
  for (int i = 0; i < 5; ++i) st.uav[i] = At(-3000 + 200 * i, 0, 1500, 0.0);
  st.uav[5] = At(-1000, 0, 1500, 0.0, 60);
  st.uav[6] = At(3000, 2000, 1500, 0.0, 60);
  VoronoiActions(env, VoronoiParams{}, a.data());
  env::PursuitEnv only_b = env;
  env::EnvState& sb = only_b.mutable_state();
  sb.status[5] = env::Status::kCaptured;
  for (int i = 2; i < 5; ++i) sb.status[i] = env::Status::kCollided;
  VoronoiActions(only_b, VoronoiParams{}, b.data());
  for (int k = 0; k < 2 * env::kActionDim; ++k) EXPECT_EQ(a[k], b[k]) << k;
  // Pursuer 0 is hidden behind pursuer 1 (no edge of B's cell): it turns left toward B's intercept point.
  // Pursuer 4, ahead on A, has the whole bisector x = -1600 as its edge: midpoint straight ahead.
  EXPECT_GT(a[0], 0.05f);
  EXPECT_NEAR(a[12], 0.0f, 1e-6);
}

TEST(VoronoiTest, AGuideBiasesTheAssignmentAndAZeroGuideIsThePlainRule) {
  // The setting of PursuersSplitAcrossEvadersAndPlanPerEvader: 2, 3 and 4 take A, 0 and 1 take B.
  const env::Scenario sc = test::LoadShipped("5v2");
  const env::RewardConfig reward;
  env::PursuitEnv env(&sc, &reward);
  env.Reset(3);
  env::EnvState& st = env.mutable_state();
  for (int i = 0; i < 5; ++i) st.uav[i] = At(-3000 + 200 * i, 0, 1500, 0.0);
  st.uav[5] = At(-1000, 0, 1500, 0.0, 60);
  st.uav[6] = At(3000, 2000, 1500, 0.0, 60);
  int who[5], target[5], assigned[5], count[2];
  double r[5][3], dist[5];
  std::vector<float> scratch(5 * env::kActionDim);
  const int m = LinesOfSight(env, scratch.data(), who, target, r);
  ASSERT_EQ(m, 5);
  AssignNearestBalanced(env, m, who, assigned, dist, count);
  EXPECT_EQ(std::vector<int>(assigned, assigned + 5), (std::vector<int>{1, 1, 0, 0, 0}));
  // A bias of 5 km toward B for pursuer 4 (5.6 km from B, 1.2 km from A): it takes B, and 1 moves to A.
  double bias[5 * 2] = {};
  bias[4 * 2 + 1] = 5000;
  AssignNearestBalanced(env, m, who, assigned, dist, count, bias);
  EXPECT_EQ(std::vector<int>(assigned, assigned + 5), (std::vector<int>{1, 0, 0, 0, 1}));
  EXPECT_NEAR(dist[4], std::hypot(5200.0, 2000.0), 1e-6) << "dist stays the distance, not the biased key";

  // Through the residual: a zero guide flies voronoi bit for bit (5v2 here, the hard 8v3 below, whose three
  // evaders make every component count), and a guide that moves pursuers to other evaders changes actions.
  const std::unique_ptr<PursuerPolicy> plain = MakePolicy("voronoi", sc);
  const ResidualRule guided("voronoi:guide=assign", 1.0, sc, "residual_on");
  std::vector<float> want(5 * env::kActionDim), zero(5 * env::kActionDim, 0.0f);
  const env::PursuitEnv* ptr = &env;
  plain->Act(&ptr, 1, nullptr, want.data());
  guided.Apply(env, zero.data());
  EXPECT_EQ(zero, want);
  const env::Scenario hard = test::LoadShipped("hard/8v3");
  env::PursuitEnv e8(&hard, &reward);
  e8.Reset(7);
  const std::unique_ptr<PursuerPolicy> plain8 = MakePolicy("voronoi:wall_inset_m=500", hard);
  const ResidualRule guided8("voronoi:wall_inset_m=500,guide=assign", 0.5, hard, "residual_on");
  std::vector<float> a(8 * env::kActionDim), rewards(8);
  for (int k = 0; k < 40 && !e8.done(); ++k) {
    std::vector<float> g(8 * env::kActionDim, 0.0f);
    const env::PursuitEnv* p8 = &e8;
    plain8->Act(&p8, 1, nullptr, a.data());
    guided8.Apply(e8, g.data());
    ASSERT_EQ(g, a) << "decision " << k;
    e8.Step(a.data(), rewards.data());
  }
  std::vector<float> third(8 * env::kActionDim, 0.0f);
  for (int i = 0; i < 8; ++i) third[i * env::kActionDim + 2] = 1.0f;  // everyone to its third-nearest evader
  const env::PursuitEnv* p8 = &e8;
  plain8->Act(&p8, 1, nullptr, a.data());
  guided8.Apply(e8, third.data());
  EXPECT_NE(third, a);
  // A rule without a guide refuses nothing and adds: guide=assign is voronoi's alone.
  EXPECT_THROW(MakePolicy("encircle:guide=assign", sc), InputError);
}

TEST(VoronoiTest, ThroughAChannelEachPlansOnWhatItHeard) {
  // A lossless channel gives the team plan; with every message lost a pursuer knows only itself, so its
  // action is the plan of an env where its teammates are out of the game (and differs from the team plan).
  const env::Scenario perfect = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/hard/5v2.yaml");
  env::Scenario lossless = perfect, silent = perfect;
  lossless.comms = env::ParseCommsOverride("loss: 0", {}, "t");
  silent.comms = env::ParseCommsOverride("loss: 1", {}, "t");
  const env::RewardConfig reward;
  env::PursuitEnv a(&perfect, &reward), b(&lossless, &reward), c(&silent, &reward);
  const int N = perfect.num_pursuers;
  std::vector<float> pa(N * env::kActionDim), pb(pa.size()), pc(pa.size()), alone(pa.size()), r(N);
  int steps = 0, differ = 0;
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    a.Reset(seed), b.Reset(seed), c.Reset(seed);
    for (int d = 0; d < 80 && !a.done() && !c.done(); ++d, ++steps) {
      bool all_alive = true;
      for (int i = 0; i < N; ++i) all_alive &= a.state().status[i] == env::Status::kActive;
      if (!all_alive) break;
      VoronoiActions(a, {}, pa.data());
      VoronoiActions(b, {}, pb.data());
      VoronoiActions(c, {}, pc.data());
      ASSERT_EQ(pa, pb) << "decision " << d;
      for (int i = 0; i < N; ++i) {
        env::PursuitEnv solo(&perfect, &reward);
        solo.mutable_state() = c.state();
        for (int k = 0; k < N; ++k)
          if (k != i) solo.mutable_state().status[k] = env::Status::kCollided;
        VoronoiActions(solo, {}, alone.data());
        for (int k = 0; k < env::kActionDim; ++k)
          ASSERT_EQ(pc[i * env::kActionDim + k], alone[i * env::kActionDim + k]) << d << " " << i << " " << k;
      }
      env::PursuitEnv c_as_perfect(&perfect, &reward);
      c_as_perfect.mutable_state() = c.state();
      VoronoiActions(c_as_perfect, {}, pb.data());
      differ += pb != pc;
      a.Step(pa.data(), r.data());
      b.Step(pa.data(), r.data());
      c.Step(pc.data(), r.data());
    }
  }
  EXPECT_GT(steps, 100);
  EXPECT_GT(differ, steps / 2);  // the teammates shape the cell: without them the plan changes
}

TEST(VoronoiTest, ClosedLoopCooperationBeatsProportionalNavigationOnAHardScenario) {
  // Against an evader as fast as the pursuers (scenarios/hard/5v2.yaml) the cell-shrinking team captures far
  // more often than PN (1000 episodes: 94.7 % vs 27.2 %, docs/design.md "Hard scenarios"); 64 episodes here.
  const env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/hard/5v2.yaml");
  eval::EvalOptions o;
  o.episodes = 64;
  o.seed = 777;
  o.threads = 1;
  const auto v = eval::Evaluate(sc, {}, *MakePolicy("voronoi", sc), o).summary;
  const auto pn = eval::Evaluate(sc, {}, *MakePolicy("pn", sc), o).summary;
  EXPECT_GT(v.success_rate, 0.75);
  EXPECT_LT(pn.success_rate, 0.5);
  // Deterministic whatever the thread count.
  o.threads = 2;
  const auto v2 = eval::Evaluate(sc, {}, *MakePolicy("voronoi", sc), o).summary;
  EXPECT_EQ(v.successes, v2.successes);
  EXPECT_EQ(v.mean_capture_time_s, v2.mean_capture_time_s);
}

TEST(VoronoiTest, RegistryParametersAreCheckedAndUnknownKeysRefused) {
  const env::Scenario sc = test::LoadShipped("3v1_fan");
  auto p = MakePolicy("voronoi:handover_m=500,lead_s=2,wall_inset_m=400", sc);
  auto* v = dynamic_cast<VoronoiPolicy*>(p.get());
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->params().handover_m, 500);
  EXPECT_EQ(v->params().lead_s, 2);
  EXPECT_EQ(v->params().wall_inset_m, 400);
  EXPECT_EQ(dynamic_cast<VoronoiPolicy*>(MakePolicy("voronoi", sc).get())->params().handover_m,
            VoronoiParams{}.handover_m);
  EXPECT_THROW(MakePolicy("voronoi:handover_m=-1", sc), InputError);
  EXPECT_THROW(MakePolicy("voronoi:lead_s=x", sc), InputError);
  EXPECT_THROW(MakePolicy("voronoi:wall_inset_m=7000", sc), InputError);  // beyond the arena's half width
  EXPECT_THROW(MakePolicy("voronoi:endgame=ram", sc), InputError);
  EXPECT_THROW(MakePolicy("voronoi:nav_constant=0", sc), InputError);
  EXPECT_FALSE(dynamic_cast<VoronoiPolicy*>(MakePolicy("voronoi:endgame=intercept", sc).get())->params().endgame_pn);
  try {
    MakePolicy("voronoi:radius=3", sc);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown parameter radius"), std::string::npos) << e.what();
  }
  const MethodInfo* info = MethodRegistry::Global().Find("voronoi");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, MethodKind::kRule);
  EXPECT_TRUE(info->team_size_independent);
}

}  // namespace
}  // namespace uavpursuit::policy
