// `uavpursuit train`: train BRNN-RL or MADDPG pursuers on a scenario (LibTorch builds only).
#ifdef UAVP_HAVE_TORCH


#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <limits>
#include <thread>
#include <vector>

#include "apps/commands.h"
#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/interrupt.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/train_config.h"
#include "uavpursuit/rl/trainer.h"

namespace uavpursuit::apps {
namespace {

/// Exit code when training stopped on a non-finite loss (checkpoint and policy of the last finite state saved).
constexpr int kExitNonFinite = 3;

struct TrainFlags {
  std::string scenario;
  std::string algo = "brnn";
  bool algo_given = false;  // --algo on the command line (else a --config's algo: key decides)
  int episodes = 3000;
  uint64_t seed = 1;
  std::string out;
  bool resume = false;
  std::string config;
  int threads = 0;  // 0: the learner's good setting (RunTrain)
  int stop_after = 0;
  std::vector<std::string> sets;  // --set KEY=VALUE
  std::string comms;
  double until_success = 0;
};

void RunTrain(const TrainFlags& f) {
  if (f.episodes < 1) throw InputError("--episodes " + std::to_string(f.episodes) + ": must be >= 1");
  if (f.out.empty()) throw InputError("--out: required");
  // The learner: --algo, else the algo: of --config (or of the run's config on --resume), else brnn.
  std::string config_path = f.config;
  if (config_path.empty() && f.resume) config_path = f.out + "/config.yaml";
  std::string algo = f.algo;
  if (!f.algo_given && !config_path.empty() && PathExists(config_path)) algo = rl::TrainConfigAlgo(config_path, f.algo);
  const rl::TrainConfig defaults = rl::TrainCommandConfig(algo, "--algo");  // a rule or a typo: one line
  env::Scenario sc = env::LoadScenario(f.scenario);
  const std::string file_channel = env::CommsToYaml(sc.comms) + "\n";
  ApplyCommsFlag(f.comms, &sc);
  // A run trained over a --comms channel records it (channel.yaml); --resume continues over that channel.
  const std::string channel_path = f.out + "/channel.yaml";
  // (Compared as parsed channels: a spelling or a comment of its own is the same channel.)
  if (f.resume) {
    const std::string recorded = std::filesystem::exists(channel_path)
                                     ? env::CommsToYaml(env::ParseCommsOverride(ReadFile(channel_path),
                                                                                env::CommsConfig{}, channel_path))
                                     : file_channel.substr(0, file_channel.size() - 1);
    if (f.comms.empty()) {
      if (recorded != env::CommsToYaml(sc.comms)) sc.comms = env::ParseCommsOverride(recorded, env::CommsConfig{}, channel_path);
    } else if (recorded != env::CommsToYaml(sc.comms)) {
      throw InputError("--comms: the run in " + f.out + " was trained over the channel " + recorded + " (" +
                       channel_path + "); resume without --comms or with the same channel");
    }
  }
  // A fresh run never writes over another: its checkpoint, metrics and policies would be replaced one by one,
  // and a run that then fails leaves a mix of the two.
  // Nor over its own inputs (`--scenario D/config.yaml --out D` replaced the file it read).
  // (config.yaml and channel.yaml alone are written before a run's first episode: no run yet.)
  static const char* const kRunFiles[] = {"checkpoint.pt",  "metrics.csv", "policy.pt",   "policy_best.pt",
                                          "policy_last.pt", "validation.csv", "learner.csv", "target.json",
                                          "wall_time.csv",  "policy_candidate.pt", "config.yaml", "channel.yaml"};
  constexpr size_t kRunEvidence = 10;  // the files before config.yaml: a run exists
  RefuseAnotherCommandsDirectory(f.out, "train");
  if (!f.resume) {
    for (size_t i = 0; i < std::size(kRunFiles); ++i) {
      const std::string path = f.out + "/" + kRunFiles[i];
      RefuseOutputOverInput("--out", path, {{"--scenario", f.scenario}, {"--config", f.config}});
      if (i < kRunEvidence && PathExists(path)) {
        if (!PathExists(f.out + "/checkpoint.pt"))
          throw InputError("--out " + f.out + ": holds a training run (" + kRunFiles[i] + ") without its checkpoint "
                           "(never written, or removed), so --resume cannot continue it; to start a new one, pick "
                           "another --out");
        throw InputError("--out " + f.out + ": holds a training run (" + kRunFiles[i] +
                         "); --resume continues it; to start a new one, pick another --out or delete it first");
      }
    }
  }
  // On --resume without --config the run's own resolved config is the config.
  if (f.resume && !std::filesystem::exists(f.out + "/checkpoint.pt")) {
    if (PathExists(f.out + "/metrics.csv"))
      throw InputError(f.out + "/checkpoint.pt: --resume given but the run in " + f.out + " has no checkpoint (never "
                       "written, or removed; its metrics.csv is there): it cannot be continued; to start a new "
                       "run, pick another --out");
    throw InputError(f.out + "/checkpoint.pt: --resume given but there is no checkpoint (run without --resume to start)");
  }
  if (!(f.until_success >= 0 && f.until_success <= 1))  // NaN too
    throw InputError("--until-success " + std::to_string(f.until_success) + ": must be in (0, 1]");
  std::vector<std::string> sets = f.sets;
  if (f.until_success > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "validation.until_success=%.17g", f.until_success);
    sets.push_back(buf);
  }
  rl::TrainConfig cfg = rl::WithOverrides(config_path.empty() ? defaults : rl::LoadTrainConfig(config_path, algo), sets);
  if (cfg.validation.until_success > 0 && cfg.validation.every_episodes <= 0)
    throw InputError("--until-success: needs validation (validation.every_episodes > 0; the config " +
                     (config_path.empty() ? std::string("defaults") : config_path) + " has it off)");

