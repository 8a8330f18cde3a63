#include "uavpursuit/study/study_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/eval/paired.h"
#include "uavpursuit/report/format.h"
#include "uavpursuit/report/learner_log.h"
#include "uavpursuit/report/paper_reference.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/report/training_log.h"
#include "uavpursuit/report/stats.h"
#include "uavpursuit/replay/replay.h"
#include "uavpursuit/study/layout.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;
using namespace report;  // statistics, figures, number formatting

namespace {

// Everything measured for one method on one scenario.
struct MethodData {
  const StudyMethod* method = nullptr;
  std::vector<int> seeds_found;
  std::vector<double> seed_success;       // per seed, fraction
  std::vector<double> seed_capture_mean;  // per seed, s (successful episodes)
  int64_t successes = 0, n = 0;
  std::vector<double> capture_times;      // pooled over seeds
  double collisions = 0;
  int timeouts = 0;
  std::map<int, std::vector<double>> seed_capture_by_episode;  // per seed: capture time of episode i, NaN if not captured
  std::string flown_scenario;  // the evaluated file's name: key (its evaluations' checksum files record it)
};

// The evaluation episodes of `a` and `b` from the same initial condition -- seed s of `a` with seed s of `b` if
// `b` has it, else with b's first seed (a rule's pseudo-seed 0) -- pooled over a's seeds: the capture-time
// differences (a - b) where both captured, and the episodes only one of them captured (the exact McNemar test).
struct PairedEpisodes {
  std::vector<double> capture_diffs;
  int64_t only_a = 0, only_b = 0;
};

PairedEpisodes PairEpisodes(const MethodData& a, const MethodData& b) {
  PairedEpisodes pe;
  for (const auto& [seed, ta] : a.seed_capture_by_episode) {
    auto it = b.seed_capture_by_episode.find(seed);
    if (it == b.seed_capture_by_episode.end()) it = b.seed_capture_by_episode.begin();
    if (it == b.seed_capture_by_episode.end()) break;
    const std::vector<double>& tb = it->second;
    for (size_t i = 0; i < std::min(ta.size(), tb.size()); ++i) {
      const bool ca = std::isfinite(ta[i]), cb = std::isfinite(tb[i]);
      if (ca && cb) pe.capture_diffs.push_back(ta[i] - tb[i]);
      pe.only_a += ca && !cb;
      pe.only_b += cb && !ca;
    }
  }
  return pe;
}

MethodData Collect(const std::string& dir, const std::string& scenario, const StudyMethod& m) {
  MethodData d;
  d.method = &m;
  for (int seed : m.seeds) {
    const std::string path = EvalPath(dir, scenario, m.name, seed, ".episodes.csv");
    if (!PathExists(path)) continue;
    // Verified against the SHA-256 its evaluation recorded beside it; a study from before that is read with
    // one warning per file.
    eval::EpisodesProvenance prov;
    const auto eps = eval::ReadVerifiedEpisodesCsv(path, &prov);
    if (eps.empty()) continue;
    if (d.flown_scenario.empty()) d.flown_scenario = prov.scenario;  // the file's name: (empty: an older study)
    d.seeds_found.push_back(seed);
    int succ = 0;
    std::vector<double> times;
    std::vector<double>& by_ep = d.seed_capture_by_episode[seed];
    by_ep.assign(eps.size(), NAN);
    for (const auto& e : eps) {
      if (e.episode >= 0 && static_cast<size_t>(e.episode) < by_ep.size() && e.stats.success())
        by_ep[static_cast<size_t>(e.episode)] = e.stats.capture_time_s;
      if (e.stats.success()) {
        ++succ;
        times.push_back(e.stats.capture_time_s);
      }
      d.collisions += e.stats.collisions;
      d.timeouts += e.stats.outcome == env::Outcome::kTimeout;
    }
    d.successes += succ;
    d.n += static_cast<int64_t>(eps.size());
    d.seed_success.push_back(static_cast<double>(succ) / eps.size());
    d.seed_capture_mean.push_back(MeanWithTInterval(times).mean);
    d.capture_times.insert(d.capture_times.end(), times.begin(), times.end());
  }
  return d;
}

// Why a method's policy could not run on `key` (a scenario or a transfer key): the first seed's
// .refused.txt (one line), or "" when none was refused.
std::string RefusedReason(const std::string& dir, const std::string& key, const StudyMethod& m) {
  for (int seed : m.seeds) {
    const std::string rp = EvalPath(dir, key, m.name, seed, ".refused.txt");
    if (!PathExists(rp)) continue;
    std::string r = ReadFile(rp);
    r = r.substr(0, r.find('\n'));  // the reason (then what it was refused on)
    while (!r.empty() && r.back() == '\r') r.pop_back();
    return r;
  }
  return "";
}

// "mean [lo, hi]" across seeds (t-interval), or the pooled Wilson interval for a single seed.
std::string SuccessCell(const MethodData& d) {
  if (d.n == 0) return "not evaluated";
  if (d.seed_success.size() >= 2) {
    const MeanCi m = MeanWithTInterval(d.seed_success);
    // A t-interval of few seeds can pass 0 or 100 %; a rate cannot (shown bounded, marked).
    const bool cut = m.lo < 0 || m.hi > 1;
    return F(100 * m.mean) + " [" + F(100 * std::max(0.0, m.lo)) + ", " + F(100 * std::min(1.0, m.hi)) + "]" +
           (cut ? "†" : "");
  }
  const Interval w = WilsonInterval(d.successes, d.n);
  return F(100.0 * d.successes / d.n) + " [" + F(100 * w.lo) + ", " + F(100 * w.hi) + "]";
}

std::string CaptureCell(const MethodData& d) {
  if (d.n == 0) return "n/a";
  std::vector<double> finite;
  for (double v : d.seed_capture_mean)
    if (std::isfinite(v)) finite.push_back(v);
  if (finite.size() >= 2) {
    const MeanCi m = MeanWithTInterval(finite);
    return F(m.mean) + " [" + F(m.lo) + ", " + F(m.hi) + "]";
  }
  // One run with captures: the t-interval over its episodes (none from a single capture), marked when the method
  // has several runs (the other cells of the column are over seeds).
  const MeanCi m = MeanWithTInterval(d.capture_times);
  if (m.n == 0) return "n/a";
  const std::string over = d.seeds_found.size() >= 2 ? " (one seed captured; over its episodes)" : "";
  if (!std::isfinite(m.lo)) return F(m.mean) + " [n/a: " + std::to_string(m.n) + " capture]" + over;
  return F(m.mean) + " [" + F(m.lo) + ", " + F(m.hi) + "]" + over;
}

// A run's log as the run wrote it: done.json (checksummed) records the SHA-256 of metrics.csv, validation.csv
// and learner.csv (runs finished before the record are not checked). An edited or damaged log is refused in
// one line instead of being drawn or tabulated as the run's.
void CheckRunLog(const std::string& run_dir, const std::string& log) {
  const std::string done = run_dir + "/done.json", path = run_dir + "/" + log;
  if (!PathExists(done) || !PathExists(path)) return;
  const nlohmann::json j = ReadJsonFile(done);
  if (!j.is_object() || !j.contains("log_sha256") || !j["log_sha256"].is_object()) return;
  const nlohmann::json& logs = j["log_sha256"];
  if (!logs.contains(log)) return;
  if (!logs[log].is_string() || logs[log].get<std::string>() != Sha256OfFile(path))
    throw InputError(path + ": not the log the run wrote (its SHA-256 differs from the one " + done +
                     " records: edited or damaged); restore it, or delete " + done + " and run the study again: the run "
                     "writes its logs again from its checkpoint");
}

}  // namespace

