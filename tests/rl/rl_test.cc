// Replay buffer, configs, policy files, training resume equality, bad inputs and a learning smoke test.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/dir_lock.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/policy/residual.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/replay_buffer.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/report/learner_log.h"
#include "uavpursuit/report/training_log.h"
#include "uavpursuit/rl/trainer.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

std::string TempDir(const std::string& name) { return test::FreshTempDir("rl_test_" + name); }

env::Scenario LoadSc(const std::string& name) { return test::ShippedScenario(name); }

// A tiny, fast training setup (2 envs, short episodes, small nets).
TrainConfig TinyConfig(const std::string& algo) {
  TrainConfig c = DefaultTrainConfig(algo);
  c.net = {16, 8};
  c.num_envs = 2;
  c.batch_size = 32;
  c.replay_capacity = 3000;
  c.learning_starts = 64;
  c.critic_warmup_episodes = algo == "brnn" ? 2 : 0;
  c.checkpoint_every_episodes = 4;
  c.curriculum = {algo == "brnn", 0.5, 10};
  return c;
}

env::Scenario ShortScenario() {
  env::Scenario sc = LoadSc("3v1_triangle");
  sc.time_limit_s = 6;  // 24 decisions
  return sc;
}

// ---- replay ----

// A capacity the machine cannot hold is an InputError naming replay_capacity, before torch tries to allocate
// it (which failed with a many-line trace, or had the process killed). 1e8 rows of 16 pursuers x 4096 floats
// are petabytes on any machine.
TEST(ReplayBufferTest, ACapacityBeyondTheMachinesMemoryIsAnInputError) {
  try {
    ReplayBuffer big(100000000, 16, 4096, 1);
    ADD_FAILURE() << "allocated a replay of petabytes";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("replay_capacity = 100000000: the replay needs"), std::string::npos) << e.what();
  }
  ReplayBuffer small(1000, 3, 36, 1);
  EXPECT_THROW(small.KeepMessages(1 << 20), InputError);  // 1000 x 3 x 3 x 2^20 messages: 35 GiB and more
}

TEST(ReplayBufferTest, SamplingIsSeededAndInBounds) {
  const int N = 3, D = 5;
  ReplayBuffer a(10, N, D, 7), b(10, N, D, 7), c(10, N, D, 8);
  std::vector<float> obs(4 * N * D), act(4 * N * 3), rew(4 * N), term(4, 0.0f);
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < N * D; ++j) obs[k * N * D + j] = static_cast<float>(k);
    for (int j = 0; j < N; ++j) rew[k * N + j] = static_cast<float>(k);
  }
  a.Add(4, obs.data(), act.data(), rew.data(), obs.data(), term.data());
  b.Add(4, obs.data(), act.data(), rew.data(), obs.data(), term.data());
  c.Add(4, obs.data(), act.data(), rew.data(), obs.data(), term.data());
  EXPECT_EQ(a.size(), 4);
  const auto ia = a.SampleIndices(200), ib = b.SampleIndices(200), ic = c.SampleIndices(200);
  EXPECT_EQ(ia, ib);
  EXPECT_NE(ia, ic);
  for (int64_t i : ia) {
    EXPECT_GE(i, 0);
    EXPECT_LT(i, 4);
  }
  const Batch batch = a.Sample(16);
  EXPECT_EQ(batch.obs.sizes(), (std::vector<int64_t>{16, N, D}));
  EXPECT_EQ(batch.rew.sizes(), (std::vector<int64_t>{16, N}));
  // Row contents are consistent (obs value k goes with reward k) and within what was stored.
  EXPECT_TRUE(torch::equal(batch.obs.select(2, 0).select(1, 0), batch.rew.select(1, 0)));
  EXPECT_LE(batch.rew.max().item<float>(), 3.0f);
  // Wrap-around keeps the newest `capacity` transitions.
  for (int r = 0; r < 3; ++r) a.Add(4, obs.data(), act.data(), rew.data(), obs.data(), term.data());
  EXPECT_EQ(a.size(), 10);
}

// ---- learner ----

TEST(LearnerTest, NonFiniteLossThrowsBeforeChangingWeights) {
  for (const std::string algo : {"brnn", "maddpg"}) {
    TrainConfig cfg = DefaultTrainConfig(algo);
    Rng rng(1);
    auto learner = MakeOffPolicyLearner(cfg, 3, 1, rng);
    const int D = env::ObservationDim(3, 1);
    Batch b;
    b.obs = torch::zeros({8, 3, D});
    b.obs.select(2, kAliveFeature).fill_(1.0);
    b.next_obs = b.obs.clone();
    b.act = torch::zeros({8, 3, 3});
    b.rew = torch::zeros({8, 3});
    b.terminated = torch::zeros({8});
    EXPECT_NO_THROW(learner->Update(b, true, 1.0, 1));
    const torch::Tensor obs = torch::rand({2, 3, D});
    learner->SyncActing();  // Act uses the acting copy of the actor
    const torch::Tensor before = learner->Act(obs);
    b.rew[0][1] = std::numeric_limits<float>::quiet_NaN();
    try {
      learner->Update(b, true, 1.0, 42);
      ADD_FAILURE() << algo << ": no NonFiniteLoss";
    } catch (const NonFiniteLoss& e) {
      EXPECT_NE(std::string(e.what()).find("update step 42"), std::string::npos) << e.what();
    }
    learner->SyncActing();
    EXPECT_TRUE(torch::equal(learner->Act(obs), before)) << algo;
  }
}

// Overlapped training computes an update's TD target ahead (ReplayUpdateWork::RunAhead, on the acting thread)
// while the update before it runs — only when that one is critic-only, since only an actor update's soft
// updates change the target networks. The target taken before a critic-only update gives the sequential run's
// networks bit for bit; taken before an actor update it would not (what the rule guards against).
TEST(LearnerTest, TdTargetAheadOfACriticOnlyUpdateIsTheSequentialOne) {
  torch::set_num_threads(1);
  const int D = env::ObservationDim(3, 1);
  auto batch = [D](uint64_t seed) {
    torch::manual_seed(seed);
    Batch b;
    b.obs = torch::rand({32, 3, D}) * 2 - 1;
    b.obs.select(2, kAliveFeature).fill_(1.0);
    b.next_obs = torch::rand({32, 3, D}) * 2 - 1;
    b.next_obs.select(2, kAliveFeature).fill_(1.0);
    b.act = torch::rand({32, 3, 3}) * 2 - 1;
    b.rew = torch::rand({32, 3});
    b.terminated = (torch::rand({32}) > 0.9).to(torch::kFloat32);
    return b;
  };
  const Batch b0 = batch(1), b1 = batch(2), b2 = batch(3);
  for (const std::string algo : {"brnn", "maddpg"}) {
    for (const bool sbs : {false, true}) {
      // Updates: b0 (actor, so the targets have moved once), b1 (critic-only or actor), b2 (actor), b1 (actor).
      auto params_after = [&](bool first_actor, bool ahead) {
        TrainConfig cfg = DefaultTrainConfig(algo);
        cfg.net = {16, 8};
        cfg.parallel_actor_critic = sbs;
        Rng rng(1);
        auto learner = MakeOffPolicyLearner(cfg, 3, 1, rng);
        learner->Update(b0, true, 1.0, 1);
        const torch::Tensor y = ahead ? learner->TdTargetNow(b2) : torch::Tensor();
        learner->Update(b1, first_actor, 1.0, 2);
        learner->UpdateWithTarget(b2, true, 1.0, 3, y);
        learner->Update(b1, true, 1.0, 4);  // its actor step follows the critic b2's target trained
        std::vector<torch::Tensor> flat;
        for (const auto& p : learner->actor().parameters()) flat.push_back(p.detach().flatten().clone());
        learner->SyncActing();
        flat.push_back(learner->Act(b0.obs).flatten());
        return torch::cat(flat);
      };
      const std::string what = algo + (sbs ? " side by side" : "");
      EXPECT_TRUE(torch::equal(params_after(false, true), params_after(false, false))) << what;
      EXPECT_FALSE(torch::equal(params_after(true, true), params_after(true, false)))
          << what << ": a target taken before an actor update is not stale: the test does not test it";
    }
  }
}

