#include "uavpursuit/rl/trainer.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/policy/heuristic.h"
#include "uavpursuit/rl/replay_buffer.h"

namespace uavpursuit::rl {
namespace {

constexpr const char* kMetricsHeader = "episode,reward,success,capture_time_s,steps,collisions";
constexpr int kCheckpointVersion = 1;

// Seed streams of one run (DeriveSeed(seed, k)).
enum Stream : uint64_t { kEnvStream = 1, kInitStream = 2, kReplayStream = 3, kNoiseStream = 4 };

struct MetricsRow {
  int episode;
  double reward;
  int success;
  double capture_time_s;
  int steps;
  int collisions;
};

std::string FormatRow(const MetricsRow& r) {
  char buf[160];
  if (r.success) {
    std::snprintf(buf, sizeof buf, "%d,%.6g,1,%.2f,%d,%d\n", r.episode, r.reward, r.capture_time_s, r.steps,
                  r.collisions);
  } else {
    std::snprintf(buf, sizeof buf, "%d,%.6g,0,,%d,%d\n", r.episode, r.reward, r.steps, r.collisions);
  }
  return buf;
}

// ---- byte blobs for the env states (plain structs: raw bytes are the exact state) ----

template <class T>
void PutPod(std::string& out, const T& v) {
  static_assert(std::is_trivially_copyable<T>::value, "raw-byte serialisation needs a trivially copyable type");
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void PutVec(std::string& out, const std::vector<T>& v) {
  PutPod(out, static_cast<uint64_t>(v.size()));
  if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
}

class BlobReader {
 public:
  BlobReader(const std::string& s, std::string what) : s_(s), what_(std::move(what)) {}
  template <class T>
  T Pod() {
    T v;
    Need(sizeof(T));
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  void Vec(std::vector<T>& v, size_t expect) {
    const uint64_t n = Pod<uint64_t>();
    if (n != expect) throw InputError(what_ + ": env state has " + std::to_string(n) + " entries, expected " + std::to_string(expect));
    v.resize(n);
    Need(sizeof(T) * n);
    if (n) std::memcpy(v.data(), s_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
  }
  bool AtEnd() const { return pos_ == s_.size(); }

 private:
  void Need(size_t n) {
    if (pos_ + n > s_.size()) throw InputError(what_ + ": truncated env state");
  }
  const std::string& s_;
  std::string what_;
  size_t pos_ = 0;
};

std::string SaveEnvStates(const env::VecEnv& v) {
  std::string out;
  for (int b = 0; b < v.num_envs(); ++b) {
    const env::EnvState& s = v.env(b).state();
    PutVec(out, s.uav);
    PutVec(out, s.control);
    PutVec(out, s.status);
    PutVec(out, s.level);
    PutVec(out, s.target_dist_m);
    PutVec(out, s.contact);
    PutPod(out, s.t_s);
    PutPod(out, s.fan_placement);
    PutPod(out, s.seed);
    PutPod(out, s.stats);
  }
  return out;
}

void LoadEnvStates(env::VecEnv& v, const std::string& blob, const std::string& what) {
  BlobReader r(blob, what);
  for (int b = 0; b < v.num_envs(); ++b) {
    env::EnvState& s = v.env(b).mutable_state();
    r.Vec(s.uav, s.uav.size());
    r.Vec(s.control, s.control.size());
    r.Vec(s.status, s.status.size());
    r.Vec(s.level, s.level.size());
    r.Vec(s.target_dist_m, s.target_dist_m.size());
    r.Vec(s.contact, s.contact.size());
    s.t_s = r.Pod<double>();
    s.fan_placement = r.Pod<int>();
    s.seed = r.Pod<uint64_t>();
    s.stats = r.Pod<env::EpisodeStats>();
  }
  if (!r.AtEnd()) throw InputError(what + ": env state blob has trailing bytes (other num_envs?)");
}

torch::Tensor BytesTensor(const std::string& s) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}
std::string TensorBytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), static_cast<size_t>(c.numel()));
}

torch::Tensor RngTensor(const Rng& r) {
  torch::Tensor t = torch::empty({4}, torch::kInt64);
  std::memcpy(t.data_ptr<int64_t>(), r.state(), 4 * sizeof(uint64_t));
  return t;
}
void SetRng(Rng& r, const torch::Tensor& t) {
  uint64_t s[4];
  std::memcpy(s, t.contiguous().data_ptr<int64_t>(), sizeof s);
  r.set_state(s);
}

torch::Tensor U64Tensor(const std::vector<uint64_t>& v) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(v.size())}, torch::kInt64);
  if (!v.empty()) std::memcpy(t.data_ptr<int64_t>(), v.data(), v.size() * sizeof(uint64_t));
  return t;
}

