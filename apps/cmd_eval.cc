// `uavpursuit eval`: evaluate a pursuer policy on a scenario; table on stdout, JSON summary to --out.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "apps/commands.h"
#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/env/learned_evader.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/report/trajectory_csv.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/registry.h"

namespace uavpursuit::apps {
namespace {

struct EvalFlags {
  std::string scenario;
  std::string policy = "heuristic";
  int episodes = 1000;
  uint64_t seed = 1;
  std::string out;
  std::string record;
  std::string episodes_csv;
  int record_episodes = 1;
  bool record_episodes_given = false;
  int threads = 0;
  std::string comms;
  std::string evader;
};

void RunEval(const EvalFlags& f) {
  if (f.episodes < 1 || f.episodes > eval::kMaxEvalEpisodes)
    throw InputError("--episodes " + std::to_string(f.episodes) + ": must be in [1, " +
                     std::to_string(eval::kMaxEvalEpisodes) + "] (more: several --seed values)");
  if (f.record.empty() && f.record_episodes_given)
    throw InputError("--record-episodes: needs --record (the file the trajectories are written to)");
  if (f.record_episodes < 0) throw InputError("--record-episodes: must be >= 0");
  const auto same = [](const std::string& a, const std::string& b) {
    return !a.empty() && !b.empty() && std::filesystem::weakly_canonical(a) == std::filesystem::weakly_canonical(b);
  };
  if (same(f.out, f.record))
    throw InputError("--record " + f.record + ": the same file as --out (one would overwrite the other)");
  if (same(f.out, f.episodes_csv) || same(f.record, f.episodes_csv))
    throw InputError("--episodes-csv " + f.episodes_csv + ": the same file as --out or --record (one would overwrite the other)");
  if (!f.episodes_csv.empty()) {
    const std::string sum = eval::EpisodesChecksumPath(f.episodes_csv);
    if (same(f.out, sum) || same(f.record, sum))
      throw InputError("--out/--record: the same file as " + sum + ", the checksum --episodes-csv writes beside it");
  }
  env::Scenario sc = env::LoadScenario(f.scenario);
  const std::string file_channel = env::CommsToYaml(sc.comms), file_evader = env::EffectiveEvader(sc);
  ApplyCommsFlag(f.comms, &sc);
  ApplyEvaderFlag(f.evader, &sc);
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {"--scenario", f.scenario}, {"--policy", f.policy}, {"--evader", f.evader},
      {"the scenario's evader weights", sc.evader_weights_path},
      {"the policy's manifest", PathExists(f.policy) ? (std::filesystem::path(f.policy).parent_path() / "manifest.json").string()
                                                     : std::string()}};
  RefuseOutputOverInput("--out", f.out, inputs);
  RefuseOutputOverInput("--record", f.record, inputs);
  RefuseOutputOverInput("--episodes-csv", f.episodes_csv, inputs);
  if (!f.episodes_csv.empty()) RefuseOutputOverInput("--episodes-csv", eval::EpisodesChecksumPath(f.episodes_csv), inputs);
  // Every output checked before the episodes run: a bad path fails now, and no other file is replaced.
  const auto starts_with = [](const std::string& head, const std::string& prefix) { return head.rfind(prefix, 0) == 0; };
  PrepareOutputFile("--out", f.out, "an evaluation summary (eval's JSON)", [](const std::string& head) {
    return JsonObjectWithKeys(head, {"policy_spec", "successes"});
  });
  PrepareOutputFile("--record", f.record, "a trajectory CSV", [&](const std::string& head) {
    return starts_with(head, report::kTrajectoryCsvHeaderV1);
  });
  PrepareOutputFile("--episodes-csv", f.episodes_csv, "an episodes CSV", [&](const std::string& head) {
    return starts_with(head, "episode,seed,");
  });
  const env::RewardConfig reward;
  // The policy file's SHA-256 as it is loaded: the episodes file records the policy flown, not the file as it
  // is when the evaluation ends.
  const std::string policy_sha256 = PathExists(f.policy) ? Sha256OfFile(f.policy) : std::string();
  auto pol = policy::MakePolicy(f.policy, sc);

  eval::EvalOptions opt;
  opt.episodes = f.episodes;
  opt.seed = f.seed;
  opt.threads = f.threads;
  opt.record_episodes = f.record.empty() ? 0 : std::min(f.record_episodes, f.episodes);
  opt.progress = [](int done, int total) {
    Progress("eval: " + std::to_string(done) + "/" + std::to_string(total) + " episodes");
  };
  const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, opt);
  Progress("eval: done", true);
  const eval::EvalSummary& s = run.summary;

