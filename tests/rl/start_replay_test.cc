// Start replay (TrainConfig::start_replay, rl/schedules.h NextStart): the kept failed starts (append, evict the
// oldest, drop on a capture), the draw, VecEnv::SetNextSeed replaying a start bit for bit without moving the
// env's own seed stream, the config keys, and training with it: replays happen, and a resumed run and a run on
// two threads are the uninterrupted one bit for bit (on- and off-policy learners).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/rl/schedules.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

TEST(StartReplayTest, KeepsFailuresDropsCapturesAndEvictsTheOldest) {
  StartReplayConfig c;
  c.prob = 0;  // no replay draws: only the bookkeeping
  c.capacity = 3;
  std::vector<uint64_t> kept;
  EXPECT_FALSE(NextStart(c, 10, /*success=*/true, 1, &kept));
  EXPECT_TRUE(kept.empty());
  NextStart(c, 10, false, 1, &kept);
  NextStart(c, 11, false, 1, &kept);
  NextStart(c, 10, false, 1, &kept);  // already kept: not twice
  EXPECT_EQ(kept, (std::vector<uint64_t>{10, 11}));
  NextStart(c, 12, false, 1, &kept);
  NextStart(c, 13, false, 1, &kept);  // beyond capacity: the oldest (10) goes
  EXPECT_EQ(kept, (std::vector<uint64_t>{11, 12, 13}));
  NextStart(c, 12, true, 1, &kept);  // captured: dropped
  EXPECT_EQ(kept, (std::vector<uint64_t>{11, 13}));
  NextStart(c, 99, true, 1, &kept);  // a capture of a start not kept changes nothing
  EXPECT_EQ(kept, (std::vector<uint64_t>{11, 13}));
}

TEST(StartReplayTest, ReplaysWithItsProbabilityUniformlyOverTheKeptStarts) {
  StartReplayConfig c;
  c.prob = 0.3;
  c.capacity = 100;
  std::vector<uint64_t> kept = {5, 6, 7, 8};
  int replays = 0;
  std::vector<int> each(4, 0);
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    // A capture of a start not kept: `kept` stays as it is.
    const std::optional<uint64_t> s = NextStart(c, 1000, true, DeriveSeed(3, k), &kept);
    if (!s) continue;
    ++replays;
    ASSERT_GE(*s, 5u);
    ASSERT_LE(*s, 8u);
    ++each[*s - 5];
  }
  EXPECT_NEAR(replays / double(n), 0.3, 0.015);
  for (int e : each) EXPECT_NEAR(e / double(replays), 0.25, 0.03);
  // Nothing kept: no replay whatever the draw; the same draw seed gives the same choice.
  std::vector<uint64_t> none;
  c.prob = 0.999;
  EXPECT_FALSE(NextStart(c, 1, true, 7, &none));
  std::vector<uint64_t> a = {1, 2, 3}, b = a;
  EXPECT_EQ(NextStart(c, 50, true, 9, &a), NextStart(c, 50, true, 9, &b));
}

TEST(StartReplayTest, VecEnvSetNextSeedReplaysAStartAndKeepsItsStream) {
  const env::Scenario sc = test::ShippedScenario("5v2");
  const env::RewardConfig reward;
  env::VecEnv venv(&sc, &reward, 2, 17), plain(&sc, &reward, 2, 17);
  const size_t per = static_cast<size_t>(venv.num_pursuers()) * venv.obs_dim();
  auto obs = [per](const env::VecEnv& v, int b) {
    return std::vector<float>(v.obs() + b * per, v.obs() + (b + 1) * per);
  };
  venv.ResetAll();
  plain.ResetAll();
  const uint64_t first = venv.episode_seed(0);
  EXPECT_EQ(first, DeriveSeed(DeriveSeed(17, 0), 0));  // the documented stream
  const std::vector<float> start = obs(venv, 0);
  venv.SetNextSeed(0, first);
  venv.ResetAll();  // env 0 replays its first start, env 1 takes its stream's next one
  plain.ResetAll();
  EXPECT_EQ(obs(venv, 0), start);
  EXPECT_EQ(venv.episode_seed(0), first);
  EXPECT_NE(obs(plain, 0), start);
  EXPECT_EQ(obs(venv, 1), obs(plain, 1));
  // Env 0's own stream did not advance: its next start is the one `plain` had at the second reset.
  const std::vector<float> second = obs(plain, 0);
  venv.ResetAll();
  EXPECT_EQ(obs(venv, 0), second);
  EXPECT_EQ(venv.episode_seed(0), plain.episode_seed(0));
}

