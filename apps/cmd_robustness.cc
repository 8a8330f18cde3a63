// `uavpursuit robustness`: evaluate methods over a grid of communication channels (study/robustness.h).
#include <cstdio>

#include "apps/commands.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/study/robustness.h"

namespace uavpursuit::apps {
namespace {

struct RobustnessFlags {
  std::string config = "configs/robustness.yaml";
  std::string out;
  int episodes = 0;       // 0: the config's eval.episodes
  uint64_t seed = 0;
  bool seed_given = false;
  int threads = 0;
  bool figures = true;
};

void RunRobustnessCommand(const RobustnessFlags& f) {
  if (f.episodes < 0) throw InputError("--episodes " + std::to_string(f.episodes) + ": must be >= 1");
  RefuseConfigAmongOutputs(FindDataPath(f.config), f.out, {"report.md", "robustness.json"});
  RefuseAnotherCommandsDirectory(f.out, "robustness");
  const study::RobustnessConfig cfg = study::LoadRobustnessConfig(FindDataPath(f.config));
  study::RobustnessOptions opt;
  opt.out_dir = f.out;
  if (f.episodes > 0) opt.episodes = f.episodes;
  if (f.seed_given) opt.seed = f.seed;
  opt.threads = f.threads;
  opt.figures = f.figures;
  const int per = static_cast<int>(cfg.points.size());
  std::fprintf(stderr, "robustness: %zu scenario(s) x %zu method(s) x %d channel(s) = %zu cells, %d episodes each -> %s\n",
               cfg.scenarios.size(), cfg.methods.size(), per, cfg.scenarios.size() * cfg.methods.size() * per,
               f.episodes > 0 ? f.episodes : cfg.episodes, f.out.c_str());
  const study::RobustnessResult r = study::RunRobustness(cfg, opt, [](const study::RobustnessProgress& p) {
    const study::RobustnessCell& c = *p.cell;
    char line[400];
    std::snprintf(line, sizeof line, "robustness: cell %d/%d  %s %s %s=%s  success %.1f %%  %s  ETA %s", p.done,
                  p.total, c.scenario.c_str(), c.method.c_str(), c.axis.c_str(), c.value.c_str(),
                  100 * c.success_rate, c.twin ? "(same inputs as an earlier cell)" : c.reused ? "(reused from DIR/cells)" : (std::to_string(c.wall_s).substr(0, 5) + " s").c_str(),
                  Hms(p.eta_s).c_str());
    std::fprintf(stderr, "%s\n", line);
    std::fflush(stderr);
  });
  std::printf("cells: %d evaluated, %d reused\n", r.evaluated, r.reused);
  if (!r.figures_note.empty()) std::printf("figures: %s\n", r.figures_note.c_str());
  std::printf("wrote %s\nwrote %s\n", r.csv_path.c_str(), r.json_path.c_str());
  if (!r.figures.empty()) std::printf("wrote %zu figures in %s/figures\n", r.figures.size(), f.out.c_str());
  std::printf("wrote %s\n", r.report_path.c_str());
}

}  // namespace

void RegisterRobustness(CLI::App& app) {
  auto f = std::make_shared<RobustnessFlags>();
  CLI::App* c = app.add_subcommand(
      "robustness",
      "Evaluate methods over a grid of communication channels: every (scenario, method, channel) cell runs the\n"
      "same --episodes initial conditions; each grid axis (loss, burst, latency_s, range_m) is swept alone from the\n"
      "perfect channel. Writes DIR/robustness.csv, robustness.json, report.md (tables, Fisher tests of the drop\n"
      "from the perfect channel) and figures/<scenario>_<axis>.png. Restartable: DIR/cells/ keeps every finished\n"
      "cell and a rerun evaluates only cells whose inputs changed. Results do not depend on --threads.\n"
      "Config (strict keys):\n"
      "  scenarios: [{name: 3v1_fan, file: scenarios/3v1_fan.yaml}]\n"
      "  methods: [{name: pn, policy: pn}, {name: brnn, policy: models/{scenario}/brnn/policy.pt}]\n"
      "  eval: {episodes: 1000, seed: 777}\n"
      "  grid: {base: {fallback: last}, loss: [0, 0.2], latency_s: [0, 0.5], range_m: [.inf, 1000],\n"
      "         burst: [{p_good_bad: 0.05, p_bad_good: 0.25, loss_good: 0, loss_bad: 0.9}]}\n"
      "  uavpursuit robustness --config configs/robustness.yaml --out out/robustness");
  c->add_option("--config", f->config, "Robustness YAML (scenarios, methods, eval, grid)")->capture_default_str()->check(kNotEmpty);
  c->add_option("--out", f->out, "Output directory (created if missing; a rerun continues it)")->required()->check(kNotEmpty);
  c->add_option("--episodes", f->episodes, "Episodes per cell (0 = the config's eval.episodes)");
  CLI::Option* seed = c->add_option("--seed", f->seed, "Root seed of the initial conditions (default: the config's eval.seed)")
      ->check(kSeedCheck);
  c->add_option("--threads", f->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->capture_default_str()->check(kThreadsCheck);
  AddNoFiguresFlag(c, &f->figures);
  c->callback([f, seed] {
    f->seed_given = seed->count() > 0;
    RunRobustnessCommand(*f);
  });
}

}  // namespace uavpursuit::apps
