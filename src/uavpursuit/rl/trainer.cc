#include "uavpursuit/rl/trainer.h"

#include <sys/resource.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <utility>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/dir_lock.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/report/learner_log.h"
#include "uavpursuit/report/training_log.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/policy/residual.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learner.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/schedules.h"

namespace uavpursuit::rl {
namespace {
// Envs per stepping thread below which a step stays on one thread (StepThreads).
constexpr int kEnvsPerStepThread = 64;

// Seed streams of one run (DeriveSeed(seed, k)).
enum Stream : uint64_t {
  kEnvStream = 1,
  kInitStream = 2,
  kReplayStream = 3,
  kNoiseStream = 4,
  kDropoutStream = 5,
  kStartReplayStream = 6
};

// User + system CPU time of this process (every thread) so far.
double ProcessCpuSeconds() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return sec(ru.ru_utime) + sec(ru.ru_stime);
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

UpdateCounts operator+(UpdateCounts a, const UpdateCounts& b) { return {a.critic + b.critic, a.actor + b.actor}; }
UpdateCounts operator-(UpdateCounts a, const UpdateCounts& b) { return {a.critic - b.critic, a.actor - b.actor}; }

// Threads stepping the VecEnv: a second one only for large batches of envs. With the pool's spinning
// hand-over a second thread pays from 16 envs in a benchmark that steps back to back (build/sim_bench,
// 3v1_fan, idle, sixteenth session: 16 / 64 / 256 envs 12.8 / 50 / 204 us on one thread, 10.7 / 32 / 112 us
// on two), but in a training the second core already has work while the envs step: the overlapped
// off-policy learner's updates, MAPPO's critic forwards of the rollout (and between steps the acting forward
// outlasts the pool's spin). So the configs' 16 envs step on one thread and `--threads 2` goes to the learner
// (SetUpdateThreads). Results do not depend on it.
int StepThreads(const TrainConfig& cfg, const TrainOptions& opt) {
  return cfg.num_envs >= kEnvsPerStepThread * 2 ? opt.env_threads : 1;
}

// The validation episodes' scenario: validation.scenario's file, which must have the training scenario's teams,
// or the training scenario itself.
env::Scenario ValidationScenario(const env::Scenario& sc, const ValidationConfig& v) {
  if (v.scenario.empty()) return sc;
  env::Scenario val = env::LoadScenario(v.scenario);
  if (val.num_pursuers != sc.num_pursuers || val.num_evaders != sc.num_evaders) {
    throw InputError("validation.scenario = " + v.scenario + ": has " + std::to_string(val.num_pursuers) + "v" +
                     std::to_string(val.num_evaders) + ", must have the training scenario's teams (" + sc.name + ", " +
                     std::to_string(sc.num_pursuers) + "v" + std::to_string(sc.num_evaders) + ")");
  }
  return val;
}

class Run {
 public:
  Run(const env::Scenario& sc, const TrainConfig& cfg, const TrainOptions& opt)
      : base_(sc),
        val_(ValidationScenario(sc, cfg.validation)),
        sc_(sc),
        cfg_(cfg),
        opt_(opt),
        n_p_(sc.num_pursuers),
        obs_dim_(env::ObservationDim(sc.num_pursuers, sc.num_evaders)),
        venv_(&sc_, &cfg_.reward, cfg.num_envs, DeriveSeed(opt.seed, kEnvStream), StepThreads(cfg, opt)),
        init_rng_(DeriveSeed(opt.seed, kInitStream)),
        learner_(MakeLearner(cfg, sc.num_pursuers, sc.num_evaders, init_rng_,
                             {DeriveSeed(opt.seed, kReplayStream), DeriveSeed(opt.seed, kNoiseStream),
                              DeriveSeed(opt.seed, kDropoutStream)})),
        ckpt_path_(opt.out_dir + "/checkpoint.pt") {
    learner_->SetUpdateThreads(opt.env_threads);
    const std::string rule = ResidualRuleSpec(cfg_);
    if (!rule.empty()) residual_ = std::make_unique<policy::ResidualRule>(rule, cfg_.residual_scale, base_, "residual_on");
  }

  TrainResult Go(const std::function<void(const TrainProgress&)>& progress);

