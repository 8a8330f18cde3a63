#include "uavpursuit/study/demo.h"

#include <filesystem>
#include <set>
#include <nlohmann/json.hpp>
#include <memory>
#include <sstream>
#include <utility>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/report/format.h"
#include "uavpursuit/report/paper_reference.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/replay/replay.h"
#include "uavpursuit/study/layout.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;
using report::F;

namespace {

// What the demo evaluates on one scenario: every rule by name, then every learned method with a shipped policy.
std::vector<std::pair<std::string, std::string>> DemoMethods(const DemoOptions& opt, const std::string& scenario,
                                                             const DemoCallbacks& cb) {
  std::vector<std::pair<std::string, std::string>> methods;  // (method, --policy spec)
  for (const policy::MethodInfo* m : policy::MethodRegistry::Global().All()) {
    if (m->kind == policy::MethodKind::kRule) {
      methods.emplace_back(m->name, m->name);
      continue;
    }
    const std::string p = opt.models + "/" + scenario + "/" + m->name + "/policy.pt";
    if (PathExists(p)) methods.emplace_back(m->name, p);
    else if (cb.note) cb.note("no shipped " + m->name + " policy for " + scenario + " (" + p + ")");
  }
  return methods;
}

}  // namespace

std::string RunDemo(const DemoOptions& opt, const DemoCallbacks& cb) {
  if (opt.episodes < 1) throw InputError("--episodes " + std::to_string(opt.episodes) + ": must be >= 1");
  // A name names a file in --scenarios-dir and the figures in --out: a path ("../x") would write outside it.
  std::set<std::string> labels;
  for (const std::string& name : opt.scenarios) {
    if (!IsFolderName(name)) throw InputError("--scenarios " + name + ": " + kFolderNameRule);
    // Every file checked before --out is made: a misspelt name leaves no empty directory behind.
    const std::string file = opt.scenarios_dir + "/" + name + ".yaml";
    if (!PathExists(file)) throw InputError("--scenarios " + name + ": no such scenario file " + file);
    // Its outputs are named by its name: field; two files of one name would write over each other's figures.
    const std::string label = env::LoadScenario(file).name;
    if (!labels.insert(label).second)
      throw InputError("--scenarios " + name + ": another scenario of this run has the same name (name: " + label +
                       "; the outputs are named by it); evaluate them in two runs");
  }
  MakeDirs(opt.out);
  std::ostringstream md;
  md << "# uavpursuit demo report\n\n"
     << "Every method is evaluated on the same " << opt.episodes << " initial conditions per scenario (episode i "
     << "starts from seed DeriveSeed(" << opt.seed << ", i)). Success: 95 % Wilson interval; capture time: mean over "
     << "successful episodes with a 95 % t-interval. Paper columns: the published Tables 2-4.\n\n"
     << "Regenerate: `build/uavpursuit demo --episodes " << opt.episodes << " --seed " << opt.seed << " --out "
     << opt.out << "`\n\n";
  nlohmann::json rows = nlohmann::json::array();  // demo.json: the tables, machine-readable
  for (const std::string& file_name : opt.scenarios) {
    const env::Scenario sc = env::LoadScenario(opt.scenarios_dir + "/" + file_name + ".yaml");
    // Labelled, matched with the paper's tables and with models/<name>/ by the scenario's own name: the
    // hard fan (scenarios/hard/3v1_fan.yaml, `name: hard_3v1_fan`) is not the paper's 3v1_fan.
    const std::string& name = sc.name;
    const env::RewardConfig reward;
    const auto methods = DemoMethods(opt, name, cb);
    md << "## " << name << (name != file_name ? " (" + opt.scenarios_dir + "/" + file_name + ".yaml)" : "") << "\n\n"
       << "| method | success % [95 % CI] | paper success % | capture time s [95 % CI] | paper capture s | "
          "collisions/episode | timeouts |\n|---|---|---|---|---|---|---|\n";
    std::vector<std::string> traj_files;
    for (const auto& [method, spec] : methods) {
      const auto pol = policy::MakePolicy(spec, sc);
      eval::EvalOptions eo;
      eo.episodes = opt.episodes;
      eo.seed = opt.seed;
      eo.threads = opt.threads;
      eo.record_episodes = opt.figures ? 1 : 0;
      if (cb.progress) {
        const std::string what = name + " " + method;
        eo.progress = [&cb, what](int done, int total) { cb.progress(what, done, total); };
      }
      const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, eo);
      DemoRow row{name, method, run.summary};
      report::PaperFigure paper{0, 0};
      row.has_paper = report::PaperReference(name, method, &paper);
      row.paper_success_pct = paper.success_pct;
      row.paper_capture_s = paper.capture_time_s;
      const eval::EvalSummary& s = row.summary;
      const auto paper_cell = [&row](double v) { return row.has_paper ? F(v) : std::string("n/a"); };
      md << "| " << method << " | " << F(100 * s.success_rate) << " [" << F(100 * s.success_ci95[0]) << ", "
         << F(100 * s.success_ci95[1]) << "] | " << paper_cell(row.paper_success_pct) << " | "
         << F(s.mean_capture_time_s) << " [" << F(s.capture_time_ci95[0]) << ", " << F(s.capture_time_ci95[1])
         << "] | " << paper_cell(row.paper_capture_s) << " | " << F(s.collisions_per_episode) << " | " << s.timeouts
         << " |\n";
      if (cb.row) cb.row(row);
      rows.push_back({{"scenario", name}, {"method", method}, {"policy", spec}, {"episodes", s.episodes},
                      {"successes", s.successes}, {"success_rate", s.success_rate},
                      {"success_ci95", {s.success_ci95[0], s.success_ci95[1]}},
                      {"mean_capture_time_s", FiniteOrNull(s.mean_capture_time_s)},
                      {"capture_time_ci95", {FiniteOrNull(s.capture_time_ci95[0]), FiniteOrNull(s.capture_time_ci95[1])}},
                      {"collisions_per_episode", s.collisions_per_episode}, {"timeouts", s.timeouts}});
      if (row.has_paper) rows.back()["paper"] = {{"success_pct", row.paper_success_pct}, {"capture_time_s", row.paper_capture_s}};
      if (opt.figures) {
        const std::string csv = opt.out + "/" + name + "_" + method + "_episode0.csv";
        eval::WriteTrajectoryCsv(csv, sc, run.trajectory);
        traj_files.push_back(csv);
      }
    }
    md << "\n";
    if (!opt.figures) continue;
    for (size_t k = 0; k < traj_files.size(); ++k) {
      const std::string png = traj_files[k].substr(0, traj_files[k].size() - 4) + ".png";
      report::TrajectoryPlotOptions o;
      o.title = name + ", " + methods[k].first + ", evaluation episode 0 (same initial condition for every method)";
      report::PlotTrajectory(traj_files[k], png, o);
      md << "![" << name << " " << methods[k].first << "](" << fs::path(png).filename().string() << ")\n\n";
    }
    // The interactive replay: every method's episode 0 on one clock (three.js from scripts/setup.sh).
    if (!replay::FindThreeJs().empty()) {
      std::vector<replay::ReplayInput> inputs;
      for (size_t k = 0; k < traj_files.size(); ++k) inputs.push_back({traj_files[k], methods[k].first});
      replay::ReplayOptions o;
      o.scenario = &sc;
      o.title = name + ": every method on evaluation episode 0";
      const std::string html = opt.out + "/" + name + "_replay.html";
      replay::WriteReplay(inputs, html, o);
      md << "[Interactive 3D replay](" << fs::path(html).filename().string() << ") of episode 0, every method on "
         << "one clock (" << (inputs.size() >= 3 ? "side by side" : "overlaid") << " at first; the viewer switches; "
         << "a self-contained HTML file: open it in a browser).\n\n";
    } else if (cb.note) {
      cb.note("no replay for " + name + ": three.js is not installed (run scripts/setup.sh)");
    }
    // Training curves of the shipped models, if their logs are shipped (rules have none).
    std::vector<report::CurveSeries> curves;
    for (const auto& [method, spec] : methods) {
      if (spec == method) continue;  // a rule
      const std::string m = fs::path(spec).parent_path().string() + "/metrics.csv";
      if (PathExists(m)) curves.push_back({method, {m}});
    }
    if (!curves.empty()) {
      const std::string png = opt.out + "/" + name + "_curves.png";
      report::CurvePlotOptions o;
      o.title = name + ": training curves of the shipped policies";
      report::PlotCurves(curves, png, o);
      md << "![" << name << " curves](" << fs::path(png).filename().string() << ")\n\n";
    }
  }
  WriteChecksummedJsonFile(opt.out + "/demo.json", {{"episodes", opt.episodes}, {"seed", opt.seed},
                                                     {"revision", BuildRevision()}, {"rows", rows}});
  const std::string path = opt.out + "/report.md";
  WriteFileAtomic(path, md.str());
  return path;
}

}  // namespace uavpursuit::study
