#include "uavpursuit/study/experiment.h"

#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/study/layout.h"
#include "uavpursuit/study/study_report.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/trainer.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;

namespace {

// A path from the experiment file: as given (relative to the working directory), else relative to the
// file's directory, else relative to the source tree.
std::string ResolvePath(const std::string& p, const std::string& cfg_path) {
  if (p.empty() || fs::path(p).is_absolute() || fs::exists(p)) return p;
  const fs::path beside = fs::path(cfg_path).parent_path() / p;
  if (fs::exists(beside)) return beside.string();
  const fs::path src = fs::path(UAVP_SOURCE_DIR) / p;
  if (fs::exists(src)) return src.string();
  return p;
}

// Recursively merges `over` into `base` (maps merge key by key; anything else replaces).
void Merge(YAML::Node base, const YAML::Node& over) {
  for (const auto& kv : over) {
    const std::string k = kv.first.as<std::string>();
    if (kv.second.IsMap() && base[k] && base[k].IsMap()) {
      Merge(base[k], kv.second);
    } else {
      base[k] = kv.second;
    }
  }
}

}  // namespace

ExperimentConfig LoadExperimentConfig(const std::string& path) {
  const config::MapReader root = config::LoadYamlFile(path);
  ExperimentConfig c;
  c.source_path = path;
  c.title = root.String("title", c.title);
  const auto scenarios = root.MapList("scenarios");
  std::set<std::string> names;
  for (const auto& s : scenarios) {
    ScenarioEntry e;
    e.name = s.String("name");
    e.file = ResolvePath(s.String("file", "scenarios/" + e.name + ".yaml"), path);
    if (!fs::exists(e.file)) s.Fail("file", e.file, "unknown scenario: no such file");
    const env::Scenario sc = env::LoadScenario(e.file);  // validates the scenario itself
    (void)sc;
    e.episodes = s.Int("episodes");
    if (e.episodes < 1) s.Fail("episodes", e.episodes, "training budget must be >= 1");
    if (!names.insert(e.name).second) s.Fail("name", e.name, "duplicate scenario name");
    s.CheckNoUnknownKeys();
    c.scenarios.push_back(e);
  }
  const auto methods = root.MapList("methods");
  names.clear();
  for (size_t i = 0; i < methods.size(); ++i) {
    const auto& m = methods[i];
    MethodEntry e;
    e.name = m.String("name");
    e.algo = m.String("algo");
    const policy::MethodInfo* method = policy::MethodRegistry::Global().Find(e.algo);
    if (method == nullptr)
      m.Fail("algo", e.algo, "unknown method (registered: " + policy::MethodRegistry::Global().Names() + ")");
    e.learned = method->kind == policy::MethodKind::kLearned;
    if (!names.insert(e.name).second) m.Fail("name", e.name, "duplicate method name");
    if (e.learned) {
      YAML::Node base;
      if (m.Has("config")) {
        const std::string cp = ResolvePath(m.String("config"), path);
        if (!fs::exists(cp)) m.Fail("config", cp, "no such file");
        base = YAML::Load(ReadFile(cp));
      } else {
        base = YAML::Load(rl::TrainConfigToYaml(rl::DefaultTrainConfig(e.algo)));
      }
      if (m.Has("overrides")) {
        const config::MapReader ov = m.Map("overrides");
        Merge(base, ov.node());
      }
      YAML::Emitter em;
      em << base;
      e.config = rl::ParseTrainConfig(em.c_str(), path + ": " + m.KeyPath("overrides") + " (config + overrides)",
                                      e.algo);
    } else if (m.Has("config") || m.Has("overrides")) {
      m.Fail("algo", e.algo, "a rule takes no config or overrides");
    }
    m.CheckNoUnknownKeys();
    c.methods.push_back(e);
  }
  c.reference = root.String("reference", "");
  if (c.reference.empty()) {
    for (const auto& m : c.methods)
      if (m.learned) {
        c.reference = m.name;
        break;
      }
  } else if (!names.count(c.reference)) {
    root.Fail("reference", c.reference, "must name one of the methods");
  }
  if (root.Has("seeds")) {
    c.seeds.clear();
    for (double s : root.Doubles("seeds", -1)) {
      if (s != std::floor(s) || s < 0 || s > 2e9) root.Fail("seeds", s, "seeds must be non-negative integers");
      c.seeds.push_back(static_cast<int>(s));
    }
    if (std::set<int>(c.seeds.begin(), c.seeds.end()).size() != c.seeds.size())
      root.Fail("seeds", "", "seeds must be distinct");
  }
  if (root.Has("eval")) {
    const config::MapReader ev = root.Map("eval");
    c.eval_episodes = ev.Int("episodes", c.eval_episodes);
    if (c.eval_episodes < 1) ev.Fail("episodes", c.eval_episodes, "must be >= 1");
    c.eval_seed = static_cast<uint64_t>(ev.InRange("seed", 0, 9e15, static_cast<double>(c.eval_seed)));
    ev.CheckNoUnknownKeys();
  }
  c.parallel_runs = root.Int("parallel_runs", c.parallel_runs);
  if (c.parallel_runs < 1 || c.parallel_runs > 64) root.Fail("parallel_runs", c.parallel_runs, "must be in [1, 64]");
  root.CheckNoUnknownKeys();
  return c;
}

