#include "uavpursuit/study/robustness.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/dir_lock.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/hash.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/report/stats.h"
#include "uavpursuit/study/layout.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;

namespace {


std::string Substitute(const std::string& s, const std::string& scenario) {
  std::string out = s;
  const std::string key = "{scenario}";
  for (size_t at = out.find(key); at != std::string::npos; at = out.find(key, at + scenario.size()))
    out.replace(at, key.size(), scenario);
  return out;
}

std::string Hex(uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string FileHash(const std::string& path) {
  const std::string content = ReadFile(path);
  Fnv1a64 h;
  h.Add(content.data(), content.size());
  return Hex(h.digest());
}

std::string AxisValue(double v) { return std::isfinite(v) ? config::Fmt(v) : std::string("inf"); }

const char* const kAxes[] = {"loss", "burst", "latency_s", "range_m"};

std::string AxisTitle(const std::string& axis) {
  if (axis == "loss") return "i.i.d. loss probability";
  if (axis == "burst") return "Gilbert-Elliott bursty loss (p_good_bad/p_bad_good, loss good-bad)";
  if (axis == "latency_s") return "latency (s)";
  if (axis == "range_m") return "link range (m)";
  return axis;
}

}  // namespace

std::string RobustnessMethod::SpecFor(const std::string& scenario) const {
  if (rule) return policy;
  return ResolveConfigPath(Substitute(policy, scenario), config_dir);
}

std::vector<std::string> RobustnessConfig::Axes() const {
  std::vector<std::string> out;
  for (const GridPoint& p : points)
    if (p.axis != "perfect" && std::find(out.begin(), out.end(), p.axis) == out.end()) out.push_back(p.axis);
  return out;
}

RobustnessConfig LoadRobustnessConfig(const std::string& path) {
  const config::MapReader root = config::LoadYamlFile(path);
  RobustnessConfig c;
  c.source_path = path;
  std::set<std::string> names;
  std::vector<env::Scenario> loaded;
  for (const auto& s : root.MapList("scenarios")) {
    RobustnessScenario e;
    e.name = s.String("name");
    if (!IsFolderName(e.name)) s.Fail("name", e.name, kFolderNameRule);
    e.file = ResolveConfigPath(s.String("file", "scenarios/" + e.name + ".yaml"), path);
    if (!PathExists(e.file)) s.Fail("file", e.file, "unknown scenario: no such file");
    loaded.push_back(env::LoadScenario(e.file));  // validates the scenario itself
    if (!names.insert(e.name).second) s.Fail("name", e.name, "duplicate scenario name");
    s.CheckNoUnknownKeys();
    c.scenarios.push_back(e);
  }
  names.clear();
  const policy::MethodRegistry& reg = policy::MethodRegistry::Global();
  for (const auto& m : root.MapList("methods")) {
    RobustnessMethod e;
    e.name = m.String("name");
    e.policy = m.String("policy");
    e.config_dir = path;
    if (!names.insert(e.name).second) m.Fail("name", e.name, "duplicate method name");
    if (!IsFolderName(e.name)) m.Fail("name", e.name, kFolderNameRule);
    // A rule with parameters ("pn:nav_constant=4") is a rule too: MakePolicy below checks its parameters.
    const policy::MethodInfo* info = policy::FindRuleSpec(e.policy);
    if (info == nullptr) info = reg.Find(e.policy);
    if (info != nullptr && info->kind == policy::MethodKind::kLearned)
      m.Fail("policy", e.policy,
             "'" + e.policy + "' is a learned method: give its policy file (e.g. models/{scenario}/" + e.policy +
                 "/policy.pt)");
    e.rule = info != nullptr;
    for (size_t i = 0; i < c.scenarios.size(); ++i) {
      const std::string spec = e.SpecFor(c.scenarios[i].name);
      if (!e.rule && !fs::exists(spec))
        m.Fail("policy", spec,
               "neither a registered rule (" + reg.Names(policy::MethodKind::kRule) +
                   ") nor an existing policy file (scenario " + c.scenarios[i].name + ")");
      // Loads the policy once: a policy file for another team size or a build without LibTorch fails here.
      policy::MakePolicy(spec, loaded[i], m.FileFor("policy") + ": " + m.KeyPath("policy"));
    }
    m.CheckNoUnknownKeys();
    c.methods.push_back(e);
  }
  if (root.Has("eval")) {
    const config::MapReader ev = root.Map("eval");
    c.episodes = ev.Int("episodes", c.episodes);
    if (c.episodes < 1) ev.Fail("episodes", c.episodes, "must be >= 1");
    c.seed = static_cast<uint64_t>(ev.InRange("seed", 0, 9e15, static_cast<double>(c.seed)));
    ev.CheckNoUnknownKeys();
  }
  const config::MapReader grid = root.Map("grid");
  env::CommsConfig base;
  if (grid.Has("base")) base = env::ReadCommsConfig(grid.Map("base"));
  base.enabled = true;
  c.base = grid.Has("base") ? base : env::CommsConfig{};
  c.points.push_back({"perfect", "perfect", 0, env::CommsConfig{}});
  auto numbers = [&](const std::string& key, double lo, double hi, const std::string& rule) {
    std::vector<double> v = grid.Doubles(key, -1);
    for (size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] >= lo && v[i] <= hi)) grid.Fail(key + "[" + std::to_string(i) + "]", v[i], rule);
      for (size_t j = 0; j < i; ++j)
        if (v[j] == v[i]) grid.Fail(key + "[" + std::to_string(i) + "]", v[i], "duplicate value");
    }
    return v;
  };
  for (const std::string axis : kAxes) {
    if (!grid.Has(axis)) continue;
    int k = 0;
    if (axis == "burst") {
      for (const auto& b : grid.MapList("burst")) {
        env::CommsConfig p = base;
        p.bursty = true;
        p.p_good_bad = b.InRange("p_good_bad", 0, 1);
        p.p_bad_good = b.InRange("p_bad_good", 0, 1);
        p.loss_good = b.InRange("loss_good", 0, 1);
        p.loss_bad = b.InRange("loss_bad", 0, 1);
        b.CheckNoUnknownKeys();
        const std::string v = "gb" + config::Fmt(p.p_good_bad) + "/bg" + config::Fmt(p.p_bad_good) + " " +
                              config::Fmt(p.loss_good) + "-" + config::Fmt(p.loss_bad);
        for (const GridPoint& q : c.points)
          if (q.axis == axis && q.value == v) b.Fail("p_good_bad", "", "duplicate burst entry");
        c.points.push_back({axis, v, k++, p});
      }
      continue;
    }
    std::vector<double> values;
    if (axis == "loss") values = numbers(axis, 0, 1, "must be a probability in [0, 1]");
    if (axis == "latency_s") values = numbers(axis, 0, 60, "must be in [0, 60] s");
    if (axis == "range_m") values = numbers(axis, 0, INFINITY, "must be >= 0 (.inf: unlimited)");
    for (double v : values) {
      env::CommsConfig p = base;
      if (axis == "loss") p.loss = v, p.bursty = false;
      if (axis == "latency_s") p.latency_s = {v, v};
      if (axis == "range_m") p.range_m = v;
      c.points.push_back({axis, AxisValue(v), k++, p});
    }
  }
  if (c.points.size() < 2) grid.Fail("loss", "", "the grid has no point: give at least one of loss, burst, latency_s, range_m");
  grid.CheckNoUnknownKeys();
  root.CheckNoUnknownKeys();
  return c;
}

