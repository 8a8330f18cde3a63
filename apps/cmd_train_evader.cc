// `uavpursuit train-evader`: train a learned evader against a fixed pursuer method (study/evader_training.h).
#include <cmath>
#include <cstdio>

#include "apps/commands.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/study/evader_training.h"

namespace uavpursuit::apps {

void RegisterTrainEvader(CLI::App& app) {
  auto o = std::make_shared<study::EvaderTrainingOptions>();
  auto scenario = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand(
      "train-evader",
      "Train a learned evader against a fixed pursuer method by the cross-entropy method: a small MLP from the\n"
      "evader's view (own state, the 3 nearest pursuers) to heading, climb and speed, the arena handling of the\n"
      "scripted evaders kept. Each generation flies --population nets on the same --episodes starts, refits a\n"
      "Gaussian over the weights to the --elites best (score: 1 per escape, else capture time / time limit) and\n"
      "scores the mean net on fixed validation starts; the best is DIR/evader.json, which a scenario flies with\n"
      "`evader_policy: {model: learned, weights: FILE}` (docs/design.md \"Evader models\"). Seeded: the same\n"
      "flags give the same file whatever --threads. Restartable with --resume. Example:\n"
      "  uavpursuit train-evader --scenario scenarios/3v1_fan.yaml --pursuers intercept --out out/evader");
  c->add_option("--scenario", *scenario, "Scenario YAML the evader flies in (its evader model is replaced)")
      ->required()->check(kNotEmpty)->transform(kDataPath);
  c->add_option("--pursuers", o->pursuers,
                "Pursuer method it trains against: a rule (e.g. intercept, pn:nav_constant=4) or a policy file;\n"
                "repeat for a pool (the score is the mean over the pool: an evader that must beat them all)")
      ->capture_default_str()->transform(kDataPath);
  c->add_option("--out", o->out_dir, "Output directory (evader.json, progress.csv, state.json)")->required()->check(kNotEmpty);
  c->add_option("--generations", o->generations, "Generations")->capture_default_str();
  c->add_option("--population", o->population, "Nets sampled per generation")->capture_default_str();
  c->add_option("--elites", o->elites, "Best nets the Gaussian is refitted to")->capture_default_str();
  c->add_option("--episodes", o->episodes, "Episodes per net and generation (the same starts for every net)")
      ->capture_default_str();
  c->add_option("--validation-episodes", o->validation_episodes, "Fixed episodes scoring the mean net each generation")
      ->capture_default_str();
  c->add_option("--hidden", o->hidden, "Hidden units of the net")->capture_default_str();
  c->add_option("--init-std", o->init_std, "Initial std of the weights")->capture_default_str();
  c->add_option("--extra-std", o->extra_std, "Noise added to the refitted std, decaying to 0 at the last generation")
      ->capture_default_str();
  c->add_option("--seed", o->seed, "Root seed")
      ->check(kSeedCheck)->capture_default_str();
  c->add_option("--threads", o->threads, "Worker threads (0 = all cores); results do not depend on it")
      ->capture_default_str()->check(kThreadsCheck);
  c->add_flag("--resume", o->resume, "Continue the training in --out (same flags)");
  c->callback([o, scenario, c] {
    for (const char* file : {"evader.json", "progress.csv", "progress.png", "state.json"})
      RefuseOutputOverInput("--out", o->out_dir + "/" + file,
                            {{"--scenario", *scenario}});
    RefuseAnotherCommandsDirectory(o->out_dir, "train-evader");
    const env::Scenario sc = env::LoadScenario(*scenario);
    std::string pool, names;
    for (const std::string& p : o->pursuers) pool += " --pursuers " + p, names += (names.empty() ? "" : " + ") + p;
    o->command = "uavpursuit train-evader --scenario " + *scenario + pool + " --out " + o->out_dir + " --generations " + std::to_string(o->generations) + " --population " +
                 std::to_string(o->population) + " --elites " + std::to_string(o->elites) + " --episodes " +
                 std::to_string(o->episodes) + " --seed " + std::to_string(o->seed);
    (void)c;
    std::printf("train-evader: %s against %s, %d generations x %d nets x %d episodes\n", sc.name.c_str(),
                names.c_str(), o->generations, o->population, o->episodes);
    const study::EvaderTrainingResult r = study::TrainEvader(sc, *o, [o](const study::EvaderGeneration& g) {
      std::printf("generation %3d/%d  score mean %.3f elite %.3f  validation %.3f (pursuers %.1f %%, %.1f s)  std %.3f  %s\n",
                  g.generation, o->generations, g.mean_score, g.elite_score, g.validation_score,
                  100 * g.pursuer_success, g.pursuer_capture_s, g.mean_std, Hms(g.wall_s).c_str());
      std::fflush(stdout);
    });
    std::printf("best validation score %.3f at generation %d: wrote %s/evader.json\n", r.best_validation_score,
                r.best_generation, o->out_dir.c_str());
  });
}

}  // namespace uavpursuit::apps