std::string ExperimentConfig::Resolved() const {
  std::ostringstream os;
  os << "# resolved experiment configuration (a rerun into this directory must match it)\n";
  os << "eval: {episodes: " << eval_episodes << ", seed: " << eval_seed << "}\nseeds: [";
  for (size_t i = 0; i < seeds.size(); ++i) os << (i ? ", " : "") << seeds[i];
  os << "]\nbudget_scale: " << budget_scale << "\nscenarios:\n";
  for (const auto& s : scenarios) os << "  - {name: " << s.name << ", episodes: " << s.episodes << "}\n";
  os << "methods:\n";
  for (const auto& m : methods) {
    os << "  - name: " << m.name << "\n    algo: " << m.algo << "\n";
    if (m.learned) {
      std::istringstream cfg(rl::TrainConfigToYaml(m.config));
      std::string line;
      os << "    config:\n";
      while (std::getline(cfg, line)) os << "      " << line << "\n";
    }
  }
  return os.str();
}

namespace {

// The resolved text as YAML with each method's training config replaced by its canonical form.
std::string CanonicalResolved(const std::string& text, const std::string& label) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap() || !root["methods"] || !root["methods"].IsSequence())
      throw InputError(label + ": not a resolved experiment configuration (no methods list)");
    YAML::Node methods = root["methods"];
    for (std::size_t i = 0; i < methods.size(); ++i) {
      if (!methods[i].IsMap() || !methods[i]["config"]) continue;
      YAML::Emitter em;
      em << methods[i]["config"];
      const std::string algo = methods[i]["algo"] ? methods[i]["algo"].as<std::string>() : "";
      methods[i]["config"] = YAML::Load(rl::CanonicalTrainConfigYaml(
          em.c_str(), label + ": methods[" + std::to_string(i) + "].config", algo));
    }
    YAML::Emitter out;
    out << root;
    return out.c_str();
  } catch (const YAML::Exception& e) {
    throw InputError(label + ": not a valid resolved experiment configuration (" + std::string(e.what()) + ")");
  }
}

}  // namespace

bool SameResolvedExperiment(const std::string& a, const std::string& label_a, const std::string& b) {
  if (a == b) return true;
  return CanonicalResolved(a, label_a) == CanonicalResolved(b, "the resolved configuration");
}

namespace {

struct RunSpec {
  const ScenarioEntry* scenario;
  const MethodEntry* method;
  int seed;
  int episodes;
  std::string dir;
};

bool RunFinished(const RunSpec& r) { return fs::exists(r.dir + "/done.json") && fs::exists(r.dir + "/policy.pt"); }

}  // namespace

double EstimateEtaSeconds(const std::vector<RunProgress>& runs, int lanes) {
  // Rates (episodes/s per run) measured per (scenario, method), per scenario and overall.
  std::map<std::pair<std::string, std::string>, std::pair<double, double>> by_method;
  std::map<std::string, std::pair<double, double>> by_scenario;
  std::pair<double, double> all{0, 0};
  for (const RunProgress& r : runs) {
    if (r.measured_s <= 0 || r.measured_episodes <= 0) continue;
    for (auto* acc : {&by_method[{r.scenario, r.method}], &by_scenario[r.scenario], &all}) {
      acc->first += static_cast<double>(r.measured_episodes);
      acc->second += r.measured_s;
    }
  }
  if (all.second <= 0) return 0;
  double run_seconds = 0, longest = 0;
  for (const RunProgress& r : runs) {
    const int64_t left = r.episodes_total - r.episodes_done;
    if (left <= 0) continue;
    std::pair<double, double> rate = all;
    if (auto it = by_method.find({r.scenario, r.method}); it != by_method.end()) {
      rate = it->second;
    } else if (auto is = by_scenario.find(r.scenario); is != by_scenario.end()) {
      rate = is->second;
    }
    const double t = static_cast<double>(left) * rate.second / rate.first;
    run_seconds += t;
    longest = std::max(longest, t);
  }
  return std::max(run_seconds / std::max(1, lanes), longest);  // one run cannot use two lanes
}