// parallel_actor_critic: the actor follows the critic as it was before the update's critic step. With the
// critic's learning rate 0 (its step changes nothing) that is the sequential update, to float rounding; with
// the critic learning, the actors part (the order is real). Two update threads: the same bits.
TEST(LearnerTest, SideBySideActorFollowsTheCriticBeforeItsStep) {
  torch::set_num_threads(1);
  for (const std::string algo : {"brnn", "maddpg"}) {
    for (const bool twin : {false, true}) {
      const int D = env::ObservationDim(3, 1);
      Rng data(7);
      Batch b;
      b.obs = torch::rand({64, 3, D}) * 2 - 1;
      b.obs.select(2, kAliveFeature).fill_(1.0);
      b.obs[5].select(1, kAliveFeature)[2] = 0.0;  // one lost pursuer
      b.next_obs = torch::rand({64, 3, D}) * 2 - 1;
      b.next_obs.select(2, kAliveFeature).fill_(1.0);
      b.act = torch::rand({64, 3, 3}) * 2 - 1;
      b.rew = torch::rand({64, 3});
      b.terminated = (torch::rand({64}) > 0.9).to(torch::kFloat32);
      auto actor_after = [&](double lr_critic, bool side_by_side, int threads, UpdateStats* stats) {
        TrainConfig cfg = DefaultTrainConfig(algo);
        cfg.lr_critic = lr_critic;
        cfg.twin_critic = twin;
        cfg.parallel_actor_critic = side_by_side;
        Rng rng(1);
        auto learner = MakeOffPolicyLearner(cfg, 3, 1, rng);
        learner->SetUpdateThreads(threads);
        for (int step = 1; step <= 3; ++step) *stats = learner->Update(b, true, 1.0, step * kReplayStatsEvery);
        std::vector<torch::Tensor> flat;
        for (const auto& p : learner->actor().parameters()) flat.push_back(p.detach().flatten().clone());
        return torch::cat(flat);
      };
      const std::string what = algo + (twin ? " twin" : "");
      UpdateStats seq, sbs, sbs2;
      const torch::Tensor frozen_seq = actor_after(0.0, false, 1, &seq);
      const torch::Tensor frozen_sbs = actor_after(0.0, true, 1, &sbs);
      EXPECT_TRUE(torch::allclose(frozen_seq, frozen_sbs, 1e-5, 1e-6)) << what;
      EXPECT_NEAR(sbs.critic_loss, seq.critic_loss, 1e-6 * (1 + std::abs(seq.critic_loss))) << what;
      EXPECT_NEAR(sbs.actor_loss, seq.actor_loss, 1e-6 * (1 + std::abs(seq.actor_loss))) << what;
      EXPECT_NEAR(sbs.q_mean, seq.q_mean, 1e-6) << what;
      EXPECT_NEAR(sbs.target_mean, seq.target_mean, 1e-6) << what;
      EXPECT_NEAR(sbs.critic_grad_norm, seq.critic_grad_norm, 1e-5 * (1 + seq.critic_grad_norm)) << what;
      EXPECT_NEAR(sbs.actor_grad_norm, seq.actor_grad_norm, 1e-5 * (1 + seq.actor_grad_norm)) << what;
      EXPECT_NEAR(sbs.action_saturation, seq.action_saturation, 1e-9) << what;
      const double lr = DefaultTrainConfig(algo).lr_critic;
      const torch::Tensor learning_seq = actor_after(lr, false, 1, &seq);
      const torch::Tensor learning_sbs = actor_after(lr, true, 1, &sbs);
      EXPECT_GT((learning_seq - learning_sbs).abs().max().item<double>(), 1e-6) << what;
      const torch::Tensor two_threads = actor_after(lr, true, 2, &sbs2);
      EXPECT_TRUE(torch::equal(two_threads, learning_sbs)) << what;
      EXPECT_EQ(sbs2.critic_loss, sbs.critic_loss) << what;
    }
  }
}

// ---- config ----

TEST(TrainConfigTest, YamlRoundTripAndBadValues) {
  TrainConfig c = DefaultTrainConfig("brnn");
  c.lr_actor = 3.25e-4;
  c.curriculum.enabled = true;
  c.reward.success = 17;
  const std::string y = TrainConfigToYaml(c);
  const TrainConfig back = ParseTrainConfig(y, "rt.yaml", "brnn");
  EXPECT_EQ(TrainConfigToYaml(back), y);
  EXPECT_EQ(back.reward.success, 17);
  EXPECT_EQ(back.reward.encircle_shaping, env::EncircleShaping::kLevel);
  EXPECT_NE(y.find("encircle_shaping: level"), std::string::npos) << "every value is written, defaults too";
  // A text from before a key existed (the key absent, so at its default) is the same configuration.
  std::string older = y;
  for (const std::string line : {"twin_critic: false\n", "overlap_updates: false\n", "  encircle_shaping: level\n"}) {
    const size_t at = older.find(line);
    ASSERT_NE(at, std::string::npos) << line;
    older.erase(at, line.size());
  }
  EXPECT_EQ(CanonicalTrainConfigYaml(older, "old.yaml", "brnn"), y);
  EXPECT_NE(CanonicalTrainConfigYaml(older + "twin_critic: true\n", "old.yaml", "brnn"), y);
  c.reward.encircle_shaping = env::EncircleShaping::kPotential;
  const TrainConfig back2 = ParseTrainConfig(TrainConfigToYaml(c), "rt.yaml", "brnn");
  EXPECT_EQ(back2.reward.encircle_shaping, env::EncircleShaping::kPotential);

  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      ParseTrainConfig(text, "bad.yaml", "brnn");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  };
  expect_error("gamma: 1.5\n", "gamma");
  expect_error("lr_actor: -1\n", "lr_actor");
  expect_error("batch_size: 0\n", "batch_size");
  expect_error("no_such_key: 1\n", "no_such_key");
  expect_error("algo: maddpg\n", "algo");
  expect_error("reward: {success: -1}\n", "success");
  expect_error("reward: {encircle_shaping: sometimes}\n", "encircle_shaping");
  expect_error("residual_on_heuristic: true\nresidual_on_intercept: true\n", "residual_on_intercept");
  expect_error("residual_on: brnn\n", "residual_on");  // a learned method, not a rule
  expect_error("residual_on: no_such_rule\n", "residual_on");
  expect_error("residual_on: voronoi\nresidual_on_heuristic: true\n", "residual_on");
  expect_error("residual_on: \"voronoi'\"\n", "residual_on");  // nothing the writer would have to escape
  expect_error("residual_scale: 0\n", "residual_scale");
  expect_error("residual_scale: 20\n", "residual_scale");
  expect_error("curriculum: {enabled: true, start_fraction: 0}\n", "start_fraction");
  // The shipped configs parse.
  EXPECT_NO_THROW(LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/configs/brnn.yaml", "brnn"));
  EXPECT_NO_THROW(LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/configs/maddpg.yaml", "maddpg"));
}

// ---- policy files ----

std::string SaveUntrainedPolicy(const std::string& algo, const env::Scenario& sc, const std::string& path,
                                uint64_t seed) {
  TrainConfig cfg = DefaultTrainConfig(algo);
  Rng rng(seed);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng);
  PolicyHeader h{algo, sc.name, sc.num_pursuers, sc.num_evaders,
                 env::ObservationDim(sc.num_pursuers, sc.num_evaders), cfg.net};
  SavePolicyFile(path, h, learner->actor());
  return path;
}