// Adds the seconds from construction to destruction to *acc.
class ScopedTimer {
 public:
  explicit ScopedTimer(double* acc) : acc_(acc), t0_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { *acc_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double* acc_;
  std::chrono::steady_clock::time_point t0_;
};

// Phased schedules (all functions of the number of finished episodes, so they resume exactly).
double Lerp(double a, double b, double frac) { return a + (b - a) * std::min(1.0, std::max(0.0, frac)); }

// Everything the loop carries between VecEnv steps.
struct RunState {
  // Validation (cfg.validation): rows "episode,successes,episodes,mean_capture_time_s,best" and the best so far.
  std::vector<std::string> validation_rows;
  int best_episode = -1;
  int best_successes = -1;
  double best_capture_s = std::numeric_limits<double>::infinity();
  int episodes_done = 0;
  int64_t env_steps = 0;
  int64_t critic_updates = 0;
  int64_t actor_updates = 0;
  std::vector<MetricsRow> metrics;
};

class Run {
 public:
  Run(const env::Scenario& sc, const TrainConfig& cfg, const TrainOptions& opt)
      : base_(sc),
        sc_(sc),
        cfg_(cfg),
        opt_(opt),
        n_p_(sc.num_pursuers),
        obs_dim_(env::ObservationDim(sc.num_pursuers, sc.num_evaders)),
        venv_(&sc_, &cfg_.reward, cfg.num_envs, DeriveSeed(opt.seed, kEnvStream), opt.env_threads),
        init_rng_(DeriveSeed(opt.seed, kInitStream)),
        learner_(MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init_rng_)),
        replay_(cfg.replay_capacity, sc.num_pursuers, obs_dim_, DeriveSeed(opt.seed, kReplayStream)),
        noise_rng_(DeriveSeed(opt.seed, kNoiseStream)),
        ckpt_path_(opt.out_dir + "/checkpoint.pt") {}

  TrainResult Go(const std::function<void(const TrainProgress&)>& progress);

 private:
  void ApplyCurriculum() {
    if (!cfg_.curriculum.enabled) return;
    const double f = Lerp(cfg_.curriculum.start_fraction, 1.0,
                          static_cast<double>(st_.episodes_done) / cfg_.curriculum.episodes);
    sc_.init.distance_m = {base_.init.distance_m.first * f, base_.init.distance_m.second * f};
  }
  double Noise() const {
    return Lerp(cfg_.noise_start, cfg_.noise_end, static_cast<double>(st_.episodes_done) / cfg_.noise_decay_episodes);
  }
  double LrFactor() const {
    return Lerp(1.0, cfg_.lr_decay, static_cast<double>(st_.episodes_done) / cfg_.lr_decay_episodes);
  }
  std::string MetaJson() const;
  void SaveCheckpoint();
  void LoadCheckpoint();
  void WriteMetrics() const;
  void SavePolicy(const std::string& name = "policy.pt");
  /// Evaluates the current actor on the validation episodes and keeps it as policy_best.pt if it is the best.
  void Validate();
  void WriteValidation() const;
  // One VecEnv step of the loop: act (batched forward + noise), step, store transitions, record episodes.
  void ActAndStep(TrainResult::Split* split);
  // The update block due at this step, if any (sequential or on the learner thread). Throws NonFiniteLoss.
  void Learn(TrainResult::Split* split);
  // After a step that finished episodes: validation, checkpoints, metrics. True: stop now (--stop-after).
  bool AfterEpisodes(int episodes_before, TrainResult::Split* split);
  // Moving averages of reward and success over the last 1000 episodes.
  void Window(double* avg_reward, double* success) const;

