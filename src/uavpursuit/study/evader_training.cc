#include "uavpursuit/study/evader_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numeric>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/dir_lock.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/learned_evader.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/report/plot.h"

namespace uavpursuit::study {
namespace {

constexpr uint64_t kSampleStream = 0xE7AD'E5A3'0001ULL;
constexpr uint64_t kEpisodeStream = 0xE7AD'E5A3'0002ULL;
constexpr uint64_t kValidationStream = 0xE7AD'E5A3'0003ULL;

// The evader's score of one episode (header).
double Score(const env::EpisodeStats& st, double time_limit_s) {
  switch (st.outcome) {
    case env::Outcome::kSuccess: return std::clamp(st.capture_time_s / time_limit_s, 0.0, 1.0);
    case env::Outcome::kTimeout:
    case env::Outcome::kPursuersLost: return 1.0;
    default: return 0.0;  // its own crash (kEvadersLost), a numerical failure
  }
}

struct Scored {
  double score = 0;
  double success = 0;
  double capture_s = 0;
};

using Pool = std::vector<std::unique_ptr<policy::PursuerPolicy>>;

Scored FlyOne(const env::Scenario& base, const std::vector<double>& w, int hidden,
              const policy::PursuerPolicy& pursuers, int episodes, uint64_t seed, int threads) {
  env::Scenario sc = base;
  auto net = std::make_shared<env::EvaderNet>();
  net->hidden = hidden;
  net->w = w;
  sc.evader_model = env::EvaderModelKind::kLearned;
  sc.evader_net = net;
  const env::RewardConfig reward;
  eval::EvalOptions opt;
  opt.episodes = episodes;
  opt.seed = seed;
  opt.threads = threads;
  opt.unit_size = 16;
  const eval::EvalRun run = eval::Evaluate(sc, reward, pursuers, opt);
  Scored s;
  for (const eval::EpisodeResult& r : run.episodes) s.score += Score(r.stats, sc.time_limit_s);
  s.score /= episodes;
  s.success = run.summary.success_rate;
  s.capture_s = run.summary.mean_capture_time_s;
  return s;
}

// Against every pursuer of the pool on the same episodes: the means over the pool.
Scored Fly(const env::Scenario& base, const std::vector<double>& w, int hidden, const Pool& pool, int episodes,
           uint64_t seed, int threads) {
  Scored s;
  double capture = 0;
  int with_captures = 0;
  for (const auto& p : pool) {
    const Scored one = FlyOne(base, w, hidden, *p, episodes, seed, threads);
    s.score += one.score / pool.size();
    s.success += one.success / pool.size();
    if (std::isfinite(one.capture_s)) capture += one.capture_s, ++with_captures;
  }
  s.capture_s = with_captures > 0 ? capture / with_captures : std::nan("");
  return s;
}

std::string Joined(const std::vector<std::string>& v) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? " + " : "") + v[i];
  return out;
}

std::string Fingerprint(const env::Scenario& sc, const EvaderTrainingOptions& o) {
  std::ostringstream f;
  f << "scenario=" << sc.name << " pursuers=" << Joined(o.pursuers) << " generations=" << o.generations
    << " population=" << o.population << " elites=" << o.elites << " episodes=" << o.episodes
    << " validation_episodes=" << o.validation_episodes << " hidden=" << o.hidden << " init_std=" << o.init_std
    << " extra_std=" << o.extra_std << " seed=" << o.seed;
  return f.str();
}

std::string ProgressCsv(const std::vector<EvaderGeneration>& rows) {
  std::ostringstream s;
  s.precision(6);
  s << "generation,mean_score,elite_score,validation_score,pursuer_success,pursuer_capture_s,mean_std,wall_s\n";
  for (const EvaderGeneration& g : rows)
    s << g.generation << ',' << g.mean_score << ',' << g.elite_score << ',' << g.validation_score << ','
      << g.pursuer_success << ',' << g.pursuer_capture_s << ',' << g.mean_std << ',' << g.wall_s << '\n';
  return s.str();
}