TEST(PolicyFileTest, SaveLoadGivesIdenticalActions) {
  const env::Scenario sc = LoadSc("3v1_fan");
  const std::string dir = TempDir("policy");
  for (const std::string algo : {"brnn", "maddpg"}) {
    TrainConfig cfg = DefaultTrainConfig(algo);
    Rng rng(3);
    auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng);
    const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
    const std::string path = dir + "/" + algo + ".pt";
    SavePolicyFile(path, {algo, sc.name, sc.num_pursuers, sc.num_evaders, D, cfg.net}, learner->actor());
    auto pol = LoadPolicyFile(path, sc);
    EXPECT_EQ(pol->name(), algo);
    std::vector<float> obs(5 * sc.num_pursuers * D);
    Rng orng(1);
    for (float& x : obs) x = static_cast<float>(orng.Uniform(-1, 1));
    const torch::Tensor want =
        learner->Act(torch::from_blob(obs.data(), {5, sc.num_pursuers, D}, torch::kFloat32)).contiguous();
    std::vector<float> got(5 * sc.num_pursuers * 3), got2(got.size());
    pol->Act(nullptr, 5, obs.data(), got.data());
    pol->Clone()->Act(nullptr, 5, obs.data(), got2.data());
    for (size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k], want.data_ptr<float>()[k]) << algo << " k=" << k;
      EXPECT_EQ(got2[k], got[k]);
    }
  }
}

// n envs of `sc`, reset from seeds seed0, seed0 + 1, ... and observed: the inputs of a policy's Act.
struct LiveEnvs {
  LiveEnvs(const env::Scenario& sc, const env::RewardConfig* reward, int n_envs, uint64_t seed0)
      : n(n_envs), D(env::ObservationDim(sc.num_pursuers, sc.num_evaders)) {
    envs.reserve(n);  // ptrs point into it
    obs.resize(static_cast<size_t>(n) * sc.num_pursuers * D);
    for (int b = 0; b < n; ++b) {
      envs.emplace_back(&sc, reward);
      envs[b].Reset(seed0 + b);
      envs[b].Observe(obs.data() + static_cast<size_t>(b) * sc.num_pursuers * D);
      ptrs.push_back(&envs[b]);
    }
  }
  LiveEnvs(const LiveEnvs&) = delete;
  LiveEnvs& operator=(const LiveEnvs&) = delete;
  // The learner's actor's actions on these observations [n, N, 3], and a policy's on these envs (flat).
  torch::Tensor ActorActions(Learner& learner) {
    const int64_t N = static_cast<int64_t>(obs.size()) / (static_cast<int64_t>(n) * D);
    return learner.Act(torch::from_blob(obs.data(), {n, N, D}, torch::kFloat32)).contiguous();
  }
  std::vector<float> PolicyActions(policy::PursuerPolicy& pol) {
    std::vector<float> a(obs.size() / D * env::kActionDim);
    pol.Act(ptrs.data(), n, obs.data(), a.data());
    return a;
  }
  int n, D;
  std::vector<env::PursuitEnv> envs;
  std::vector<const env::PursuitEnv*> ptrs;
  std::vector<float> obs;
};

// residual_on / residual_scale: written only when set (every older config reads back as written), quoted,
// and read back to the same config.
// `train` without --config (the study's settings for the replay learners): the closing rate toward the evader
// that was the nearest, and the study's checkpoint interval; the key round-trips and is written only when set.
TEST(TrainConfigTest, TrainCommandDefaultsForTheReplayLearners) {
  for (const std::string algo : {"brnn", "maddpg"}) {
    const TrainConfig c = TrainCommandConfig(algo, "--algo");
    EXPECT_EQ(c.reward.closing, env::ClosingTarget::kSameTarget) << algo;
    EXPECT_EQ(c.checkpoint_every_episodes, 2500) << algo;
    EXPECT_TRUE(c.overlap_updates) << algo;
    const std::string yaml = TrainConfigToYaml(c);
    EXPECT_NE(yaml.find("  closing: same_target\n"), std::string::npos) << algo;
    EXPECT_EQ(ParseTrainConfig(yaml, "cmd.yaml", algo).reward.closing, env::ClosingTarget::kSameTarget) << algo;
    EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig(algo)).find("closing:"), std::string::npos) << algo;
    // The actor beside the critic: off (1.8 s slower captures at 30,000 fan episodes, docs/performance.md),
    // written only when set, so the configs' resolved files are unchanged; a set value round-trips.
    EXPECT_FALSE(c.parallel_actor_critic) << algo;
    EXPECT_EQ(yaml.find("parallel_actor_critic"), std::string::npos) << algo;
    TrainConfig side = c;
    side.parallel_actor_critic = true;
    EXPECT_TRUE(ParseTrainConfig(TrainConfigToYaml(side), "cmd.yaml", algo).parallel_actor_critic) << algo;
  }
  EXPECT_THROW(ParseTrainConfig("reward:\n  closing: farthest\n", "bad.yaml", "brnn"), InputError);
  EXPECT_THROW(ParseTrainConfig("parallel_actor_critic: 3\n", "bad.yaml", "brnn"), InputError);
}

TEST(TrainConfigTest, ResidualOnAnyRuleRoundTrips) {
  const TrainConfig plain = DefaultTrainConfig("mappo_brnn");
  EXPECT_EQ(TrainConfigToYaml(plain).find("residual_on: "), std::string::npos);
  EXPECT_EQ(TrainConfigToYaml(plain).find("residual_scale"), std::string::npos);
  const TrainConfig c =
      ParseTrainConfig("algo: mappo_brnn\nresidual_on: \"pn:nav_constant=4\"\nresidual_scale: 0.25\n", "r.yaml", "mappo_brnn");
  EXPECT_EQ(c.residual_on, "pn:nav_constant=4");
  EXPECT_EQ(c.residual_scale, 0.25);
  EXPECT_EQ(ResidualRuleSpec(c), "pn:nav_constant=4");
  const std::string yaml = TrainConfigToYaml(c);
  EXPECT_NE(yaml.find("residual_on: \"pn:nav_constant=4\"\n"), std::string::npos) << yaml;
  const TrainConfig back = ParseTrainConfig(yaml, "back.yaml", "mappo_brnn");
  EXPECT_EQ(TrainConfigToYaml(back), yaml);
  TrainConfig legacy = plain;
  legacy.residual_on_intercept = true;
  EXPECT_EQ(ResidualRuleSpec(legacy), "intercept");
}

// residual_on: a policy file records the rule and the scale and flies clamp(rule + scale x actor).
TEST(PolicyFileTest, ResidualOnVoronoiRecordsTheRuleAndTheScale) {
  const env::Scenario sc = LoadSc("hard/3v1_fan");
  const std::string dir = TempDir("residual_voronoi");
  TrainConfig cfg = DefaultTrainConfig("brnn");
  Rng rng(4);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng);
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  PolicyHeader h{"brnn", sc.name, sc.num_pursuers, sc.num_evaders, D, cfg.net};
  h.residual_on = "voronoi";
  h.residual_scale = 0.3;
  SavePolicyFile(dir + "/r.pt", h, learner->actor());
  const PolicyHeader back = ReadPolicyHeader(dir + "/r.pt");
  EXPECT_EQ(back.residual_on, "voronoi");
  EXPECT_EQ(back.residual_scale, 0.3);
  EXPECT_FALSE(back.residual_on_heuristic || back.residual_on_intercept);
  auto pol = LoadPolicyFile(dir + "/r.pt", sc);
  EXPECT_EQ(pol->name(), "brnn+voronoi");
  const int n = 3;
  LiveEnvs live(sc, &cfg.reward, n, 200);
  const std::vector<env::PursuitEnv>& envs = live.envs;
  const torch::Tensor raw = live.ActorActions(*learner);
  const std::vector<float> got = live.PolicyActions(*pol);
  const policy::ResidualRule vor("voronoi", 0.3, sc, "test");
  for (int b = 0; b < n; ++b) {
    const size_t per = static_cast<size_t>(sc.num_pursuers) * env::kActionDim;
    std::vector<float> want(raw.data_ptr<float>() + b * per, raw.data_ptr<float>() + (b + 1) * per);
    vor.Apply(envs[b], want.data());
    EXPECT_EQ(std::vector<float>(got.begin() + b * per, got.begin() + (b + 1) * per), want) << "b " << b;
  }
  // The same policy on another team (BRNN-RL is team-size independent): the rule is built for that scenario.
  EXPECT_EQ(LoadPolicyFile(dir + "/r.pt", LoadSc("hard/4v1_fan"))->name(), "brnn+voronoi");
}