TEST(StartReplayTest, ConfigKeysNameFileKeyAndRuleAndAreWrittenOnlyWhenOn) {
  auto message = [](const std::string& yaml) {
    try {
      ParseTrainConfig(yaml, "t.yaml", "mappo_brnn");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("start_replay: {prob: 1}\n").find("t.yaml: start_replay.prob = 1: must be in [0, 1)"),
            std::string::npos);
  EXPECT_NE(message("start_replay: {prob: 0.5, capacity: 0}\n").find("t.yaml: start_replay.capacity = 0"),
            std::string::npos);
  EXPECT_NE(message("start_replay: {prob: 0.5, typo: 1}\n").find("typo"), std::string::npos);
  EXPECT_EQ(message("start_replay: {prob: 0.5, capacity: 64}\n"), "no error");
  EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig("brnn")).find("start_replay"), std::string::npos);
  TrainConfig c = DefaultTrainConfig("brnn");
  c.start_replay = {0.25, 40};
  const TrainConfig back = ParseTrainConfig(TrainConfigToYaml(c), "back", "brnn");
  EXPECT_EQ(back.start_replay.prob, 0.25);
  EXPECT_EQ(back.start_replay.capacity, 40);
  EXPECT_EQ(TrainConfigToYaml(back), TrainConfigToYaml(c));
}

// Every episode ends by truncation (6 s, 24 decisions): every start fails, so replays are frequent.
env::Scenario ShortScenario() {
  env::Scenario sc = test::ShippedScenario("3v1_triangle");
  sc.time_limit_s = 6;
  return sc;
}

TrainConfig Tiny(const std::string& algo) {
  TrainConfig c = DefaultTrainConfig(algo);
  c.net = {16, 8};
  c.num_envs = 3;
  c.checkpoint_every_episodes = 5;
  c.start_replay = {0.5, 4};
  if (IsOnPolicy(algo)) {
    c.ppo.rollout_steps = 8;
    c.ppo.epochs = 2;
    c.ppo.minibatches = 2;
  } else {
    c.replay_capacity = 256;
    c.batch_size = 16;
    c.learning_starts = 32;
  }
  return c;
}

TEST(StartReplayTest, TrainingReplaysAndResumesAndThreadCountReproduceTheRun) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  for (const std::string algo : {"mappo_brnn", "brnn"}) {
    const TrainConfig cfg = Tiny(algo);
    TrainOptions opt;
    opt.episodes = 16;
    opt.seed = 5;
    opt.out_dir = test::FreshTempDir("start_replay_full_" + algo);
    const TrainResult full = Train(sc, cfg, opt);
    ASSERT_EQ(full.episodes_done, 16);
    // About half of the 13+ episodes started after a failure replay one (every start fails here).
    EXPECT_GE(full.start_replays, 3) << algo;
    EXPECT_LE(full.start_replays, 13) << algo;

    TrainOptions part = opt;
    part.out_dir = test::FreshTempDir("start_replay_part_" + algo);
    part.stop_after_episodes = 7;
    Train(sc, cfg, part);
    part.stop_after_episodes = 0;
    part.resume = true;
    const TrainResult second = Train(sc, cfg, part);
    EXPECT_EQ(second.start_replays, full.start_replays) << algo;
    EXPECT_EQ(ReadFile(part.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << algo;
    EXPECT_EQ(ReadFile(part.out_dir + "/policy.pt"), ReadFile(opt.out_dir + "/policy.pt")) << algo;

    TrainOptions two = opt;
    two.out_dir = test::FreshTempDir("start_replay_threads_" + algo);
    two.env_threads = 2;
    const TrainResult t2 = Train(sc, cfg, two);
    EXPECT_EQ(t2.start_replays, full.start_replays) << algo;
    EXPECT_EQ(ReadFile(two.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << algo;

    // Replay off is another run (the replayed starts change the episodes), and writes no start_replay key.
    TrainConfig off = cfg;
    off.start_replay.prob = 0;
    TrainOptions o = opt;
    o.out_dir = test::FreshTempDir("start_replay_off_" + algo);
    const TrainResult r_off = Train(sc, off, o);
    EXPECT_EQ(r_off.start_replays, 0);
    EXPECT_NE(ReadFile(o.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << algo;
    EXPECT_EQ(ReadFile(o.out_dir + "/config.yaml").find("start_replay"), std::string::npos);
    EXPECT_NE(ReadFile(opt.out_dir + "/config.yaml").find("start_replay:\n  prob: 0.5\n  capacity: 4"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace uavpursuit::rl
