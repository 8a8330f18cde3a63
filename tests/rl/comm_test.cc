// Communication in the learners: decentralized evaluation of policy files on a channel, the comm_layer
// variants in configs and policy files, and message dropout in the BRNN-RL updates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/replay_buffer.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

std::string TempDir(const std::string& name) { return test::FreshTempDir("comm_test_" + name); }

env::Scenario LoadSc(const std::string& name) { return test::ShippedScenario(name); }

std::string ModelPath(const std::string& sc, const std::string& algo) {
  return std::string(UAVP_SOURCE_DIR) + "/models/" + sc + "/" + algo + "/policy.pt";
}

void ExpectInputError(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected InputError containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

// Flies `sc` from `seed` for up to `decisions` decisions while every pursuer is active, with the actions of
// `policy`, and returns them per decision. With `other`, an env of that scenario copy flies the same actions
// in lockstep and `other_actions` receives what the policy does on it.
std::vector<std::vector<float>> Fly(const env::Scenario& sc, policy::PursuerPolicy& policy, uint64_t seed,
                                    int decisions, const env::Scenario* other = nullptr,
                                    std::vector<std::vector<float>>* other_actions = nullptr) {
  const env::RewardConfig reward;
  env::PursuitEnv e(&sc, &reward), f(other ? other : &sc, &reward);
  e.Reset(seed);
  f.Reset(seed);
  const int N = sc.num_pursuers;
  std::vector<float> obs(static_cast<size_t>(N) * e.obs_dim()), a(N * env::kActionDim), r(N);
  std::vector<std::vector<float>> out;
  for (int d = 0; d < decisions && !e.done(); ++d) {
    bool all_active = true;
    for (int i = 0; i < N; ++i) all_active = all_active && e.state().status[i] == env::Status::kActive;
    if (!all_active) break;
    if (other) {
      const env::PursuitEnv* fs[] = {&f};
      f.Observe(obs.data());
      policy.Act(fs, 1, obs.data(), a.data());
      other_actions->push_back(a);
    }
    const env::PursuitEnv* es[] = {&e};
    e.Observe(obs.data());
    policy.Act(es, 1, obs.data(), a.data());
    out.push_back(a);
    e.Step(a.data(), r.data());
    if (other) f.Step(a.data(), r.data());
  }
  return out;
}

// A shipped BRNN-RL policy on a lossless channel (decentralized forward on the held messages) acts as on the
// perfect channel (single pass); on a channel that loses everything each pursuer acts alone and differently.
TEST(CommPolicyTest, LosslessChannelActsAsThePerfectOneAndTotalLossDiffers) {
  for (const std::string name : {"3v1_fan", "5v2"}) {
    const env::Scenario perfect = LoadSc(name);
    env::Scenario lossless = perfect, lost = perfect;
    lossless.comms = env::ParseCommsOverride("loss: 0", {}, "t");
    lost.comms = env::ParseCommsOverride("loss: 1", {}, "t");
    auto pol = LoadPolicyFile(ModelPath(name, "brnn"), perfect);
    std::vector<std::vector<float>> b, c;
    const auto a = Fly(perfect, *pol, 3, 40, &lossless, &b);
    Fly(perfect, *pol, 3, 1, &lost, &c);
    ASSERT_GT(a.size(), 10u) << name;
    ASSERT_EQ(a.size(), b.size()) << name;
    for (size_t d = 0; d < a.size(); ++d) {
      for (size_t k = 0; k < a[d].size(); ++k) ASSERT_NEAR(a[d][k], b[d][k], 1e-5f) << name << " d " << d << " k " << k;
    }
    ASSERT_EQ(c.size(), 1u);
    float diff = 0;
    for (size_t k = 0; k < c[0].size(); ++k) diff = std::max(diff, std::abs(c[0][k] - a[0][k]));
    EXPECT_GT(diff, 1e-4f) << name;
  }
}

// A policy file acts on late copies through its SentMessageCache (the projections computed when the copy was
// sent): on a jittered latency with losses (fallback last) its actions are those of a fresh clone (nothing
// cached, every copy encoded afresh) to float rounding, and an evaluation does not depend on the thread count
// (one cache per worker's clone; a stream per episode).
TEST(CommPolicyTest, LateCopiesFromTheCacheActAsEncodedAfresh) {
  env::Scenario sc = LoadSc("5v2");
  sc.comms = env::ParseCommsOverride("loss: 0.2, latency_s: [0.25, 0.75]", {}, "t");
  auto pol = LoadPolicyFile(ModelPath("5v2", "brnn"), sc);
  const env::RewardConfig reward;
  env::PursuitEnv e(&sc, &reward);
  e.Reset(11);
  const int N = sc.num_pursuers;
  std::vector<float> obs(static_cast<size_t>(N) * e.obs_dim()), a(N * env::kActionDim), fresh(a.size()), r(N);
  int decisions = 0;
  for (; decisions < 60 && !e.done(); ++decisions) {
    const env::PursuitEnv* es[] = {&e};
    e.Observe(obs.data());
    pol->Act(es, 1, obs.data(), a.data());
    pol->Clone()->Act(es, 1, obs.data(), fresh.data());
    for (size_t k = 0; k < a.size(); ++k) ASSERT_NEAR(a[k], fresh[k], 1e-5f) << "decision " << decisions << " k " << k;
    e.Step(a.data(), r.data());
  }
  EXPECT_GT(decisions, 30);
  eval::EvalOptions opt;
  opt.episodes = 6;
  opt.seed = 5;
  opt.unit_size = 2;
  opt.threads = 1;
  const eval::EvalRun one = eval::Evaluate(sc, reward, *pol, opt);
  opt.threads = 2;
  const eval::EvalRun two = eval::Evaluate(sc, reward, *pol, opt);
  ASSERT_EQ(one.episodes.size(), two.episodes.size());
  for (size_t k = 0; k < one.episodes.size(); ++k) {
    EXPECT_EQ(one.episodes[k].stats.outcome, two.episodes[k].stats.outcome) << k;
    EXPECT_EQ(one.episodes[k].stats.decisions, two.episodes[k].stats.decisions) << k;
    EXPECT_EQ(one.episodes[k].stats.team_reward, two.episodes[k].stats.team_reward) << k;
  }
}

TEST(CommPolicyTest, ShippedPoliciesAreBiGru) {
  for (const std::string name : {"3v1_fan", "3v1_triangle", "5v2"}) {
    EXPECT_EQ(ReadPolicyHeader(ModelPath(name, "brnn")).net.comm, nn::CommLayer::kBiGru) << name;
  }
}

TEST(CommPolicyTest, EveryCommLayerRoundTripsThroughAPolicyFile) {
  const env::Scenario sc = LoadSc("3v1_fan");
  env::Scenario lossy = sc;
  lossy.comms = env::ParseCommsOverride("loss: 0.5", {}, "t");
  const std::string dir = TempDir("variants");
  const int N = sc.num_pursuers, D = env::ObservationDim(N, sc.num_evaders);
  for (const nn::CommLayer comm : {nn::CommLayer::kBiGru, nn::CommLayer::kMean, nn::CommLayer::kNone}) {
    SCOPED_TRACE(nn::CommLayerName(comm));
    TrainConfig cfg = DefaultTrainConfig("brnn");
    cfg.net.comm = comm;
    Rng rng(3);
    auto learner = MakeLearner(cfg, N, sc.num_evaders, rng);
    const std::string path = dir + "/" + nn::CommLayerName(comm) + ".pt";
    SavePolicyFile(path, {"brnn", sc.name, N, sc.num_evaders, D, cfg.net}, learner->actor());
    EXPECT_EQ(ReadPolicyHeader(path).net.comm, comm);
    auto pol = LoadPolicyFile(path, sc);
    std::vector<float> obs(5 * N * D), got(5 * N * 3);
    Rng orng(1);
    for (float& x : obs) x = static_cast<float>(orng.Uniform(-1, 1));
    const torch::Tensor want = learner->Act(torch::from_blob(obs.data(), {5, N, D}, torch::kFloat32)).contiguous();
    pol->Act(nullptr, 5, obs.data(), got.data());
    for (size_t k = 0; k < got.size(); ++k) ASSERT_EQ(got[k], want.data_ptr<float>()[k]) << k;
    // The decentralized path runs for each variant on a lossy channel.
    auto lossy_pol = LoadPolicyFile(path, lossy);
    EXPECT_FALSE(Fly(lossy, *lossy_pol, 2, 5).empty());
  }
}

TEST(CommConfigTest, CommLayerAndMessageDropoutKeys) {
  TrainConfig c = DefaultTrainConfig("brnn");
  EXPECT_EQ(c.net.comm, nn::CommLayer::kBiGru);
  EXPECT_EQ(c.message_dropout, 0.0);
  c.net.comm = nn::CommLayer::kMean;
  c.message_dropout = 0.25;
  const std::string y = TrainConfigToYaml(c);
  EXPECT_NE(y.find("comm_layer: mean"), std::string::npos);
  const TrainConfig back = ParseTrainConfig(y, "rt.yaml", "brnn");
  EXPECT_EQ(back.net.comm, nn::CommLayer::kMean);
  EXPECT_EQ(back.message_dropout, 0.25);
  EXPECT_EQ(ParseTrainConfig("comm_layer: none\n", "x.yaml", "brnn").net.comm, nn::CommLayer::kNone);
  EXPECT_NE(y.find("message_dropout: 0.25"), std::string::npos);
  // At their defaults the keys are not written (resolved texts of older configs are unchanged), and a text
  // that spells the defaults out is the same configuration.
  const std::string d = TrainConfigToYaml(DefaultTrainConfig("brnn"));
  EXPECT_EQ(d.find("comm_layer"), std::string::npos);
  EXPECT_EQ(d.find("message_dropout"), std::string::npos);
  EXPECT_EQ(CanonicalTrainConfigYaml("gamma: 0.99\n", "a.yaml", "brnn"),
            CanonicalTrainConfigYaml("comm_layer: bigru\nmessage_dropout: 0\n", "b.yaml", "brnn"));
  ExpectInputError([] { ParseTrainConfig("comm_layer: ring\n", "bad.yaml", "brnn"); }, "bad.yaml: comm_layer");
  ExpectInputError([] { ParseTrainConfig("message_dropout: 1\n", "bad.yaml", "brnn"); }, "message_dropout");
  ExpectInputError([] { ParseTrainConfig("message_dropout: -0.1\n", "bad.yaml", "brnn"); }, "message_dropout");
  TrainConfig m = DefaultTrainConfig("maddpg");
  m.message_dropout = 0.5;
  Rng rng(1);
  ExpectInputError([&] { MakeLearner(m, 3, 1, rng); }, "message_dropout");
}

// ---- message dropout ----

Batch RandomBatch(int B, int N, int D, uint64_t seed) {
  Rng r(seed);
  auto fill = [&r](std::vector<int64_t> shape) {
    int64_t n = 1;
    for (int64_t s : shape) n *= s;
    std::vector<float> v(static_cast<size_t>(n));
    for (float& x : v) x = static_cast<float>(r.Uniform(-1, 1));
    return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
  };
  Batch b;
  b.obs = fill({B, N, D});
  b.obs.select(2, kAliveFeature).fill_(1.0);
  b.next_obs = fill({B, N, D});
  b.next_obs.select(2, kAliveFeature).fill_(1.0);
  b.act = fill({B, N, 3});
  b.rew = fill({B, N});
  b.terminated = torch::zeros({B});
  return b;
}

// Actor and critic weights after three updates with `p`.
std::vector<torch::Tensor> WeightsAfterUpdates(double p, uint64_t dropout_seed) {
  TrainConfig cfg = DefaultTrainConfig("brnn");
  cfg.message_dropout = p;
  Rng rng(7);
  auto learner = MakeOffPolicyLearner(cfg, 4, 1, rng, {1, 2, dropout_seed});
  const int D = env::ObservationDim(4, 1);
  for (int u = 0; u < 3; ++u) learner->Update(RandomBatch(32, 4, D, 10 + u), true, 1.0, u);
  std::vector<torch::Tensor> w;
  for (const auto& t : learner->actor().parameters()) w.push_back(t.detach().clone());
  return w;
}

bool Same(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!torch::equal(a[i], b[i])) return false;
  return true;
}