TEST(PolicyFileTest, ResidualPolicyAddsTheRuleAction) {
  // A residual policy flies clamp(actor + rule) per pursuer, on live envs (rule: pure pursuit or intercept);
  // the flag survives the file.
  for (const bool intercept : {false, true}) {
  SCOPED_TRACE(intercept ? "intercept" : "heuristic");
  const env::Scenario sc = LoadSc("3v1_triangle");
  const std::string dir = TempDir("residual_policy");
  TrainConfig cfg = DefaultTrainConfig("brnn");
  Rng rng(4);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng);
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  PolicyHeader h{"brnn", sc.name, sc.num_pursuers, sc.num_evaders, D, cfg.net};
  (intercept ? h.residual_on_intercept : h.residual_on_heuristic) = true;
  SavePolicyFile(dir + "/r.pt", h, learner->actor());
  EXPECT_EQ(ReadPolicyHeader(dir + "/r.pt").residual_on_heuristic, !intercept);
  EXPECT_EQ(ReadPolicyHeader(dir + "/r.pt").residual_on_intercept, intercept);
  auto pol = LoadPolicyFile(dir + "/r.pt", sc);
  EXPECT_EQ(pol->name(), intercept ? "brnn+intercept" : "brnn+heuristic");
  const int n = 4;
  LiveEnvs live(sc, &cfg.reward, n, 100);
  const std::vector<env::PursuitEnv>& envs = live.envs;
  const torch::Tensor raw = live.ActorActions(*learner);
  const std::vector<float> got = live.PolicyActions(*pol);
  int differs_from_heuristic = 0;
  for (int b = 0; b < n; ++b) {
    float heur[3 * env::kActionDim];
    (intercept ? policy::InterceptActions : policy::HeuristicActions)(envs[b], heur);
    for (int k = 0; k < sc.num_pursuers * env::kActionDim; ++k) {
      const size_t i = static_cast<size_t>(b) * sc.num_pursuers * env::kActionDim + k;
      EXPECT_EQ(got[i], std::clamp(raw.data_ptr<float>()[i] + heur[k], -1.0f, 1.0f)) << "b " << b << " k " << k;
      differs_from_heuristic += got[i] != heur[k];
    }
  }
  EXPECT_GT(differs_from_heuristic, 0);
  }
}

void ExpectInputError(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected InputError containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
}

TEST(PolicyFileTest, BadFilesAreInputErrors) {
  const env::Scenario fan = LoadSc("3v1_fan"), tri = LoadSc("3v1_triangle"), big = LoadSc("5v2");
  const std::string dir = TempDir("badpolicy");
  const std::string good = SaveUntrainedPolicy("brnn", fan, dir + "/good.pt", 1);
  ExpectInputError([&] { LoadPolicyFile(dir + "/missing.pt", fan); }, "missing.pt");
  WriteFileAtomic(dir + "/garbage.pt", "this is not a policy");
  ExpectInputError([&] { LoadPolicyFile(dir + "/garbage.pt", fan); }, "garbage.pt");
  const std::string bytes = ReadFile(good);
  WriteFileAtomic(dir + "/truncated.pt", bytes.substr(0, bytes.size() / 2));
  ExpectInputError([&] { LoadPolicyFile(dir + "/truncated.pt", fan); }, "truncated.pt");
  EXPECT_NO_THROW(LoadPolicyFile(good, tri));  // the per-agent layout decides, not the scenario's name
  ExpectInputError([&] { LoadPolicyFile(good, big); }, "good.pt: num_evaders");
  EXPECT_NO_THROW(LoadPolicyFile(good, fan));
}

// Weights of another architecture under a header that passes its checks (fuzz_policy_file, finding 7: a header
// gru_hidden 3 over gru_hidden 4 weights loaded, then the BiGRU's view threw a std::runtime_error out of Act).
// LibTorch's Module::load takes any shape; nn::LoadChecked refuses it in one line naming the tensor.
TEST(PolicyFileTest, WeightsOfAnotherSizeThanTheHeaderAreRefused) {
  const env::Scenario fan = LoadSc("3v1_fan");
  const std::string dir = TempDir("shape_policy");
  const int D = env::ObservationDim(fan.num_pursuers, fan.num_evaders);
  for (const std::string algo : {"brnn", "maddpg", "mappo", "mappo_brnn"}) {
    TrainConfig cfg = DefaultTrainConfig(algo);
    Rng rng(1);
    auto learner = MakeLearner(cfg, fan.num_pursuers, fan.num_evaders, rng);
    nn::NetSizes lie = cfg.net;
    lie.hidden += 1;
    lie.gru_hidden -= 1;
    const std::string path = dir + "/" + algo + ".pt";
    SavePolicyFile(path, {algo, fan.name, fan.num_pursuers, fan.num_evaders, D, lie}, learner->actor());
    ExpectInputError([&] { LoadPolicyFile(path, fan); }, algo + ".pt: actor weights do not match the header");
    try {
      LoadPolicyFile(path, fan);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("the network needs ["), std::string::npos) << e.what();
    }
  }
}

// nn::LoadChecked on a module and on Adam: an archive of another shape is refused, one of the same shape loads.
TEST(LoadCheckedTest, RefusesOtherShapesOfParametersAndAdamMoments) {
  torch::nn::Linear small(3, 2), big(4, 2), other(3, 2);
  // What `save` writes into an archive, as bytes; and bytes read back as an archive.
  auto bytes_of = [](const std::function<void(torch::serialize::OutputArchive&)>& save) {
    torch::serialize::OutputArchive a;
    save(a);
    std::ostringstream os;
    a.save_to(os);
    return os.str();
  };
  auto archive = [](const std::string& bytes) {
    std::istringstream is(bytes);
    torch::serialize::InputArchive a;
    a.load_from(is);
    return a;
  };
  auto a_big = archive(bytes_of([&](auto& a) { big->save(a); }));
  try {
    nn::LoadChecked(*other, a_big);
    ADD_FAILURE() << "loaded a [2, 4] weight into a [2, 3] layer";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("parameter weight is [2, 4] Float, the network needs [2, 3] Float"),
              std::string::npos) << e.what();
  }
  torch::nn::Linear fresh(3, 2);  // a refused load leaves its module as LibTorch left it
  auto a_small = archive(bytes_of([&](auto& a) { small->save(a); }));
  EXPECT_NO_THROW(nn::LoadChecked(*fresh, a_small));
  EXPECT_TRUE(torch::equal(fresh->weight, small->weight));
  // Adam moments: step both optimizers once so they hold state, then load the 4-input one's into the 3-input's.
  auto stepped = [](torch::nn::Linear& m) {
    auto opt = std::make_unique<torch::optim::Adam>(m->parameters(), torch::optim::AdamOptions(1e-3));
    m->forward(torch::ones({1, m->weight.size(1)})).sum().backward();
    opt->step();
    return opt;
  };
  auto opt_small = stepped(small), opt_big = stepped(big), opt_other = stepped(fresh);
  auto b_big = archive(bytes_of([&](auto& a) { opt_big->save(a); }));
  try {
    nn::LoadChecked(*opt_other, b_big);
    ADD_FAILURE() << "loaded Adam moments of a [2, 4] weight for a [2, 3] one";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Adam state of parameter 0: exp_avg is [2, 4] Float"), std::string::npos)
        << e.what();
  }
  auto b_small = archive(bytes_of([&](auto& a) { opt_small->save(a); }));
  EXPECT_NO_THROW(nn::LoadChecked(*opt_other, b_small));
}

