#include "uavpursuit/rl/bench.h"
#include "uavpursuit/common/atomic_file.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/replay_buffer.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"

namespace uavpursuit::rl {
namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

TrainConfig ShippedConfig(const std::string& algo) {
  const std::string p = FindDataPath("configs/" + algo + ".yaml");
  return PathExists(p) ? LoadTrainConfig(p, algo) : DefaultTrainConfig(algo);
}

InferenceBench MeasureInference(const std::string& algo, const env::Scenario& sc, int batch, double min_seconds) {
  TrainConfig cfg = ShippedConfig(algo);
  cfg.replay_capacity = 1;  // acting only: no experience
  Rng rng(1);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng);
  const int D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  const torch::Tensor obs = torch::rand({batch, sc.num_pursuers, D}, torch::TensorOptions().dtype(torch::kFloat32));
  learner->Act(obs);  // warm-up
  int64_t calls = 0;
  const auto t0 = Clock::now();
  double el = 0;
  do {
    for (int k = 0; k < 20; ++k) learner->Act(obs);
    calls += 20;
    el = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (el < min_seconds);
  InferenceBench r;
  r.latency_us = 1e6 * el / calls;
  r.pursuer_decisions_per_s = static_cast<double>(calls) * batch * sc.num_pursuers / el;
  return r;
}

const char* BrnnInferenceModeName(BrnnInferenceMode mode) {
  switch (mode) {
    case BrnnInferenceMode::kSinglePass: return "single pass";
    case BrnnInferenceMode::kDecentralizedCurrent: return "current";
    case BrnnInferenceMode::kDecentralizedLate: return "late";
    case BrnnInferenceMode::kDecentralizedLossy: return "20 % loss";
    case BrnnInferenceMode::kDecentralizedJitter: return "jitter";
    case BrnnInferenceMode::kDecentralizedStale: return "stale";
  }
  return "?";
}

InferenceBench MeasureBrnnInference(const env::Scenario& sc, int batch, BrnnInferenceMode mode, double min_seconds,
                                    bool cached) {
  const TrainConfig cfg = ShippedConfig("brnn");
  const int N = sc.num_pursuers, L = env::LocalObservationDim(sc.num_evaders);
  nn::BrnnActor actor(L, cfg.net);
  Rng rng(1);
  nn::InitParameters(*actor, rng);
  c10::InferenceMode inference;  // as a policy file acts (rl/policy_file.cc)
  // A cyclic sequence of decisions, each with new observations; a late copy is what its sender sent that many
  // calls before (as a channel delivers it, and as SentMessageCache finds it). Current: what ReceivedMessages
  // gives on a lossless channel (every receiver holds every local observation). Late: every teammate holds the
  // sender's previous local observation. Lossy: current messages, each link (receiver != sender) lost with
  // probability 0.2. Jitter: each teammate's copy is one of the sender's three previous local observations, the
  // age drawn per link. Stale: receiver r holds sender s's message from 1 + (r - s - 1 mod N) decisions before
  // (every copy older and different per receiver).
  constexpr int kDecisions = 16;
  torch::manual_seed(7);
  std::vector<torch::Tensor> obs, msgs, mask;
  for (int k = 0; k < kDecisions; ++k) obs.push_back(torch::rand({batch, N, env::ObservationDim(N, sc.num_evaders)}));
  std::vector<torch::Tensor> locals;
  for (const torch::Tensor& o : obs) locals.push_back(o.narrow(2, 0, L));
  const torch::Tensor hist = torch::stack(locals, 0);  // [decisions, B, N, L]
  const torch::Tensor self = torch::eye(N).unsqueeze(0);  // [1, N, N]
  const torch::Tensor b_idx = torch::arange(batch).view({batch, 1, 1}).expand({batch, N, N});
  const torch::Tensor s_idx = torch::arange(N).view({1, 1, N}).expand({batch, N, N});
  const torch::Tensor r_idx = torch::arange(N).view({1, N, 1}).expand({batch, N, N});
  for (int k = 0; k < kDecisions; ++k) {
    torch::Tensor m = locals[static_cast<size_t>(k)].unsqueeze(1).expand({batch, N, N, L}).contiguous();
    torch::Tensor k_mask = torch::ones({batch, N, N});
    // Teammates' copies `age` [B, N, N] decisions old (the diagonal stays the current message).
    const auto copies = [&](const torch::Tensor& age) {
      const torch::Tensor at = torch::remainder(k - age, kDecisions);
      const torch::Tensor older = hist.index({at, b_idx, s_idx});  // [B, N, N, L]
      m = torch::where(self.unsqueeze(3) > 0.5, m, older).contiguous();
    };
    if (mode == BrnnInferenceMode::kDecentralizedLate) {
      copies(torch::ones({batch, N, N}, torch::kLong));
    } else if (mode == BrnnInferenceMode::kDecentralizedLossy) {
      k_mask = torch::max((torch::rand({batch, N, N}) >= 0.2).to(torch::kFloat32), self);
    } else if (mode == BrnnInferenceMode::kDecentralizedJitter) {
      copies(torch::randint(1, 4, {batch, N, N}, torch::kLong));
    } else if (mode == BrnnInferenceMode::kDecentralizedStale) {
      copies(1 + torch::remainder(r_idx - s_idx - 1, N));
    }
    msgs.push_back(m);
    mask.push_back(k_mask);
  }
  nn::SentMessageCache cache;
  std::vector<uint64_t> streams(static_cast<size_t>(batch));
  for (int b = 0; b < batch; ++b) streams[static_cast<size_t>(b)] = static_cast<uint64_t>(b);
  int call = 0;
  const auto act = [&] {
    const size_t k = static_cast<size_t>(call++ % kDecisions);
    if (mode == BrnnInferenceMode::kSinglePass) return actor->forward(obs[k]);
    return cached ? actor->ForwardDecentralized(msgs[k], mask[k], &cache, streams)
                  : actor->ForwardDecentralized(msgs[k], mask[k]);
  };
  for (int k = 0; k < kDecisions; ++k) act();  // warm-up (and the cache's history)
  int64_t calls = 0;
  const auto t0 = Clock::now();
  double el = 0;
  do {
    for (int k = 0; k < 20; ++k) act();
    calls += 20;
    el = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (el < min_seconds);
  InferenceBench r;
  r.latency_us = 1e6 * el / calls;
  r.pursuer_decisions_per_s = static_cast<double>(calls) * batch * N / el;
  return r;
}

namespace {
// An on-policy learner's updates: rollouts of its own exploring actions on random observations (alive), each
// update one minibatch step of the rollout's epochs x minibatches; `batch` is ignored (the minibatch size is
// num_envs x ppo.rollout_steps / ppo.minibatches env steps).
UpdateBench MeasureRolloutUpdates(const TrainConfig& cfg, const env::Scenario& sc, double min_seconds) {
  Rng rng(2);
  auto learner = MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, rng, {3, 4});
  const int B = cfg.num_envs, N = sc.num_pursuers, D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  std::vector<float> obs(static_cast<size_t>(B) * N * D), rew(static_cast<size_t>(B) * N), term(B, 0.0f);
  std::vector<uint8_t> trunc(B, 0);
  Rng fill(4);
  const auto one_update_block = [&] {
    while (!learner->UpdateDue(TrainClock{})) {
      for (auto& v : obs) v = static_cast<float>(fill.Uniform(-1, 1));
      for (size_t i = 0; i < obs.size(); i += D) obs[i + kAliveFeature] = 1.0f;
      for (auto& v : rew) v = static_cast<float>(fill.Uniform(-1, 1));
      const torch::Tensor o = torch::from_blob(obs.data(), {B, N, D}, torch::kFloat32);
      const ActOutput a = learner->Act(o, TrainClock{}, true);
      learner->Observe({B, obs.data(), a.actions.data_ptr<float>(), rew.data(), obs.data(), term.data(), trunc.data(), &a});
    }
    const auto t0 = Clock::now();
    auto work = learner->PrepareUpdate(TrainClock{});
    work->Run();
    learner->SyncActing();
    return std::pair{std::chrono::duration<double>(Clock::now() - t0).count(), work->applied().critic};
  };
  one_update_block();  // warm-up
  double el = 0;
  int64_t updates = 0;
  do {
    const auto [s, n] = one_update_block();
    el += s;
    updates += n;
  } while (el < min_seconds);
  return UpdateBench{updates / el, 1e3 * el / updates};
}
}  // namespace

UpdateBench MeasureUpdates(const std::string& algo, const env::Scenario& sc, double min_seconds, int batch) {
  if (IsOnPolicy(algo)) return MeasureRolloutUpdates(ShippedConfig(algo), sc, min_seconds);
  TrainConfig cfg = ShippedConfig(algo);
  if (batch > 0) cfg.batch_size = batch;
  Rng rng(2);
  const int n = 4096;
  cfg.replay_capacity = n;
  auto learner = MakeOffPolicyLearner(cfg, sc.num_pursuers, sc.num_evaders, rng, {3, 4});
  const int N = sc.num_pursuers, D = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  ReplayBuffer& replay = learner->replay();
  std::vector<float> obs(static_cast<size_t>(n) * N * D), act(static_cast<size_t>(n) * N * 3), rew(n * N), term(n);
  Rng fill(4);
  for (auto& v : obs) v = static_cast<float>(fill.Uniform(-1, 1));
  for (auto& v : act) v = static_cast<float>(fill.Uniform(-1, 1));
  for (auto& v : rew) v = static_cast<float>(fill.Uniform(-1, 1));
  for (size_t i = 0; i < obs.size(); i += D) obs[i + kAliveFeature] = 1.0f;
  replay.Add(n, obs.data(), act.data(), rew.data(), obs.data(), term.data());
  learner->Update(replay.Sample(cfg.batch_size), true, 1.0, 0);  // warm-up
  int64_t updates = 0;
  const auto t0 = Clock::now();
  double el = 0;
  do {
    for (int k = 0; k < 5; ++k) learner->Update(replay.Sample(cfg.batch_size), (updates + k) % cfg.actor_delay == 0, 1.0, updates + k);
    updates += 5;
    el = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (el < min_seconds);
  return UpdateBench{updates / el, 1e3 * el / updates};
}

TrainBench MeasureTraining(const std::string& algo, const env::Scenario& sc, int episodes) {
  return MeasureTraining(ShippedConfig(algo), sc, episodes);
}

TrainBench MeasureTraining(TrainConfig cfg, const env::Scenario& sc, int episodes) {
  const std::string algo = cfg.algo;
  cfg.checkpoint_every_episodes = 1000000000;  // no checkpoints inside the measurement
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("uavp_bench_" + algo + "_" + sc.name + "_" + std::to_string(::getpid())))
                              .string();
  TrainOptions opt;
  opt.episodes = episodes;
  opt.seed = 1;
  opt.out_dir = dir;
  const TrainResult res = Train(sc, cfg, opt);
  std::filesystem::remove_all(dir);
  TrainBench b;
  b.episodes = res.episodes_done;
  b.wall_s = res.wall_s;
  b.episodes_per_s = res.episodes_per_s;
  b.env_decisions_per_s = static_cast<double>(res.env_steps) * cfg.num_envs / res.wall_s;
  b.updates_per_s = res.updates / res.wall_s;
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  b.peak_rss_mib = ru.ru_maxrss / 1024.0;
  return b;
}

}  // namespace uavpursuit::rl