namespace {

double FromJson(const nlohmann::json& j) { return j.is_null() ? NAN : j.get<double>(); }

nlohmann::json CellJson(const RobustnessCell& c) {
  return {{"scenario", c.scenario},
          {"method", c.method},
          {"axis", c.axis},
          {"value", c.value},
          {"index", c.index},
          {"comms", c.comms_yaml},
          {"channel", c.comms_text},
          {"episodes", c.episodes},
          {"successes", c.successes},
          {"success_rate", c.success_rate},
          {"success_ci95", {c.success_lo, c.success_hi}},
          {"mean_capture_time_s", FiniteOrNull(c.capture_mean_s)},
          {"capture_time_ci95", {FiniteOrNull(c.capture_lo_s), FiniteOrNull(c.capture_hi_s)}},
          {"mean_duration_s", c.mean_duration_s}};
}

// The result part of a cell file back into a cell (labels come from the current config).
void ReadResult(const nlohmann::json& r, RobustnessCell* c) {
  c->episodes = JsonInt(r.at("episodes"), "episodes");
  c->successes = JsonInt(r.at("successes"), "successes");
  if (c->episodes < 1 || c->successes < 0 || c->successes > c->episodes)
    throw InputError("successes, episodes: need 0 <= successes <= episodes >= 1");
  c->success_rate = r.at("success_rate").get<double>();
  c->success_lo = r.at("success_ci95").at(0).get<double>();
  c->success_hi = r.at("success_ci95").at(1).get<double>();
  c->capture_mean_s = FromJson(r.at("mean_capture_time_s"));
  c->capture_lo_s = FromJson(r.at("capture_time_ci95").at(0));
  c->capture_hi_s = FromJson(r.at("capture_time_ci95").at(1));
  c->mean_duration_s = r.at("mean_duration_s").get<double>();
}

std::string F(const char* fmt, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

std::string PValue(double p) {
  if (!std::isfinite(p)) return "-";
  if (p < 1e-4) return "< 1e-4";
  return F("%.4f", p);
}

// The mean i.i.d.-equivalent loss of a Gilbert-Elliott channel (stationary distribution of the chain).
double MeanBurstLoss(const env::CommsConfig& c) {
  const double s = c.p_good_bad + c.p_bad_good;
  const double bad = s > 0 ? c.p_good_bad / s : 0;
  return (1 - bad) * c.loss_good + bad * c.loss_bad;
}

}  // namespace

RobustnessResult RunRobustness(const RobustnessConfig& cfg, const RobustnessOptions& opt,
                               const std::function<void(const RobustnessProgress&)>& progress) {
  if (opt.out_dir.empty()) throw InputError("robustness: no output directory");
  const int episodes = opt.episodes.value_or(cfg.episodes);
  const uint64_t seed = opt.seed.value_or(cfg.seed);
  if (episodes < 1) throw InputError("--episodes " + std::to_string(episodes) + ": must be >= 1");
  if (opt.threads < 0) throw InputError("--threads " + std::to_string(opt.threads) + ": must be >= 0 (0 = all cores)");
  const std::string& dir = opt.out_dir;
  MakeDirs(dir);
  const DirectoryLock lock(dir, "robustness");  // one writer per grid directory

  // Every cell with its inputs; cells whose file holds the same inputs are reused.
  struct Pending {
    RobustnessCell cell;
    const GridPoint* point;
    size_t scenario, method;
    std::string spec, path;
    nlohmann::json inputs;
    nlohmann::json legacy_inputs;  ///< the same inputs as a cell from before the content digest recorded them
    int twin = -1;  ///< an earlier cell of this run with the same inputs (evaluated once)
  };
  std::vector<Pending> all;
  // The scenario's content digest (its values, and a learned evader's weights; a comment edit is the same).
  // Each file read once here: the cells are keyed by, and evaluated on, the same content.
  std::vector<env::Scenario> scenarios;
  std::vector<std::string> scenario_digest, scenario_fnv1a;  // the latter: how cells before the digest keyed it
  for (const auto& s : cfg.scenarios) {
    scenarios.push_back(env::LoadScenario(s.file));
    scenario_digest.push_back(scenarios.back().content_digest);
    scenario_fnv1a.push_back(FileHash(s.file));
  }
  std::map<std::string, int> first_with_inputs;
  for (size_t si = 0; si < cfg.scenarios.size(); ++si)
    for (size_t mi = 0; mi < cfg.methods.size(); ++mi) {
      const RobustnessMethod& m = cfg.methods[mi];
      const std::string spec = m.SpecFor(cfg.scenarios[si].name);
      const std::string policy_hash = m.rule ? std::string() : FileHash(spec);
      for (const GridPoint& p : cfg.points) {
        Pending q;
        q.point = &p;
        q.scenario = si;
        q.method = mi;
        q.spec = spec;
        q.cell.scenario = cfg.scenarios[si].name;
        q.cell.method = m.name;
        q.cell.axis = p.axis;
        q.cell.value = p.value;
        q.cell.index = p.index;
        q.cell.comms_yaml = env::CommsToYaml(p.comms);
        q.cell.comms_text = p.comms.Describe();
        q.path = dir + "/cells/" + q.cell.scenario + "/" + m.name + "/" + p.axis + "_" + std::to_string(p.index) + ".json";
        q.inputs = {{"scenario", q.cell.scenario},  {"scenario_digest", scenario_digest[si]},
                    {"policy", m.rule ? m.policy : Substitute(m.policy, q.cell.scenario)},
                    {"policy_fnv1a", policy_hash}, {"comms", q.cell.comms_yaml},
                    {"episodes", episodes},         {"seed", seed}};
        q.legacy_inputs = q.inputs;
        q.legacy_inputs.erase("scenario_digest");
        q.legacy_inputs["scenario_fnv1a"] = scenario_fnv1a[si];
        const std::string key = DumpJson(q.inputs);
        if (auto it = first_with_inputs.find(key); it != first_with_inputs.end()) {
          q.twin = it->second;
        } else {
          first_with_inputs[key] = static_cast<int>(all.size());
        }
        all.push_back(std::move(q));
      }
    }
  // Reuse pass.
  std::vector<char> have(all.size(), 0);
  for (size_t i = 0; i < all.size(); ++i) {
    Pending& q = all[i];
    if (!PathExists(q.path)) continue;
    try {
      // Only a cell with its checksum, verified (an edited or damaged file, or one from before checksums, is
      // evaluated again rather than loaded).
      bool verified = false;
      const nlohmann::json j = ReadJsonFile(q.path, /*warn_if_unchecked=*/false, &verified);
      if (!verified) continue;
      if (j.at("inputs") != q.inputs && j.at("inputs") != q.legacy_inputs) continue;
      ReadResult(j.at("result"), &q.cell);
      q.cell.wall_s = j.value("wall_s", 0.0);
      q.cell.reused = true;
      have[i] = 1;
    } catch (const std::exception&) {
      continue;  // unreadable or of an older layout: evaluate again
    }
  }

  RobustnessResult res;
  RobustnessProgress prog;
  prog.total = static_cast<int>(all.size());
  std::map<std::string, std::pair<double, int>> per_method;  // measured wall seconds / cells, this process
  double measured_s = 0;
  int measured = 0;
  auto eta = [&](size_t from) {
    if (measured == 0) return 0.0;
    double t = 0;
    for (size_t i = from; i < all.size(); ++i) {
      if (have[i] || all[i].twin >= 0) continue;
      auto it = per_method.find(all[i].cell.method);
      t += it != per_method.end() ? it->second.first / it->second.second : measured_s / measured;
    }
    return t;
  };
  const env::RewardConfig reward;
  for (size_t i = 0; i < all.size(); ++i) {
    Pending& q = all[i];
    if (!have[i]) {
      if (q.twin >= 0) {
        const RobustnessCell& t = all[q.twin].cell;
        RobustnessCell c = q.cell;
        c.episodes = t.episodes, c.successes = t.successes, c.success_rate = t.success_rate;
        c.success_lo = t.success_lo, c.success_hi = t.success_hi, c.capture_mean_s = t.capture_mean_s;
        c.capture_lo_s = t.capture_lo_s, c.capture_hi_s = t.capture_hi_s, c.mean_duration_s = t.mean_duration_s;
        c.wall_s = 0;
        c.reused = true;
        c.twin = true;
        q.cell = c;
        ++prog.reused;
      } else {
        env::Scenario sc = scenarios[q.scenario];
        sc.comms = q.point->comms;
        const auto pol = policy::MakePolicy(q.spec, sc, "method " + q.cell.method);
        eval::EvalOptions eo;
        eo.episodes = episodes;
        eo.seed = seed;
        eo.threads = opt.threads;
        eo.record_episodes = 0;
        const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, eo);
        RobustnessCell& c = q.cell;
        c.episodes = static_cast<int>(run.episodes.size());
        c.successes = 0;
        std::vector<double> capture;
        double duration = 0;
        for (const eval::EpisodeResult& e : run.episodes) {
          if (e.stats.success()) {
            ++c.successes;
            capture.push_back(e.stats.capture_time_s);
          }
          duration += e.stats.duration_s;
        }
        c.success_rate = c.episodes ? static_cast<double>(c.successes) / c.episodes : NAN;
        const report::Interval w = report::WilsonInterval(c.successes, c.episodes);
        c.success_lo = w.lo, c.success_hi = w.hi;
        const report::MeanCi ci = report::MeanWithTInterval(capture);
        c.capture_mean_s = ci.mean, c.capture_lo_s = ci.lo, c.capture_hi_s = ci.hi;
        c.mean_duration_s = c.episodes ? duration / c.episodes : NAN;
        c.wall_s = run.wall_s;
        c.reused = false;
        ++prog.evaluated;
        measured_s += run.wall_s;
        ++measured;
        auto& pm = per_method[c.method];
        pm.first += run.wall_s;
        ++pm.second;
      }
      MakeDirs(fs::path(q.path).parent_path().string());
      const nlohmann::json j = {{"inputs", q.inputs},
                                {"result", CellJson(q.cell)},
                                {"wall_s", q.cell.wall_s},
                                {"revision", BuildRevision()}};
      WriteChecksummedJsonFile(q.path, j);
      have[i] = 1;
    } else {
      ++prog.reused;
    }
    prog.done = static_cast<int>(i) + 1;
    prog.cell = &q.cell;
    prog.eta_s = eta(i + 1);
    if (progress) progress(prog);
  }
  res.evaluated = prog.evaluated;
  res.reused = prog.reused;