  const env::Scenario base_;
  env::Scenario sc_;  // the envs' scenario (curriculum edits init.distance_m in place between steps)
  TrainConfig cfg_;
  TrainOptions opt_;
  int n_p_, obs_dim_;
  env::VecEnv venv_;
  Rng init_rng_;
  std::unique_ptr<Learner> learner_;
  ReplayBuffer replay_;
  Rng noise_rng_;
  std::string ckpt_path_;
  RunState st_;
  // Wall time of the whole run: this process's (since t0_) plus what the checkpoint recorded before it
  // (unknown for checkpoints from before the key existed).
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  double wall_before_s_ = 0;
  bool wall_before_known_ = true;
  double WallTotal() const {
    return wall_before_known_
               ? wall_before_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count()
               : -1.0;
  }
  std::vector<float> prev_obs_, actions_, env_actions_, rew_, term_;  // per-step buffers [B, N_p, ...]

  // One block of updates (updates_per_step of them), fixed when it is due: batches sampled, phases decided.
  struct Block {
    std::vector<Batch> batches;
    std::vector<char> actor;  // update the actor in update k?
    double lr_factor = 1;
    int64_t first_step = 1;   // update step number of batches[0] (critic updates so far + 1)
    int done = 0;             // updates applied (a NonFiniteLoss stops the block)
  };
  Block PrepareBlock();
  void RunBlock(Block& b);
  /// Overlapped mode: waits for the in-flight block (no-op if none). Throws its NonFiniteLoss after
  /// correcting the counters to the updates actually applied.
  void WaitBlock();
  Block inflight_;
  bool has_inflight_ = false;
  // Last member: destroyed (joined) first, before anything an in-flight block may still be using.
  std::unique_ptr<AsyncWorker> worker_;  // overlap_updates: the learner thread
};

Run::Block Run::PrepareBlock() {
  Block b;
  b.lr_factor = LrFactor();
  b.first_step = st_.critic_updates + 1;
  for (int u = 0; u < cfg_.updates_per_step; ++u) {
    b.batches.push_back(replay_.Sample(cfg_.batch_size));
    const bool actor = st_.episodes_done >= cfg_.critic_warmup_episodes &&
                       (st_.critic_updates + 1) % cfg_.actor_delay == 0;
    b.actor.push_back(actor ? 1 : 0);
    // Counted when scheduled; WaitBlock/the sequential path take back what a NonFiniteLoss left undone.
    ++st_.critic_updates;
    if (actor) ++st_.actor_updates;
  }
  return b;
}

void Run::RunBlock(Block& b) {
  for (size_t u = 0; u < b.batches.size(); ++u) {
    learner_->Update(b.batches[u], b.actor[u] != 0, b.lr_factor, b.first_step + static_cast<int64_t>(u));
    ++b.done;
  }
}

void Run::WaitBlock() {
  if (!has_inflight_) return;
  has_inflight_ = false;
  try {
    worker_->Wait();
  } catch (const NonFiniteLoss&) {
    st_.critic_updates = inflight_.first_step - 1 + inflight_.done;
    for (size_t u = static_cast<size_t>(inflight_.done); u < inflight_.actor.size(); ++u) st_.actor_updates -= inflight_.actor[u];
    throw;
  }
}

std::string Run::MetaJson() const {
  nlohmann::json j;
  j["version"] = kCheckpointVersion;
  j["algo"] = cfg_.algo;
  j["scenario"] = base_.name;
  j["num_pursuers"] = base_.num_pursuers;
  j["num_evaders"] = base_.num_evaders;
  j["obs_dim"] = obs_dim_;
  j["seed"] = opt_.seed;
  j["config"] = TrainConfigToYaml(cfg_);
  j["wall_s_total"] = WallTotal();  // not compared on resume
  return j.dump();
}