nlohmann::json RowJson(const EvaderGeneration& g) {
  return {g.generation, g.mean_score, g.elite_score, g.validation_score, g.pursuer_success,
          std::isfinite(g.pursuer_capture_s) ? g.pursuer_capture_s : -1.0, g.mean_std, g.wall_s};
}
EvaderGeneration RowFrom(const nlohmann::json& j) {
  EvaderGeneration g;
  g.generation = JsonInt(j.at(0), "rows: generation");
  g.mean_score = j.at(1).get<double>();
  g.elite_score = j.at(2).get<double>();
  g.validation_score = j.at(3).get<double>();
  g.pursuer_success = j.at(4).get<double>();
  g.pursuer_capture_s = j.at(5).get<double>() < 0 ? std::nan("") : j.at(5).get<double>();
  g.mean_std = j.at(6).get<double>();
  g.wall_s = j.at(7).get<double>();
  return g;
}

void CheckOptions(const EvaderTrainingOptions& o) {
  auto bad = [](const std::string& flag, const std::string& rule) { throw InputError(flag + ": " + rule); };
  if (o.out_dir.empty()) bad("--out", "an output directory is required");
  if (o.generations < 1 || o.generations > 100000) bad("--generations", "must be in [1, 100000]");
  if (o.population < 2 || o.population > 4096) bad("--population", "must be in [2, 4096]");
  if (o.elites < 1 || o.elites >= o.population) bad("--elites", "must be in [1, population - 1]");
  if (o.episodes < 1 || o.episodes > 100000) bad("--episodes", "must be in [1, 100000]");
  if (o.validation_episodes < 1 || o.validation_episodes > 100000) bad("--validation-episodes", "must be in [1, 100000]");
  if (o.hidden < 1 || o.hidden > 256) bad("--hidden", "must be in [1, 256]");
  if (!(o.init_std > 0) || !(o.init_std <= 10)) bad("--init-std", "must be in (0, 10]");
  if (!(o.extra_std >= 0) || !(o.extra_std <= 10)) bad("--extra-std", "must be in [0, 10]");
  if (o.threads < 0) bad("--threads", "must be >= 0 (0 = all cores)");
  if (o.pursuers.empty()) bad("--pursuers", "name at least one pursuer method");
}

}  // namespace