  // Significance of the change from the perfect channel, Holm-adjusted per (scenario, method).
  for (size_t base = 0; base < all.size(); base += cfg.points.size()) {
    const RobustnessCell& ref = all[base].cell;  // points[0] is "perfect"
    all[base].cell.delta = NAN, all[base].cell.p_fisher = NAN, all[base].cell.p_holm = NAN;
    std::vector<std::pair<double, size_t>> ps;
    for (size_t k = 1; k < cfg.points.size(); ++k) {
      RobustnessCell& c = all[base + k].cell;
      const report::TestResult t = report::FisherExactTwoSided(c.successes, c.episodes, ref.successes, ref.episodes);
      c.delta = t.effect_size;
      c.p_fisher = t.p_value;
      ps.push_back({t.p_value, base + k});
    }
    std::stable_sort(ps.begin(), ps.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    double running = 0;
    for (size_t r = 0; r < ps.size(); ++r) {
      running = std::max(running, std::min(1.0, static_cast<double>(ps.size() - r) * ps[r].first));
      all[ps[r].second].cell.p_holm = running;
    }
  }
  for (const Pending& q : all) res.cells.push_back(q.cell);

  // CSV.
  std::ostringstream csv;
  csv << "scenario,method,axis,value,comms,episodes,successes,success_rate,success_lo95,success_hi95,"
         "capture_time_mean_s,capture_time_lo95_s,capture_time_hi95_s,mean_duration_s,delta_vs_perfect,"
         "p_fisher,p_holm\n";
  auto g = [](double v) { return std::isfinite(v) ? F("%.6g", v) : std::string(); };
  for (const RobustnessCell& c : res.cells) {
    csv << CsvField(c.scenario) << ',' << CsvField(c.method) << ',' << c.axis << ',' << CsvField(c.value) << ','
        << CsvField(c.comms_yaml) << ',' << c.episodes << ',' << c.successes << ',' << g(c.success_rate) << ','
        << g(c.success_lo) << ',' << g(c.success_hi) << ',' << g(c.capture_mean_s) << ',' << g(c.capture_lo_s) << ','
        << g(c.capture_hi_s) << ',' << g(c.mean_duration_s) << ',' << g(c.delta) << ',' << g(c.p_fisher) << ','
        << g(c.p_holm) << '\n';
  }
  res.csv_path = dir + "/robustness.csv";
  WriteFileAtomic(res.csv_path, csv.str());

  // Figures: per scenario and axis, success rate and capture time vs the axis value (perfect first).
  const std::vector<std::string> axes = cfg.Axes();
  std::map<std::pair<std::string, std::string>, std::string> figure_of;
  if (opt.figures && !report::GnuplotAvailable()) res.figures_note = "gnuplot not found: figures skipped";
  if (opt.figures && res.figures_note.empty()) {
    for (size_t si = 0; si < cfg.scenarios.size(); ++si)
      for (const std::string& axis : axes) {
        report::PointPlotOptions po;
        po.title = cfg.scenarios[si].name + ": " + AxisTitle(axis) + " (" + std::to_string(episodes) +
                   " episodes, seed " + std::to_string(seed) + ")";
        po.xlabel = AxisTitle(axis);
        std::vector<size_t> ks{0};
        for (size_t k = 1; k < cfg.points.size(); ++k)
          if (cfg.points[k].axis == axis) ks.push_back(k);
        for (size_t k : ks) po.xticks.push_back(cfg.points[k].value);
        report::PointPanel rate{"success rate (%, Wilson 95 %)", {}, -2, 102};
        report::PointPanel cap{"capture time (s, mean, t 95 %)", {}, NAN, NAN};
        for (size_t mi = 0; mi < cfg.methods.size(); ++mi) {
          report::PointSeries r{cfg.methods[mi].name, {}, {}, {}}, t{cfg.methods[mi].name, {}, {}, {}};
          for (size_t k : ks) {
            const RobustnessCell& c = res.cells[(si * cfg.methods.size() + mi) * cfg.points.size() + k];
            r.y.push_back(100 * c.success_rate), r.lo.push_back(100 * c.success_lo), r.hi.push_back(100 * c.success_hi);
            t.y.push_back(c.capture_mean_s), t.lo.push_back(c.capture_lo_s), t.hi.push_back(c.capture_hi_s);
          }
          rate.series.push_back(r);
          cap.series.push_back(t);
        }
        const std::string rel = "figures/" + cfg.scenarios[si].name + "_" + axis + ".png";
        try {
          report::PlotPointPanels({rate, cap}, dir + "/" + rel, po);
          res.figures.push_back(dir + "/" + rel);
          figure_of[{cfg.scenarios[si].name, axis}] = rel;
        } catch (const std::runtime_error& e) {
          if (res.figures_note.empty()) res.figures_note = std::string("figures failed: ") + e.what();
        }
      }
  }

  // JSON.
  nlohmann::json j;
  j["config"] = cfg.source_path;
  j["episodes"] = episodes;
  j["seed"] = seed;
  j["base"] = env::CommsToYaml(cfg.base);
  j["axes"] = axes;
  j["scenarios"] = nlohmann::json::array();
  for (const auto& s : cfg.scenarios) j["scenarios"].push_back(s.name);
  j["methods"] = nlohmann::json::array();
  for (const auto& m : cfg.methods) j["methods"].push_back({{"name", m.name}, {"policy", m.policy}});
  j["cells"] = nlohmann::json::array();
  for (const RobustnessCell& c : res.cells) {
    nlohmann::json cj = CellJson(c);
    cj["delta_vs_perfect"] = FiniteOrNull(c.delta);
    cj["p_fisher"] = FiniteOrNull(c.p_fisher);
    cj["p_holm"] = FiniteOrNull(c.p_holm);
    j["cells"].push_back(cj);
  }
  res.json_path = dir + "/robustness.json";
  WriteFileAtomic(res.json_path, DumpJson(j, 2) + "\n");

  // Report.
  std::ostringstream md;
  md << "# Robustness to the communication channel\n\n"
     << "Config `" << cfg.source_path << "`: " << cfg.scenarios.size() << " scenario(s), " << cfg.methods.size()
     << " method(s), " << episodes << " evaluation episodes per cell on common initial conditions (seed " << seed
     << "). Each axis is swept alone from the perfect channel"
     << (cfg.base.enabled ? " with the base channel `" + env::CommsToYaml(cfg.base) + "` (" + cfg.base.Describe() + ")"
                          : std::string())
     << "; the reference row is the perfect channel of the paper (no `comms:`).\n\n"
     << "Success rates with Wilson 95 % intervals; capture times are the mean over successful episodes with a "
        "Student t 95 % interval. Δ is the change of the success rate from the perfect channel in percentage "
        "points; p is Fisher's exact test (two-sided) on the success counts, Holm-adjusted over the grid points "
        "of each scenario and method. \"no difference\" means Holm p >= 0.05.\n\n";
  for (size_t si = 0; si < cfg.scenarios.size(); ++si) {
    const std::string& sn = cfg.scenarios[si].name;
    auto cell = [&](size_t mi, size_t k) -> const RobustnessCell& {
      return res.cells[(si * cfg.methods.size() + mi) * cfg.points.size() + k];
    };
    md << "## " << sn << "\n\n### Perfect channel\n\n| method | success % [95 % CI] | capture time s [95 % CI] | "
          "worst grid point | its success % |\n|---|---|---|---|---|\n";
    for (size_t mi = 0; mi < cfg.methods.size(); ++mi) {
      const RobustnessCell& r = cell(mi, 0);
      size_t worst = 0;  // the lowest grid point below the perfect channel (first of equals), else none
      for (size_t k = 1; k < cfg.points.size(); ++k)
        if (cell(mi, k).success_rate < cell(mi, worst).success_rate) worst = k;
      md << "| " << cfg.methods[mi].name << " | " << F("%.1f", 100 * r.success_rate) << " ["
         << F("%.1f", 100 * r.success_lo) << ", " << F("%.1f", 100 * r.success_hi) << "] | "
         << F("%.1f", r.capture_mean_s) << " [" << F("%.1f", r.capture_lo_s) << ", " << F("%.1f", r.capture_hi_s)
         << "] | "
         << (worst == 0 ? std::string("none lower") : cfg.points[worst].axis + " " + cfg.points[worst].value)
         << " | " << (worst == 0 ? std::string("-") : F("%.1f", 100 * cell(mi, worst).success_rate)) << " |\n";
    }
    md << "\n";
    for (const std::string& axis : axes) {
      md << "### " << AxisTitle(axis) << "\n\n";
      if (auto it = figure_of.find({sn, axis}); it != figure_of.end())
        md << "![" << sn << " " << axis << "](" << it->second << ")\n\n";
      md << "| method | " << axis << " | success % [95 % CI] | Δ pp | Fisher p | Holm p | result | capture time s "
            "[95 % CI] | mean duration s |\n|---|---|---|---|---|---|---|---|---|\n";
      for (size_t mi = 0; mi < cfg.methods.size(); ++mi)
        for (size_t k = 1; k < cfg.points.size(); ++k) {
          if (cfg.points[k].axis != axis) continue;
          const RobustnessCell& c = cell(mi, k);
          std::string value = c.value;
          if (axis == "burst") value += " (mean loss " + F("%.2f", MeanBurstLoss(cfg.points[k].comms)) + ")";
          const std::string verdict = !(c.p_holm < 0.05) ? "no difference" : c.delta < 0 ? "**drop**" : "**rise**";
          md << "| " << c.method << " | " << value << " | " << F("%.1f", 100 * c.success_rate) << " ["
             << F("%.1f", 100 * c.success_lo) << ", " << F("%.1f", 100 * c.success_hi) << "] | "
             << F("%+.1f", 100 * c.delta) << " | " << PValue(c.p_fisher) << " | " << PValue(c.p_holm) << " | "
             << verdict << " | " << F("%.1f", c.capture_mean_s) << " [" << F("%.1f", c.capture_lo_s) << ", "
             << F("%.1f", c.capture_hi_s) << "] | " << F("%.1f", c.mean_duration_s) << " |\n";
        }
      md << "\n";
    }
  }
  md << "## Channels\n\n| axis | value | channel |\n|---|---|---|\n";
  for (const GridPoint& p : cfg.points)
    md << "| " << p.axis << " | " << p.value << " | " << p.comms.Describe() << " |\n";
  md << "\nMethods: ";
  for (size_t mi = 0; mi < cfg.methods.size(); ++mi)
    md << (mi ? ", " : "") << cfg.methods[mi].name << " (`" << cfg.methods[mi].policy << "`)";
  md << ".\n";
  if (!res.figures_note.empty()) md << "\nFigures: " << res.figures_note << ".\n";
  res.report_path = dir + "/report.md";
  WriteFileAtomic(res.report_path, md.str());
  return res;
}

}  // namespace uavpursuit::study
