// MAPPO (rl/mappo.h): the squashed Gaussian's log-density against a numerical one, GAE against a hand-computed
// rollout (terminated vs truncated vs a lost pursuer), the value normalizer, config rules (overlap_updates and
// the ppo: keys), resume-exactly and thread-count determinism of training (both actors, the BRNN one also
// decentralized over a lossy channel), policy-file round trips, and a learning smoke test.
#include "uavpursuit/rl/mappo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/report/learner_log.h"
#include "uavpursuit/rl/learned_method.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"
#include "../test_util.h"

namespace uavpursuit::rl {
namespace {

std::string TempDir(const std::string& name) { return test::FreshTempDir("mappo_test_" + name); }

env::Scenario LoadSc(const std::string& name) { return test::ShippedScenario(name); }

env::Scenario ShortScenario() {
  env::Scenario sc = LoadSc("3v1_triangle");
  sc.time_limit_s = 6;  // 24 decisions: every episode ends by truncation or capture
  return sc;
}

// Small and fast: 2 envs, rollouts of 8 steps (a checkpoint lands inside a rollout), 2 epochs x 2 minibatches.
TrainConfig TinyConfig(const std::string& algo) {
  TrainConfig c = DefaultTrainConfig(algo);
  c.net = {16, 8};
  c.num_envs = 2;
  c.ppo.rollout_steps = 8;
  c.ppo.epochs = 2;
  c.ppo.minibatches = 2;
  c.checkpoint_every_episodes = 4;
  return c;
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

TEST(MappoTest, SquashedLogProbMatchesNumericalDensity) {
  // Density of a = tanh(u), u ~ N(mu, sigma^2) per component: P(a in [a0 - h, a0 + h]) / 2h from the normal CDF.
  const std::vector<double> mu{0.3, -1.2, 2.0}, log_std{-0.5, 0.2, -1.0}, a{0.4, -0.95, 0.97};
  const double h = 1e-5;
  double log_num = 0;
  for (size_t k = 0; k < 3; ++k) {
    const double s = std::exp(log_std[k]);
    const double p = NormalCdf((std::atanh(a[k] + h) - mu[k]) / s) - NormalCdf((std::atanh(a[k] - h) - mu[k]) / s);
    log_num += std::log(p / (2 * h));
  }
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  std::vector<double> u(3);
  for (size_t k = 0; k < 3; ++k) u[k] = std::atanh(a[k]);
  const torch::Tensor ut = torch::tensor(u, opts).view({1, 3}), mt = torch::tensor(mu, opts).view({1, 3});
  const double lp = SquashedGaussianLogProb(ut, mt, torch::tensor(log_std, opts)).item<double>();
  EXPECT_NEAR(lp, log_num, 1e-4);
  // Without the change of variables it would be off by sum log(1 - a^2) (about 5.3 here).
  double jac = 0;
  for (double x : a) jac += std::log(1 - x * x);
  EXPECT_GT(std::abs(jac), 1.0);
  // Finite far in the tails, where 1 - tanh(u)^2 underflows in float.
  const torch::Tensor far = torch::full({1, 3}, 30.0f);
  EXPECT_TRUE(std::isfinite(SquashedGaussianLogProb(far, torch::zeros({1, 3}), torch::zeros({3})).item<double>()));
}

TEST(MappoTest, ActSamplesTheSquashedGaussianItReports) {
  const env::Scenario sc = LoadSc("3v1_fan");
  for (const std::string algo : {"mappo", "mappo_brnn"}) {
    TrainConfig cfg = DefaultTrainConfig(algo);
    Rng init(3);
    auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {1, 2});
    const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
    const torch::Tensor obs = torch::rand({5, sc.num_pursuers, D});
    const ActOutput det = learner->Act(obs, TrainClock{}, false);
    const ActOutput a = learner->Act(obs, TrainClock{}, true);
    ASSERT_TRUE(a.pre_squash.defined() && a.log_prob.defined()) << algo;
    EXPECT_TRUE(torch::equal(a.actions, torch::tanh(a.pre_squash))) << algo;
    EXPECT_EQ(a.log_prob.sizes(), (std::vector<int64_t>{5, sc.num_pursuers})) << algo;
    // Deterministic: the squashed mean (in the box), no sample; exploring: around it with std exp(init_log_std).
    EXPECT_FALSE(det.pre_squash.defined()) << algo;
    EXPECT_LT(det.actions.abs().max().item<float>(), 1.0f) << algo;
    const double spread = (a.pre_squash - torch::atanh(det.actions)).std().item<double>();
    EXPECT_NEAR(spread, std::exp(cfg.ppo.init_log_std), 0.25 * std::exp(cfg.ppo.init_log_std)) << algo;
    const torch::Tensor logstd = torch::full({3}, cfg.ppo.init_log_std);
    EXPECT_TRUE(torch::allclose(a.log_prob, SquashedGaussianLogProb(a.pre_squash, torch::atanh(det.actions), logstd),
                                1e-4, 1e-3))
        << algo;
  }
}

TEST(MappoTest, GaeMatchesAHandComputedRollout) {
  // 3 steps, 2 envs x 2 pursuers. Env 0 terminates at t = 1, env 1 is truncated at t = 1 (bootstrap 0.6);
  // pursuer 1 of env 0 is lost at t = 0. Rewards 1, 2, 0.5 and values 0.5, 0.4, 0.3 for every agent; the
  // last step bootstraps 0.7.
  GaeInput in;
  in.T = 3, in.M = 4, in.E = 2;
  for (int t = 0; t < 3; ++t) {
    for (int m = 0; m < 4; ++m) {
      in.reward.push_back(std::vector<float>{1, 2, 0.5f}[t]);
      in.value.push_back(std::vector<float>{0.5f, 0.4f, 0.3f}[t]);
      in.boot_value.push_back(t == 2 ? 0.7f : (t == 1 && m >= 2 ? 0.6f : 99.0f));  // 99: must not be read
      in.alive_next.push_back(m == 1 ? 0.0f : 1.0f);
    }
    in.terminated.insert(in.terminated.end(), {t == 1 ? 1.0f : 0.0f, 0.0f});
    in.truncated.insert(in.truncated.end(), {0.0f, t == 1 ? 1.0f : 0.0f});
  }
  std::vector<float> adv, ret;
  ComputeGae(in, 0.9, 0.5, &adv, &ret);
  // By hand (gamma 0.9, lambda 0.5):
  //  t = 2 (not done, bootstrap 0.7): delta = 0.5 + 0.9 * 0.7 - 0.3 = 0.83 = A_2.
  //  env 0, t = 1 terminated: A_1 = 2 - 0.4 = 1.6; t = 0: delta = 1 + 0.9 * 0.4 - 0.5 = 0.86, A_0 = 0.86 + 0.45 * 1.6.
  //  env 1, t = 1 truncated: A_1 = 2 + 0.9 * 0.6 - 0.4 = 2.14 (no chain into the next episode); A_0 = 0.86 + 0.45 * 2.14.
  //  the lost pursuer: no future at any step: A_t = r_t - V_t.
  const std::vector<float> want_adv{1.58f, 0.5f, 1.823f, 1.823f,  // t = 0: (e0 p0), (e0 p1), (e1 p0), (e1 p1)
                                    1.6f,  1.6f, 2.14f,  2.14f,   // t = 1
                                    0.83f, 0.2f, 0.83f,  0.83f};  // t = 2
  ASSERT_EQ(adv.size(), want_adv.size());
  for (size_t k = 0; k < adv.size(); ++k) {
    EXPECT_NEAR(adv[k], want_adv[k], 1e-5) << k;
    EXPECT_NEAR(ret[k], want_adv[k] + in.value[k], 1e-5) << k;
  }
}

TEST(MappoTest, ValueNormalizerIsTheDebiasedRunningMeanAndStd) {
  ValueNormalizer n;
  EXPECT_DOUBLE_EQ(n.stddev(), 0.1);  // variance floor 1e-2
  n.Update(3.0, 9.0 + 4.0);  // mean 3, std 2
  EXPECT_NEAR(n.mean(), 3.0, 1e-9);
  EXPECT_NEAR(n.stddev(), 2.0, 1e-6);
  n.Update(5.0, 25.0 + 4.0);
  EXPECT_NEAR(n.mean(), 4.0, 1e-4);  // beta ~ 1: the two batches weigh alike
  ValueNormalizer m;
  m.set_state(n.state());
  EXPECT_EQ(m.mean(), n.mean());
}

TEST(MappoTest, ConfigRulesNameFileKeyAndRule) {
  auto message = [](const std::string& yaml, const std::string& algo) {
    try {
      ParseTrainConfig(yaml, "t.yaml", algo);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("overlap_updates: true\n", "mappo").find("t.yaml: overlap_updates = true: must be false"),
            std::string::npos);
  EXPECT_NE(message("ppo: {clip: 0}\n", "mappo_brnn").find("t.yaml: ppo.clip = 0: must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(message("ppo: {epochs: 3, typo: 1}\n", "mappo").find("typo"), std::string::npos);
  EXPECT_NE(message("ppo: {epochs: 3}\n", "brnn").find("t.yaml: ppo"), std::string::npos);
  EXPECT_NE(message("num_envs: 2\nppo: {rollout_steps: 2, minibatches: 5}\n", "mappo").find("ppo.minibatches = 5"),
            std::string::npos);
  EXPECT_NE(message("message_dropout: 0.2\n", "mappo_brnn").find("message_dropout"), std::string::npos);
  EXPECT_NE(message("parallel_actor_critic: true\n", "mappo").find("t.yaml: parallel_actor_critic = true: must be false"),
            std::string::npos);
  // A replay learner's key is refused unless at its default (which a resolved config carries): it would do nothing.
  EXPECT_NE(message("tau: 0.02\n", "mappo").find("t.yaml: tau = 0.02: a setting of the replay learners, not of mappo"),
            std::string::npos);
  EXPECT_NE(message("huber: false\n", "mappo_brnn").find("t.yaml: huber = false: a setting of the replay learners"),
            std::string::npos);
  const TrainConfig d = DefaultTrainConfig("mappo");
  EXPECT_EQ(message("batch_size: " + std::to_string(d.batch_size) + "\n", "mappo"), "no error");
  EXPECT_EQ(message("batch_size: 8\n", "brnn"), "no error");
  // A stored config (a checkpoint's, a study's resolved one) of an older version may carry one: set back to its
  // default, so the run still continues.
  EXPECT_NE(CanonicalTrainConfigYaml("batch_size: 8\n", "stored", "mappo").find("batch_size: " + std::to_string(d.batch_size)),
            std::string::npos);
  // The resolved config round-trips with its ppo: block; the replay-based learners' configs have none.
  TrainConfig c = DefaultTrainConfig("mappo");
  c.ppo.epochs = 7;
  c.ppo.clip_value = false;
  const TrainConfig back = ParseTrainConfig(TrainConfigToYaml(c), "back", "mappo");
  EXPECT_EQ(TrainConfigToYaml(back), TrainConfigToYaml(c));
  EXPECT_EQ(back.ppo.epochs, 7);
  EXPECT_FALSE(back.ppo.clip_value);
  EXPECT_EQ(TrainConfigToYaml(DefaultTrainConfig("brnn")).find("ppo:"), std::string::npos);
  // `train --algo mappo` without --config: valid, sequential.
  const TrainConfig cmd = TrainCommandConfig("mappo", "--algo");
  EXPECT_FALSE(cmd.overlap_updates);
  EXPECT_EQ(cmd.ppo.log_std_max, 0.0);  // the std bounded at 1 (docs/performance.md, 5v2)
  EXPECT_EQ(cmd.reward.closing, env::ClosingTarget::kSameTarget);
  EXPECT_EQ(TrainCommandConfig("mappo_brnn", "--algo").reward.closing, env::ClosingTarget::kSameTarget);
  EXPECT_EQ(TrainCommandConfig("mappo_brnn", "--algo").ppo.log_std_max, PpoConfig{}.log_std_max);
  std::string err;
  EXPECT_TRUE(cmd.IsValid(&err)) << err;
  EXPECT_TRUE(IsOnPolicy("mappo") && IsOnPolicy("mappo_brnn") && !IsOnPolicy("brnn") && !IsOnPolicy("nope"));
  // The shipped configs are the built-in defaults (documented there key by key).
  for (const std::string algo : {"mappo", "mappo_brnn"}) {
    const TrainConfig shipped = LoadTrainConfig(std::string(UAVP_SOURCE_DIR) + "/configs/" + algo + ".yaml", algo);
    EXPECT_EQ(TrainConfigToYaml(shipped), TrainConfigToYaml(DefaultTrainConfig(algo))) << algo;
  }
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

// Interrupted after 6 episodes (a checkpoint inside a rollout) and resumed = the uninterrupted run, bit for
// bit; and the same run with 2 env threads. The BRNN actor also over a lossy channel, where it acts (and is
// updated) on the messages each pursuer holds.
TEST(MappoTest, ResumeAndThreadCountReproduceTheRun) {
  torch::set_num_threads(1);
  env::Scenario lossy = ShortScenario();
  lossy.comms = env::ParseCommsOverride("loss: 0.4, latency_s: 0.5", {}, "t");
  struct Case {
    std::string algo;
    env::Scenario sc;
    int noise_hold = 1;
  };
  for (const Case& c : {Case{"mappo", ShortScenario()}, Case{"mappo_brnn", ShortScenario()}, Case{"mappo_brnn", lossy},
                        Case{"mappo_brnn", ShortScenario(), 5}}) {
    const std::string tag = c.algo + (c.sc.comms.enabled ? "_lossy" : "") + (c.noise_hold > 1 ? "_held" : "");
    TrainConfig cfg = TinyConfig(c.algo);
    cfg.ppo.noise_hold = c.noise_hold;  // 5: checkpoints land inside holds, which a resume must continue
    TrainOptions opt;
    opt.episodes = 14;
    opt.seed = 3;
    opt.out_dir = TempDir("full_" + tag);
    const TrainResult full = Train(c.sc, cfg, opt);
    ASSERT_EQ(full.episodes_done, 14);
    ASSERT_GT(full.updates, 0) << tag;
    EXPECT_EQ(full.updates % (cfg.ppo.epochs * cfg.ppo.minibatches), 0) << tag;
    EXPECT_FALSE(full.non_finite) << full.message;

    TrainOptions part = opt;
    part.out_dir = TempDir("part_" + tag);
    part.stop_after_episodes = 6;
    const TrainResult first = Train(c.sc, cfg, part);
    EXPECT_LT(first.episodes_done, 14);
    part.stop_after_episodes = 0;
    part.resume = true;
    const TrainResult second = Train(c.sc, cfg, part);
    EXPECT_EQ(second.updates, full.updates) << tag;
    EXPECT_EQ(ReadFile(part.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << tag;
    EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", c.sc), PolicyActions(opt.out_dir + "/policy.pt", c.sc)) << tag;
    EXPECT_EQ(ReadFile(part.out_dir + "/learner.csv"), ReadFile(opt.out_dir + "/learner.csv")) << tag;

    TrainOptions two = opt;
    two.out_dir = TempDir("threads_" + tag);
    two.env_threads = 2;  // env stepping and the actor's and critic's updates side by side (SetUpdateThreads)
    Train(c.sc, cfg, two);
    EXPECT_EQ(ReadFile(two.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << tag;
    EXPECT_EQ(ReadFile(two.out_dir + "/learner.csv"), ReadFile(opt.out_dir + "/learner.csv")) << tag;
    EXPECT_EQ(PolicyActions(two.out_dir + "/policy.pt", c.sc), PolicyActions(opt.out_dir + "/policy.pt", c.sc)) << tag;

    // Minibatches in two parts (train's default without --config): two update threads give the one-thread run.
    TrainConfig in_parts = cfg;
    in_parts.ppo.batch_parts = 2;
    TrainOptions p1 = opt, p2 = opt;
    p1.out_dir = TempDir("parts1_" + tag);
    p2.out_dir = TempDir("parts2_" + tag);
    p2.env_threads = 2;
    Train(c.sc, in_parts, p1);
    Train(c.sc, in_parts, p2);
    EXPECT_EQ(ReadFile(p2.out_dir + "/metrics.csv"), ReadFile(p1.out_dir + "/metrics.csv")) << tag;
    EXPECT_EQ(ReadFile(p2.out_dir + "/learner.csv"), ReadFile(p1.out_dir + "/learner.csv")) << tag;
    EXPECT_EQ(PolicyActions(p2.out_dir + "/policy.pt", c.sc), PolicyActions(p1.out_dir + "/policy.pt", c.sc)) << tag;
    EXPECT_NE(ReadFile(p1.out_dir + "/config.yaml").find("batch_parts: 2"), std::string::npos) << tag;

    // Another seed is another run (the test can see a difference).
    TrainOptions other = opt;
    other.out_dir = TempDir("seed_" + tag);
    other.seed = 4;
    Train(c.sc, cfg, other);
    EXPECT_NE(PolicyActions(other.out_dir + "/policy.pt", c.sc), PolicyActions(opt.out_dir + "/policy.pt", c.sc)) << tag;
    EXPECT_NE(ReadFile(opt.out_dir + "/config.yaml").find("ppo:"), std::string::npos);
    if (c.noise_hold > 1) {  // held exploration is another run than fresh draws, and its config says so
      EXPECT_NE(ReadFile(opt.out_dir + "/config.yaml").find("  noise_hold: 5\n"), std::string::npos);
      TrainConfig fresh = cfg;
      fresh.ppo.noise_hold = 1;
      TrainOptions f = opt;
      f.out_dir = TempDir("fresh_" + tag);
      Train(c.sc, fresh, f);
      EXPECT_NE(ReadFile(f.out_dir + "/metrics.csv"), ReadFile(opt.out_dir + "/metrics.csv")) << tag;
      EXPECT_EQ(ReadFile(f.out_dir + "/config.yaml").find("noise_hold"), std::string::npos);
    }
  }
}

// ppo.noise_hold = K: each env's exploration draws are held for K decisions and redrawn when its episode
// ends; the actions stay the Gaussian the learner reports (log-densities of the held draws).
TEST(MappoTest, NoiseHoldKeepsEachEnvsDrawsForKDecisionsAndRedrawsAtAReset) {
  const env::Scenario sc = LoadSc("3v1_fan");
  for (const std::string algo : {"mappo", "mappo_brnn"}) {
    TrainConfig cfg = DefaultTrainConfig(algo);
    cfg.num_envs = 2;
    cfg.ppo.noise_hold = 3;
    Rng init(3);
    auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {1, 2});
    const int N = sc.num_pursuers, D = env::ObservationDim(N, sc.num_evaders);
    const torch::Tensor obs = torch::rand({2, N, D});
    const torch::Tensor mean = torch::atanh(learner->Act(obs, TrainClock{}, false).actions);
    std::vector<ActOutput> a;
    for (int k = 0; k < 4; ++k) a.push_back(learner->Act(obs, TrainClock{}, true));
    EXPECT_TRUE(torch::equal(a[1].pre_squash, a[0].pre_squash)) << algo;
    EXPECT_TRUE(torch::equal(a[2].pre_squash, a[0].pre_squash)) << algo;
    EXPECT_FALSE(torch::equal(a[3].pre_squash[0], a[0].pre_squash[0])) << algo;  // held 3, then redrawn
    EXPECT_FALSE(torch::equal(a[3].pre_squash[1], a[0].pre_squash[1])) << algo;
    const torch::Tensor logstd = torch::full({3}, cfg.ppo.init_log_std);
    EXPECT_TRUE(torch::allclose(a[3].log_prob, SquashedGaussianLogProb(a[3].pre_squash, mean, logstd), 1e-4, 1e-3));
    // Env 0's episode ends at the step of a[3]: its next decision draws afresh, env 1 keeps a[3]'s draws.
    const torch::Tensor o = obs.contiguous();
    std::vector<float> rew(2 * N, 0.0f), term{1.0f, 0.0f};
    std::vector<uint8_t> trunc{0, 0};
    const torch::Tensor act = a[3].actions.contiguous();
    Transitions t;
    t.n = 2;
    t.obs = o.data_ptr<float>();
    t.act = act.data_ptr<float>();
    t.rew = rew.data();
    t.next_obs = o.data_ptr<float>();
    t.terminated = term.data();
    t.truncated = trunc.data();
    t.acted = &a[3];
    learner->Observe(t);
    // A checkpoint inside the holds (env 0 about to draw afresh, env 1 one decision into its hold): a learner
    // restored from it continues them (training episodes rarely end on a hold's boundary).
    std::stringstream bytes;
    {
      torch::serialize::OutputArchive ar;
      learner->Save(ar);
      ar.save_to(bytes);
    }
    Rng init2(5);
    auto restored = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init2, {7, 8});
    torch::serialize::InputArchive in;
    in.load_from(bytes);
    restored->Load(in, "checkpoint");
    const ActOutput next = learner->Act(obs, TrainClock{}, true);
    EXPECT_FALSE(torch::equal(next.pre_squash[0], a[3].pre_squash[0])) << algo;
    EXPECT_TRUE(torch::equal(next.pre_squash[1], a[3].pre_squash[1])) << algo;
    for (int k = 0; k < 3; ++k) {
      const ActOutput x = k == 0 ? next : learner->Act(obs, TrainClock{}, true);
      EXPECT_TRUE(torch::equal(restored->Act(obs, TrainClock{}, true).pre_squash, x.pre_squash)) << algo << " " << k;
    }
    // A checkpoint of a run without holds does not resume one with them.
    TrainConfig plain = cfg;
    plain.ppo.noise_hold = 1;
    auto unheld = MakeLearner(plain, sc.num_pursuers, sc.num_evaders, init2, {7, 8});
    std::stringstream plain_bytes;
    {
      torch::serialize::OutputArchive ar;
      unheld->Save(ar);
      ar.save_to(plain_bytes);
    }
    torch::serialize::InputArchive in2;
    in2.load_from(plain_bytes);
    EXPECT_THROW(restored->Load(in2, "checkpoint"), InputError) << algo;
  }
}

// ppo.target_kl: an update stops once a minibatch step's KL (before its step) exceeds 1.5 x the target. The
// first step of an update starts at the acting policy (KL 0 to rounding), so with a tiny target each update
// applies a few steps of its 20; the counters, learner.csv's steps_applied and a resume agree with it.
TEST(MappoTest, TargetKlStopsAnUpdateAndTheCountersFollow) {
  torch::set_num_threads(1);
  TrainConfig cfg = TinyConfig("mappo");
  cfg.ppo.target_kl = 1e-9;
  const int per = cfg.ppo.epochs * cfg.ppo.minibatches;
  TrainOptions opt;
  opt.episodes = 14;
  opt.seed = 3;
  opt.out_dir = TempDir("target_kl");
  const TrainResult full = Train(ShortScenario(), cfg, opt);
  ASSERT_EQ(full.episodes_done, 14);
  EXPECT_FALSE(full.non_finite) << full.message;
  const report::LearnerLog log = report::ReadLearnerLog(opt.out_dir + "/learner.csv");
  const int applied_col = log.Column("steps_applied");
  ASSERT_GE(applied_col, 0);
  ASSERT_GE(log.updates.size(), 2u);
  int64_t prev = 0;
  for (size_t i = 0; i < log.updates.size(); ++i) {
    const int64_t steps = log.updates[i] - prev;  // the steps this update applied
    prev = log.updates[i];
    EXPECT_GE(steps, 1);
    EXPECT_LT(steps, per);  // stopped early
    EXPECT_NEAR(log.values[i][static_cast<size_t>(applied_col)], static_cast<double>(steps) / per, 1e-9);
  }
  EXPECT_EQ(full.updates, prev);
  EXPECT_NE(ReadFile(opt.out_dir + "/config.yaml").find("  target_kl: 1e-09\n"), std::string::npos);

  TrainOptions part = opt;
  part.out_dir = TempDir("target_kl_part");
  part.stop_after_episodes = 6;
  Train(ShortScenario(), cfg, part);
  part.stop_after_episodes = 0;
  part.resume = true;
  const TrainResult second = Train(ShortScenario(), cfg, part);
  EXPECT_EQ(second.updates, full.updates);
  EXPECT_EQ(ReadFile(part.out_dir + "/learner.csv"), ReadFile(opt.out_dir + "/learner.csv"));
  EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", ShortScenario()),
            PolicyActions(opt.out_dir + "/policy.pt", ShortScenario()));

  // Off (the default): every scheduled step, and no steps_applied column.
  TrainConfig off = cfg;
  off.ppo.target_kl = 0;
  TrainOptions o = opt;
  o.out_dir = TempDir("target_kl_off");
  const TrainResult all = Train(ShortScenario(), off, o);
  EXPECT_EQ(all.updates % per, 0);
  EXPECT_LT(report::ReadLearnerLog(o.out_dir + "/learner.csv").Column("steps_applied"), 0);
}

// ppo.value_warmup_episodes: the updates prepared before that many episodes have finished train the value
// function alone — the actor, its std and its Adam state untouched (a policy that starts good is not moved by
// an untrained critic's advantages) — and both after; a run stopped inside the warm-up and resumed is the run;
// the key is in the resolved YAML only when set.
TEST(MappoTest, ValueWarmupTrainsTheCriticAloneThenBoth) {
  torch::set_num_threads(1);
  for (const std::string algo : {"mappo", "mappo_brnn"}) {
    TrainConfig cfg = TinyConfig(algo);
    cfg.ppo.entropy_coef = 5.0;  // big, visible steps of the std once the actor trains
    cfg.lr_actor = 0.05;
    cfg.ppo.value_warmup_episodes = 6;
    TrainOptions opt;
    opt.episodes = 14;
    opt.seed = 3;
    opt.out_dir = TempDir("warmup_" + algo);
    const TrainResult full = Train(ShortScenario(), cfg, opt);
    ASSERT_EQ(full.episodes_done, 14) << algo;
    const report::LearnerLog log = report::ReadLearnerLog(opt.out_dir + "/learner.csv");
    const int kl = log.Column("approx_kl"), pl = log.Column("policy_loss"), vl = log.Column("value_loss"),
              sd = log.Column("std_heading");
    ASSERT_TRUE(kl >= 0 && pl >= 0 && vl >= 0 && sd >= 0) << algo;
    const double init_std = std::exp(cfg.ppo.init_log_std);
    int frozen = 0, trained = 0;
    double prev_std = 0;
    for (size_t i = 0; i < log.values.size(); ++i) {
      const std::vector<double>& row = log.values[i];
      // The row's std is the rollout's (before its update): a changed std means an earlier update moved it.
      if (log.episode[i] < cfg.ppo.value_warmup_episodes) {  // on-policy: the update's episodes are its rollout's
        ++frozen;
        EXPECT_EQ(row[static_cast<size_t>(kl)], 0.0) << algo << " row " << i;
        EXPECT_EQ(row[static_cast<size_t>(pl)], 0.0) << algo << " row " << i;
        EXPECT_GT(row[static_cast<size_t>(vl)], 0.0) << algo << " row " << i;
        EXPECT_NEAR(row[static_cast<size_t>(sd)], init_std, 1e-6) << algo << " row " << i;
      } else {
        ++trained;
        EXPECT_GT(row[static_cast<size_t>(kl)], 0.0) << algo << " row " << i;
      }
      prev_std = row[static_cast<size_t>(sd)];
    }
    EXPECT_GE(frozen, 1) << algo << ": no update inside the warm-up: the test does not test it";
    EXPECT_GE(trained, 2) << algo << ": no update after the warm-up: the test does not test it";
    EXPECT_GT(std::abs(prev_std - init_std), 1e-3) << algo << ": the actor never trained after the warm-up";
    EXPECT_NE(ReadFile(opt.out_dir + "/config.yaml").find("  value_warmup_episodes: 6\n"), std::string::npos);

    // A warm-up longer than the run leaves the actor as it was initialised: the policy acts as the same seed's
    // untrained one; without a warm-up the same run's actor has moved.
    TrainConfig all = cfg;
    all.ppo.value_warmup_episodes = 1000;
    TrainOptions a = opt, b = opt;
    a.out_dir = TempDir("warmup_all_" + algo);
    Train(ShortScenario(), all, a);
    b.episodes = 2;  // ends before its first update
    b.out_dir = TempDir("warmup_none_yet_" + algo);
    Train(ShortScenario(), all, b);
    EXPECT_EQ(PolicyActions(a.out_dir + "/policy.pt", ShortScenario()),
              PolicyActions(b.out_dir + "/policy.pt", ShortScenario())) << algo;
    EXPECT_NE(PolicyActions(a.out_dir + "/policy.pt", ShortScenario()),
              PolicyActions(opt.out_dir + "/policy.pt", ShortScenario())) << algo;

    // Stopped at episode 4 (inside the warm-up) and resumed: the same run, bit for bit.
    TrainOptions part = opt;
    part.out_dir = TempDir("warmup_part_" + algo);
    part.stop_after_episodes = 4;
    Train(ShortScenario(), cfg, part);
    part.stop_after_episodes = 0;
    part.resume = true;
    Train(ShortScenario(), cfg, part);
    EXPECT_EQ(ReadFile(part.out_dir + "/learner.csv"), ReadFile(opt.out_dir + "/learner.csv")) << algo;
    EXPECT_EQ(PolicyActions(part.out_dir + "/policy.pt", ShortScenario()),
              PolicyActions(opt.out_dir + "/policy.pt", ShortScenario())) << algo;
  }
  TrainConfig bad = TinyConfig("mappo");
  EXPECT_THROW(WithOverrides(bad, {"ppo.value_warmup_episodes=-1"}), InputError);
  EXPECT_EQ(TrainConfigToYaml(bad).find("value_warmup"), std::string::npos);  // unset: not in the resolved YAML
}

// ppo.batch_parts: a minibatch's losses and gradients in parts (uneven here: 16 env steps in 3 parts) are the
// whole minibatch's, to float rounding — the same statistics and the same actor gradient, with lost pursuers
// (masked out) in the rollout; gradient clipping off so the raw gradients are compared.
TEST(MappoTest, MinibatchInPartsIsTheWholeMinibatchsUpdate) {
  torch::set_num_threads(1);
  const env::Scenario sc = LoadSc("3v1_fan");
  const int N = sc.num_pursuers, D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  // Also with the squashed entropy bonus (its per-sample terms in every part) weighted up to matter.
  for (const auto& variant : std::vector<std::pair<std::string, std::string>>{
           {"mappo", "gaussian"}, {"mappo_brnn", "gaussian"}, {"mappo", "squashed"}, {"mappo_brnn", "squashed"}}) {
    const std::string& algo = variant.first;  // not a structured binding: clang 14 cannot capture one in a lambda
    const std::string& entropy = variant.second;
    struct Out {
      std::vector<std::pair<std::string, double>> stats;
      std::vector<torch::Tensor> grads;
    };
    const auto update = [&](int parts, int threads) {
      TrainConfig cfg = TinyConfig(algo);
      cfg.ppo.epochs = 1;
      cfg.ppo.minibatches = 1;
      cfg.ppo.batch_parts = parts;
      cfg.ppo.entropy = entropy;
      if (entropy == "squashed") cfg.ppo.entropy_coef = 0.5;
      cfg.grad_clip = 0;
      Rng init(11);
      auto learner = MakeLearner(cfg, N, sc.num_evaders, init, {5, 6});
      learner->SetUpdateThreads(threads);
      torch::manual_seed(7);
      const int B = cfg.num_envs;
      for (int t = 0; t < cfg.ppo.rollout_steps; ++t) {
        torch::Tensor obs = torch::rand({B, N, D}), next = torch::rand({B, N, D});
        obs.select(2, kAliveFeature).fill_(1.0f);
        next.select(2, kAliveFeature).fill_(1.0f);
        if (t >= 3) obs.index_put_({0, 1, kAliveFeature}, 0.0f);  // pursuer 1 of env 0 lost from step 3 on
        if (t >= 2) next.index_put_({0, 1, kAliveFeature}, 0.0f);
        const ActOutput acted = learner->Act(obs, TrainClock{}, true);
        std::vector<float> rew(static_cast<size_t>(B) * N), term(static_cast<size_t>(B), 0.0f);
        for (size_t k = 0; k < rew.size(); ++k) rew[k] = static_cast<float>((k * 7 + t) % 5) - 2.0f;
        std::vector<uint8_t> trunc(static_cast<size_t>(B), 0);
        if (t == 4) term[1] = 1.0f;
        const torch::Tensor a = acted.actions.contiguous();
        Transitions tr;
        tr.n = B;
        tr.obs = obs.data_ptr<float>();
        tr.act = a.data_ptr<float>();
        tr.rew = rew.data();
        tr.next_obs = next.data_ptr<float>();
        tr.terminated = term.data();
        tr.truncated = trunc.data();
        tr.acted = &acted;
        learner->Observe(tr);
      }
      TrainClock clock;
      clock.lr_factor = 1.0;
      EXPECT_TRUE(learner->UpdateDue(clock));
      auto work = learner->PrepareUpdate(clock);
      work->Run();
      Out o;
      o.stats = work->diagnostics();
      for (const torch::Tensor& p : learner->actor().parameters()) o.grads.push_back(p.grad().clone());
      return o;
    };
    const Out whole = update(1, 1), parts = update(3, 1), parts2 = update(3, 2);
    ASSERT_EQ(whole.stats.size(), parts.stats.size());
    for (size_t k = 0; k < whole.stats.size(); ++k) {
      EXPECT_NEAR(parts.stats[k].second, whole.stats[k].second, 1e-5 * (1 + std::abs(whole.stats[k].second)))
          << algo << " " << whole.stats[k].first;
    }
    ASSERT_EQ(whole.grads.size(), parts.grads.size());
    double norm = 0;
    for (size_t i = 0; i < whole.grads.size(); ++i) {
      ASSERT_TRUE(whole.grads[i].defined() && parts.grads[i].defined()) << algo << " parameter " << i;
      EXPECT_TRUE(torch::allclose(parts.grads[i], whole.grads[i], 1e-4, 1e-6)) << algo << " parameter " << i;
      norm += whole.grads[i].norm().item<double>();
      // Two threads: the same parts, the same sums, bit for bit.
      EXPECT_TRUE(torch::equal(parts2.grads[i], parts.grads[i])) << algo << " parameter " << i;
    }
    EXPECT_GT(norm, 1e-3) << algo;  // a gradient to compare
  }
}

// Trains `cfg` for 8 episodes of ShortScenario (seed 3) into `dir` and reads its learner.csv.
report::LearnerLog TrainEightEpisodes(const TrainConfig& cfg, const std::string& dir) {
  TrainOptions opt;
  opt.episodes = 8;
  opt.seed = 3;
  opt.out_dir = dir;
  Train(ShortScenario(), cfg, opt);
  return report::ReadLearnerLog(dir + "/learner.csv");
}

// The squashed action's entropy: the quadrature against a Monte Carlo estimate, -E log p(tanh(u)), and its
// shape in the std: a maximum near 0.9 where the pre-squash Gaussian's grows without bound.
TEST(MappoTest, SquashedEntropyMatchesSamplesAndHasAMaximumInTheStd) {
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  torch::manual_seed(11);
  const std::vector<double> mu{0.0, 1.5, -0.4}, log_std{0.0, -1.2, 0.7};
  const torch::Tensor mt = torch::tensor(mu, opts).view({1, 3}), lt = torch::tensor(log_std, opts);
  const int64_t n = 400000;
  const torch::Tensor u = mt + torch::exp(lt) * torch::randn({n, 3}, opts);
  const double mc = -SquashedGaussianLogProb(u, mt.expand({n, 3}), lt).mean().item<double>();
  EXPECT_NEAR(SquashedGaussianEntropy(mt, lt).item<double>(), mc, 0.01);
  // The same in float, the learner's dtype.
  EXPECT_NEAR(SquashedGaussianEntropy(mt.to(torch::kFloat32), lt.to(torch::kFloat32)).item<double>(), mc, 0.01);
  const auto h = [&](double s) {
    return SquashedGaussianEntropy(torch::zeros({1, 1}, opts), torch::full({1}, std::log(s), opts)).item<double>();
  };
  EXPECT_GT(h(0.9), h(0.3));
  EXPECT_GT(h(0.9), h(3.0));
  EXPECT_GT(h(3.0), h(30.0));  // ever lower: a bonus on it cannot drive the std away
  // A mean deep in the saturation costs entropy too.
  EXPECT_LT(SquashedGaussianEntropy(torch::full({1, 1}, 4.0, opts), torch::zeros({1}, opts)).item<double>(), h(1.0));
}

// A strong bonus on the pre-squash Gaussian's entropy drives the std up; on the squashed action's it holds
// the std near its maximum instead (no bound configured). The key is in the resolved YAML only when set.
TEST(MappoTest, SquashedEntropyBonusHoldsTheStd) {
  torch::set_num_threads(1);
  double last_max[2] = {0, 0};
  for (const bool squashed : {false, true}) {
    TrainConfig cfg = TinyConfig("mappo");
    cfg.ppo.init_log_std = -0.5;
    cfg.ppo.entropy_coef = 5.0;
    cfg.lr_actor = 0.05;
    if (squashed) cfg.ppo.entropy = "squashed";
    const std::string dir = TempDir(squashed ? "entropy_squashed" : "entropy_gaussian");
    const report::LearnerLog log = TrainEightEpisodes(cfg, dir);
    ASSERT_GE(log.values.size(), 3u);
    for (const char* name : {"std_heading", "std_climb", "std_speed"})
      last_max[squashed] = std::max(last_max[squashed], log.values.back()[static_cast<size_t>(log.Column(name))]);
    const std::string yaml = ReadFile(dir + "/config.yaml");
    EXPECT_EQ(yaml.find("  entropy: squashed\n") != std::string::npos, squashed);
  }
  EXPECT_GT(last_max[0], 3.0) << "the Gaussian bonus did not push the std up: the test does not test it";
  EXPECT_LT(last_max[1], 2.0);
  TrainConfig bad = TinyConfig("mappo");
  EXPECT_THROW(WithOverrides(bad, {"ppo.entropy=uniform"}), InputError);
  EXPECT_EQ(WithOverrides(bad, {"ppo.entropy=squashed"}).ppo.entropy, "squashed");
}

// learner.csv: one row per rollout (updates = epochs x minibatches apart), the statistics in range, the first
// rollout's std the configured initial one; the off-policy learners write none.
TEST(MappoTest, LogStdBoundsHoldTheActingStd) {
  torch::set_num_threads(1);
  // A strong entropy bonus pushes the std up; log_std_max holds it at exp(max). With no bonus and a floor,
  // it never goes below exp(min).
  for (const bool cap : {true, false}) {
    TrainConfig cfg = TinyConfig("mappo");
    cfg.ppo.init_log_std = -0.5;
    cfg.ppo.entropy_coef = cap ? 5.0 : 0.0;
    cfg.lr_actor = 0.05;  // big steps, so a bound is reached within the run
    if (cap) cfg.ppo.log_std_max = -0.4;
    else cfg.ppo.log_std_min = -0.6;
    const report::LearnerLog log = TrainEightEpisodes(cfg, TempDir(cap ? "log_std_max" : "log_std_min"));
    ASSERT_GE(log.values.size(), 3u);
    bool at_bound = false;
    for (const std::vector<double>& row : log.values)
      for (const char* name : {"std_heading", "std_climb", "std_speed"}) {
        const double sd = row[static_cast<size_t>(log.Column(name))];
        if (cap) EXPECT_LE(sd, std::exp(-0.4) + 1e-6);
        else EXPECT_GE(sd, std::exp(-0.6) - 1e-6);
        at_bound = at_bound || std::abs(sd - std::exp(cap ? -0.4 : -0.6)) < 1e-5;
      }
    EXPECT_TRUE(at_bound) << "the bound was never reached: the test does not test it";
  }
  TrainConfig bad = TinyConfig("mappo");
  EXPECT_THROW(WithOverrides(bad, {"ppo.log_std_min=-1", "ppo.log_std_max=-1"}), InputError);
  EXPECT_THROW(WithOverrides(bad, {"ppo.log_std_max=3"}), InputError);
  EXPECT_EQ(TrainConfigToYaml(bad).find("log_std_m"), std::string::npos);  // unset: not in the resolved YAML
  const TrainConfig b = WithOverrides(bad, {"ppo.log_std_max=-0.3"});
  EXPECT_NE(TrainConfigToYaml(b).find("  log_std_max: -0.3\n"), std::string::npos);
}

TEST(MappoTest, LearnerLogHasOneRowPerRolloutWithSaneStatistics) {
  torch::set_num_threads(1);
  TrainConfig cfg = TinyConfig("mappo");
  cfg.ppo.init_log_std = -0.5;
  TrainOptions opt;
  opt.episodes = 10;
  opt.seed = 5;
  opt.out_dir = TempDir("learner_log");
  const TrainResult r = Train(ShortScenario(), cfg, opt);
  // The strict reader of `plot learner` takes the file as written.
  const report::LearnerLog log = report::ReadLearnerLog(opt.out_dir + "/learner.csv");
  EXPECT_EQ(log.columns.size(), 11u);
  EXPECT_EQ(log.Column("std_speed"), 8);
  std::vector<std::string> lines;
  std::stringstream file(ReadFile(opt.out_dir + "/learner.csv"));
  for (std::string l; std::getline(file, l);) lines.push_back(l);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[0], "episode,env_steps,updates,policy_loss,value_loss,approx_kl,approx_kl_last,clip_frac,entropy,"
                      "std_heading,std_climb,std_speed,explained_variance,mean_return");
  const int per = cfg.ppo.epochs * cfg.ppo.minibatches;
  EXPECT_EQ(static_cast<int64_t>(lines.size() - 1) * per, r.updates);
  int prev_updates = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<double> v;
    std::stringstream ss(lines[i]);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 14u) << lines[i];
    EXPECT_EQ(static_cast<int>(v[2]), prev_updates + per) << lines[i];
    prev_updates = static_cast<int>(v[2]);
    EXPECT_EQ(static_cast<int64_t>(v[1]), static_cast<int64_t>(i) * cfg.ppo.rollout_steps * cfg.num_envs) << lines[i];
    for (double x : v) EXPECT_TRUE(std::isfinite(x)) << lines[i];
    EXPECT_GE(v[5], 0.0) << lines[i];  // the KL estimator is >= 0 sample by sample
    EXPECT_GE(v[7], 0.0) << lines[i];
    EXPECT_LE(v[7], 1.0) << lines[i];
    EXPECT_LE(v[12], 1.0) << lines[i];
    if (i == 1) {  // before any update: the initial std, its entropy
      for (int a = 9; a <= 11; ++a) EXPECT_NEAR(v[a], std::exp(-0.5), 1e-5) << lines[i];
      EXPECT_NEAR(v[8], 3 * (0.5 + 0.5 * std::log(2 * M_PI) - 0.5), 1e-5) << lines[i];
      EXPECT_GT(v[5], 0.0) << "a policy that did not move: " << lines[i];
    }
  }
  TrainOptions off = opt;
  off.out_dir = TempDir("learner_log_brnn");
  off.episodes = 2;
  TrainConfig bc = DefaultTrainConfig("brnn");
  bc.net = {16, 8};
  bc.num_envs = 2;
  Train(ShortScenario(), bc, off);
  EXPECT_FALSE(std::filesystem::exists(off.out_dir + "/learner.csv"));
}

TEST(MappoTest, PolicyFileActsLikeTheLearnersMeanAction) {
  const env::Scenario sc = LoadSc("3v1_fan");
  const std::string dir = TempDir("policy");
  for (const std::string algo : {"mappo", "mappo_brnn"}) {
    const TrainConfig cfg = DefaultTrainConfig(algo);
    Rng init(11);
    auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {1, 2});
    PolicyHeader h;
    h.algo = algo;
    h.scenario = sc.name;
    h.num_pursuers = sc.num_pursuers;
    h.num_evaders = sc.num_evaders;
    h.obs_dim = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
    h.net = cfg.net;
    const std::string path = dir + "/" + algo + ".pt";
    SavePolicyFile(path, h, learner->actor());
    const std::vector<float> from_file = PolicyActions(path, sc);
    std::vector<float> obs(7 * sc.num_pursuers * h.obs_dim);
    Rng r(5);
    for (float& x : obs) x = static_cast<float>(r.Uniform(-1, 1));
    const torch::Tensor a = learner->Act(torch::from_blob(obs.data(), {7, sc.num_pursuers, h.obs_dim}));
    EXPECT_EQ(from_file, std::vector<float>(a.data_ptr<float>(), a.data_ptr<float>() + a.numel())) << algo;
    // Team-size independence: the BRNN actor runs on 4v1, the MLP (sized for 3 pursuers) is refused.
    const env::Scenario four = LoadSc("teams/4v1_fan");
    if (algo == "mappo_brnn") {
      EXPECT_EQ(PolicyActions(path, four).size(), size_t{7 * 4 * 3});
    } else {
      EXPECT_THROW(LoadPolicyFile(path, four), InputError);
    }
  }
}

TEST(MappoTest, BrnnActorRawForwardsAreThePreTanhActions) {
  Rng init(2);
  nn::BrnnActor actor(env::LocalObservationDim(1), nn::NetSizes{16, 8});
  nn::InitParameters(*actor, init, 0.5);
  torch::NoGradGuard no_grad;
  const torch::Tensor obs = torch::rand({4, 3, env::ObservationDim(3, 1)});
  EXPECT_TRUE(torch::equal(actor->forward(obs), torch::tanh(actor->ForwardRaw(obs))));
  const int L = env::LocalObservationDim(1);
  const torch::Tensor msgs = torch::rand({4, 3, 3, L}), mask = torch::ones({4, 3, 3});
  EXPECT_TRUE(torch::equal(actor->ForwardDecentralized(msgs, mask), torch::tanh(actor->ForwardDecentralizedRaw(msgs, mask))));
}

// Learning smoke test: on an easy 3v1 (short distances, large capture radius) a briefly trained MAPPO policy
// captures clearly more often than its untrained initialisation (measured margin on this seed in the message).
TEST(MappoTest, MappoLearnsOnEasyScenario) {
  torch::set_num_threads(1);
  env::Scenario sc = LoadSc("3v1_triangle");
  sc.init.distance_m = {500, 800};
  sc.capture_radius_m = 120;
  sc.time_limit_s = 30;
  TrainConfig cfg = DefaultTrainConfig("mappo");
  cfg.net = {32, 16};
  cfg.num_envs = 16;
  cfg.ppo.rollout_steps = 32;
  cfg.checkpoint_every_episodes = 100000;
  TrainOptions opt;
  opt.episodes = 300;
  opt.seed = 1;
  opt.out_dir = TempDir("smoke");
  Train(sc, cfg, opt);

  Rng init(12345);
  auto untrained = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init, {});
  PolicyHeader h;
  h.algo = "mappo";
  h.scenario = sc.name;
  h.num_pursuers = sc.num_pursuers;
  h.num_evaders = sc.num_evaders;
  h.obs_dim = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  h.net = cfg.net;
  SavePolicyFile(opt.out_dir + "/untrained.pt", h, untrained->actor());
  eval::EvalOptions eo;
  eo.episodes = 200;
  eo.seed = 77;
  eo.threads = 1;
  const env::RewardConfig reward;
  const double before =
      eval::Evaluate(sc, reward, *LoadPolicyFile(opt.out_dir + "/untrained.pt", sc), eo).summary.success_rate;
  const double after = eval::Evaluate(sc, reward, *LoadPolicyFile(opt.out_dir + "/policy.pt", sc), eo).summary.success_rate;
  std::printf("mappo smoke: untrained success %.3f, trained success %.3f\n", before, after);
  EXPECT_GT(after, before + 0.2);
}

}  // namespace
}  // namespace uavpursuit::rl