void Run::SaveCheckpoint() {
  torch::serialize::OutputArchive a, learner, replay;
  a.write("meta", c10::IValue(MetaJson()));
  learner_->Save(learner);
  a.write("learner", learner);
  replay_.Save(replay);
  a.write("replay", replay);
  a.write("rng_replay", RngTensor(replay_.rng()));
  a.write("rng_noise", RngTensor(noise_rng_));
  a.write("env_states", BytesTensor(SaveEnvStates(venv_)));
  a.write("episode_counters", U64Tensor(venv_.episode_counters()));
  a.write("vec_obs", torch::from_blob(const_cast<float*>(venv_.obs()),
                                      {cfg_.num_envs, n_p_, obs_dim_}, torch::kFloat32).clone());
  a.write("counters", torch::tensor({static_cast<int64_t>(st_.episodes_done), st_.env_steps, st_.critic_updates,
                                     st_.actor_updates}));
  std::string metrics;
  for (const MetricsRow& r : st_.metrics) metrics += FormatRow(r);
  a.write("metrics", c10::IValue(metrics));
  if (cfg_.validation.every_episodes > 0) {
    std::string rows;
    for (const std::string& r : st_.validation_rows) rows += r + "\n";
    a.write("validation", c10::IValue(rows));
    a.write("validation_best", torch::tensor({static_cast<double>(st_.best_episode),
                                              static_cast<double>(st_.best_successes), st_.best_capture_s},
                                             torch::kFloat64));
  }
  // Streamed to the file: a checkpoint holds the replay buffer (1 GB at 400,000 5v2 transitions), so it is
  // not assembled in memory first (that had tripled the process's peak RSS at every checkpoint).
  WriteFileAtomicWith(ckpt_path_, [&](const std::string& tmp) { a.save_to(tmp); });
}

