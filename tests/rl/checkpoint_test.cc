// The checkpoint module and the learners' state in it: a round trip restores the loop state, the envs and the
// learner (networks, replay contents and Rngs), the file keeps the version-1 keys, and a checkpoint of
// another run is refused.
#include "uavpursuit/rl/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {
namespace {

struct Fixture {
  env::Scenario sc = env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_triangle.yaml");
  TrainConfig cfg;
  int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  Fixture() {
    cfg = DefaultTrainConfig("brnn");
    cfg.net = {16, 8};
    cfg.replay_capacity = 64;
    cfg.batch_size = 16;
    cfg.num_envs = 2;
  }
  CheckpointMeta Meta() const {
    return {cfg.algo, sc.name, sc.num_pursuers, sc.num_evaders, D, 7, TrainConfigToYaml(cfg)};
  }
  std::unique_ptr<Learner> NewLearner(uint64_t init_seed) const {
    Rng init(init_seed);
    return MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {11, 12});
  }
};

// Steps `venv` a few times with actions of `learner` (exploring), handing it the transitions.
void Play(Learner& learner, env::VecEnv& venv, int steps, const TrainClock& clock) {
  const int B = venv.num_envs(), N = venv.num_pursuers(), D = venv.obs_dim();
  std::vector<float> obs(static_cast<size_t>(B) * N * D), rew(static_cast<size_t>(B) * N), term(B, 0.0f);
  for (int s = 0; s < steps; ++s) {
    std::copy(venv.obs(), venv.obs() + obs.size(), obs.begin());
    const ActOutput a = learner.Act(torch::from_blob(obs.data(), {B, N, D}, torch::kFloat32), clock, true);
    venv.Step(a.actions.data_ptr<float>());
    for (size_t k = 0; k < rew.size(); ++k) rew[k] = static_cast<float>(venv.rewards()[k]);
    learner.Observe({B, obs.data(), a.actions.data_ptr<float>(), rew.data(), venv.obs(), term.data(),
                     venv.truncated(), &a});
    venv.ResetDone();
  }
}

TEST(CheckpointTest, RoundTripRestoresLoopEnvsAndLearner) {
  Fixture f;
  const std::string path = (std::filesystem::temp_directory_path() / "uavp_ckpt_test.pt").string();
  env::VecEnv venv(&f.sc, &f.cfg.reward, f.cfg.num_envs, 5);
  venv.ResetAll();
  auto learner = f.NewLearner(1);
  TrainClock clock;
  clock.noise = 0.3;
  Play(*learner, venv, 5, clock);
  LoopState st;
  st.episodes_done = 3;
  st.env_steps = 5;
  st.updates = {4, 2};
  st.metrics = {{1, -2.5, false, 0, 24, 0}, {2, 7.125, true, 3.25, 13, 1}, {3, 1, false, 0, 24, 0}};
  st.validation_rows = {"2,1,8,3.250,1"};
  st.best_episode = 2;
  st.best_successes = 1;
  st.best_capture_s = 3.25;
  st.start_replay = {9, 3};
  st.start_replays = 5;
  SaveCheckpoint(path, f.Meta(), 12.5, *learner, venv, st, true);

  // The version-1 keys are all there (older binaries and tools read them).
  torch::serialize::InputArchive a;
  a.load_from(path);
  for (const char* key : {"meta", "learner", "replay", "rng_replay", "rng_noise", "env_states", "episode_counters",
                          "vec_obs", "counters", "metrics", "validation", "validation_best"}) {
    c10::IValue v;
    EXPECT_TRUE(a.try_read(key, v)) << key;
  }

  // Another learner (other initial weights) and fresh envs take the saved state.
  auto other = f.NewLearner(2);
  const LoadedCheckpoint c = LoadCheckpoint(path, f.Meta(), true, *other);
  EXPECT_EQ(c.wall_s_total, 12.5);
  EXPECT_EQ(c.state.episodes_done, 3);
  EXPECT_EQ(c.state.env_steps, 5);
  EXPECT_EQ(c.state.updates.critic, 4);
  EXPECT_EQ(c.state.updates.actor, 2);
  EXPECT_EQ(report::FormatTrainingLog(c.state.metrics), report::FormatTrainingLog(st.metrics));
  EXPECT_EQ(c.state.validation_rows, st.validation_rows);
  EXPECT_EQ(c.state.best_episode, 2);
  EXPECT_EQ(c.state.best_capture_s, 3.25);
  EXPECT_EQ(c.state.start_replay, (std::vector<uint64_t>{9, 3}));
  EXPECT_EQ(c.state.start_replays, 5);
  env::VecEnv venv2(&f.sc, &f.cfg.reward, f.cfg.num_envs, 99);
  venv2.ResetAll();
  RestoreEnvs(c.envs, venv2, path);
  EXPECT_EQ(venv2.episode_counters(), venv.episode_counters());
  for (int b = 0; b < f.cfg.num_envs; ++b) EXPECT_EQ(venv2.episode_seed(b), venv.episode_seed(b));

  // From here both continue identically: the same explored actions, replay minibatches and env steps.
  auto* off_a = dynamic_cast<OffPolicyLearner*>(learner.get());
  auto* off_b = dynamic_cast<OffPolicyLearner*>(other.get());
  ASSERT_TRUE(off_a && off_b);
  EXPECT_EQ(off_b->replay().size(), off_a->replay().size());
  EXPECT_EQ(off_b->replay().SampleIndices(32), off_a->replay().SampleIndices(32));
  Play(*learner, venv, 3, clock);
  Play(*other, venv2, 3, clock);
  const int n = f.cfg.num_envs * f.sc.num_pursuers * f.D;
  EXPECT_TRUE(std::equal(venv.obs(), venv.obs() + n, venv2.obs()));
  const Batch x = off_a->replay().Sample(16), y = off_b->replay().Sample(16);
  EXPECT_TRUE(torch::equal(x.act, y.act));
}

TEST(CheckpointTest, OtherRunOrMissingFileIsInputError) {
  Fixture f;
  const std::string path = (std::filesystem::temp_directory_path() / "uavp_ckpt_test_other.pt").string();
  env::VecEnv venv(&f.sc, &f.cfg.reward, f.cfg.num_envs, 5);
  venv.ResetAll();
  auto learner = f.NewLearner(1);
  SaveCheckpoint(path, f.Meta(), 1.0, *learner, venv, LoopState{}, false);
  auto expect = [&](const CheckpointMeta& m, const std::string& needle) {
    try {
      LoadCheckpoint(path, m, false, *learner);
      ADD_FAILURE() << "no InputError for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  CheckpointMeta m = f.Meta();
  m.seed = 8;
  expect(m, "--seed 7");
  m = f.Meta();
  m.algo = "maddpg";
  expect(m, "algo");
  m = f.Meta();
  m.scenario = "5v2";
  expect(m, "scenario");
  std::filesystem::remove(path);
  expect(f.Meta(), "no checkpoint");
}

}  // namespace
}  // namespace uavpursuit::rl