 private:
  // The schedules at the current episode count, with the counters (what the learner sees).
  TrainClock Clock() const {
    TrainClock c;
    c.episodes_done = st_.episodes_done;
    c.env_steps = st_.env_steps;
    c.updates = st_.updates;
    c.noise = NoiseSigma(cfg_, st_.episodes_done);
    c.lr_factor = LrFactor(cfg_, st_.episodes_done);
    return c;
  }
  void ApplyCurriculum() {
    const int episodes = cfg_.curriculum.success_gate > 0 ? curriculum_episodes_ : st_.episodes_done;
    const double f = CurriculumScale(cfg_, episodes);
    sc_.init.distance_m = {base_.init.distance_m.first * f, base_.init.distance_m.second * f};
    // Evader speeds: the scenario's randomization (or none) times the curriculum's factor; once the factor is 1
    // the scenario's own section again, so the episodes are those of a run without the curriculum.
    sc_.randomize = base_.randomize;
    const double fs = CurriculumSpeedScale(cfg_, episodes);
    if (fs != 1.0) {
      sc_.randomize.enabled = true;  // an absent section's ranges are [1, 1]: the factor exactly
      sc_.randomize.evader_speed_scale = {base_.randomize.evader_speed_scale.first * fs,
                                          base_.randomize.evader_speed_scale.second * fs};
    }
  }
  CheckpointMeta Meta() const;
  void Save() { SaveCheckpoint(ckpt_path_, Meta(), WallTotal(), *learner_, venv_, st_, Validating()); }
  void Resume();
  void WriteMetrics() const;
  void ReadWallRows();
  void WriteTarget() const;
  void SavePolicy(const std::string& name = "policy.pt");
  bool Validating() const { return cfg_.validation.every_episodes > 0; }
  /// Evaluates the current actor on the validation episodes and keeps it as policy_best.pt if it is the best.
  void Validate();
  void WriteValidation() const;
  // One VecEnv step of the loop: act (exploring), step, hand the transitions to the learner, record episodes.
  void ActAndStep(TrainResult::Split* split);
  // The update work due at this step, if any (sequential or on the learner thread). Throws NonFiniteLoss.
  void Learn(TrainResult::Split* split);
  void ChooseNextStart(int b, bool success);
  // After a step that finished episodes: validation, checkpoints, metrics. True: stop now (--stop-after).
  bool AfterEpisodes(int episodes_before, TrainResult::Split* split);
  // Moving averages of reward and success over the last 1000 episodes.
  void Window(double* avg_reward, double* success) const;
  // After `work` ran or threw NonFiniteLoss: takes back the updates it scheduled but did not apply (a
  // NonFiniteLoss; ppo.target_kl's early stop).
  void Unschedule(const UpdateWork& work) { st_.updates = st_.updates - (work.scheduled() - work.applied()); }
  /// Overlapped mode: waits for the work in flight (no-op if none). Rethrows its NonFiniteLoss after
  /// correcting the counters to the updates actually applied.
  void WaitWork();
  /// Appends the statistics of a finished work, if its learner logs any, to learner.csv's rows.
  void RecordDiagnostics(const UpdateWork& work);

  const env::Scenario base_;
  const env::Scenario val_;  // the validation episodes' scenario (validation.scenario, or base_)
  env::Scenario sc_;  // the envs' scenario (curriculum edits init.distance_m in place between steps)
  TrainConfig cfg_;
  TrainOptions opt_;
  int n_p_, obs_dim_;
  env::VecEnv venv_;
  Rng init_rng_;
  std::unique_ptr<Learner> learner_;
  std::unique_ptr<policy::ResidualRule> residual_;  // the rule the actions are residual on, or null
  std::string ckpt_path_;
  std::unique_ptr<DirectoryLock> lock_;  ///< out_dir/.lock for the run's lifetime: one writer per run
  LoopState st_;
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
  std::vector<float> msgs_, mask_;  // held messages [B, N_p, N_p, L] and their mask (a channel that is not perfect)
  // wall_time.csv rows (episode, wall_s of the whole run); restored from the file on resume up to the checkpoint.
  std::vector<std::pair<int, double>> wall_rows_;
  // Stop when good: set by the validation that reached cfg.validation.until_success (or on resuming a run that
  // had, from target.json).
  bool reached_ = false;
  bool interrupted_ = false;  // TrainOptions::stop_requested seen: checkpoint at this boundary and stop
  int target_episode_ = -1;
  int64_t target_env_steps_ = -1;
  double target_wall_s_ = -1;

