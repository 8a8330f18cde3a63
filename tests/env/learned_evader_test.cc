// The learned evader (env/learned_evader.h): its features (team-size independent, nearest pursuers first,
// absent and lost pursuers left out), the starting net flees its nearest pursuer, evader files round-trip and
// are verified, scenarios name them, and an evaluation against it does not depend on the thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <vector>
#include <sstream>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/env/learned_evader.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/heuristic.h"
#include "../test_util.h"

namespace uavpursuit::env {
namespace {

std::string Path(const std::string& rel) { return std::string(UAVP_SOURCE_DIR) + "/scenarios/" + rel; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The net CEM starts from: all weights 0 but the speed output's bias.
EvaderNet Fleeing(int hidden = 4) {
  EvaderNet net;
  net.hidden = hidden;
  net.w.assign(EvaderNet::NumWeights(hidden), 0.0);
  net.w.back() = 2.0;
  return net;
}

TEST(LearnedEvaderTest, FeaturesAreTeamSizeIndependentNearestFirst) {
  const Scenario multi = LoadScenario(Path("teams/2to6v1_fan.yaml"));
  const RewardConfig reward;
  PursuitEnv m(&multi, &reward);
  uint64_t seed = 0;
  do m.Reset(++seed);
  while (m.present() != 3);
  const Scenario three = LoadScenario(Path("3v1_fan.yaml"));
  PursuitEnv t(&three, &reward);
  t.Reset(seed);
  double fm[kLearnedEvaderInputs], ft[kLearnedEvaderInputs];
  LearnedEvaderFeatures(multi, m.state(), multi.num_pursuers, fm);
  LearnedEvaderFeatures(three, t.state(), three.num_pursuers, ft);
  for (int i = 0; i < kLearnedEvaderInputs; ++i) {
    EXPECT_EQ(fm[i], ft[i]) << i;
    EXPECT_TRUE(std::isfinite(fm[i]));
  }
  // Blocks in order of distance, each flagged present.
  const double* b = ft + kLearnedEvaderOwn;
  for (int q = 0; q < kLearnedEvaderThreats; ++q) EXPECT_EQ(b[q * kLearnedEvaderThreatBlock + 7], 1.0);
  for (int q = 1; q < kLearnedEvaderThreats; ++q)
    EXPECT_LE(b[(q - 1) * kLearnedEvaderThreatBlock + 3], b[q * kLearnedEvaderThreatBlock + 3]);
  // With two pursuers the third block is empty.
  EnvState st = t.state();
  st.status[0] = Status::kCollided;
  LearnedEvaderFeatures(three, st, three.num_pursuers, ft);
  for (int f = 0; f < kLearnedEvaderThreatBlock; ++f) EXPECT_EQ(b[2 * kLearnedEvaderThreatBlock + f], 0.0);
}

TEST(LearnedEvaderTest, TheStartingNetFleesItsNearestPursuerAtNearlyFullSpeed) {
  Scenario sc = LoadScenario(Path("3v1_fan.yaml"));
  sc.evader_model = EvaderModelKind::kLearned;
  sc.evader_net = std::make_shared<EvaderNet>(Fleeing());
  const RewardConfig reward;
  PursuitEnv env(&sc, &reward);
  env.Reset(3);
  int level = -1;
  const int k = sc.num_pursuers;
  const sim::AutopilotCommand c = LearnedEvader().Command(sc, env.state(), k, &level);
  double d;
  int near = -1;
  double best = 1e300;
  for (int i = 0; i < sc.num_pursuers; ++i) {
    const auto& p = env.state().uav[i];
    const auto& e = env.state().uav[k];
    d = std::hypot(std::hypot(p.x_m - e.x_m, p.y_m - e.y_m), p.z_m - e.z_m);
    if (d < best) best = d, near = i;
  }
  const auto& p = env.state().uav[near];
  const auto& e = env.state().uav[k];
  const double ax = e.x_m - p.x_m, ay = e.y_m - p.y_m, an = std::hypot(ax, ay);
  EXPECT_NEAR(c.dx * ax / an + c.dy * ay / an, 1.0, 1e-9) << "flies straight away, level";
  EXPECT_NEAR(c.dz, 0.0, 1e-12);
  EXPECT_NEAR(c.speed_mps, sc.evader_type.min_speed_mps + 0.5 * (1 + std::tanh(2.0)) *
                                                              (sc.evader_type.max_speed_mps - sc.evader_type.min_speed_mps),
              1e-9);
  EXPECT_GE(level, 0);
}

TEST(LearnedEvaderTest, FilesRoundTripAreVerifiedAndScenariosNameThem) {
  const std::string dir = test::FreshTempDir("learned_evader_files");
  EvaderNet net = Fleeing(5);
  for (size_t i = 0; i < net.w.size(); ++i) net.w[i] += 0.001 * static_cast<double>(i % 7);
  SaveEvaderFile(dir + "/ev.json", net, {"3v1_fan", "intercept", "cmd", "rev"});
  EvaderFileInfo info;
  const EvaderNet back = LoadEvaderFile(dir + "/ev.json", &info);
  EXPECT_EQ(back.hidden, 5);
  EXPECT_EQ(back.w, net.w);
  EXPECT_EQ(info.trained_against, "intercept");
  // A scenario naming it (relative to the scenario's folder) flies it; eval is thread-count independent.
  std::string text = ReadText(Path("3v1_fan.yaml"));
  const size_t at = text.find("evader_policy:\n");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 15, "  model: learned\n  weights: ev.json\n");
  WriteFileAtomic(dir + "/learned.yaml", text);
  const Scenario sc = LoadScenario(dir + "/learned.yaml");
  ASSERT_EQ(sc.evader_model, EvaderModelKind::kLearned);
  ASSERT_NE(sc.evader_net, nullptr);
  EXPECT_EQ(sc.evader_net->w, net.w);
  const RewardConfig reward;
  policy::InterceptPolicy intercept;
  eval::EvalOptions opt;
  opt.episodes = 24;
  opt.seed = 5;
  opt.unit_size = 4;
  opt.threads = 1;
  const eval::EvalSummary a = eval::Evaluate(sc, reward, intercept, opt).summary;
  opt.threads = 2;
  const eval::EvalSummary b = eval::Evaluate(sc, reward, intercept, opt).summary;
  EXPECT_EQ(a.successes, b.successes);
  EXPECT_EQ(a.mean_capture_time_s, b.mean_capture_time_s);
  // ... and differently from the threat table.
  const eval::EvalSummary table = eval::Evaluate(LoadScenario(Path("3v1_fan.yaml")), reward, intercept, opt).summary;
  EXPECT_NE(a.mean_capture_time_s, table.mean_capture_time_s);

  // A changed weight is detected; bad files and scenario keys are one line naming the key.
  std::string j = ReadText(dir + "/ev.json");
  const size_t w = j.find("0.001");
  ASSERT_NE(w, std::string::npos);
  j[w + 4] = '2';
  WriteFileAtomic(dir + "/bad.json", j);
  auto expect_error = [](const std::function<void()>& fn, const std::vector<std::string>& parts) {
    try {
      fn();
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    }
  };
  expect_error([&] { LoadEvaderFile(dir + "/bad.json"); }, {"bad.json", "corrupted"});
  nlohmann::json short_one = {{"format", "uavpursuit-evader-v1"}, {"features", kLearnedEvaderInputs},
                              {"hidden", 5}, {"weights", {1.0, 2.0}}};
  WriteChecksummedJsonFile(dir + "/short.json", short_one);
  expect_error([&] { LoadEvaderFile(dir + "/short.json"); }, {"short.json", "weights", "must hold"});
  short_one["format"] = "other";
  WriteChecksummedJsonFile(dir + "/fmt.json", short_one);
  expect_error([&] { LoadEvaderFile(dir + "/fmt.json"); }, {"fmt.json", "format"});
  std::string no_weights = ReadText(Path("3v1_fan.yaml"));
  no_weights.insert(no_weights.find("evader_policy:\n") + 15, "  model: learned\n");
  expect_error([&] { ParseScenario(no_weights, "nw.yaml"); }, {"nw.yaml", "evader_policy.model", "weights"});
  std::string stray = ReadText(Path("3v1_fan.yaml"));
  stray.insert(stray.find("evader_policy:\n") + 15, "  weights: ev.json\n");
  expect_error([&] { ParseScenario(stray, "st.yaml"); }, {"st.yaml", "evader_policy.weights", "only for model: learned"});
  std::string missing = ReadText(Path("3v1_fan.yaml"));
  missing.insert(missing.find("evader_policy:\n") + 15, "  model: learned\n  weights: " + dir + "/nope.json\n");
  expect_error([&] { ParseScenario(missing, "mi.yaml"); }, {"mi.yaml", "evader_policy.weights", "nope.json"});
}

}  // namespace
}  // namespace uavpursuit::env