std::string RunExperiment(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                          const std::function<void(const ExperimentProgress&)>& progress) {
  const std::string& dir = opt.out_dir;
  MakeDirs(dir);
  // Refuse a directory that holds runs of another configuration; never overwrite what is there.
  const std::string resolved_path = dir + "/experiment.resolved.yaml";
  const std::string resolved = cfg.Resolved();
  if (fs::exists(resolved_path)) {
    if (!SameResolvedExperiment(ReadFile(resolved_path), resolved_path, resolved))
      throw InputError(dir + ": holds runs of a different experiment configuration (" + resolved_path +
                       " differs from " + cfg.source_path + "); use another --out");
  } else {
    WriteFileAtomic(resolved_path, resolved);
  }
  StudyIndex index;
  index.title = cfg.title;
  index.reference = cfg.reference;
  index.eval_episodes = cfg.eval_episodes;
  index.eval_seed = cfg.eval_seed;
  index.command = opt.command;
  for (const auto& s : cfg.scenarios) index.scenarios.push_back(s.name);
  for (const auto& m : cfg.methods)
    index.methods.push_back({m.name, m.algo, m.learned ? cfg.seeds : std::vector<int>{0}, m.learned});
  WriteStudyIndex(dir, index);

  // Training runs.
  std::vector<RunSpec> runs;
  for (const auto& s : cfg.scenarios)
    for (const auto& m : cfg.methods) {
      if (!m.learned) continue;
      const int budget = std::max(1, static_cast<int>(std::lround(s.episodes * cfg.budget_scale)));
      for (int seed : cfg.seeds) runs.push_back({&s, &m, seed, budget, RunDir(dir, s.name, m.name, seed)});
    }
  std::mutex mu;
  ExperimentProgress prog;
  prog.stage = "train";
  prog.runs_total = static_cast<int>(runs.size());
  std::vector<int64_t> run_done(runs.size(), 0);
  for (size_t i = 0; i < runs.size(); ++i) {
    prog.episodes_total += runs[i].episodes;
    if (RunFinished(runs[i])) {
      run_done[i] = runs[i].episodes;
      ++prog.runs_done;
    }
  }
  // What this process measured of each run: the first progress report of a run is its baseline (a
  // resumed run starts at its checkpoint's episodes, which are not progress made here).
  using Clock = std::chrono::steady_clock;
  std::vector<int64_t> base_episodes(runs.size(), -1);
  std::vector<Clock::time_point> base_time(runs.size());
  std::vector<RunProgress> rp(runs.size());
  for (size_t i = 0; i < runs.size(); ++i) {
    rp[i].scenario = runs[i].scenario->name;
    rp[i].method = runs[i].method->name;
    rp[i].episodes_total = runs[i].episodes;
  }
  auto report_progress = [&] {
    int64_t d = 0;
    const Clock::time_point now = Clock::now();
    for (size_t i = 0; i < runs.size(); ++i) {
      d += run_done[i];
      rp[i].episodes_done = run_done[i];
      if (base_episodes[i] >= 0) {
        rp[i].measured_episodes = run_done[i] - base_episodes[i];
        rp[i].measured_s = std::chrono::duration<double>(now - base_time[i]).count();
      }
    }
    prog.episodes_done = d;
    prog.eta_s = EstimateEtaSeconds(rp, cfg.parallel_runs);
    if (progress) progress(prog);
  };
  // Called with the lock held after run i reported `episodes`.
  auto record = [&](size_t i, int64_t episodes) {
    if (base_episodes[i] < 0) {
      base_episodes[i] = episodes;
      base_time[i] = Clock::now();
    }
    run_done[i] = episodes;
    report_progress();
  };
  report_progress();
  // The app sets torch's intra-op threads to 1: one core per run, runs in parallel.
  ParallelFor(opt.partial ? 0 : static_cast<int>(runs.size()), cfg.parallel_runs, [&](int i, int) {
    const RunSpec& r = runs[i];
    if (RunFinished(r)) return;
    nn::SetComputeThreadsHere(1);  // one core per run (this may be a worker thread)
    MakeDirs(r.dir);
    const env::Scenario sc = env::LoadScenario(r.scenario->file);
    rl::TrainOptions to;
    to.episodes = r.episodes;
    to.seed = static_cast<uint64_t>(r.seed);
    to.out_dir = r.dir;
    to.resume = fs::exists(r.dir + "/checkpoint.pt");
    // Which binaries trained this run (a run resumed by another revision lists both; done.json keeps them).
    const std::string rev_path = r.dir + "/revisions.txt";
    WriteFileAtomic(rev_path, (fs::exists(rev_path) ? ReadFile(rev_path) : std::string()) + BuildRevision() +
                                  (to.resume ? " resumed\n" : " started\n"));
    to.env_threads = 1;
    to.stop_after_episodes = opt.stop_after_episodes;
    const rl::TrainResult res = rl::Train(sc, r.method->config, to, [&](const rl::TrainProgress& p) {
      std::lock_guard<std::mutex> lock(mu);
      record(static_cast<size_t>(i), p.episodes_done);
    });
    std::lock_guard<std::mutex> lock(mu);
    run_done[i] = res.episodes_done;
    if (res.non_finite) throw std::runtime_error(r.dir + ": training stopped: " + res.message);
    if (res.episodes_done >= r.episodes) {
      std::vector<std::string> revisions;  // distinct, in order
      std::istringstream lines(ReadFile(rev_path));
      for (std::string rev, what; lines >> rev >> what;)
        if (std::find(revisions.begin(), revisions.end(), rev) == revisions.end()) revisions.push_back(rev);
      nlohmann::json j{{"episodes", res.episodes_done}, {"updates", res.updates}, {"wall_s", res.wall_s},
                       {"episodes_per_s", res.episodes_per_s}, {"revisions", revisions}};
      if (res.wall_total_s >= 0) j["wall_s_total"] = res.wall_total_s;  // across resumes
      WriteFileAtomic(r.dir + "/done.json", j.dump(2) + "\n");
      ++prog.runs_done;
    }
    report_progress();
  });
  if (opt.stop_after_episodes > 0) {
    bool all = true;
    for (const auto& r : runs) all &= RunFinished(r);
    if (!all) return "";  // interrupted on purpose (tests)
  }

  // Evaluation: every method, every seed, the same initial conditions.
  prog.stage = "eval";
  report_progress();
  const env::RewardConfig reward;
  for (const auto& s : cfg.scenarios) {
    const env::Scenario sc = env::LoadScenario(s.file);
    for (const auto& m : cfg.methods) {
      const std::vector<int> seeds = m.learned ? cfg.seeds : std::vector<int>{0};
      for (int seed : seeds) {
        const std::string episodes_csv = EvalPath(dir, s.name, m.name, seed, ".episodes.csv");
        if (fs::exists(episodes_csv)) continue;
        const std::string run_dir = RunDir(dir, s.name, m.name, seed);
        if (m.learned && !fs::exists(run_dir + "/done.json")) continue;  // unfinished (partial)
        MakeDirs(fs::path(episodes_csv).parent_path().string());
        std::unique_ptr<policy::PursuerPolicy> pol;
        if (m.learned) pol = rl::LoadPolicyFile(run_dir + "/policy.pt", sc);
        else pol = policy::MakePolicy(m.algo, sc, "method " + m.name);
        eval::EvalOptions eo;
        eo.episodes = cfg.eval_episodes;
        eo.seed = cfg.eval_seed;
        eo.threads = 0;
        eo.record_episodes = 1;
        const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, eo);
        eval::WriteTrajectoryCsv(EvalPath(dir, s.name, m.name, seed, ".trajectory.csv"), sc, run.trajectory);
        eval::WriteEpisodesCsv(episodes_csv, run.episodes);  // last: its presence marks the evaluation done
      }
    }
  }
  prog.stage = "report";
  report_progress();
  return WriteStudyReport(dir, opt.figures);
}

}  // namespace uavpursuit::study