TEST(MessageDropoutTest, UpdatesAreSeededAndDropoutChangesThem) {
  const auto off = WeightsAfterUpdates(0, 3), off_other_seed = WeightsAfterUpdates(0, 99);
  EXPECT_TRUE(Same(off, off_other_seed)) << "p = 0 draws nothing";
  const auto on = WeightsAfterUpdates(0.5, 3), on_again = WeightsAfterUpdates(0.5, 3);
  EXPECT_TRUE(Same(on, on_again));
  EXPECT_FALSE(Same(on, off));
  EXPECT_FALSE(Same(on, WeightsAfterUpdates(0.5, 4)));
}

// Trains 8 short episodes straight and interrupted after 4 + resumed: the same run (metrics and policy).
void ExpectResumeExact(const env::Scenario& sc, const TrainConfig& cfg, const std::string& name) {
  torch::set_num_threads(1);
  TrainOptions opt;
  opt.episodes = 8;
  opt.seed = 4;
  opt.out_dir = TempDir(name + "_full");
  const TrainResult full = Train(sc, cfg, opt);
  ASSERT_GT(full.updates, 0);
  TrainOptions part = opt;
  part.out_dir = TempDir(name + "_part");
  part.stop_after_episodes = 4;
  Train(sc, cfg, part);
  part.stop_after_episodes = 0;
  part.resume = true;
  Train(sc, cfg, part);
  EXPECT_EQ(ReadFile(part.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv"));
  auto a = LoadPolicyFile(part.out_dir + "/policy.pt", sc), b = LoadPolicyFile(opt.out_dir + "/policy.pt", sc);
  EXPECT_EQ(Fly(sc, *a, 5, 20), Fly(sc, *b, 5, 20));
}

TrainConfig Tiny() {
  TrainConfig cfg = DefaultTrainConfig("brnn");
  cfg.net = {16, 8};
  cfg.num_envs = 2;
  cfg.batch_size = 32;
  cfg.replay_capacity = 3000;
  cfg.learning_starts = 64;
  cfg.critic_warmup_episodes = 2;
  cfg.checkpoint_every_episodes = 4;
  return cfg;
}

env::Scenario Short() {
  env::Scenario sc = LoadSc("3v1_triangle");
  sc.time_limit_s = 6;
  return sc;
}

// Curriculum over the evader's speed (curriculum.evader_speed_start): the runs differ from the same run
// without it (the envs fly the slower evaders), an interrupted run resumes to the same run mid-ramp, and a
// start outside (0, 1] is refused with one line.
TEST(CurriculumTest, EvaderSpeedRampChangesTheRunAndResumesExactly) {
  torch::set_num_threads(1);
  TrainConfig cfg = Tiny();
  cfg.curriculum = {true, 1.0, 6};
  cfg.curriculum.evader_speed_start = 0.5;
  ExpectResumeExact(Short(), cfg, "speed_ramp");
  TrainOptions opt;
  opt.episodes = 4;
  opt.seed = 4;
  opt.out_dir = TempDir("speed_ramp_on");
  Train(Short(), cfg, opt);
  TrainConfig off = cfg;
  off.curriculum.evader_speed_start = 1.0;
  TrainOptions opt_off = opt;
  opt_off.out_dir = TempDir("speed_ramp_off");
  Train(Short(), off, opt_off);
  EXPECT_NE(ReadFile(opt.out_dir + "/metrics.csv"), ReadFile(opt_off.out_dir + "/metrics.csv"));
  // The distance part at start_fraction 1 and the speed part at 1: the run without any curriculum, bit for bit.
  TrainConfig none = off;
  none.curriculum.enabled = false;
  TrainOptions opt_none = opt;
  opt_none.out_dir = TempDir("speed_ramp_none");
  Train(Short(), none, opt_none);
  EXPECT_EQ(ReadFile(opt_off.out_dir + "/metrics.csv"), ReadFile(opt_none.out_dir + "/metrics.csv"));
  for (const char* v : {"1.5", "0"})
    ExpectInputError(
        [&] {
          ParseTrainConfig(std::string("curriculum: {enabled: true, evader_speed_start: ") + v + "}\n", "b.yaml", "brnn");
        },
        "evader_speed_start");
}

// A success-gated speed ramp holds the evaders slow while the pursuers fail: a different run from the
// ramp by episodes (the tiny runs capture little, so the gate stays mostly shut), and it resumes exactly
// (the count is recomputed from the checkpoint's metrics).
TEST(CurriculumTest, SuccessGatedRampChangesTheRunAndResumesExactly) {
  torch::set_num_threads(1);
  TrainConfig cfg = Tiny();
  cfg.curriculum = {true, 1.0, 6};
  cfg.curriculum.evader_speed_start = 0.5;
  cfg.curriculum.success_gate = 0.5;
  cfg.curriculum.gate_window = 3;
  ExpectResumeExact(Short(), cfg, "gated_ramp");
  TrainConfig by_episodes = cfg;
  by_episodes.curriculum.success_gate = 0;
  TrainOptions a, b;
  a.episodes = b.episodes = 8;
  a.seed = b.seed = 4;
  a.out_dir = TempDir("gated_ramp_on");
  b.out_dir = TempDir("gated_ramp_off");
  Train(Short(), cfg, a);
  Train(Short(), by_episodes, b);
  EXPECT_NE(ReadFile(a.out_dir + "/metrics.csv"), ReadFile(b.out_dir + "/metrics.csv"));
}

// The dropout stream is in the checkpoint: an interrupted run resumes to the same run.
TEST(MessageDropoutTest, TrainingResumesExactly) {
  TrainConfig cfg = Tiny();
  cfg.message_dropout = 0.3;
  ExpectResumeExact(Short(), cfg, "dropout");
}

// On a lossy channel the rollouts act decentralized (each pursuer on the messages it holds); still exact.
TEST(CommTrainTest, DecentralizedRolloutsOnALossyChannelResumeExactly) {
  env::Scenario sc = Short();
  sc.comms = env::ParseCommsOverride("loss: 0.3", {}, "t");
  ExpectResumeExact(sc, Tiny(), "lossy");
}

// held_message_updates: the replay keeps the (stale, lossy) messages each pursuer acted on, and the checkpoint
// keeps them, so the interrupted run resumes to the same run.
TEST(CommTrainTest, HeldMessageUpdatesResumeExactly) {
  env::Scenario sc = Short();
  sc.comms = env::ParseCommsOverride("loss: 0.3, latency_s: 0.5", {}, "t");
  TrainConfig cfg = Tiny();
  cfg.held_message_updates = true;
  ExpectResumeExact(sc, cfg, "held");
}

// The option changes what the actor is updated on: the same run with and without it gives other policies,
// and the replay holds the messages with their mask (own message always held).
TEST(CommTrainTest, HeldMessageUpdatesChangeTheActorUpdate) {
  torch::set_num_threads(1);
  env::Scenario sc = Short();
  sc.comms = env::ParseCommsOverride("loss: 0.6, latency_s: 0.5", {}, "t");
  auto train = [&](bool held, const std::string& name) {
    TrainConfig cfg = Tiny();
    cfg.held_message_updates = held;
    TrainOptions opt;
    opt.episodes = 8;
    opt.seed = 4;
    opt.out_dir = TempDir(name);
    EXPECT_GT(Train(sc, cfg, opt).updates, 0);
    return LoadPolicyFile(opt.out_dir + "/policy.pt", sc);
  };
  auto off = train(false, "held_off"), on = train(true, "held_on");
  EXPECT_NE(Fly(sc, *off, 5, 20), Fly(sc, *on, 5, 20));

  ReplayBuffer rb(16, 3, env::ObservationDim(3, 1), 1);
  rb.KeepMessages(2);
  std::vector<float> o(3 * env::ObservationDim(3, 1), 0.5f), a(9), r(3), t(1), m(3 * 3 * 2), k(9, 0.0f);
  for (size_t i = 0; i < m.size(); ++i) m[i] = static_cast<float>(i);
  for (int i = 0; i < 3; ++i) k[i * 3 + i] = 1.0f;
  k[1] = 1.0f;  // receiver 0 holds sender 1
  rb.Add(1, o.data(), a.data(), r.data(), o.data(), t.data(), m.data(), k.data());
  const Batch b = rb.Sample(2);
  ASSERT_TRUE(b.msgs.defined());
  EXPECT_EQ(b.msgs.sizes(), (std::vector<int64_t>{2, 3, 3, 2}));
  EXPECT_EQ(b.msgs[1][2][1][1].item<float>(), 2 * 3 * 2 + 1 * 2 + 1);
  EXPECT_EQ(b.mask[0].sum().item<float>(), 4.0f);
}

TEST(CommTrainTest, HeldMessageUpdatesRefusedWhereTheyMeanNothing) {
  TrainConfig cfg = Tiny();
  cfg.held_message_updates = true;
  TrainOptions opt;
  opt.episodes = 2;
  opt.out_dir = TempDir("held_refused");
  ExpectInputError([&] { Train(Short(), cfg, opt); }, "held_message_updates: true needs a channel");
  env::Scenario lossy = Short();
  lossy.comms = env::ParseCommsOverride("loss: 0.3", {}, "t");
  TrainConfig m = DefaultTrainConfig("maddpg");
  m.held_message_updates = true;
  m.num_envs = 2;
  ExpectInputError([&] { Train(lossy, m, opt); }, "held_message_updates: maddpg has no communication layer");
  ExpectInputError([&] { CanonicalTrainConfigYaml("held_message_updates: true\n", "p.yaml", "mappo_brnn"); },
                   "held_message_updates");
  EXPECT_NE(CanonicalTrainConfigYaml("held_message_updates: true\n", "b.yaml", "brnn").find("held_message_updates: true"),
            std::string::npos);
  EXPECT_EQ(CanonicalTrainConfigYaml("gamma: 0.99\n", "b.yaml", "brnn").find("held_message_updates"), std::string::npos);
}

}  // namespace
}  // namespace uavpursuit::rl