// nn::CheckDense: a tensor as a crafted pickle record can make it (LibTorch 1.13's unpickler sets the record's
// offset and strides on the TensorImpl unchecked) is refused; a dense one passes.
TEST(LoadCheckedTest, CheckDenseRefusesTensorsBeyondTheirStorageOrStrided) {
  EXPECT_NO_THROW(nn::CheckDense(torch::zeros({3, 4}), "t"));
  EXPECT_NO_THROW(nn::CheckDense(torch::zeros({0}), "t"));
  torch::Tensor beyond = torch::zeros({12});
  beyond.unsafeGetTensorImpl()->set_storage_offset(54);
  try {
    nn::CheckDense(beyond, "parameter b");
    ADD_FAILURE() << "accepted a tensor beyond its storage";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("parameter b ([12] Float at offset 54) lies beyond its storage of 48 bytes"),
              std::string::npos) << e.what();
  }
  EXPECT_THROW(nn::CheckDense(torch::zeros({4, 3}).t(), "t"), std::runtime_error);          // strided view
  EXPECT_THROW(nn::CheckDense(torch::zeros({3}).expand({2, 3}), "t"), std::runtime_error);  // stride 0
  EXPECT_THROW(nn::CheckDense(torch::Tensor(), "t"), std::runtime_error);
}

// ---- training ----

std::string Slurp(const std::string& p) { return ReadFile(p); }

// Trains `opt` again into a fresh dir `name`, interrupted after `stop_after` episodes and resumed; returns
// the resumed run's result (its files are in the returned options' out_dir).
TrainResult StopAndResume(const env::Scenario& sc, const TrainConfig& cfg, TrainOptions* opt,
                          const std::string& name, int stop_after) {
  opt->out_dir = TempDir(name);
  opt->stop_after_episodes = stop_after;
  Train(sc, cfg, *opt);
  opt->stop_after_episodes = 0;
  opt->resume = true;
  return Train(sc, cfg, *opt);
}

std::vector<float> PolicyActions(const std::string& path, const env::Scenario& sc) {
  auto pol = LoadPolicyFile(path, sc);
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  std::vector<float> obs(7 * sc.num_pursuers * D), act(7 * sc.num_pursuers * 3);
  Rng r(5);
  for (float& x : obs) x = static_cast<float>(r.Uniform(-1, 1));
  pol->Act(nullptr, 7, obs.data(), act.data());
  return act;
}

TEST(TrainTest, ResumeReproducesUninterruptedRun) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  for (const std::string algo : {"brnn", "maddpg"}) {
    const TrainConfig cfg = TinyConfig(algo);
    TrainOptions opt;
    opt.episodes = 14;
    opt.seed = 3;
    opt.out_dir = TempDir("full_" + algo);
    const TrainResult full = Train(sc, cfg, opt);
    ASSERT_EQ(full.episodes_done, 14);
    ASSERT_GT(full.updates, 0);

    TrainOptions part = opt;
    part.out_dir = TempDir("part_" + algo);
    part.stop_after_episodes = 6;
    const TrainResult first = Train(sc, cfg, part);
    EXPECT_GE(first.episodes_done, 6);
    EXPECT_LT(first.episodes_done, 14);
    EXPECT_FALSE(std::filesystem::exists(part.out_dir + "/policy.pt"));
    part.stop_after_episodes = 0;
    part.resume = true;
    const TrainResult second = Train(sc, cfg, part);
    EXPECT_EQ(second.episodes_done, 14);
    EXPECT_EQ(second.updates, full.updates) << algo;
    // The run's wall time spans both processes (the checkpoint carries the first one's).
    EXPECT_GE(full.wall_total_s, full.wall_s) << algo;
    EXPECT_GT(second.wall_total_s, second.wall_s) << algo;
    // (The checkpoint carries the first process's total at its last checkpoint, not at its exit: on a loaded
    // machine the tail after that checkpoint can outlast the whole second process, hence the slack.)
    EXPECT_GE(second.wall_total_s + 0.5, first.wall_total_s) << algo;
    EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv")) << algo;
    EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc)) << algo;
    // metrics.csv: header and one row per episode.
    const std::string m = Slurp(opt.out_dir + "/metrics.csv");
    EXPECT_EQ(m.substr(0, m.find('\n')), "episode,reward,success,capture_time_s,steps,collisions,env_steps");
    EXPECT_EQ(std::count(m.begin(), m.end(), '\n'), 15);
    EXPECT_TRUE(std::filesystem::exists(opt.out_dir + "/config.yaml"));
    // learner.csv: the statistics of every kReplayStatsEvery-th update, the same after the resume.
    ASSERT_GE(full.updates, kReplayStatsEvery) << algo;
    const std::string l = Slurp(opt.out_dir + "/learner.csv");
    EXPECT_EQ(l.substr(0, l.find('\n')),
              "episode,env_steps,updates,critic_loss,q_mean,target_mean,critic_grad_norm,actor_loss,actor_grad_norm,"
              "action_saturation") << algo;
    EXPECT_EQ(std::count(l.begin(), l.end(), '\n'), 1 + full.updates / kReplayStatsEvery) << algo;
    const report::LearnerLog log = report::ParseLearnerLog(l, "learner.csv");
    for (size_t r = 0; r < log.updates.size(); ++r) {
      EXPECT_EQ(log.updates[r], static_cast<int64_t>(r + 1) * kReplayStatsEvery) << algo;
      EXPECT_TRUE(std::isfinite(log.values[r][log.Column("q_mean")])) << algo;
      EXPECT_GE(log.values[r][log.Column("critic_grad_norm")], 0.0) << algo;
    }
    EXPECT_EQ(Slurp(part.out_dir + "/learner.csv"), l) << algo;
  }
}

// overlap_updates: updates on a second thread while the envs step with the previous block's actor. The run
// must still be a function of the seed (two runs agree), resume exactly, and differ from the sequential run
// (the acting lag is real). steps_per_update 3 with 2 updates per block makes the blocks longer than a step.
TEST(TrainTest, OverlappedUpdatesAreDeterministicAndResumeExactly) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  TrainConfig cfg = TinyConfig("brnn");
  cfg.steps_per_update = 3;
  cfg.updates_per_step = 2;
  cfg.overlap_updates = true;
  TrainOptions opt;
  opt.episodes = 14;
  opt.seed = 5;
  opt.out_dir = TempDir("ovl_a");
  const TrainResult a = Train(sc, cfg, opt);
  ASSERT_GT(a.updates, 0);
  TrainOptions again = opt;
  again.out_dir = TempDir("ovl_b");
  const TrainResult b = Train(sc, cfg, again);
  EXPECT_EQ(b.updates, a.updates);
  EXPECT_EQ(Slurp(again.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
  EXPECT_EQ(PolicyActions(again.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc));

  TrainOptions part = opt;
  const TrainResult c = StopAndResume(sc, cfg, &part, "ovl_part", 6);
  EXPECT_EQ(c.updates, a.updates);
  EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
  ASSERT_GE(a.updates, kReplayStatsEvery);  // learner.csv has rows
  EXPECT_EQ(Slurp(part.out_dir + "/learner.csv"), Slurp(opt.out_dir + "/learner.csv"));
  EXPECT_EQ(Slurp(again.out_dir + "/learner.csv"), Slurp(opt.out_dir + "/learner.csv"));
  EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc));

  TrainConfig seq = cfg;
  seq.overlap_updates = false;
  TrainOptions so = opt;
  so.out_dir = TempDir("ovl_seq");
  const TrainResult d = Train(sc, seq, so);
  EXPECT_EQ(d.updates, a.updates);  // same schedule ...
  EXPECT_NE(PolicyActions(so.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc));  // ... other run
  EXPECT_NE(Slurp(opt.out_dir + "/config.yaml").find("overlap_updates: true"), std::string::npos);
  EXPECT_NE(Slurp(so.out_dir + "/config.yaml").find("overlap_updates: false"), std::string::npos);
}

