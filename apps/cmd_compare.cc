// `uavpursuit compare`: two methods on the same evaluation episodes, paired (eval/paired.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/eval/paired.h"

namespace uavpursuit::apps {
namespace {

struct CompareFlags {
  std::string a, b, out;
};

void RunCompare(const CompareFlags& f) {
  RefuseOutputOverInput("--out", f.out, {{"A", f.a}, {"B", f.b}, {"A's checksum file", eval::EpisodesChecksumPath(f.a)},
                                         {"B's checksum file", eval::EpisodesChecksumPath(f.b)}});
  // An existing file is replaced only if it is a comparison this command wrote (was: any file, a policy too).
  PrepareOutputFile("--out", f.out, "a comparison (compare's JSON)", [](const std::string& head) {
    return JsonObjectWithKeys(head, {"mcnemar_exact_p", "only_a"});
  });
  // The scenario names and scenario files' SHA-256 their checksum files record ("" for files from before them).
  // And their content digests: an edit of comments or spacing is the same scenario.
  eval::EpisodesProvenance pa, pb;
  const std::vector<eval::EpisodeResult> a = eval::ReadVerifiedEpisodesCsv(f.a, &pa);
  const std::vector<eval::EpisodeResult> b = eval::ReadVerifiedEpisodesCsv(f.b, &pb);
  const std::string &sa = pa.scenario, &sb = pb.scenario;
  const bool two_files = !pa.scenario_digest.empty() && !pb.scenario_digest.empty()
                             ? pa.scenario_digest != pb.scenario_digest
                             : !pa.scenario_file_sha256.empty() && !pb.scenario_file_sha256.empty() &&
                                   pa.scenario_file_sha256 != pb.scenario_file_sha256;
  // Every episode's start fingerprint compared (files of this version) says more than the scenario names:
  // it refuses a scenario file changed under its name and pairs a copy with another evader or channel.
  const eval::PairedComparison c = eval::ComparePaired(a, b, f.a, f.b);
  if (!c.starts_compared && !sa.empty() && !sb.empty() && sa != sb) {
    throw InputError(f.b + ": evaluated on scenario " + sb + ", " + f.a + " on " + sa +
                     ": not the same initial conditions (compare evaluations of one scenario)");
  }
  const double n = static_cast<double>(c.episodes);
  std::printf("%lld paired episodes (the same initial conditions: %s)\n", static_cast<long long>(c.episodes),
              c.starts_compared ? "every episode's start fingerprint agrees"
                                : "the same start seeds; a file without start fingerprints, from before them");
  std::error_code same_ec;
  if (std::filesystem::equivalent(f.a, f.b, same_ec) || Sha256OfFile(f.a) == Sha256OfFile(f.b))
    std::printf("  note: A and B are the same %s: every pair agrees (compare two methods' files)\n",
                std::filesystem::equivalent(f.a, f.b, same_ec) ? "file" : "results, byte for byte");
  // The same starts on two scenario files (another evader model, channel, speeds, rules or time limit): a
  // paired comparison of two problems, which may be the point (robustness) — said, not refused.
  if (!sa.empty() && !sb.empty() && sa != sb) {
    std::printf("  note: A ran on scenario %s, B on %s: the same starts, not the same scenario\n", sa.c_str(), sb.c_str());
  } else if (two_files) {
    std::printf("  note: A and B ran on scenario %s from two different files or overrides (an edit, another copy, "
                "or eval's --evader / --comms): the same starts, maybe not the same rules, speeds, limits, evader "
                "or channel\n", sa.c_str());
  }
  const auto line = [&](const char* tag, const std::string& name, int64_t s, const report::Interval& ci) {
    std::printf("  %s %-40s success %5.1f %% [%.1f, %.1f] (%lld)\n", tag, name.c_str(), 100 * s / n, 100 * ci.lo,
                100 * ci.hi, static_cast<long long>(s));
  };
  line("A", f.a, c.a_successes, c.a_ci);
  line("B", f.b, c.b_successes, c.b_ci);
  std::printf("  success A - B                %+.1f points; captured by A only %lld, by B only %lld: exact McNemar p = %.3g\n",
              100 * (c.a_successes - c.b_successes) / n, static_cast<long long>(c.only_a),
              static_cast<long long>(c.only_b), c.mcnemar_p);
  std::printf("  failed by both               %lld (%.1f if the failures were independent)\n",
              static_cast<long long>(c.both_fail), c.both_fail_if_independent);
  if (c.capture_diff.n >= 2) {
    std::printf("  capture time A - B           %+.2f s [%.2f, %.2f] on the %d episodes both capture: paired t p = %.3g\n",
                c.capture_diff.mean, c.capture_diff.lo, c.capture_diff.hi, c.capture_diff.n, c.capture_p);
  } else {
    std::printf("  capture time A - B           n/a (%d episodes captured by both)\n", c.capture_diff.n);
  }
  if (!f.out.empty()) {
    nlohmann::json j;
    j["a"] = {{"file", f.a}, {"scenario", sa}, {"scenario_file_sha256", pa.scenario_file_sha256}, {"scenario_digest", pa.scenario_digest}, {"successes", c.a_successes}, {"success_rate", c.a_successes / n},
              {"success_ci95", {c.a_ci.lo, c.a_ci.hi}}};
    j["b"] = {{"file", f.b}, {"scenario", sb}, {"scenario_file_sha256", pb.scenario_file_sha256}, {"scenario_digest", pb.scenario_digest}, {"successes", c.b_successes}, {"success_rate", c.b_successes / n},
              {"success_ci95", {c.b_ci.lo, c.b_ci.hi}}};
    j["episodes"] = c.episodes;
    j["start_fingerprints_compared"] = c.starts_compared;
    j["success_difference"] = (c.a_successes - c.b_successes) / n;
    j["only_a"] = c.only_a;
    j["only_b"] = c.only_b;
    j["both_fail"] = c.both_fail;
    j["both_fail_if_independent"] = c.both_fail_if_independent;
    j["mcnemar_exact_p"] = c.mcnemar_p;
    j["capture_time_difference_s"] = {{"mean", FiniteOrNull(c.capture_diff.mean)},
                                      {"ci95", {FiniteOrNull(c.capture_diff.lo), FiniteOrNull(c.capture_diff.hi)}},
                                      {"pairs", c.capture_diff.n},
                                      {"paired_t_p", FiniteOrNull(c.capture_p)}};
    if (const std::string dir = std::filesystem::path(f.out).parent_path().string(); !dir.empty()) MakeDirs(dir);
    WriteFileAtomic(f.out, DumpJson(j, 2) + "\n");
    std::printf("wrote %s\n", f.out.c_str());
  }
}

}  // namespace

void RegisterCompare(CLI::App& app) {
  auto f = std::make_shared<CompareFlags>();
  CLI::App* c = app.add_subcommand(
      "compare",
      "Compare two methods on the same evaluation episodes, paired by initial condition: each one's success rate\n"
      "(Wilson 95 %), the episodes only one of them captures and the exact McNemar test on them, the episodes both\n"
      "fail against the count if their failures were independent, and the capture-time difference on the episodes\n"
      "both capture (t-interval, paired t-test). Inputs: per-episode files of `eval --episodes-csv` run with the\n"
      "same --scenario, --episodes and --seed, or an experiment's eval/<scenario>/<method>/seed<s>.episodes.csv;\n"
      "each verified against the SHA-256 recorded beside it. Every episode's start must agree: its seed and its\n"
      "start fingerprint (a hash of every UAV's initial state and the episode's draws), so files whose episodes\n"
      "start elsewhere are refused (another --seed, another geometry, a scenario edited under its name), while the\n"
      "same starts pair even on two scenario files (another evader, channel or limits: compare prints both names).\n"
      "Files written before the fingerprints (no `start` column) pair by start seed and the scenario names.\n"
      "  uavpursuit eval --scenario scenarios/hard/8v3.yaml --policy R/policy.pt --seed 777 --episodes-csv a.csv\n"
      "  uavpursuit eval --scenario scenarios/hard/8v3.yaml --policy voronoi --seed 777 --episodes-csv b.csv\n"
      "  uavpursuit compare a.csv b.csv --out ab.json");
  c->add_option("A", f->a, "Per-episode results of method A (episodes.csv)")->required()->check(kNotEmpty);
  c->add_option("B", f->b, "Per-episode results of method B, from the same initial conditions")
      ->required()
      ->check(kNotEmpty);
  c->add_option("--out", f->out, "Also write the comparison as JSON here")->check(kNotEmpty);
  c->callback([f] { RunCompare(*f); });
}

}  // namespace uavpursuit::apps