std::string WriteStudyReport(const std::string& dir, bool figures) {
  const StudyIndex index = ReadStudyIndex(dir);
  const std::string fig_dir = dir + "/figures";
  if (figures) MakeDirs(fig_dir);
  std::ostringstream md;
  md << "# " << (index.title.empty() ? "uavpursuit study" : index.title) << "\n\n";
  if (!index.command.empty()) md << "Produced by: `" << index.command << "`\n\n";
  md << "Evaluation: " << index.eval_episodes << " episodes per trained policy (and for each rule), the same "
     << "initial conditions for every method (episode i starts from seed DeriveSeed(" << index.eval_seed
     << ", i)). Success and capture time are the mean across training seeds with a 95 % t-interval (a method "
     << "with one run, such as a rule, shows its 95 % Wilson / t-interval over episodes; † marks an interval over "
     << "seeds cut at 0 or 100 %, which a t-interval of few seeds can pass). Capture time "
     << "is averaged over successful episodes. Paper columns: the published Tables 2-4.\n\n";

  int cells = 0, not_evaluated = 0;  // the main tables' method x scenario cells, and those without a result
  for (const std::string& sc : index.scenarios) {
    md << "## " << sc << "\n\n";
    std::vector<MethodData> data;
    for (const auto& m : index.methods) data.push_back(Collect(dir, sc, m));

    md << "| method | runs | success % [95 % CI] | paper % | capture time s [95 % CI] | paper s | "
          "collisions/episode | timeouts (all runs' episodes) |\n|---|---|---|---|---|---|---|---|\n";
    std::vector<std::string> refusals;
    std::string flown;  // the scenario file's name: key, as any method's evaluations record it
    for (const auto& d : data)
      if (flown.empty()) flown = d.flown_scenario;
    for (const auto& d : data) {
      PaperFigure pf{NAN, NAN};
      // By what was flown (the scenario file's name: key, as its evaluations record it), not the entry's name:
      // an entry called 3v1_fan on scenarios/hard/3v1_fan.yaml is not the paper's scenario.
      PaperReference(flown.empty() ? sc : flown, d.method->algo, &pf);
      std::string success = SuccessCell(d);
      if (d.n == 0) {  // a given policy file that does not fit this scenario
        const std::string why = RefusedReason(dir, sc, *d.method);
        if (!why.empty()) {
          success = "refused";
          refusals.push_back(d.method->name + ": " + why);
        }
      }
      ++cells;
      not_evaluated += success == "not evaluated";
      md << "| " << d.method->name << " | " << d.seeds_found.size() << " | " << success << " | "
         << F(pf.success_pct) << " | " << CaptureCell(d) << " | " << F(pf.capture_time_s) << " | "
         << (d.n ? F(d.collisions / d.n, 2) : "n/a") << " | " << (d.n ? std::to_string(d.timeouts) : "n/a")
         << " |\n";
    }
    md << "\n";
    for (const std::string& r : refusals) md << "- refused: " << r << "\n";
    if (!refusals.empty()) md << "\n";

    // Significance of the reference method against each other method.
    const MethodData* ref = nullptr;
    for (const auto& d : data)
      if (d.method->name == index.reference) ref = &d;
    if (ref != nullptr && ref->n > 0) {
      md << "Significance, " << ref->method->name << " vs each baseline (pooled episodes: Fisher exact test on "
         << "success, Mann-Whitney U on capture times of successful episodes; across seeds: Welch t-tests on "
         << "per-seed success rates and per-seed mean capture times, which keep the training-seed variance the pooled "
         << "tests leave out; effect sizes: difference in success rate, Cohen's h, rank-biserial r "
         << "(negative r: the reference captures faster)). Paired Δ: capture-time difference on the episodes both "
         << "methods captured from the same initial condition (mean [95 % t-interval], number of pairs): the "
         << "plain means above average over different episode sets when success rates differ. McNemar p "
         << "(paired): the exact test on the episodes only one of the two captured from the same initial "
         << "condition (their counts: reference only / baseline only), pooled over the seeds' pairs as the "
         << "Fisher test pools episodes; it sees differences of a point or two that the unpaired test needs "
         << "many more episodes for.\n\n"
         << "| vs | Δ success (pts) | Fisher p | McNemar p (paired) | Cohen's h | Welch p (seeds) | capture Δ s | "
            "Mann-Whitney p | r | capture Welch p (seeds) | paired Δ s [95 % CI] (pairs) |\n"
         << "|---|---|---|---|---|---|---|---|---|---|---|\n";
      for (const auto& d : data) {
        if (&d == ref || d.n == 0) continue;
        const TestResult fisher = FisherExactTwoSided(ref->successes, ref->n, d.successes, d.n);
        const TestResult z = TwoProportionZTest(ref->successes, ref->n, d.successes, d.n);
        std::string welch = "n/a (needs >= 2 seeds each)";
        if (ref->seed_success.size() >= 2 && d.seed_success.size() >= 2) {
          const auto spread = [](const std::vector<double>& v) {
            return *std::max_element(v.begin(), v.end()) > *std::min_element(v.begin(), v.end());
          };
          welch = (spread(ref->seed_success) || spread(d.seed_success))
                      ? P(WelchTTest(ref->seed_success, d.seed_success).p_value)
                      : "n/a (no spread across seeds)";
        }
        std::string welch_capture = "n/a (needs >= 2 seeds each with captures)";
        {
          const auto finite = [](const std::vector<double>& v) {
            std::vector<double> out;
            for (double x : v)
              if (std::isfinite(x)) out.push_back(x);
            return out;
          };
          const std::vector<double> a = finite(ref->seed_capture_mean), b = finite(d.seed_capture_mean);
          if (a.size() >= 2 && b.size() >= 2) {
            const double p = WelchTTest(a, b).p_value;
            welch_capture = std::isfinite(p) ? P(p) : "n/a (no spread across seeds)";
          }
        }
        const TestResult mw = MannWhitneyU(ref->capture_times, d.capture_times);
        const double dt = MeanWithTInterval(ref->capture_times).mean - MeanWithTInterval(d.capture_times).mean;
        const PairedEpisodes pe = PairEpisodes(*ref, d);
        const size_t pairs = pe.capture_diffs.size();
        const MeanCi paired = MeanWithTInterval(pe.capture_diffs);
        const std::string mcnemar_cell = pe.only_a + pe.only_b > 0
                                             ? P(eval::McNemarExactP(pe.only_a, pe.only_b)) + " (" +
                                                   std::to_string(pe.only_a) + " / " + std::to_string(pe.only_b) + ")"
                                             : "n/a (0 / 0)";
        const std::string paired_cell =
            pairs >= 2 ? F(paired.mean) + " [" + F(paired.lo) + ", " + F(paired.hi) + "] (" + std::to_string(pairs) + ")"
                       : "n/a (" + std::to_string(pairs) + ")";
        md << "| " << d.method->name << " | " << F(100 * fisher.effect_size) << " | " << P(fisher.p_value) << " | "
           << mcnemar_cell << " | " << F(z.effect_size, 3) << " | " << welch << " | " << F(dt) << " | " << P(mw.p_value) << " | "
           << F(mw.effect_size, 3) << " | " << welch_capture << " | " << paired_cell << " |\n";
      }
      md << "\n";
    }

    // Validated policy selection (runs trained with `validation:`): which snapshot became policy.pt.
    std::ostringstream sel;
    std::map<std::string, std::string> validated_on;  // method -> validation.scenario, where set
    std::set<std::string> validated_on_eval_starts;   // methods whose validation episodes are the evaluation's
    for (const auto& m : index.methods) {
      for (int seed : m.seeds) {
        const std::string p = RunDir(dir, sc, m.name, seed) + "/validation.csv";
        if (!PathExists(p)) continue;
        CheckRunLog(RunDir(dir, sc, m.name, seed), "validation.csv");
        const std::vector<report::ValidationLogRow> rows = report::ReadValidationLog(p);
        if (rows.empty()) continue;
        // Where it validated, from the run's own resolved config (validation.scenario; empty: where it trains).
        const std::string cfg = RunDir(dir, sc, m.name, seed) + "/config.yaml";
        if (PathExists(cfg)) {
          try {
            const config::MapReader root = config::LoadYamlFile(cfg);
            if (root.Has("validation")) {
              const config::MapReader vm = root.Map("validation");
              const std::string v = vm.String("scenario", "");
              if (!v.empty()) validated_on[m.name] = v;
              // The same seed on the same scenario: the validation episodes are the evaluation's first ones.
              if (v.empty() && vm.String("seed", "") == std::to_string(index.eval_seed))
                validated_on_eval_starts.insert(m.name);
            }
          } catch (const InputError&) {  // an unreadable config.yaml leaves the note out, not the table
          }
        }
        const report::ValidationLogRow* best = nullptr;
        for (const auto& r : rows)
          if (r.best) best = &r;
        const report::ValidationLogRow& last = rows.back();
        auto cell = [](const report::ValidationLogRow& r) {
          return F(100.0 * r.successes / std::max(1, r.episodes)) + " % / " +
                 (r.successes > 0 ? F(r.capture_s) + " s" : "n/a");
        };
        sel << "| " << m.name << " | " << seed << " | " << rows.size() << " | "
            << (best ? std::to_string(best->episode) : "none") << " | " << (best ? cell(*best) : "n/a") << " | "
            << last.episode << " | " << cell(last) << " |\n";
      }
    }
    if (!sel.str().empty()) {
      md << "Policy selection (runs with `validation:`): policy.pt is the snapshot that captured most often on "
         << "the fixed validation episodes, without exploration noise (ties: shorter mean capture time); ";
      if (validated_on_eval_starts.empty()) {
        md << "the evaluation above uses other initial conditions, so it is not biased by the choice.";
      } else {
        std::string names;
        for (const std::string& n : validated_on_eval_starts) names += (names.empty() ? "" : ", ") + n;
        md << "**for " << names << " the validation seed is the evaluation's (" << index.eval_seed
           << "): the policy was chosen on the evaluation's first episodes, so the table above is biased in its "
           << "favour** (give `eval.seed` or the method's `validation.seed` another value).";
      }
      for (const auto& [name, file] : validated_on)
        md << " " << name << " validates on `" << file << "` (`validation.scenario`), not on the scenario it trains on.";
      md << "\n\n"
         << "| method | seed | validations | selected at episode | its validation success / capture | "
            "last validation at episode | last success / capture |\n|---|---|---|---|---|---|---|\n"
         << sel.str() << "\n";
    }

    // The training runs: how long they took and which binaries trained them (done.json).
    std::ostringstream runs;
    bool any_target = false;
    for (const auto& m : index.methods) {
      for (int seed : m.seeds) {
        const std::string p = RunDir(dir, sc, m.name, seed) + "/done.json";
        if (!m.learned || !PathExists(p)) continue;
        const nlohmann::json j = ReadJsonFile(p);
        try {
          std::string revs;
          if (j.contains("revisions") && j["revisions"].is_array()) {
            for (const auto& r : j["revisions"]) revs += (revs.empty() ? "" : " then ") + r.get<std::string>();
          }
          const double wall_total_s = j.value("wall_s_total", -1.0);
          std::string target = "-";
          if (j.contains("target")) {  // validation.until_success: where the run got there and stopped
            const nlohmann::json& t = j.at("target");
            target = "episode " + std::to_string(JsonInt(t.at("episode"), p + ": target.episode")) + ", " +
                     F(t.at("env_steps").get<double>() / 1e6) + " M steps, " + F(t.at("wall_s").get<double>() / 60) +
                     " min";
            any_target = true;
          }
          runs << "| " << m.name << " | " << seed << " | " << JsonInt(j, "episodes", 0, p) << " | "
               << JsonInt(j, "updates", 0, p) << " | "
               << (wall_total_s >= 0 ? F(wall_total_s / 60) : std::string("not recorded")) << " | "
               << F(j.value("episodes_per_s", 0.0)) << " | " << target << " | "
               << (revs.empty() ? "not recorded" : revs) << " |\n";
        } catch (const nlohmann::json::exception& e) {
          throw InputError(p + ": unexpected field type (" + std::string(e.what()) + ")");
        }
      }
    }
    if (!runs.str().empty()) {
      md << "Training runs (wall: the whole run across resumes, redone work after an interruption included; "
         << "episodes/s: its last uninterrupted segment; \"trained by\": the revisions of the binaries that "
         << "trained the run, from its revisions.txt"
         << (any_target ? "; \"reached target\": where the validation success first reached validation."
                          "until_success and training stopped (environment steps: decisions summed over the envs)"
                        : "")
         << "):\n\n"
         << "| method | seed | episodes | updates | wall min | episodes/s | reached target | trained by |\n"
         << "|---|---|---|---|---|---|---|---|\n"
         << runs.str() << "\n";
    }

    // Transfer (`transfer:` of the scenario entry): the same policies and rules on scenarios they were not
    // trained on, with the same evaluation episodes; a learned policy that cannot run there is "refused".
    const auto tr = index.transfer.find(sc);
    if (tr != index.transfer.end() && !tr->second.empty()) {
      std::vector<std::string> keys{sc}, columns{sc + " (own)"};
      for (const std::string& t : tr->second) {
        keys.push_back(TransferKey(sc, t));
        columns.push_back(t);
      }
      std::vector<std::vector<double>> heat;
      std::vector<std::vector<std::string>> heat_label;
      std::vector<std::string> rows;
      std::vector<std::pair<std::string, std::vector<std::string>>> refusals;  // per method: reason, targets
      md << "### Transfer: from " << sc << " to other scenarios\n\n"
         << "Every method on " << sc << " (\"own\": the policies trained there, given policy files, rules) and, "
         << "unchanged, on each target: success % [95 % CI] / mean capture time s (over the successful episodes "
         << "of all seeds pooled, where the table above averages the seeds' means), " << index.eval_episodes
         << " episodes per policy (the same initial-condition seeds as above); no training on the targets. "
         << "\"refused\": the policy's networks do not fit the target (reasons below the table).\n\n| method |";
      for (const std::string& c : columns) md << " " << c << " |";
      md << "\n|---|";
      for (size_t k = 0; k < columns.size(); ++k) md << "---|";
      md << "\n";
      for (const auto& m : index.methods) {
        rows.push_back(m.name);
        heat.emplace_back();
        heat_label.emplace_back();
        md << "| " << m.name << " |";
        for (size_t k = 0; k < keys.size(); ++k) {
          const std::string& key = keys[k];
          const MethodData d = Collect(dir, key, m);
          const std::string refused = RefusedReason(dir, key, m);
          if (d.n > 0) {
            const double mean = 100 * MeanWithTInterval(d.seed_success).mean;
            md << " " << SuccessCell(d) << " / " << (d.capture_times.empty() ? "n/a" : F(MeanWithTInterval(
                                                                                          d.capture_times).mean))
               << " |";
            heat.back().push_back(mean);
            heat_label.back().push_back(F(mean));
          } else if (!refused.empty()) {
            md << " refused |";
            // One line per method and reason (the path and scenario name in it vary: keep the rule after them).
            const size_t colon = refused.find(": ");
            std::string rule = colon == std::string::npos ? refused : refused.substr(colon + 2);
            rule = rule.substr(0, rule.find(", scenario "));  // the target's own part varies per column
            const std::string head = m.name + ": " + rule;
            auto it = std::find_if(refusals.begin(), refusals.end(), [&](const auto& r) { return r.first == head; });
            if (it == refusals.end()) it = refusals.insert(refusals.end(), {head, {}});
            it->second.push_back(k == 0 ? sc : tr->second[k - 1]);
            heat.back().push_back(NAN);
            heat_label.back().push_back("refused");
          } else {
            md << " not evaluated |";
            heat.back().push_back(NAN);
            heat_label.back().push_back("n/a");
          }
        }
        md << "\n";
      }
      md << "\n";
      for (const auto& [head, where] : refusals) {
        md << "- refused on";
        for (size_t k = 0; k < where.size(); ++k) md << (k ? ", " : " ") << where[k];
        md << " — " << head << "\n";
      }
      if (!refusals.empty()) md << "\n";
      if (figures) {
        HeatMapOptions ho;
        ho.title = sc + " and its transfer targets: success rate (%) per method (mean over training seeds)";
        ho.xlabel = "evaluated on";
        ho.ylabel = "method";
        ho.rows = rows;
        ho.columns = columns;
        ho.height_px = std::clamp(260 + 70 * static_cast<int>(rows.size()), 400, 1600);
        ho.width_px = std::clamp(400 + 170 * static_cast<int>(columns.size()), 900, 3000);
        PlotHeatMap(heat, heat_label, fig_dir + "/" + sc + "_transfer.png", ho);
        md << "![" << sc << " transfer](figures/" << sc << "_transfer.png)\n\n";
      }
    }

    if (!figures) continue;
    // Figures 7/9/11: training curves of the learners, mean and band across seeds.
    std::vector<CurveSeries> curves;
    for (const auto& m : index.methods) {
      if (!m.learned) continue;
      CurveSeries s{m.name, {}};
      for (int seed : m.seeds) {
        const std::string p = RunDir(dir, sc, m.name, seed) + "/metrics.csv";
        CheckRunLog(RunDir(dir, sc, m.name, seed), "metrics.csv");
        if (PathExists(p) && fs::file_size(p) > 60) s.csv_paths.push_back(p);
      }
      if (!s.csv_paths.empty()) curves.push_back(s);
    }
    if (!curves.empty()) {
      const std::string png = fig_dir + "/" + sc + "_curves.png";
      CurvePlotOptions o;
      o.title = sc + ": training reward and success rate";
      PlotCurves(curves, png, o);
      md << "![" << sc << " training curves](figures/" << sc << "_curves.png)\n\n";
      // The same against the runs' wall-clock time, when every run recorded it (wall_time.csv): time to a policy.
      bool walls = true;
      for (const CurveSeries& c : curves)
        for (const std::string& p : c.csv_paths) walls &= PathExists((fs::path(p).parent_path() / "wall_time.csv").string());
      if (walls) {
        const std::string wpng = fig_dir + "/" + sc + "_curves_wall.png";
        o.title = sc + ": training reward and success rate against wall-clock time";
        o.x_axis = CurveAxis::kWallSeconds;
        PlotCurves(curves, wpng, o);
        md << "![" << sc << " training curves against wall-clock time](figures/" << sc << "_curves_wall.png)\n\n";
      }
    }
    // The learners' update statistics (learner.csv), one colour per method, every seed a line: the on-policy
    // learners' (`_learner.png`) and the replay learners' (`_learner_replay.png`, their header has q_mean) apart,
    // since a figure shows the statistics every run of it has.
    std::vector<LearnerPlotInput> learner_runs[2];
    for (const auto& m : index.methods) {
      if (!m.learned) continue;
      for (int seed : m.seeds) {
        const std::string rd = RunDir(dir, sc, m.name, seed);
        if (!PathExists(rd + "/learner.csv") || !PathExists(rd + "/metrics.csv") || fs::file_size(rd + "/metrics.csv") <= 60)
          continue;
        CheckRunLog(rd, "learner.csv");
        CheckRunLog(rd, "metrics.csv");
        learner_runs[ReadLearnerLog(rd + "/learner.csv").Column("q_mean") >= 0 ? 1 : 0].push_back({m.name, rd});
      }
    }
    for (int replay = 0; replay < 2; ++replay) {
      if (learner_runs[replay].empty()) continue;
      LearnerPlotOptions lo;
      lo.title = sc + (replay ? ": the replay learners' update statistics (one line per seed)"
                              : ": the on-policy learners' update statistics (one line per seed)");
      const std::string name = sc + (replay ? "_learner_replay.png" : "_learner.png");
      PlotLearnerLogs(learner_runs[replay], fig_dir + "/" + name, lo);
      md << "![" << sc << (replay ? " replay learner statistics" : " learner statistics") << "](figures/" << name
         << ")\n\n";
    }
    // Figures 8/10/12: evaluation episode 0 (the same initial condition) for every method.
    std::vector<replay::ReplayInput> replay_inputs;
    for (const auto& m : index.methods) {
      if (m.seeds.empty()) continue;
      const std::string csv = EvalPath(dir, sc, m.name, m.seeds.front(), ".trajectory.csv");
      if (!PathExists(csv)) continue;
      // As the evaluation wrote it (its checksum file keeps its SHA-256; older studies' do not): a recording
      // cut at a line boundary still parses, and would be drawn as a shorter episode.
      if (const std::string sum = eval::EpisodesChecksumPath(EvalPath(dir, sc, m.name, m.seeds.front(), ".episodes.csv"));
          PathExists(sum)) {
        const std::string want = eval::ReadEpisodesProvenance(sum).trajectory_csv_sha256;
        if (!want.empty() && want != Sha256OfFile(csv))
          throw InputError(csv + ": not the recording the evaluation wrote (its SHA-256 differs from the one " + sum +
                           " records: edited or cut short); delete it and run the study again to record it again");
      }
      if (replay::IsReplayableTrajectory(csv)) replay_inputs.push_back({csv, m.name});
      const std::string png = fig_dir + "/" + sc + "_" + m.name + "_trajectory.png";
      TrajectoryPlotOptions o;
      o.title = sc + ", " + m.name + (m.learned ? " (training seed " + std::to_string(m.seeds.front()) + ")" : "") +
                ": evaluation episode 0 (same initial condition for every method)";
      PlotTrajectory(csv, png, o);
      md << "![" << sc << " " << m.name << " trajectory](figures/" << sc << "_" << m.name << "_trajectory.png)\n\n";
    }
    // The interactive replay of the same episode, every method on one clock, from the recordings of the
    // current format (older directories' recordings lack its columns) when three.js is installed.
    if (!replay_inputs.empty() && !replay::FindThreeJs().empty()) {
      replay::ReplayOptions o;
      o.title = sc + ": every method on evaluation episode 0 (first seed)";
      try {
        replay::WriteReplay(replay_inputs, fig_dir + "/" + sc + "_replay.html", o);
        md << "[Interactive 3D replay](figures/" << sc << "_replay.html) of episode 0, every method on one clock ("
           << (replay_inputs.size() >= 3 ? "side by side" : "overlaid") << " at first; the viewer switches; open it "
           << "in a browser).\n\n";
      } catch (const InputError& e) {
        // A scenario that is not a shipped file (the replay needs its arena and Table 1): the report stands.
        md << "(No interactive replay: " << e.what() << ")\n\n";
      }
    }
  }
  std::string text = md.str();
  if (not_evaluated > 0) {  // said at the top, not only in the cells: a partial study is not a finished one
    const std::string note = "**Incomplete: " + std::to_string(not_evaluated) + " of " + std::to_string(cells) +
                             " method × scenario results are missing (\"not evaluated\": runs not finished, or "
                             "evaluation files removed); the tables compare what is there.**\n\n";
    const size_t at = text.find("\n## ");
    text.insert(at == std::string::npos ? text.size() : at + 1, note);
    std::fprintf(stderr, "warning: %s: %d of %d results missing (not evaluated); the report says so\n", dir.c_str(),
                 not_evaluated, cells);
  }
  const std::string out = dir + "/report.md";
  WriteFileAtomic(out, text);
  return out;
}

}  // namespace uavpursuit::study