// validation: the policy kept as policy.pt is the best validated one, the last one is policy_last.pt, and an
// interrupted run resumes to the same files.
TEST(TrainTest, ValidationKeepsTheBestPolicyAndResumesExactly) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  TrainConfig cfg = TinyConfig("brnn");
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  TrainOptions opt;
  opt.episodes = 12;
  opt.seed = 2;
  opt.out_dir = TempDir("val_a");
  const TrainResult a = Train(sc, cfg, opt);
  const std::string csv = Slurp(opt.out_dir + "/validation.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;  // header + episodes 4, 8, 12
  ASSERT_GE(a.best_episode, 4);
  EXPECT_EQ(a.best_episode % 4, 0);
  EXPECT_EQ(Slurp(opt.out_dir + "/policy.pt"), Slurp(opt.out_dir + "/policy_best.pt"));
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir + "/policy_last.pt"));
  EXPECT_FALSE(std::filesystem::exists(opt.out_dir + "/policy_candidate.pt"));
  // The kept policy scores what validation.csv says on the validation episodes.
  const auto pol = LoadPolicyFile(opt.out_dir + "/policy.pt", sc);
  eval::EvalOptions eo;
  eo.episodes = 8;
  eo.seed = 11;
  eo.threads = 1;
  EXPECT_EQ(eval::Evaluate(sc, cfg.reward, *pol, eo).summary.successes, a.best_successes);

  TrainOptions part = opt;
  const TrainResult b = StopAndResume(sc, cfg, &part, "val_part", 6);
  EXPECT_EQ(b.best_episode, a.best_episode);
  EXPECT_EQ(Slurp(part.out_dir + "/validation.csv"), csv);
  EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc));
  EXPECT_EQ(PolicyActions(part.out_dir + "/policy_last.pt", sc), PolicyActions(opt.out_dir + "/policy_last.pt", sc));
}

// policy_best.pt becomes policy.pt at the end: a damaged one is refused on resume, and one replaced by another
// (valid) policy since the run wrote it is refused at the end (the checkpoint records its SHA-256); before, either
// was copied into policy.pt and the run reported success.
TEST(TrainTest, AResumedRunRefusesADamagedOrReplacedBestPolicy) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  TrainConfig cfg = TinyConfig("brnn");
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  cfg.checkpoint_every_episodes = 2;
  TrainOptions opt;
  opt.episodes = 6;
  opt.seed = 2;
  opt.out_dir = TempDir("best_damaged");
  const TrainResult a = Train(sc, cfg, opt);
  ASSERT_EQ(a.best_episode, 4);
  const std::string best = opt.out_dir + "/policy_best.pt", good = Slurp(best);
  const auto message = [&] {
    TrainOptions r = opt;
    r.resume = true;
    try {
      Train(sc, cfg, r);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string bad = good;
  bad[bad.size() / 2] ^= 0x10;
  WriteFileAtomic(best, bad);
  EXPECT_NE(message().find(best + ": corrupted policy file"), std::string::npos) << message();
  TrainOptions other = opt;
  other.seed = 3;
  other.out_dir = TempDir("best_other");
  Train(sc, cfg, other);
  WriteFileAtomic(best, Slurp(other.out_dir + "/policy.pt"));  // a valid policy, not this run's
  EXPECT_NE(message().find(best + ": not the validated best policy this run recorded"), std::string::npos) << message();
  WriteFileAtomic(best, good);
  EXPECT_EQ(message(), "no error");
  EXPECT_EQ(Slurp(opt.out_dir + "/policy.pt"), good);
}

// Two writers in one run directory would leave a mix of two runs: the second is refused while the first runs.
TEST(TrainTest, OneWriterPerRunDirectory) {
  const std::string dir = TempDir("locked_run");
  const DirectoryLock held(dir, "experiment");
  const env::Scenario sc = ShortScenario();
  TrainOptions opt;
  opt.episodes = 2;
  opt.out_dir = dir;
  try {
    Train(sc, TinyConfig("brnn"), opt);
    FAIL() << "trained in a locked directory";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + ": another `uavpursuit experiment` is running on this directory"),
              std::string::npos)
        << e.what();
  }
}

// validation.scenario: the validation episodes come from that file (here the fan with a 1.1 km capture radius,
// which an untrained policy captures in), not from the training scenario; the resolved config records it; a
// file with other teams is refused with one line naming the key.
TEST(TrainTest, ValidationScenarioIsWhereTheValidationEpisodesComeFrom) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  std::string yaml = Slurp(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const size_t at = yaml.find("capture_radius_m: 60");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, 20, "capture_radius_m: 1100");
  const std::string dir = TempDir("val_scenario");
  const std::string easy = dir + "/easy_fan.yaml";
  WriteFileAtomic(easy, yaml);
  TrainConfig cfg = TinyConfig("brnn");
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  cfg.validation.scenario = easy;
  TrainOptions opt;
  opt.episodes = 8;
  opt.seed = 2;
  opt.out_dir = dir + "/run";
  const TrainResult a = Train(sc, cfg, opt);
  const env::Scenario val = env::LoadScenario(easy);
  eval::EvalOptions eo;
  eo.episodes = 8;
  eo.seed = 11;
  eo.threads = 1;
  const auto pol = LoadPolicyFile(opt.out_dir + "/policy.pt", val);
  EXPECT_GT(a.best_successes, 0);
  EXPECT_EQ(eval::Evaluate(val, cfg.reward, *pol, eo).summary.successes, a.best_successes);
  EXPECT_EQ(eval::Evaluate(sc, cfg.reward, *pol, eo).summary.successes, 0);  // the 6 s training scenario: none
  EXPECT_NE(Slurp(opt.out_dir + "/config.yaml").find("  scenario: \"" + easy + "\""), std::string::npos);
  const TrainConfig back = ParseTrainConfig(Slurp(opt.out_dir + "/config.yaml"), "back", "brnn");
  EXPECT_EQ(back.validation.scenario, easy);

  cfg.validation.scenario = std::string(UAVP_SOURCE_DIR) + "/scenarios/5v2.yaml";
  opt.out_dir = dir + "/other_teams";
  try {
    Train(sc, cfg, opt);
    ADD_FAILURE() << "a 5v2 validation scenario for a 3v1 run was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("validation.scenario = "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("has 5v2, must have the training scenario's teams"), std::string::npos)
        << e.what();
  }
  try {
    ParseTrainConfig("validation: {scenario: 'a\"b.yaml'}\n", "t.yaml", "brnn");
    ADD_FAILURE() << "a quote in validation.scenario was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml: validation.scenario"), std::string::npos) << e.what();
  }
}