  // Thread count is set once, here: one torch intra-op thread on every thread (two intra-op threads buy 1.1x
  // at the update's batch and cost more than that on a busy machine, docs/performance.md), and --threads for
  // the learner's own update work (Learner::SetUpdateThreads: MAPPO's minibatch parts or halves, the replay
  // learners' halves with parallel_actor_critic), validation and env stepping from 128 envs; results do not
  // depend on the count.
  // --threads 0: two on a machine with two cores or more.
  const int threads = f.threads > 0 ? f.threads : (std::thread::hardware_concurrency() >= 2 ? 2 : 1);
  nn::SetComputeThreadsHere(1);
  rl::TrainOptions opt;
  opt.episodes = f.episodes;
  opt.seed = f.seed;
  opt.out_dir = f.out;
  opt.resume = f.resume;
  opt.env_threads = threads;
  opt.stop_after_episodes = f.stop_after;
  InstallStopOnSignal();  // Ctrl-C / SIGTERM: a checkpoint at the next episode boundary, then exit
  opt.stop_requested = &StopRequested();

  std::printf("train %s on %s (%dv%d): %d episodes, seed %llu, %d envs, %d thread%s -> %s\n", cfg.algo.c_str(),
              sc.name.c_str(), sc.num_pursuers, sc.num_evaders, f.episodes, static_cast<unsigned long long>(f.seed),
              cfg.num_envs, threads, threads == 1 ? "" : "s", f.out.c_str());
  if (sc.comms.enabled) std::printf("channel: %s\n", sc.comms.Describe().c_str());
  std::fflush(stdout);
  if (!f.resume && (sc.comms.enabled || !f.comms.empty()))  // once the run holds the directory's lock
    opt.files_when_locked.push_back({channel_path, env::CommsToYaml(sc.comms) + "\n"});
  const rl::TrainResult r = rl::Train(sc, cfg, opt, [](const rl::TrainProgress& p) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "episode %d/%d  %.1f eps/s  ETA %s  avg reward(1000) %.1f  success(1000) %.1f%%",
                  p.episodes_done, p.episodes_total, p.episodes_per_s, Hms(p.eta_s).c_str(), p.avg_reward_1000,
                  100 * p.success_1000);
    Progress(buf);
  });
  Progress("train: done", true);
  if (r.non_finite) {
    std::fprintf(stderr, "error: %s; stopped after %d episodes (checkpoint, metrics and policy of the last finite "
                 "state saved in %s)\n", r.message.c_str(), r.episodes_done, f.out.c_str());
    std::exit(kExitNonFinite);
  }
  // env steps as metrics.csv and target.json count them: decisions summed over the envs (VecEnv steps x envs).
  std::printf("episodes %d  env steps %lld  updates %lld  wall %.1f s  (%.1f episodes/s)\n", r.episodes_done,
              static_cast<long long>(r.env_steps) * cfg.num_envs, static_cast<long long>(r.updates), r.wall_s,
              r.episodes_per_s);
  if (f.resume && r.reached_target && r.episodes_at_start == r.episodes_done) {
    std::printf("nothing trained: the run had already stopped when good (validation.until_success %g) at episode "
                "%d; to train past its target, start a new run without --until-success\n",
                cfg.validation.until_success, r.target_episode);
  } else if (f.resume && r.episodes_at_start >= f.episodes) {
    std::printf("nothing trained: the run already has %d episodes (>= --episodes %d); a larger --episodes continues "
                "it\n", r.episodes_at_start, f.episodes);
  }
  if (f.resume) {
    if (r.wall_total_s >= 0) {
      std::printf("whole run across resumes: wall %.1f s\n", r.wall_total_s);
    } else {
      std::printf("whole run across resumes: wall not known (the checkpoint predates that record)\n");
    }
  }
  const rl::TrainResult::Split& sp = r.split;
  const double w = std::max(r.wall_s, 1e-9);
  // replay_s: the replay's inserts and sampling, or an on-policy learner's rollout storage.
  std::printf("time: acting %.0f%%  env %.0f%%  %s %.0f%%  updates %.0f%%%s  writes %.0f%%  other %.0f%%\n",
              100 * sp.act_s / w, 100 * sp.env_s / w, rl::IsOnPolicy(cfg.algo) ? "rollout storage" : "replay",
              100 * sp.replay_s / w, 100 * sp.update_s / w,
              cfg.overlap_updates ? " (waiting for the learner thread)" : "", 100 * sp.io_s / w,
              100 * (w - sp.act_s - sp.env_s - sp.replay_s - sp.update_s - sp.io_s) / w);
  // How busy the machine's cores were: the process's CPU time per wall second, and that minus the time spent
  // spinning for work (the useful work).
  const int cores = HardwareThreads();
  std::printf("cores: CPU %.2f of the machine's %d (%.0f %%), spinning %.2f, useful work %.2f cores (%.0f %%)\n",
              r.cpu_s / w, cores, 100 * r.cpu_s / w / cores, r.spin_s / w, (r.cpu_s - r.spin_s) / w,
              100 * (r.cpu_s - r.spin_s) / w / cores);
  if (r.reached_target) {
    std::printf("stopped when good: validation success %d/%d >= %.1f %% at episode %d, %lld env steps, %.1f s "
                "wall (target.json)\n", r.best_successes, cfg.validation.episodes, 100 * cfg.validation.until_success,
                r.target_episode, static_cast<long long>(r.target_env_steps), r.target_wall_s);
  } else if (cfg.validation.until_success > 0 && r.episodes_done >= f.episodes) {
    std::printf("target not reached: validation success stayed below %.1f %% within %d episodes\n",
                100 * cfg.validation.until_success, f.episodes);
  }
  const bool finished = r.episodes_done >= f.episodes || r.reached_target;
  if (cfg.validation.every_episodes > 0 && r.best_episode >= 0 && finished) {
    char cap[48] = "";
    if (r.best_successes > 0) std::snprintf(cap, sizeof cap, ", mean capture %.1f s", r.best_capture_s);
    std::printf("validation: kept the policy of episode %d (%d/%d validation episodes captured%s) as policy.pt; "
                "the last one is policy_last.pt (validation.csv)\n",
                r.best_episode, r.best_successes, cfg.validation.episodes, cap);
  }
  if (cfg.start_replay.prob > 0)
    std::printf("start replay: %lld of %d training episodes started from a kept failed start (start_replay.prob "
                "%.2f)\n", static_cast<long long>(r.start_replays), r.episodes_done, cfg.start_replay.prob);
  std::printf("last %d episodes: avg team reward %.2f  success %.1f %%\n", std::min(1000, r.episodes_done),
              r.avg_reward_1000, 100 * r.success_1000);
  if (finished) {
    std::string files;
    for (const char* name : {"config.yaml", "channel.yaml", "metrics.csv", "wall_time.csv", "checkpoint.pt",
                             "policy.pt", "policy_best.pt", "policy_last.pt", "validation.csv", "target.json",
                             "learner.csv"})
      if (PathExists(f.out + "/" + name)) files += (files.empty() ? "" : ",") + std::string(name);
    std::printf("wrote %s/{%s}\n", f.out.c_str(), files.c_str());
    if (PathExists(f.out + "/learner.csv")) std::printf("  plot learner --input %s: the update statistics\n", f.out.c_str());
  } else if (r.interrupted) {
    std::printf("interrupted at %d of %d episodes: checkpoint written (%s/checkpoint.pt); the same command with "
                "--resume continues it exactly\n", r.episodes_done, f.episodes, f.out.c_str());
    std::fflush(stdout);
    std::exit(128 + StopSignal());
  } else {
    std::printf("stopped at %d episodes (--stop-after); resume with --resume\n", r.episodes_done);
  }
}

}  // namespace