  std::printf("scenario %s  policy %s  episodes %d  seed %llu\n", sc.name.c_str(), pol->name().c_str(), s.episodes,
              static_cast<unsigned long long>(f.seed));
  std::printf("  %-28s %s\n", "channel", sc.comms.Describe().c_str());
  std::printf("  %-28s %s\n", "evader", DescribeEvader(sc).c_str());
  std::printf("  %-28s %7.1f %%   [%.1f, %.1f] (Wilson 95%%)\n", "success rate", 100 * s.success_rate,
              100 * s.success_ci95[0], 100 * s.success_ci95[1]);
  if (s.successes == 0)
    std::printf("  %-28s     n/a     (no successful episode)\n", "mean capture time");
  else if (std::isfinite(s.capture_time_ci95[0]))
    std::printf("  %-28s %7.1f s   [%.1f, %.1f] (95%%, successful episodes)\n", "mean capture time",
                s.mean_capture_time_s, s.capture_time_ci95[0], s.capture_time_ci95[1]);
  else  // none, or one: no interval
    std::printf("  %-28s %7.1f s   (%d successful episode%s: no interval)\n", "mean capture time",
                s.mean_capture_time_s, s.successes, s.successes == 1 ? "" : "s");
  std::printf("  %-28s %7.1f s\n", "median capture time", s.median_capture_time_s);
  std::printf("  %-28s %7d   pursuers lost %d   numerical failures %d\n", "timeouts", s.timeouts,
              s.pursuers_lost, s.numerical_failures);
  std::printf("  %-28s %7.3f   ground impacts/episode %.3f   failed episodes with a collision %d\n",
              "collisions/episode", s.collisions_per_episode, s.crashes_per_episode, s.failures_with_collision);
  std::printf("  %-28s %7.2f s  (%.0f episodes/s)\n", "wall time", run.wall_s, s.episodes / std::max(run.wall_s, 1e-9));

  // Every output or none: a path that cannot be written leaves the files of an earlier run as they were.
  StagedFiles files;
  for (const std::string* p : {&f.out, &f.episodes_csv, &f.record})  // their directories (PrepareOutputFile)
    if (const std::string dir = std::filesystem::path(*p).parent_path().string(); !p->empty() && !dir.empty()) MakeDirs(dir);
  if (!f.out.empty()) files.Add(f.out, eval::EvalSummaryJson(run, sc, f.scenario, pol->name(), f.policy, f.seed));
  if (!f.episodes_csv.empty()) {
    const std::string policy_file = policy_sha256.empty() ? std::string() : f.policy;  // else a rule
    // What ran: the file's content, and the evader and channel when --evader / --comms changed them.
    eval::EpisodesProvenance made_on{sc.name, f.scenario, env::FlownDigest(sc, file_channel, file_evader), policy_file};
    made_on.policy_sha256 = policy_sha256;
    eval::StageEpisodesCsvWithChecksum(&files, f.episodes_csv, run.episodes, made_on);
  }
  if (!f.record.empty()) files.Add(f.record, eval::TrajectoryCsvText(sc, run.trajectory));
  files.Commit();
  if (!f.out.empty()) std::printf("wrote %s\n", f.out.c_str());
  if (!f.episodes_csv.empty()) {
    std::printf("wrote %s (%d episodes; its SHA-256 in %s)\n", f.episodes_csv.c_str(), s.episodes,
                eval::EpisodesChecksumPath(f.episodes_csv).c_str());
  }
  if (!f.record.empty())
    std::printf("wrote %s (%d episode%s)\n", f.record.c_str(), opt.record_episodes, opt.record_episodes == 1 ? "" : "s");
}

}  // namespace

void RegisterEval(CLI::App& app) {
  auto f = std::make_shared<EvalFlags>();
  CLI::App* c = app.add_subcommand(
      "eval",
      "Evaluate a pursuer policy: runs --episodes episodes (episode i starts from seed DeriveSeed(--seed, i), so\n"
      "every policy meets the same initial conditions), prints success rate, capture time, collisions and\n"
      "timeouts; with --out writes a JSON summary (same seed => identical JSON apart from the 'timing' object),\n"
      "with --episodes-csv every episode's result (for `compare`), with --record trajectories.");
  c->add_option("--scenario", f->scenario, "Scenario YAML file (e.g. scenarios/3v1_fan.yaml; relative paths: the working\n"
                "directory, else the checkout)")->required()->check(kNotEmpty)->transform(kDataPath);
  std::string rules;
  for (const policy::MethodInfo* m : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kRule))
    rules += "\n  " + m->name + ": " + m->summary;
  c->add_option("--policy", f->policy,
                "A rule or a policy file written by `uavpursuit train` (DIR/policy.pt). Rules:" + rules)
      ->capture_default_str()->check(kNotEmpty)->transform(kDataPath);
  c->add_option("--episodes", f->episodes, "Number of evaluation episodes")->capture_default_str();
  c->add_option("--seed", f->seed, "Root seed of the evaluation initial conditions")
      ->check(kSeedCheck)->capture_default_str();
  c->add_option("--out", f->out, "Write the JSON summary here (atomic write)")->check(kNotEmpty);
  c->add_option("--record", f->record, "Write trajectories of the first --record-episodes episodes to this CSV")->check(kNotEmpty);
  CLI::Option* record_episodes =
      c->add_option("--record-episodes", f->record_episodes, "How many episodes --record keeps")->capture_default_str();
  c->add_option("--episodes-csv", f->episodes_csv,
                "Write every episode's result to this CSV (episode, seed, outcome, success, capture_time_s,\n"
                "collisions, crashes, team_reward, start: a fingerprint of the episode's initial condition; an\n"
                "experiment's eval/<scenario>/<method>/seedN.episodes.csv\n"
                "format, with its SHA-256 beside it in PATH.sha256.json): the same --seed gives every method the\n"
                "same starts, so two files pair by episode (`uavpursuit compare A B`)")
      ->check(kNotEmpty);
  c->add_option("--threads", f->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->capture_default_str()->check(kThreadsCheck);
  c->add_option("--comms", f->comms, kCommsHelp)->check(kNotEmpty);
  c->add_option("--evader", f->evader, kEvaderHelp)->check(kNotEmpty)->transform(kDataPath);
  c->callback([f, record_episodes] {
    f->record_episodes_given = record_episodes->count() > 0;
    RunEval(*f);
  });
}

}  // namespace uavpursuit::apps