EvaderTrainingResult TrainEvader(const env::Scenario& sc, const EvaderTrainingOptions& opt,
                                 const std::function<void(const EvaderGeneration&)>& progress) {
  CheckOptions(opt);
  const auto t0 = std::chrono::steady_clock::now();
  Pool pursuers;
  for (const std::string& spec : opt.pursuers) pursuers.push_back(policy::MakePolicy(spec, sc, "--pursuers"));
  const int n = env::EvaderNet::NumWeights(opt.hidden);
  const int threads = opt.threads > 0 ? opt.threads : HardwareThreads();
  MakeDirs(opt.out_dir);
  const DirectoryLock lock(opt.out_dir, "train-evader");  // one writer: two would interleave their generations
  const std::string state_path = opt.out_dir + "/state.json", best_path = opt.out_dir + "/evader.json";
  const std::string fingerprint = Fingerprint(sc, opt);
  // The pursuers' policy files by content (a rule: ""): the fingerprint names them by path only.
  std::vector<std::string> pursuer_files;
  for (const std::string& spec : opt.pursuers) pursuer_files.push_back(PathExists(spec) ? Sha256OfFile(spec) : "");

  // The initial mean: the net that flees its nearest pursuer level at (nearly) full speed -- all weights 0 but
  // the speed output's bias (tanh(2) = 0.96) -- so the search starts from a sensible evader, not a random one.
  std::vector<double> mean(n, 0.0), sd(n, opt.init_std), best_mean;
  mean[n - 1] = 2.0;
  std::vector<EvaderGeneration> rows;
  EvaderTrainingResult res;
  double wall_before = 0;
  if (opt.resume && !PathExists(state_path))
    throw InputError(state_path + ": --resume given but there is no evader training here (run without --resume to start)");
  if (PathExists(state_path)) {
    if (!opt.resume)
      throw InputError(opt.out_dir + ": holds an evader training (state.json); pass --resume to continue it or "
                       "choose another --out");
    const nlohmann::json j = ReadJsonFile(state_path, /*warn_if_unchecked=*/true);
    try {
      if (const std::string then = j.at("options").get<std::string>(); then != fingerprint) {
        // Name what differs: the fingerprint is "key=value" fields separated by spaces.
        std::istringstream a(then), b(fingerprint);
        std::string diff, fa, fb;
        while (true) {
          const bool ga = static_cast<bool>(a >> fa), gb = static_cast<bool>(b >> fb);
          if (!ga && !gb) break;
          if (ga != gb || fa != fb) {
            diff = (ga ? fa : std::string("(none)")) + " -> " + (gb ? fb : std::string("(none)"));
            break;
          }
        }
        throw InputError(state_path + ": options: this training was made with other options (" + diff +
                         "); resume with the options it was started with (--generations included: the search's "
                         "spread schedule depends on it), or start a new training in another --out");
      }
      if (j.contains("scenario_digest") &&
          !env::SameContent(j["scenario_digest"].is_string() ? j["scenario_digest"].get<std::string>() : "?",
                            sc.content_digest))
        throw InputError(state_path + ": the evader was trained on scenario " + sc.name + " as it was then; " +
                         env::ContentFiles(sc) + " has been edited since (its content differs); resume with the file "
                         "as it was, or start a new training in another --out");
      if (j.contains("pursuers_sha256") && j["pursuers_sha256"] != pursuer_files)
        throw InputError(state_path + ": the evader was trained against other pursuers: a --pursuers policy file "
                         "has been replaced since (its SHA-256 differs); resume with the files as they were, or "
                         "start a new training in another --out");
      mean = j.at("mean").get<std::vector<double>>();
      sd = j.at("std").get<std::vector<double>>();
      best_mean = j.at("best_mean").get<std::vector<double>>();
      res.best_generation = JsonInt(j.at("best_generation"), state_path + ": best_generation");
      res.best_validation_score = j.at("best_score").get<double>();
      wall_before = j.at("wall_s").get<double>();
      for (const auto& r : j.at("rows")) rows.push_back(RowFrom(r));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(state_path + ": not an evader training state (" + std::string(e.what()) + ")");
    }
    if (static_cast<int>(mean.size()) != n || static_cast<int>(sd.size()) != n ||
        (!best_mean.empty() && static_cast<int>(best_mean.size()) != n))
      throw InputError(state_path + ": weights: sizes disagree with hidden = " + std::to_string(opt.hidden));
    // What the search itself can write: finite weights of a net (|w| < 1e6), spreads >= 0 (a refit to one
    // elite with the extra noise decayed is 0), one row per generation in order.
    auto finite = [&](const std::vector<double>& v, const char* key, bool spread) {
      for (double x : v)
        if (!std::isfinite(x) || std::fabs(x) >= 1e6 || (spread && !(x >= 0)))
          throw InputError(state_path + ": " + key + ": must be finite numbers below 1e6 in size" +
                           (spread ? " and >= 0" : ""));
    };
    finite(mean, "mean", false);
    finite(sd, "std", true);
    finite(best_mean, "best_mean", false);
    for (size_t i = 0; i < rows.size(); ++i)
      if (rows[i].generation != static_cast<int>(i) + 1)
        throw InputError(state_path + ": rows[" + std::to_string(i) + "]: generation must be " + std::to_string(i + 1));
    if (res.best_generation < 0 || res.best_generation > static_cast<int>(rows.size()))
      throw InputError(state_path + ": best_generation: must be a generation of rows (0.." + std::to_string(rows.size()) + ")");
  }
  const env::EvaderFileInfo info{sc.name, Joined(opt.pursuers), opt.command, BuildRevision()};
  const uint64_t val_seed = DeriveSeed(opt.seed, kValidationStream);
  const int first = static_cast<int>(rows.size()) + 1;
  for (int g = first; g <= opt.generations && (opt.stop_after <= 0 || g < first + opt.stop_after); ++g) {
    // Sample the population (seeded per generation: the same whatever came before).
    Rng rng(DeriveSeed(DeriveSeed(opt.seed, kSampleStream), static_cast<uint64_t>(g)));
    std::vector<std::vector<double>> pop(opt.population, std::vector<double>(n));
    for (auto& w : pop)
      for (int i = 0; i < n; ++i) w[i] = mean[i] + sd[i] * rng.Normal();
    const uint64_t ep_seed = DeriveSeed(DeriveSeed(opt.seed, kEpisodeStream), static_cast<uint64_t>(g));
    std::vector<double> score(opt.population);
    ParallelFor(opt.population, threads, [&](int i, int) {
      score[i] = Fly(sc, pop[i], opt.hidden, pursuers, opt.episodes, ep_seed, 1).score;
    });
    // Refit to the elites (ties: lower index first, so the order is fixed).
    std::vector<int> order(opt.population);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] > score[b]; });
    const double extra = opt.extra_std * (1.0 - static_cast<double>(g - 1) / std::max(1, opt.generations - 1));
    double elite = 0, sd_sum = 0;
    for (int e = 0; e < opt.elites; ++e) elite += score[order[e]] / opt.elites;
    for (int i = 0; i < n; ++i) {
      double m = 0, v = 0;
      for (int e = 0; e < opt.elites; ++e) m += pop[order[e]][i] / opt.elites;
      for (int e = 0; e < opt.elites; ++e) v += (pop[order[e]][i] - m) * (pop[order[e]][i] - m) / opt.elites;
      mean[i] = m;
      sd[i] = std::sqrt(v) + extra;
      sd_sum += sd[i];
    }
    // Validate the mean net; keep the best.
    const Scored val = Fly(sc, mean, opt.hidden, pursuers, opt.validation_episodes, val_seed, threads);
    EvaderGeneration row;
    row.generation = g;
    row.mean_score = std::accumulate(score.begin(), score.end(), 0.0) / opt.population;
    row.elite_score = elite;
    row.validation_score = val.score;
    row.pursuer_success = val.success;
    row.pursuer_capture_s = val.capture_s;
    row.mean_std = sd_sum / n;
    row.wall_s = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rows.push_back(row);
    if (val.score > res.best_validation_score) {
      res.best_validation_score = val.score;
      res.best_generation = g;
      best_mean = mean;
      env::EvaderNet net;
      net.hidden = opt.hidden;
      net.w = best_mean;
      SaveEvaderFile(best_path, net, info);
    }
    // State last: a kill before this line redoes the generation (it is seeded, so to the same numbers).
    WriteFileAtomic(opt.out_dir + "/progress.csv", ProgressCsv(rows));
    nlohmann::json st;
    st["options"] = fingerprint;
    st["scenario_digest"] = sc.content_digest;  // checked on --resume (absent in states from before it)
    st["pursuers_sha256"] = pursuer_files;
    st["mean"] = mean;
    st["std"] = sd;
    st["best_mean"] = best_mean;
    st["best_generation"] = res.best_generation;
    st["best_score"] = res.best_validation_score;
    st["wall_s"] = row.wall_s;
    nlohmann::json js = nlohmann::json::array();
    for (const EvaderGeneration& r : rows) js.push_back(RowJson(r));
    st["rows"] = js;
    WriteChecksummedJsonFile(state_path, st);
    if (progress) progress(row);
  }
  // The kept evader must be on disk as the state records it: a resume of a finished (or killed) training whose
  // evader.json was lost or damaged since writes it again from the state's best weights.
  if (!best_mean.empty()) {
    bool intact = false;
    try {
      intact = PathExists(best_path) && env::LoadEvaderFile(best_path).w == best_mean;
    } catch (const InputError&) {
    }
    if (!intact) {
      env::EvaderNet net;
      net.hidden = opt.hidden;
      net.w = best_mean;
      SaveEvaderFile(best_path, net, info);
    }
  }
  res.generations_done = static_cast<int>(rows.size());
  if (!rows.empty()) res.last = rows.back();
  if (!rows.empty() && report::GnuplotAvailable()) {
    // DIR/progress.png: the evader's scores and the pursuers' validation success per generation.
    report::PointSeries mean{"population mean", {}, {}, {}}, elite{"elites", {}, {}, {}},
        val{"mean net (validation)", {}, {}, {}}, succ{"pursuers' success", {}, {}, {}};
    report::PointPlotOptions po;
    po.title = "train-evader: " + sc.name + " against " + Joined(opt.pursuers);
    po.xlabel = "generation";
    const size_t every = std::max<size_t>(1, rows.size() / 10);
    for (const EvaderGeneration& r : rows) {
      for (auto [series, y] : {std::pair{&mean, r.mean_score}, std::pair{&elite, r.elite_score},
                               std::pair{&val, r.validation_score}, std::pair{&succ, 100 * r.pursuer_success}}) {
        series->y.push_back(y);
        series->lo.push_back(y);
        series->hi.push_back(y);
      }
      po.xticks.push_back((r.generation - 1) % static_cast<int>(every) == 0 ? std::to_string(r.generation) : "");
    }
    report::PointPanel a{"evader score (1 = escape)", {mean, elite, val}, 0.0, 1.0};
    report::PointPanel b{"pursuers' success on validation (%)", {succ}, 0.0, 100.0};
    try {
      report::PlotPointPanels({a, b}, opt.out_dir + "/progress.png", po);
    } catch (const std::runtime_error&) {
      // A figure is a convenience: progress.csv holds the numbers.
    }
  }
  return res;
}

}  // namespace uavpursuit::study