  // Counted in st_.updates when scheduled; Unschedule takes back what a work left undone.
  // The episode count the curriculum reads with curriculum.success_gate (CurriculumEpisodes; recomputed from
  // the metrics on resume); without a gate it reads st_.episodes_done.
  int curriculum_episodes_ = 0;
  std::unique_ptr<UpdateWork> inflight_;
  // Last member: destroyed (joined) first, before anything in-flight work may still be using.
  std::unique_ptr<AsyncWorker> worker_;  // overlap_updates: the learner thread
};

void Run::WaitWork() {
  if (!inflight_) return;
  const std::unique_ptr<UpdateWork> work = std::move(inflight_);
  try {
    learner_->HelpUpdate([this] { return !worker_->busy(); });
    worker_->Wait();
  } catch (const NonFiniteLoss&) {
    Unschedule(*work);
    throw;
  }
  Unschedule(*work);
  RecordDiagnostics(*work);
}

void Run::RecordDiagnostics(const UpdateWork& work) {
  const std::vector<std::pair<std::string, double>> d = work.diagnostics();
  if (d.empty()) return;
  std::string header = report::kLearnerLogKeyColumns;
  for (const auto& [name, value] : d) header += "," + name;
  if (st_.learner_log_header.empty()) st_.learner_log_header = header;
  UAVP_CHECK(header == st_.learner_log_header);  // one learner, the same statistics every time
  std::string row = std::to_string(st_.episodes_done) + "," + std::to_string(st_.env_steps * cfg_.num_envs) + "," +
                    std::to_string(st_.updates.critic);
  char cell[32];
  for (const auto& [name, value] : d) {
    std::snprintf(cell, sizeof cell, ",%.6g", value);
    row += cell;
  }
  st_.learner_log_rows.push_back(row);
}

CheckpointMeta Run::Meta() const {
  CheckpointMeta m;
  m.algo = cfg_.algo;
  m.scenario = base_.name;
  m.num_pursuers = base_.num_pursuers;
  m.num_evaders = base_.num_evaders;
  m.obs_dim = obs_dim_;
  m.seed = opt_.seed;
  m.config_yaml = TrainConfigToYaml(cfg_);
  m.scenario_digest = base_.content_digest;
  m.scenario_file = env::ContentFiles(base_);
  if (!cfg_.validation.scenario.empty()) {
    m.validation_digest = val_.content_digest;
    m.validation_file = env::ContentFiles(val_);
  }
  m.channel = env::CommsToYaml(base_.comms);
  return m;
}

void Run::Resume() {
  LoadedCheckpoint c = LoadCheckpoint(ckpt_path_, Meta(), Validating(), *learner_);
  wall_before_s_ = c.wall_s_total;
  wall_before_known_ = wall_before_s_ >= 0;
  st_ = std::move(c.state);
  curriculum_episodes_ = CurriculumEpisodes(cfg_, st_.metrics);
  // Env states need the curriculum of the checkpoint time (envs reset later read sc_).
  ApplyCurriculum();
  venv_.ResetAll();  // sizes the per-env state vectors; overwritten next
  RestoreEnvs(c.envs, venv_, ckpt_path_);
  if (st_.best_episode >= 0 && !PathExists(opt_.out_dir + "/policy_best.pt"))
    throw InputError(opt_.out_dir + "/policy_best.pt: missing (the checkpoint records a validated best policy)");
  // Damaged, it would become policy.pt at the end. (Its identity is checked there: a validation after this
  // checkpoint, redone by the resumed run, may have written the file on disk.)
  if (st_.best_episode >= 0)
    VerifyChecksummedFile(opt_.out_dir + "/policy_best.pt", "policy file", EndsLikeZipArchive);
  ReadWallRows();
  // A run that stopped at its target checkpointed there and then wrote target.json: it is finished.
  const std::string target = opt_.out_dir + "/target.json";
  if (cfg_.validation.until_success > 0 && PathExists(target)) {
    nlohmann::json j;
    try {
      j = ReadJsonFile(target, /*warn_if_unchecked=*/true);
      if (j.at("episode").get<int>() == st_.episodes_done) {
        reached_ = true;
        target_episode_ = st_.episodes_done;
        target_env_steps_ = j.at("env_steps").get<int64_t>();
        target_wall_s_ = j.at("wall_s").get<double>();
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(target + ": not a target record of this trainer (" + e.what() + ")");
    }
  }
}

void Run::WriteMetrics() const {
  WriteFileAtomic(opt_.out_dir + "/metrics.csv", report::FormatTrainingLog(st_.metrics));
  std::string w = "episode,wall_s\n";
  char row[64];
  for (const auto& [episode, wall_s] : wall_rows_) {
    std::snprintf(row, sizeof row, "%d,%.3f\n", episode, wall_s);
    w += row;
  }
  WriteFileAtomic(opt_.out_dir + "/wall_time.csv", w);
  if (!st_.learner_log_header.empty()) {
    std::string l = st_.learner_log_header + "\n";
    for (const std::string& r : st_.learner_log_rows) l += r + "\n";
    WriteFileAtomic(opt_.out_dir + "/learner.csv", l);
  }
}

// The wall_time.csv rows of the episodes the checkpoint holds (rows past it are redone). A missing or unreadable
// file (it is not reproducible and not in the checkpoint) only loses those rows: the curves interpolate.
void Run::ReadWallRows() {
  wall_rows_.clear();
  const std::string path = opt_.out_dir + "/wall_time.csv";
  if (!PathExists(path)) return;
  std::istringstream in(ReadFile(path));
  std::string line;
  std::getline(in, line);
  if (line != "episode,wall_s") return;
  while (std::getline(in, line)) {
    int episode = 0;
    double wall_s = 0;
    if (std::sscanf(line.c_str(), "%d,%lf", &episode, &wall_s) != 2 || episode > st_.episodes_done) break;
    if (!wall_rows_.empty() && episode <= wall_rows_.back().first) break;
    wall_rows_.emplace_back(episode, wall_s);
  }
}

void Run::WriteTarget() const {
  nlohmann::json j{{"until_success", cfg_.validation.until_success},
                   {"episode", target_episode_},
                   {"env_steps", target_env_steps_},
                   {"wall_s", target_wall_s_},
                   {"validation_episodes", cfg_.validation.episodes},
                   {"validation_successes", st_.best_successes}};
  WriteChecksummedJsonFile(opt_.out_dir + "/target.json", j);  // verified on resume (ReadJsonFile)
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
  h.residual_on = cfg_.residual_on;
  h.residual_scale = cfg_.residual_scale;
  SavePolicyFile(opt_.out_dir + "/" + name, h, learner_->actor());
}

void Run::Validate() {
  const std::string cand = opt_.out_dir + "/policy_candidate.pt";
  SavePolicy("policy_candidate.pt");
  const std::unique_ptr<policy::PursuerPolicy> pol = LoadPolicyFile(cand, val_);
  eval::EvalOptions eo;
  eo.episodes = cfg_.validation.episodes;
  eo.seed = static_cast<uint64_t>(cfg_.validation.seed);
  eo.threads = std::max(1, opt_.env_threads);
  const eval::EvalSummary r = eval::Evaluate(val_, cfg_.reward, *pol, eo).summary;
  const double cap = r.successes > 0 ? r.mean_capture_time_s : std::numeric_limits<double>::infinity();
  const bool best = r.successes > st_.best_successes || (r.successes == st_.best_successes && cap < st_.best_capture_s);
  if (best) {
    st_.best_sha256 = Sha256OfFile(cand);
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
  const double target = cfg_.validation.until_success;
  if (target > 0 && r.successes >= target * r.episodes - 1e-9) {
    reached_ = true;
    target_episode_ = st_.episodes_done;
    target_env_steps_ = st_.env_steps * cfg_.num_envs;
    target_wall_s_ = WallTotal();
  }
}

void Run::WriteValidation() const {
  std::string s = std::string(report::kValidationLogHeader) + "\n";
  for (const std::string& r : st_.validation_rows) s += r + "\n";
  WriteFileAtomic(opt_.out_dir + "/validation.csv", s);
}

void Run::ActAndStep(TrainResult::Split* split) {
  // Act: one batched forward for all envs, exploring (the off-policy learners add seeded Gaussian noise).
  const int B = cfg_.num_envs;
  std::memcpy(prev_obs_.data(), venv_.obs(), prev_obs_.size() * sizeof(float));
  ActOutput acted;
  {
    ScopedTimer timer(&split->act_s);
    if (venv_.env(0).acts_on_messages() && learner_->ActsOnMessages()) {
      // A channel that is not perfect or a team of varying size: each pursuer acts on the messages it holds
      // (decentralized execution;
      // the replay keeps the observations, and with held_message_updates these messages for the actor's update).
      const int L = env::LocalObservationDim(base_.num_evaders);
      const size_t per_msgs = static_cast<size_t>(n_p_) * n_p_ * L, per_mask = static_cast<size_t>(n_p_) * n_p_;
      msgs_.resize(B * per_msgs);
      mask_.resize(B * per_mask);
      for (int b = 0; b < B; ++b) venv_.env(b).ReceivedMessages(msgs_.data() + b * per_msgs, mask_.data() + b * per_mask);
      acted = learner_->ActOnMessages(torch::from_blob(msgs_.data(), {B, n_p_, n_p_, L}, torch::kFloat32),
                                      torch::from_blob(mask_.data(), {B, n_p_, n_p_}, torch::kFloat32), Clock(),
                                      /*explore=*/true);
    } else {
      const torch::Tensor o = torch::from_blob(prev_obs_.data(), {B, n_p_, obs_dim_}, torch::kFloat32);
      acted = learner_->Act(o, Clock(), /*explore=*/true);
    }
    std::memcpy(actions_.data(), acted.actions.data_ptr<float>(), actions_.size() * sizeof(float));
  }
  // Step, hand over the transitions (next obs is the post-step obs, before any reset), record episodes.
  {
    ScopedTimer timer(&split->env_s);
    if (residual_) {
      // The envs fly clamp(rule + scale x action); the learner keeps the actor's (residual) action.
      const size_t per = static_cast<size_t>(n_p_) * env::kActionDim;
      venv_.StepWith(env_actions_.data(), [this, per](int b, const env::PursuitEnv& e, float* a) {
        std::memcpy(a, actions_.data() + b * per, per * sizeof(float));
        residual_->Apply(e, a);
      });
    } else {
      venv_.Step(actions_.data());
    }
  }
  for (size_t k = 0; k < rew_.size(); ++k) rew_[k] = static_cast<float>(venv_.rewards()[k] * cfg_.reward_scale);
  for (int b = 0; b < B; ++b) term_[b] = venv_.terminated()[b] ? 1.0f : 0.0f;
  {
    ScopedTimer timer(&split->replay_s);
    Transitions t;
    t.n = B;
    t.obs = prev_obs_.data();
    t.act = actions_.data();
    t.rew = rew_.data();
    t.next_obs = venv_.obs();
    t.terminated = term_.data();
    t.truncated = venv_.truncated();
    t.acted = &acted;
    learner_->Observe(t);
  }
  std::vector<env::CompletedEpisode> done = venv_.completed();
  std::sort(done.begin(), done.end(), [](const auto& x, const auto& y) { return x.env_index < y.env_index; });
  for (const env::CompletedEpisode& c : done) {
    if (st_.episodes_done >= opt_.episodes) break;
    const env::EpisodeStats& e = c.stats;
    // The step that ended the episode is counted: env_steps_ + 1 VecEnv steps of B envs.
    st_.metrics.push_back({st_.episodes_done + 1, e.team_reward, e.success(), e.capture_time_s, e.decisions,
                           e.collisions, (st_.env_steps + 1) * B});
    ++st_.episodes_done;
    if (cfg_.curriculum.success_gate > 0 && CurriculumGateOpen(cfg_.curriculum, st_.metrics, st_.metrics.size() - 1))
      ++curriculum_episodes_;
    if (const double w = WallTotal(); w >= 0) wall_rows_.emplace_back(st_.episodes_done, w);
    if (cfg_.start_replay.prob > 0) ChooseNextStart(c.env_index, e.success());
  }
  ApplyCurriculum();
  {
    ScopedTimer timer(&split->env_s);
    venv_.ResetDone();
  }
  ++st_.env_steps;
}

// Start replay: env b's episode that just ended updates the kept failed starts and may give env b's next start.
// Called in env order for the episodes of a step, one draw per finished episode from its own seed (DeriveSeed
// of the episode's number): the choice depends on the run's seed and history only, not on the thread count, and
// a resume continues it (the kept starts are in the checkpoint).
void Run::ChooseNextStart(int b, bool success) {
  const uint64_t draw = DeriveSeed(DeriveSeed(opt_.seed, kStartReplayStream), static_cast<uint64_t>(st_.episodes_done));
  if (const std::optional<uint64_t> start =
          NextStart(cfg_.start_replay, venv_.episode_seed(b), success, draw, &st_.start_replay)) {
    venv_.SetNextSeed(b, *start);
    ++st_.start_replays;
  }
}

void Run::Learn(TrainResult::Split* split) {
  // Learn when the learner says work is due. Sequential: the work runs now and the envs act with its result
  // from the next step. Overlapped: the work runs on the learner thread until the next work is due; the envs
  // act meanwhile with the policy of the work before (synced here, after waiting for it).
  if (!learner_->UpdateDue(Clock())) return;
  if (worker_) {
    // The next work is prepared (its minibatches sampled) before waiting for the one in flight — the same draws
    // from the same replay as after it: the learner thread neither samples nor adds — so that while the acting
    // thread would only wait, it can do the part of the next work the running one cannot change (RunAhead).
    std::unique_ptr<UpdateWork> next;
    {
      ScopedTimer timer(&split->replay_s);
      next = learner_->PrepareUpdate(Clock());
    }
    {
      ScopedTimer timer(&split->update_s);
      if (inflight_) next->RunAhead(*inflight_);
      WaitWork();
      learner_->SyncActing();
    }
    inflight_ = std::move(next);
    st_.updates = st_.updates + inflight_->scheduled();
    worker_->Submit([work = inflight_.get()] { work->Run(); });
    return;
  }
  std::unique_ptr<UpdateWork> work;
  {
    ScopedTimer timer(&split->replay_s);
    work = learner_->PrepareUpdate(Clock());
    st_.updates = st_.updates + work->scheduled();
  }
  ScopedTimer timer(&split->update_s);
  try {
    work->Run();
  } catch (const NonFiniteLoss&) {
    Unschedule(*work);
    throw;
  }
  Unschedule(*work);
  RecordDiagnostics(*work);
  learner_->SyncActing();
}

bool Run::AfterEpisodes(int before, TrainResult::Split* split) {
  // Validation first: a checkpoint taken at the same step then already holds its outcome.
  const int vevery = cfg_.validation.every_episodes;
  if (vevery > 0 && (before / vevery != st_.episodes_done / vevery || st_.episodes_done >= opt_.episodes)) {
    WaitWork();
    ScopedTimer timer(&split->io_s);
    Validate();
  }
  // Checkpoint at the step where the episode counter crosses a multiple of checkpoint_every_episodes.
  const int every = cfg_.checkpoint_every_episodes;
  const bool crossed = before / every != st_.episodes_done / every;
  if (opt_.stop_requested != nullptr && opt_.stop_requested->load()) interrupted_ = true;
  const bool stop = interrupted_ || (opt_.stop_after_episodes > 0 && st_.episodes_done >= opt_.stop_after_episodes);
  if (reached_) {  // stop when good: checkpoint here, then record the target (a resume sees both)
    WaitWork();
    ScopedTimer timer(&split->io_s);
    Save();
    WriteMetrics();
    WriteTarget();
    return true;
  }
  if ((crossed || stop) && st_.episodes_done < opt_.episodes) {
    WaitWork();  // a checkpoint holds no half-done work (resume continues identically)
    ScopedTimer timer(&split->io_s);
    Save();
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
    s += st_.metrics[k].success ? 1 : 0;
  }
  *avg_reward = n ? r / n : 0;
  *success = n ? s / n : 0;
}

TrainResult Run::Go(const std::function<void(const TrainProgress&)>& progress) {
  MakeDirs(opt_.out_dir);
  // Two writers would leave a mix of two runs (a `train` beside another, or beside the study training it).
  lock_ = std::make_unique<DirectoryLock>(opt_.out_dir, opt_.lock_command);
  if (!opt_.resume && PathExists(ckpt_path_))  // one that finished between the caller's checks and the lock
    throw InputError(opt_.out_dir + ": holds a training run (checkpoint.pt); --resume continues it");
  if (!opt_.resume)
    for (const auto& [path, content] : opt_.files_when_locked) WriteFileAtomic(path, content);
  if (opt_.resume) {
    Resume();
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
  const double cpu0 = ProcessCpuSeconds();
  const int64_t spin0 = SpinNanoseconds().load();
  auto cpu_accounting = [&](TrainResult* r) {
    r->cpu_s = ProcessCpuSeconds() - cpu0;
    r->spin_s = 1e-9 * static_cast<double>(SpinNanoseconds().load() - spin0);
  };
  const int start_episodes = st_.episodes_done;
  TrainResult res;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  if (cfg_.overlap_updates) {
    const int threads = torch::get_num_threads();
    worker_ = std::make_unique<AsyncWorker>([threads] { nn::SetComputeThreadsHere(threads); });
  }

  try {
    while (st_.episodes_done < opt_.episodes && !reached_) {
      const double sigma = NoiseSigma(cfg_, st_.episodes_done);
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
      p.updates = st_.updates.critic;
      p.noise = sigma;
      if (progress) progress(p);
      if (AfterEpisodes(before, &res.split)) break;
    }
    WaitWork();
  } catch (const NonFiniteLoss& e) {
    // A loss became NaN/inf: save what was learned so far (the failing update was not applied) and stop.
    Save();
    WriteMetrics();
    SavePolicy();
    res.non_finite = true;
    res.message = e.what();
    res.episodes_done = st_.episodes_done;
    res.updates = st_.updates.critic;
    res.env_steps = st_.env_steps;
    res.wall_s = elapsed();
    res.wall_total_s = WallTotal();
    cpu_accounting(&res);
    return res;
  }
  const bool finished = st_.episodes_done >= opt_.episodes || reached_;
  if (finished) {
    ScopedTimer timer(&res.split.io_s);
    if (!reached_) Save();  // a run stopped at its target saved its checkpoint when it got there
    // The logs again from the state (the checkpoint's): a resumed finished run restores an edited or lost one.
    WriteMetrics();
    if (Validating()) WriteValidation();
    if (Validating() && st_.best_episode >= 0) {
      // policy.pt is the validated best; the last one stays available.
      SavePolicy("policy_last.pt");
      const std::string best_path = opt_.out_dir + "/policy_best.pt", best = ReadFile(best_path);
      VerifyChecksummedBytes(best, best_path, "policy file", EndsLikeZipArchive);
      if (!st_.best_sha256.empty() && Sha256Hex(best) != st_.best_sha256)
        throw InputError(best_path + ": not the validated best policy this run recorded (its SHA-256 differs): "
                         "replaced since, or written by a validation after the checkpoint this run resumed from "
                         "(then resume with a larger --episodes, past that validation); else restore it");
      WriteFileAtomic(opt_.out_dir + "/policy.pt", best);
    } else {
      SavePolicy();
    }
  }
  res.episodes_done = st_.episodes_done;
  res.updates = st_.updates.critic;
  res.env_steps = st_.env_steps;
  res.wall_s = elapsed();
  res.wall_total_s = WallTotal();
  res.episodes_per_s = (st_.episodes_done - start_episodes) / std::max(res.wall_s, 1e-9);
  res.episodes_at_start = start_episodes;
  Window(&res.avg_reward_1000, &res.success_1000);
  res.best_episode = st_.best_episode;
  res.best_successes = st_.best_successes;
  res.best_capture_s = st_.best_capture_s;
  res.reached_target = reached_;
  res.interrupted = interrupted_ && st_.episodes_done < opt_.episodes;
  res.start_replays = st_.start_replays;
  res.target_episode = target_episode_;
  res.target_env_steps = target_env_steps_;
  res.target_wall_s = target_wall_s_;
  cpu_accounting(&res);
  return res;
}

}  // namespace

TrainResult Train(const env::Scenario& scenario, const TrainConfig& cfg, const TrainOptions& opt,
                  const std::function<void(const TrainProgress&)>& progress) {
  std::string err;
  if (!cfg.IsValid(&err)) throw InputError("training config: " + err);
  if (opt.episodes < 1) throw InputError("--episodes " + std::to_string(opt.episodes) + ": must be >= 1");
  if (opt.out_dir.empty()) throw InputError("--out: an output directory is required");
  if (cfg.held_message_updates && !scenario.comms.enabled && scenario.randomize.pursuers.empty())
    throw InputError("held_message_updates: true needs a channel that is not perfect (a comms: section in the "
                     "scenario or --comms) or a team of varying size (randomize: pursuers:): on the perfect "
                     "channel every pursuer holds the whole team's picture");
  Run run(scenario, cfg, opt);
  return run.Go(progress);
}

}  // namespace uavpursuit::rl