// Stop when good (validation.until_success): training ends at the first validation at or above the target,
// target.json records where (its env steps are those of metrics.csv at that episode), policy.pt is that policy,
// and resuming the finished run changes nothing. wall_time.csv has one increasing row per episode.
TEST(TrainTest, UntilSuccessStopsAtTheFirstValidationThatReachesTheTarget) {
  torch::set_num_threads(1);
  const env::Scenario sc = LoadSc("3v1_fan");
  TrainConfig cfg = TinyConfig("brnn");
  cfg.residual_on_intercept = true;  // lead pursuit flies the pursuers: validation captures from the start
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  cfg.validation.until_success = 0.5;
  cfg.checkpoint_every_episodes = 100;
  TrainOptions opt;
  opt.episodes = 400;
  opt.seed = 3;
  opt.out_dir = TempDir("until_a");
  const TrainResult a = Train(sc, cfg, opt);
  ASSERT_TRUE(a.reached_target);
  EXPECT_LT(a.episodes_done, 400);
  EXPECT_EQ(a.target_episode, a.episodes_done);
  EXPECT_GE(a.best_successes, 4);
  const std::string target = Slurp(opt.out_dir + "/target.json");
  EXPECT_NE(target.find("\"episode\": " + std::to_string(a.target_episode)), std::string::npos) << target;
  EXPECT_NE(target.find("\"env_steps\": " + std::to_string(a.target_env_steps)), std::string::npos) << target;
  const std::vector<report::TrainingLogRow> rows = report::ReadTrainingLog(opt.out_dir + "/metrics.csv");
  ASSERT_EQ(static_cast<int>(rows.size()), a.episodes_done);
  EXPECT_EQ(rows.back().env_steps, a.target_env_steps);
  EXPECT_EQ(a.target_env_steps, a.env_steps * cfg.num_envs);
  EXPECT_GT(a.target_wall_s, 0);
  EXPECT_EQ(Slurp(opt.out_dir + "/policy.pt"), Slurp(opt.out_dir + "/policy_best.pt"));
  // wall_time.csv: header plus one row per episode, wall time not decreasing.
  std::istringstream wall(Slurp(opt.out_dir + "/wall_time.csv"));
  std::string line;
  std::getline(wall, line);
  EXPECT_EQ(line, "episode,wall_s");
  int n = 0;
  double last = 0;
  for (int e; std::getline(wall, line); ++n) {
    double w = -1;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf", &e, &w), 2) << line;
    EXPECT_EQ(e, n + 1);
    EXPECT_GE(w, last);
    last = w;
  }
  EXPECT_EQ(n, a.episodes_done);
  // Resuming the finished run: nothing more is trained.
  const std::string metrics = Slurp(opt.out_dir + "/metrics.csv");
  TrainOptions again = opt;
  again.resume = true;
  const TrainResult b = Train(sc, cfg, again);
  EXPECT_TRUE(b.reached_target);
  EXPECT_EQ(b.episodes_done, a.episodes_done);
  EXPECT_EQ(b.target_env_steps, a.target_env_steps);
  EXPECT_EQ(Slurp(opt.out_dir + "/metrics.csv"), metrics);
  // The same run without a target trains on past that episode (the target changes nothing before it).
  TrainConfig full = cfg;
  full.validation.until_success = 0;
  TrainOptions fo = opt;
  fo.episodes = a.episodes_done + 4;
  fo.out_dir = TempDir("until_full");
  Train(sc, full, fo);
  const std::vector<report::TrainingLogRow> frows = report::ReadTrainingLog(fo.out_dir + "/metrics.csv");
  ASSERT_GT(frows.size(), rows.size());
  for (size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(frows[k].env_steps, rows[k].env_steps) << k;
  // The target needs validation.
  TrainConfig bad = cfg;
  bad.validation.every_episodes = 0;
  std::string err;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("validation.until_success"), std::string::npos) << err;
  EXPECT_THROW(ParseTrainConfig("validation: {until_success: 0.9}\n", "t.yaml", "brnn"), InputError);
  EXPECT_THROW(ParseTrainConfig("validation: {every_episodes: 10, until_success: 1.5}\n", "t.yaml", "brnn"),
               InputError);
}

// A policy's actions on a few freshly reset envs (residual policies read the env state).
std::vector<float> EnvActions(const std::string& path, const env::Scenario& sc) {
  auto pol = LoadPolicyFile(path, sc);
  const env::RewardConfig reward;
  LiveEnvs live(sc, &reward, 3, 7);
  return live.PolicyActions(*pol);
}

TEST(TrainTest, ResidualTrainingResumesExactly) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  TrainConfig cfg = TinyConfig("brnn");
  cfg.residual_on_heuristic = true;
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  TrainOptions opt;
  opt.episodes = 8;
  opt.seed = 3;
  opt.out_dir = TempDir("residual_a");
  Train(sc, cfg, opt);
  EXPECT_TRUE(ReadPolicyHeader(opt.out_dir + "/policy.pt").residual_on_heuristic);
  EXPECT_NE(Slurp(opt.out_dir + "/config.yaml").find("residual_on_heuristic: true"), std::string::npos);
  TrainOptions part = opt;
  StopAndResume(sc, cfg, &part, "residual_part", 4);
  EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
  EXPECT_EQ(EnvActions(part.out_dir + "/policy.pt", sc), EnvActions(opt.out_dir + "/policy.pt", sc));
  // Not the same run as without the residual (the flag reaches the envs).
  TrainConfig plain = cfg;
  plain.residual_on_heuristic = false;
  TrainOptions popt = opt;
  popt.out_dir = TempDir("residual_plain");
  Train(sc, plain, popt);
  EXPECT_NE(Slurp(popt.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
}

// residual_on: voronoi at scale 0.5 (the generic residual path): recorded, resumes exactly, changes the run.
TEST(TrainTest, ResidualOnVoronoiTrainingResumesExactly) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  TrainConfig cfg = TinyConfig("brnn");
  cfg.residual_on = "voronoi";
  cfg.residual_scale = 0.5;
  cfg.validation.every_episodes = 4;
  cfg.validation.episodes = 8;
  cfg.validation.seed = 11;
  TrainOptions opt;
  opt.episodes = 8;
  opt.seed = 3;
  opt.out_dir = TempDir("residual_vor_a");
  Train(sc, cfg, opt);
  EXPECT_EQ(ReadPolicyHeader(opt.out_dir + "/policy.pt").residual_on, "voronoi");
  EXPECT_EQ(ReadPolicyHeader(opt.out_dir + "/policy.pt").residual_scale, 0.5);
  EXPECT_NE(Slurp(opt.out_dir + "/config.yaml").find("residual_on: \"voronoi\""), std::string::npos);
  TrainOptions part = opt;
  StopAndResume(sc, cfg, &part, "residual_vor_part", 4);
  EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
  EXPECT_EQ(EnvActions(part.out_dir + "/policy.pt", sc), EnvActions(opt.out_dir + "/policy.pt", sc));
  TrainConfig other = cfg;
  other.residual_scale = 1.0;
  TrainOptions oopt = opt;
  oopt.out_dir = TempDir("residual_vor_scale1");
  Train(sc, other, oopt);
  EXPECT_NE(Slurp(oopt.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv"));
}

// twin_critic (clipped double Q): both critics and their optimisers are in the checkpoint (an interrupted run
// resumes to the same weights), and the second critic changes the run.
TEST(TrainTest, TwinCriticTrainingResumesExactlyAndDiffers) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  for (const std::string algo : {"brnn", "maddpg"}) {
    TrainConfig cfg = TinyConfig(algo);
    cfg.twin_critic = true;
    TrainOptions opt;
    opt.episodes = 8;
    opt.seed = 4;
    opt.out_dir = TempDir("twin_a_" + algo);
    const TrainResult a = Train(sc, cfg, opt);
    ASSERT_GT(a.updates, 0) << algo;
    EXPECT_NE(Slurp(opt.out_dir + "/config.yaml").find("twin_critic: true"), std::string::npos);
    TrainOptions part = opt;
    StopAndResume(sc, cfg, &part, "twin_part_" + algo, 4);
    EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv")) << algo;
    EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc)) << algo;
    TrainConfig single = cfg;
    single.twin_critic = false;
    TrainOptions so = opt;
    so.out_dir = TempDir("twin_single_" + algo);
    Train(sc, single, so);
    EXPECT_NE(PolicyActions(so.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc)) << algo;
    EXPECT_NE(Slurp(so.out_dir + "/config.yaml").find("twin_critic: false"), std::string::npos);
  }
}