void RegisterTrain(CLI::App& app) {
  auto f = std::make_shared<TrainFlags>();
  CLI::App* c = app.add_subcommand(
      "train",
      "Train pursuers with a learned method (--algo) on a scenario.\n"
      "Writes into --out: config.yaml (every resolved value), metrics.csv (one row per episode:\n"
      "episode,reward,success,capture_time_s,steps,collisions,env_steps), wall_time.csv, checkpoint.pt (every\ncheckpoint_every_episodes "
      "and at the end: networks, optimizers, replay, RNG and env states) and policy.pt (for `eval --policy`).\n"
      "With validation (validation.every_episodes > 0, the defaults): validation.csv, policy.pt = the validated\n"
      "best (also policy_best.pt), policy_last.pt = the last one; with --until-success, target.json. learner.csv:\n"
      "the update statistics (`plot learner`).\n"
      "--resume continues from checkpoint.pt and reproduces an uninterrupted run exactly (same --seed; any\n"
      "--threads). Ctrl-C or SIGTERM: a checkpoint at the next episode boundary, then exit 130 / 143 (--resume\n"
      "continues). Exit codes: 0 ok, 2 bad input (flags, files, missing checkpoint), 3 a loss became NaN/inf\n"
      "(training stops; checkpoint and policy of the last finite state are saved), 1 internal error.");
  c->add_option("--scenario", f->scenario, "Scenario YAML file (e.g. scenarios/3v1_fan.yaml; relative paths: the working\n"
                "directory, else the checkout)")->required()->check(kNotEmpty)->transform(kDataPath);
  std::string about;
  for (const policy::MethodInfo* m : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned)) {
    about += "\n  " + m->name + ": " + m->summary;
  }
  CLI::Option* algo_opt = c->add_option(
      "--algo", f->algo, "Learned method (default: the algo: of --config if it has one, else brnn):" + about);
  algo_opt->capture_default_str();
  c->add_option("--episodes", f->episodes, "Total episode budget (a resumed run continues up to it; the paper's budgets: 30000 on\n"
                "3v1, 50000 on 5v2, as the study configs set them)")
      ->capture_default_str();
  c->add_option("--seed", f->seed, "Root seed (envs, initial weights, replay sampling, exploration noise)")
      ->check(kSeedCheck)
      ->capture_default_str();
  c->add_option("--out", f->out, "Output directory (created if missing)")->required()->check(kNotEmpty);
  c->add_flag("--resume", f->resume, "Continue from --out/checkpoint.pt (error if there is none)");
  c->add_option("--config", f->config,
                "Training config YAML (configs/brnn.yaml, configs/maddpg.yaml). Default: the settings of the\n"
                "paper study and the shipped policies (steps_per_update=8, replay_capacity=400000, potential\n"
                "encirclement shaping, validated selection every 500 episodes) with the updates overlapped on a\n"
                "second core (overlap_updates=true); for mappo / mappo_brnn configs/mappo*.yaml with validation\n"
                "every 500 episodes, ppo.batch_parts=2 and, for mappo, the pre-squash std bounded at 1\n"
                "(ppo.log_std_max=0); for every learner the closing rate toward the evader that was the nearest\n"
                "(reward.closing=same_target: with several evaders the first capture takes nothing back; one evader:\n"
                "the same reward); --out/config.yaml with --resume")
      ->check(kNotEmpty)->transform(kDataPath);
  c->add_option("--set", f->sets,
                "Override a config value, KEY=VALUE (repeatable; nested keys with dots), e.g.\n"
                "--set steps_per_update=8 --set overlap_updates=true --set reward.capture_team=20");
  c->add_option("--until-success", f->until_success,
                "Stop when good: end training at the first validation (every validation.every_episodes, on\n"
                "validation.episodes fixed episodes) whose success rate is at least this, e.g. 0.95; records the\n"
                "episode, environment steps and wall time in --out/target.json (= --set validation.until_success=X)");
  c->add_option("--threads", f->threads,
                "Threads of the run; 0 (the default) = 2 on a machine with >= 2 cores, else 1. mappo, mappo_brnn:\n"
                "the update's minibatch parts (ppo.batch_parts; 2 without --config) or its actor and critic side by\n"
                "side; brnn, maddpg with parallel_actor_critic=true: the update's actor and critic halves side by side\n"
                "(overlapped, the acting thread takes one while it waits). Also validation and env stepping from 128\n"
                "envs. Results do not depend on it")
      ->capture_default_str()->check(kThreadsCheck);
  c->add_option("--stop-after", f->stop_after, "Testing: checkpoint and stop after this many episodes (0 = off)")
      ->check(CLI::Range(0, std::numeric_limits<int>::max()))
      ->capture_default_str();
  c->add_option("--comms", f->comms, std::string(kCommsHelp) + "\n(give the same --comms to --resume)")
      ->check(kNotEmpty);
  c->callback([f, algo_opt] {
    f->algo_given = algo_opt->count() > 0;
    RunTrain(*f);
  });
}

}  // namespace uavpursuit::apps
#endif  // UAVP_HAVE_TORCH