void Run::LoadCheckpoint() {
  if (!std::filesystem::exists(ckpt_path_)) {
    throw InputError(ckpt_path_ + ": --resume given but there is no checkpoint (run without --resume to start)");
  }
  try {
    torch::serialize::InputArchive a;
    a.load_from(ckpt_path_);  // read from the file, not a copy in memory (the replay buffer can be 1 GB)
    c10::IValue meta_v;
    if (!a.try_read("meta", meta_v) || !meta_v.isString()) throw InputError(ckpt_path_ + ": not a training checkpoint");
    const nlohmann::json meta = nlohmann::json::parse(meta_v.toStringRef());
    if (meta.at("version").get<int>() != kCheckpointVersion) throw InputError(ckpt_path_ + ": unsupported checkpoint version");
    if (meta.at("algo").get<std::string>() != cfg_.algo)
      throw InputError(ckpt_path_ + ": checkpoint is for algo " + meta.at("algo").get<std::string>() + ", not " + cfg_.algo);
    if (meta.at("scenario").get<std::string>() != base_.name || meta.at("obs_dim").get<int>() != obs_dim_)
      throw InputError(ckpt_path_ + ": checkpoint is for scenario " + meta.at("scenario").get<std::string>() +
                       ", not " + base_.name);
    if (meta.at("seed").get<uint64_t>() != opt_.seed)
      throw InputError(ckpt_path_ + ": checkpoint was made with --seed " + std::to_string(meta.at("seed").get<uint64_t>()) +
                       ", not " + std::to_string(opt_.seed));
    if (CanonicalTrainConfigYaml(meta.at("config").get<std::string>(), ckpt_path_ + " (its training config)",
                                 cfg_.algo) != TrainConfigToYaml(cfg_))
      throw InputError(ckpt_path_ + ": the training config differs from the checkpoint's (resume with the run's config.yaml)");
    wall_before_s_ = meta.value("wall_s_total", -1.0);
    wall_before_known_ = wall_before_s_ >= 0;
    torch::serialize::InputArchive learner, replay;
    a.read("learner", learner);
    learner_->Load(learner);
    a.read("replay", replay);
    replay_.Load(replay, ckpt_path_);
    // A fresh tensor per read: InputArchive::read set_()s into a defined tensor, which fails across sizes.
    auto read = [&](const char* key) {
      torch::Tensor x;
      a.read(key, x);
      return x;
    };
    torch::Tensor t = read("rng_replay");
    SetRng(replay_.rng(), t);
    t = read("rng_noise");
    SetRng(noise_rng_, t);
    t = read("counters");
    st_.episodes_done = static_cast<int>(t[0].item<int64_t>());
    st_.env_steps = t[1].item<int64_t>();
    st_.critic_updates = t[2].item<int64_t>();
    st_.actor_updates = t[3].item<int64_t>();
    // Env states need the curriculum of the checkpoint time (envs reset later read sc_).
    ApplyCurriculum();
    venv_.ResetAll();  // sizes the per-env state vectors; overwritten below
    t = read("env_states");
    LoadEnvStates(venv_, TensorBytes(t), ckpt_path_);
    t = read("episode_counters");
    if (t.numel() != cfg_.num_envs) throw InputError(ckpt_path_ + ": episode counters disagree with num_envs");
    std::memcpy(venv_.episode_counters().data(), t.contiguous().data_ptr<int64_t>(), sizeof(uint64_t) * cfg_.num_envs);
    t = read("vec_obs");
    if (t.numel() != static_cast<int64_t>(cfg_.num_envs) * n_p_ * obs_dim_) throw InputError(ckpt_path_ + ": observation buffer size");
    std::memcpy(venv_.mutable_obs(), t.contiguous().data_ptr<float>(), sizeof(float) * t.numel());
    c10::IValue metrics;
    a.read("metrics", metrics);
    st_.metrics.clear();
    std::istringstream ms(metrics.toStringRef());
    std::string line;
    while (std::getline(ms, line)) {
      MetricsRow r{};
      // episode,reward,success,capture,steps,collisions (capture may be empty)
      std::vector<std::string> f;
      std::stringstream ls(line);
      std::string cell;
      while (std::getline(ls, cell, ',')) f.push_back(cell);
      if (f.size() != 6) throw InputError(ckpt_path_ + ": corrupt metrics in checkpoint");
      r.episode = std::stoi(f[0]);
      r.reward = std::stod(f[1]);
      r.success = std::stoi(f[2]);
      r.capture_time_s = f[3].empty() ? 0 : std::stod(f[3]);
      r.steps = std::stoi(f[4]);
      r.collisions = std::stoi(f[5]);
      st_.metrics.push_back(r);
    }
    st_.validation_rows.clear();
    if (cfg_.validation.every_episodes > 0) {
      c10::IValue rows;
      if (!a.try_read("validation", rows) || !rows.isString()) throw InputError(ckpt_path_ + ": no validation state");
      std::istringstream vs(rows.toStringRef());
      for (std::string l; std::getline(vs, l);) st_.validation_rows.push_back(l);
      t = read("validation_best");
      if (t.numel() != 3) throw InputError(ckpt_path_ + ": corrupt validation state");
      const torch::Tensor vb = t.to(torch::kFloat64).contiguous();
      st_.best_episode = static_cast<int>(vb[0].item<double>());
      st_.best_successes = static_cast<int>(vb[1].item<double>());
      st_.best_capture_s = vb[2].item<double>();
      if (st_.best_episode >= 0 && !std::filesystem::exists(opt_.out_dir + "/policy_best.pt"))
        throw InputError(opt_.out_dir + "/policy_best.pt: missing (the checkpoint records a validated best policy)");
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw InputError(ckpt_path_ + ": corrupt checkpoint (" + what.substr(0, what.find('\n')) + ")");
  }
}

void Run::WriteMetrics() const {
  std::string s = std::string(kMetricsHeader) + "\n";
  for (const MetricsRow& r : st_.metrics) s += FormatRow(r);
  WriteFileAtomic(opt_.out_dir + "/metrics.csv", s);
}

void Run::SavePolicy(const std::string& name) {
  PolicyHeader h;
  h.algo = cfg_.algo;
  h.scenario = base_.name;
  h.num_pursuers = base_.num_pursuers;
  h.num_evaders = base_.num_evaders;
  h.obs_dim = obs_dim_;
  h.net = cfg_.net;
  h.residual_on_heuristic = cfg_.residual_on_heuristic;
  h.residual_on_intercept = cfg_.residual_on_intercept;
  SavePolicyFile(opt_.out_dir + "/" + name, h, learner_->actor());
}

void Run::Validate() {
  const std::string cand = opt_.out_dir + "/policy_candidate.pt";
  SavePolicy("policy_candidate.pt");
  const std::unique_ptr<policy::PursuerPolicy> pol = LoadPolicyFile(cand, base_);
  eval::EvalOptions eo;
  eo.episodes = cfg_.validation.episodes;
  eo.seed = static_cast<uint64_t>(cfg_.validation.seed);
  eo.threads = std::max(1, opt_.env_threads);
  const eval::EvalSummary r = eval::Evaluate(base_, cfg_.reward, *pol, eo).summary;
  const double cap = r.successes > 0 ? r.mean_capture_time_s : std::numeric_limits<double>::infinity();
  const bool best = r.successes > st_.best_successes || (r.successes == st_.best_successes && cap < st_.best_capture_s);
  if (best) {
    std::filesystem::rename(cand, opt_.out_dir + "/policy_best.pt");
    st_.best_episode = st_.episodes_done;
    st_.best_successes = r.successes;
    st_.best_capture_s = cap;
  } else {
    std::filesystem::remove(cand);
  }
  char row[160];
  std::snprintf(row, sizeof row, "%d,%d,%d,%.3f,%d", st_.episodes_done, r.successes, r.episodes,
                r.successes > 0 ? cap : 0.0, best ? 1 : 0);
  st_.validation_rows.push_back(row);
  WriteValidation();
}

void Run::WriteValidation() const {
  std::string s = "episode,successes,episodes,mean_capture_time_s,best\n";
  for (const std::string& r : st_.validation_rows) s += r + "\n";
  WriteFileAtomic(opt_.out_dir + "/validation.csv", s);
}

void Run::ActAndStep(TrainResult::Split* split) {
  // Act: one batched forward for all envs, then seeded Gaussian noise, clamped to the action box.
  const int B = cfg_.num_envs;
  const double sigma = Noise();
  std::memcpy(prev_obs_.data(), venv_.obs(), prev_obs_.size() * sizeof(float));
  {
    ScopedTimer timer(&split->act_s);
    const torch::Tensor o = torch::from_blob(prev_obs_.data(), {B, n_p_, obs_dim_}, torch::kFloat32);
    const torch::Tensor a = learner_->Act(o).contiguous();
    std::memcpy(actions_.data(), a.data_ptr<float>(), actions_.size() * sizeof(float));
    for (float& x : actions_) x = static_cast<float>(std::clamp(x + sigma * noise_rng_.Normal(), -1.0, 1.0));
  }
  // Step, store the transitions (next obs is the post-step obs, before any reset), record episodes.
  {
    ScopedTimer timer(&split->env_s);
    if (cfg_.residual_on_heuristic || cfg_.residual_on_intercept) {
      // The envs fly clamp(rule + action); the replay keeps the actor's (residual) action.
      const size_t per = static_cast<size_t>(n_p_) * env::kActionDim;
      const bool intercept = cfg_.residual_on_intercept;
      venv_.StepWith(env_actions_.data(), [this, per, intercept](int b, const env::PursuitEnv& e, float* a) {
        std::memcpy(a, actions_.data() + b * per, per * sizeof(float));
        policy::AddRuleActions(intercept, e, a);
      });
    } else {
      venv_.Step(actions_.data());
    }
  }
  for (size_t k = 0; k < rew_.size(); ++k) rew_[k] = static_cast<float>(venv_.rewards()[k] * cfg_.reward_scale);
  for (int b = 0; b < B; ++b) term_[b] = venv_.terminated()[b] ? 1.0f : 0.0f;
  {
    ScopedTimer timer(&split->replay_s);
    replay_.Add(B, prev_obs_.data(), actions_.data(), rew_.data(), venv_.obs(), term_.data());
  }
  std::vector<env::CompletedEpisode> done = venv_.completed();
  std::sort(done.begin(), done.end(), [](const auto& x, const auto& y) { return x.env_index < y.env_index; });
  for (const env::CompletedEpisode& c : done) {
    if (st_.episodes_done >= opt_.episodes) break;
    const env::EpisodeStats& e = c.stats;
    st_.metrics.push_back({st_.episodes_done + 1, e.team_reward, e.success() ? 1 : 0, e.capture_time_s, e.decisions,
                           e.collisions});
    ++st_.episodes_done;
  }
  ApplyCurriculum();
  {
    ScopedTimer timer(&split->env_s);
    venv_.ResetDone();
  }
  ++st_.env_steps;
}

void Run::Learn(TrainResult::Split* split) {
  // Learn on the fixed schedule; phased: critic-only during warm-up, then one actor update per actor_delay.
  // Sequential: the block runs now and the envs act with its result from the next step. Overlapped: the
  // block runs on the learner thread until the next block is due; the envs act meanwhile with the actor
  // of the block before (synced here, after waiting for it).
  if (replay_.size() < std::max(cfg_.learning_starts, cfg_.batch_size) ||
      st_.env_steps % cfg_.steps_per_update != 0 || cfg_.updates_per_step <= 0)
    return;
  if (worker_) {
    {
      ScopedTimer timer(&split->update_s);
      WaitBlock();
      learner_->SyncActing();
    }
    ScopedTimer timer(&split->replay_s);
    inflight_ = PrepareBlock();
    has_inflight_ = true;
    worker_->Submit([this] { RunBlock(inflight_); });
    return;
  }
  Block b;
  {
    ScopedTimer timer(&split->replay_s);
    b = PrepareBlock();
  }
  ScopedTimer timer(&split->update_s);
  try {
    RunBlock(b);
  } catch (const NonFiniteLoss&) {
    st_.critic_updates = b.first_step - 1 + b.done;
    for (size_t u = static_cast<size_t>(b.done); u < b.actor.size(); ++u) st_.actor_updates -= b.actor[u];
    throw;
  }
  learner_->SyncActing();
}

bool Run::AfterEpisodes(int before, TrainResult::Split* split) {
  // Validation first: a checkpoint taken at the same step then already holds its outcome.
  const int vevery = cfg_.validation.every_episodes;
  if (vevery > 0 && (before / vevery != st_.episodes_done / vevery || st_.episodes_done >= opt_.episodes)) {
    WaitBlock();
    ScopedTimer timer(&split->io_s);
    Validate();
  }
  // Checkpoint at the step where the episode counter crosses a multiple of checkpoint_every_episodes.
  const int every = cfg_.checkpoint_every_episodes;
  const bool crossed = before / every != st_.episodes_done / every;
  const bool stop = opt_.stop_after_episodes > 0 && st_.episodes_done >= opt_.stop_after_episodes;
  if ((crossed || stop) && st_.episodes_done < opt_.episodes) {
    WaitBlock();  // a checkpoint holds no half-done block (resume continues identically)
    ScopedTimer timer(&split->io_s);
    SaveCheckpoint();
    WriteMetrics();
  }
  if (stop && st_.episodes_done < opt_.episodes) return true;
  // metrics.csv also between checkpoints, for monitoring (a resume rewrites it from the checkpoint).
  if (!crossed && before / 100 != st_.episodes_done / 100) {
    ScopedTimer timer(&split->io_s);
    WriteMetrics();
  }
  return false;
}

void Run::Window(double* avg_reward, double* success) const {
  const size_t n = std::min<size_t>(1000, st_.metrics.size());
  double r = 0, s = 0;
  for (size_t k = st_.metrics.size() - n; k < st_.metrics.size(); ++k) {
    r += st_.metrics[k].reward;
    s += st_.metrics[k].success;
  }
  *avg_reward = n ? r / n : 0;
  *success = n ? s / n : 0;
}

TrainResult Run::Go(const std::function<void(const TrainProgress&)>& progress) {
  MakeDirs(opt_.out_dir);
  if (opt_.resume) {
    LoadCheckpoint();
  } else {
    ApplyCurriculum();
    venv_.ResetAll();
  }
  WriteFileAtomic(opt_.out_dir + "/config.yaml", TrainConfigToYaml(cfg_));

  const int B = cfg_.num_envs;
  prev_obs_.assign(static_cast<size_t>(B) * n_p_ * obs_dim_, 0.0f);
  actions_.assign(static_cast<size_t>(B) * n_p_ * env::kActionDim, 0.0f);
  env_actions_.assign(actions_.size(), 0.0f);
  rew_.assign(static_cast<size_t>(B) * n_p_, 0.0f);
  term_.assign(B, 0.0f);
  const auto t0 = std::chrono::steady_clock::now();
  t0_ = t0;
  const int start_episodes = st_.episodes_done;
  TrainResult res;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  if (cfg_.overlap_updates) {
    const int threads = torch::get_num_threads();
    worker_ = std::make_unique<AsyncWorker>([threads] { nn::SetComputeThreadsHere(threads); });
  }

  try {
    while (st_.episodes_done < opt_.episodes) {
      const double sigma = Noise();
      const int before = st_.episodes_done;
      ActAndStep(&res.split);
      Learn(&res.split);
      if (st_.episodes_done == before) continue;
      const double el = elapsed();
      TrainProgress p;
      p.episodes_done = st_.episodes_done;
      p.episodes_total = opt_.episodes;
      p.episodes_per_s = (st_.episodes_done - start_episodes) / std::max(el, 1e-9);
      p.eta_s = p.episodes_per_s > 0 ? (opt_.episodes - st_.episodes_done) / p.episodes_per_s : 0;
      Window(&p.avg_reward_1000, &p.success_1000);
      p.updates = st_.critic_updates;
      p.noise = sigma;
      if (progress) progress(p);
      if (AfterEpisodes(before, &res.split)) break;
    }
    WaitBlock();
  } catch (const NonFiniteLoss& e) {
    // A loss became NaN/inf: save what was learned so far (the failing update was not applied) and stop.
    SaveCheckpoint();
    WriteMetrics();
    SavePolicy();
    res.non_finite = true;
    res.message = e.what();
    res.episodes_done = st_.episodes_done;
    res.updates = st_.critic_updates;
    res.env_steps = st_.env_steps;
    res.wall_s = elapsed();
    res.wall_total_s = WallTotal();
    return res;
  }
  if (st_.episodes_done >= opt_.episodes) {
    ScopedTimer timer(&res.split.io_s);
    SaveCheckpoint();
    WriteMetrics();
    if (cfg_.validation.every_episodes > 0 && st_.best_episode >= 0) {
      // policy.pt is the validated best; the last one stays available.
      SavePolicy("policy_last.pt");
      WriteFileAtomic(opt_.out_dir + "/policy.pt", ReadFile(opt_.out_dir + "/policy_best.pt"));
    } else {
      SavePolicy();
    }
  }
  res.episodes_done = st_.episodes_done;
  res.updates = st_.critic_updates;
  res.env_steps = st_.env_steps;
  res.wall_s = elapsed();
  res.wall_total_s = WallTotal();
  res.episodes_per_s = (st_.episodes_done - start_episodes) / std::max(res.wall_s, 1e-9);
  Window(&res.avg_reward_1000, &res.success_1000);
  res.best_episode = st_.best_episode;
  res.best_successes = st_.best_successes;
  res.best_capture_s = st_.best_capture_s;
  return res;
}

}  // namespace

TrainResult Train(const env::Scenario& scenario, const TrainConfig& cfg, const TrainOptions& opt,
                  const std::function<void(const TrainProgress&)>& progress) {
  std::string err;
  if (!cfg.IsValid(&err)) throw InputError("training config: " + err);
  if (opt.episodes < 1) throw InputError("--episodes " + std::to_string(opt.episodes) + ": must be >= 1");
  if (opt.out_dir.empty()) throw InputError("--out: an output directory is required");
  Run run(scenario, cfg, opt);
  return run.Go(progress);
}

}  // namespace uavpursuit::rl