// The replay learners' updates in independent pieces two at a time (--threads 2: the TD target beside the
// critics' forward, the critics' steps beside the actor's forward; with parallel_actor_critic the two halves):
// metrics, learner statistics and policy byte-identical with one thread and with two, overlapped or not,
// twin critics and message dropout included, and resumed.
TEST(TrainTest, SideBySideUpdatesDoNotDependOnTheThreadCount) {
  torch::set_num_threads(1);
  const env::Scenario sc = ShortScenario();
  struct Case {
    std::string algo;
    bool pac, twin;
    double dropout;
  };
  for (const Case& c : {Case{"brnn", true, false, 0}, Case{"maddpg", true, false, 0}, Case{"brnn", false, false, 0},
                        Case{"maddpg", false, false, 0}, Case{"brnn", false, true, 0.2}}) {
    for (const bool overlap : {true, false}) {
      TrainConfig cfg = TinyConfig(c.algo);
      cfg.parallel_actor_critic = c.pac;
      cfg.twin_critic = c.twin;
      cfg.message_dropout = c.dropout;
      cfg.overlap_updates = overlap;
      cfg.steps_per_update = 1;
      const std::string what = c.algo + (c.pac ? " pac" : "") + (c.twin ? " twin" : "") +
                               (overlap ? " overlapped" : " sequential");
      const std::string tag = c.algo + std::to_string(c.pac) + std::to_string(c.twin) + std::to_string(overlap);
      TrainOptions opt;
      opt.episodes = 10;
      opt.seed = 6;
      opt.env_threads = 1;
      opt.out_dir = TempDir("sbs_1_" + tag);
      const TrainResult a = Train(sc, cfg, opt);
      ASSERT_GE(a.updates, kReplayStatsEvery) << what;
      TrainOptions two = opt;
      two.env_threads = 2;
      two.out_dir = TempDir("sbs_2_" + tag);
      const TrainResult b = Train(sc, cfg, two);
      EXPECT_EQ(b.updates, a.updates) << what;
      EXPECT_EQ(Slurp(two.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv")) << what;
      EXPECT_EQ(Slurp(two.out_dir + "/learner.csv"), Slurp(opt.out_dir + "/learner.csv")) << what;
      EXPECT_EQ(PolicyActions(two.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc)) << what;
      EXPECT_EQ(Slurp(opt.out_dir + "/config.yaml").find("parallel_actor_critic: true") != std::string::npos, c.pac);
      if (overlap) {
        TrainOptions part = two;
        StopAndResume(sc, cfg, &part, "sbs_part_" + tag, 5);
        EXPECT_EQ(Slurp(part.out_dir + "/metrics.csv"), Slurp(opt.out_dir + "/metrics.csv")) << what;
        EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", sc), PolicyActions(opt.out_dir + "/policy.pt", sc)) << what;
      }
    }
  }
}

TEST(TrainTest, ResumeWithoutCheckpointIsInputError) {
  const env::Scenario sc = ShortScenario();
  TrainOptions opt;
  opt.episodes = 4;
  opt.out_dir = TempDir("nockpt");
  opt.resume = true;
  ExpectInputError([&] { Train(sc, TinyConfig("brnn"), opt); }, "checkpoint");
}

TEST(TrainTest, ResumeWithOtherSeedOrConfigIsInputError) {
  const env::Scenario sc = ShortScenario();
  TrainOptions opt;
  opt.episodes = 3;
  opt.seed = 1;
  opt.out_dir = TempDir("mismatch");
  Train(sc, TinyConfig("brnn"), opt);
  opt.episodes = 5;
  opt.resume = true;
  opt.seed = 2;
  ExpectInputError([&] { Train(sc, TinyConfig("brnn"), opt); }, "seed");
  opt.seed = 1;
  TrainConfig other = TinyConfig("brnn");
  other.gamma = 0.9;
  ExpectInputError([&] { Train(sc, other, opt); }, "config");
}

// A checkpoint that is truncated, not a checkpoint at all, or made for another algorithm or scenario: a
// one-line InputError naming the file, and the file is left as it was.
TEST(TrainTest, CorruptOrForeignCheckpointIsInputError) {
  const env::Scenario sc = ShortScenario();
  TrainOptions opt;
  opt.episodes = 3;
  opt.seed = 1;
  opt.out_dir = TempDir("bad_ckpt");
  Train(sc, TinyConfig("brnn"), opt);
  const std::string ckpt = opt.out_dir + "/checkpoint.pt";
  const std::string good = Slurp(ckpt);
  opt.episodes = 5;
  opt.resume = true;
  // Another algorithm and another scenario, with the right file.
  ExpectInputError([&] { Train(sc, TinyConfig("maddpg"), opt); }, "algo");
  env::Scenario five = LoadSc("5v2");
  five.time_limit_s = 6;
  ExpectInputError([&] { Train(five, TinyConfig("brnn"), opt); }, "scenario");
  // Truncated and garbage files.
  WriteFileAtomic(ckpt, good.substr(0, good.size() / 2));
  ExpectInputError([&] { Train(sc, TinyConfig("brnn"), opt); }, "checkpoint.pt");
  WriteFileAtomic(ckpt, "not a zip archive");
  ExpectInputError([&] { Train(sc, TinyConfig("brnn"), opt); }, "checkpoint.pt");
  EXPECT_EQ(Slurp(ckpt), "not a zip archive") << "a failed resume does not touch the checkpoint";
}

// Learning smoke test: on an easy 3v1 (short distances, large capture radius) a briefly trained BRNN policy
// captures clearly more often than its untrained initialisation. Thresholds are honest margins measured on
// this seed, not best cases.
TEST(TrainTest, BrnnLearnsOnEasyScenario) {
  torch::set_num_threads(1);
  env::Scenario sc = LoadSc("3v1_triangle");
  sc.init.distance_m = {500, 800};
  sc.capture_radius_m = 120;
  sc.time_limit_s = 30;
  TrainConfig cfg = DefaultTrainConfig("brnn");
  cfg.net = {32, 16};
  cfg.num_envs = 16;
  cfg.batch_size = 128;
  cfg.learning_starts = 500;
  cfg.critic_warmup_episodes = 10;
  cfg.noise_decay_episodes = 150;
  cfg.noise_start = 0.4;
  cfg.steps_per_update = 1;
  cfg.lr_actor = 1e-3;
  cfg.lr_critic = 2e-3;
  cfg.checkpoint_every_episodes = 1000;
  TrainOptions opt;
  opt.episodes = 200;
  opt.seed = 1;
  opt.out_dir = TempDir("smoke");
  Train(sc, cfg, opt);

  const std::string untrained = SaveUntrainedPolicy("brnn", sc, opt.out_dir + "/untrained.pt", 12345);
  eval::EvalOptions eo;
  eo.episodes = 200;
  eo.seed = 77;
  eo.threads = 1;
  const env::RewardConfig reward;
  const double before = eval::Evaluate(sc, reward, *LoadPolicyFile(untrained, sc), eo).summary.success_rate;
  const double after = eval::Evaluate(sc, reward, *LoadPolicyFile(opt.out_dir + "/policy.pt", sc), eo).summary.success_rate;
  std::printf("smoke: untrained success %.3f, trained success %.3f\n", before, after);
  EXPECT_GT(after, before + 0.2);
}

}  // namespace
}  // namespace uavpursuit::rl
