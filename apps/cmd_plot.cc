// `uavpursuit plot trajectory|curves|learner`: the paper's figures and the learner's statistics via gnuplot.
#include <cctype>
#include <cstdio>

#include "apps/commands.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/report/learner_log.h"
#include "uavpursuit/report/plot.h"

namespace uavpursuit::apps {
namespace {

// Every figure is a PNG: any other --out name is refused, so no figure replaces a run's files (policy.pt,
// wall_time.csv, config.yaml) by a slip of the flag.
void CheckPngOut(const std::string& out) {
  std::string ext = out.size() >= 4 ? out.substr(out.size() - 4) : "";
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext != ".png") throw InputError("--out " + out + ": must name a .png file (figures are PNG)");
}

}  // namespace


void RegisterPlot(CLI::App& app) {
  CLI::App* plot = app.add_subcommand("plot", "Draw figures: 'trajectory' (3D + XY/XZ/YZ), 'curves' (training) or 'learner' (update statistics)");
  plot->require_subcommand(1);

  struct TrajFlags {
    std::string input, out, title;
    int episode = -1;
  };
  auto tf = std::make_shared<TrajFlags>();
  CLI::App* t = plot->add_subcommand(
      "trajectory", "The paper's trajectory figure from `eval --record` output: (a) 3D view, (b) XY, (c) XZ,\n"
                    "(d) YZ projections; one colour per UAV, start points and capture points marked.");
  t->add_option("--input", tf->input, "Trajectory CSV written by `uavpursuit eval --record`")->required()->check(kNotEmpty);
  t->add_option("--out", tf->out, "Output PNG")->required()->check(kNotEmpty);
  t->add_option("--episode", tf->episode, "Episode to draw (-1 = first in the file)")->capture_default_str();
  t->add_option("--title", tf->title, "Figure title");
  t->callback([tf] {
    CheckPngOut(tf->out);
    report::TrajectoryPlotOptions o;
    o.episode = tf->episode;
    o.title = tf->title;
    RefuseOutputOverInput("--out", tf->out, {{"--input", tf->input}});
    report::PlotTrajectory(tf->input, tf->out, o);
    std::printf("wrote %s\n", tf->out.c_str());
  });

  struct CurveFlags {
    std::vector<std::string> inputs, labels;
    std::string out, title;
    int window = 0;
    std::string x = "episodes";
  };
  auto cf = std::make_shared<CurveFlags>();
  CLI::App* c = plot->add_subcommand(
      "curves", "Training curves (the paper's Figs. 7/9/11): average reward and success rate per episode,\n"
                "moving average over --window episodes. Several --input files with the same --label are seeds\n"
                "of one method and are drawn as mean with a band; otherwise each input is its own curve.");
  c->add_option("--input", cf->inputs, "metrics.csv files (or run directories holding metrics.csv)")->required()->check(kNotEmpty);
  c->add_option("--label", cf->labels, "One label per --input (default: the file's directory name)");
  c->add_option("--window", cf->window,
                "Moving-average window (episodes); 0 (default): 1000 as the paper's figures, or a twentieth of the "
                "shortest run if that is less (the first points average the episodes so far)")
      ->capture_default_str();
  c->add_option("--x", cf->x,
                "x axis: episodes, steps (environment steps: decisions summed over the training envs, metrics.csv\n"
                "env_steps) or wall (the run's wall-clock seconds, wall_time.csv beside metrics.csv); seeds are\n"
                "averaged per episode index at their mean x")
      ->check(CLI::IsMember({"episodes", "steps", "wall"}))
      ->capture_default_str();
  c->add_option("--out", cf->out, "Output PNG")->required()->check(kNotEmpty);
  c->add_option("--title", cf->title, "Figure title");
  c->callback([cf] {
    CheckPngOut(cf->out);
    if (!cf->labels.empty() && cf->labels.size() != cf->inputs.size())
      throw InputError("--label: give one label per --input (" + std::to_string(cf->inputs.size()) + ")");
    std::vector<report::CurveSeries> series;
    for (size_t i = 0; i < cf->inputs.size(); ++i) {
      std::string path = cf->inputs[i];
      if (path.size() < 4 || path.substr(path.size() - 4) != ".csv") path += "/metrics.csv";
      std::string label = cf->labels.empty() ? cf->inputs[i] : cf->labels[i];
      auto it = std::find_if(series.begin(), series.end(), [&](const auto& s) { return s.label == label; });
      if (it == series.end()) series.push_back({label, {path}});
      else it->csv_paths.push_back(path);
    }
    if (cf->window < 0)
      throw InputError("--window " + std::to_string(cf->window) + ": must be >= 1 (episodes), or 0 (automatic)");
    for (const report::CurveSeries& sr : series)
      for (const std::string& p : sr.csv_paths) RefuseOutputOverInput("--out", cf->out, {{"--input", p}});
    report::CurvePlotOptions o;
    o.window = cf->window;
    o.title = cf->title;
    o.x_axis = cf->x == "steps" ? report::CurveAxis::kEnvSteps
               : cf->x == "wall" ? report::CurveAxis::kWallSeconds
                                 : report::CurveAxis::kEpisodes;
    report::PlotCurves(series, cf->out, o);
    std::printf("wrote %s\n", cf->out.c_str());
  });

  struct LearnerFlags {
    std::vector<std::string> inputs, labels;
    std::string stats;  // comma-separated; split here (CLI11's delimiter drops empty items and then takes the
                        // next flag as a value)
    std::string out, title, x = "episodes";
    int window = 1, success_window = 500;
  };
  auto lf = std::make_shared<LearnerFlags>();
  CLI::App* l = plot->add_subcommand(
      "learner", "A learner's update statistics (learner.csv: MAPPO one row per rollout — losses, approx KL, clip\n"
                 "fraction, entropy, action std, explained variance; BRNN-RL and MADDPG one row per 50 updates —\n"
                 "critic loss, mean Q and TD target, gradient norms, actions at the box's faces) beside training\n"
                 "and validation success; one stacked panel per statistic, one line per run. What to read when a\n"
                 "run collapses.");
  l->add_option("--input", lf->inputs, "Run directories (holding learner.csv, metrics.csv, validation.csv)")->required()->check(kNotEmpty);
  l->add_option("--label", lf->labels, "One label per --input (default: the directory)");
  l->add_option("--stats", lf->stats,
                "Panels, comma-separated: learner.csv columns (MAPPO: policy_loss, value_loss, approx_kl,\n"
                "approx_kl_last, clip_frac, entropy, std_heading, std_climb, std_speed, explained_variance,\n"
                "mean_return; replay learners: critic_loss, q_mean, target_mean, critic_grad_norm, actor_loss,\n"
                "actor_grad_norm, action_saturation), success (training success, metrics.csv) and validation\n"
                "(validation.csv) [default: those of success, validation, std_speed, std_heading, approx_kl,\n"
                "explained_variance, q_mean, target_mean, critic_grad_norm, action_saturation every run has]")
      ->check(kNotEmpty);
  l->add_option("--x", lf->x, "x axis: episodes or steps (environment steps)")
      ->check(CLI::IsMember({"episodes", "steps"}))
      ->capture_default_str();
  l->add_option("--window", lf->window, "Moving average over this many updates")->capture_default_str();
  l->add_option("--success-window", lf->success_window, "Moving average of the training success (episodes)")
      ->capture_default_str();
  l->add_option("--out", lf->out, "Output PNG")->required()->check(kNotEmpty);
  l->add_option("--title", lf->title, "Figure title");
  l->callback([lf] {
    CheckPngOut(lf->out);
    if (!lf->labels.empty() && lf->labels.size() != lf->inputs.size())
      throw InputError("--label: give one label per --input (" + std::to_string(lf->inputs.size()) + ")");
    std::vector<report::LearnerPlotInput> runs;
    for (size_t i = 0; i < lf->inputs.size(); ++i) {
      std::string dir = lf->inputs[i];
      if (dir.size() > 12 && dir.substr(dir.size() - 12) == "/learner.csv") dir.resize(dir.size() - 12);
      runs.push_back({lf->labels.empty() ? lf->inputs[i] : lf->labels[i], dir});
    }
    report::LearnerPlotOptions o;
    if (!lf->stats.empty()) {
      o.stats = csv::SplitCommas(lf->stats);
      for (const std::string& name : o.stats)
        if (name.empty()) throw InputError("--stats = '" + lf->stats + "': an empty statistic name (give names between the commas)");
    }
    if (lf->window < 1) throw InputError("--window " + std::to_string(lf->window) + ": must be >= 1 (updates)");
    if (lf->success_window < 1)
      throw InputError("--success-window " + std::to_string(lf->success_window) + ": must be >= 1 (episodes)");
    for (const report::LearnerPlotInput& r : runs) {
      for (const char* file : {"/learner.csv", "/metrics.csv", "/validation.csv"})
        RefuseOutputOverInput("--out", lf->out, {{"--input", r.dir + file}});
    }
    o.x_env_steps = lf->x == "steps";
    o.window = lf->window;
    o.success_window = lf->success_window;
    o.title = lf->title;
    report::PlotLearnerLogs(runs, lf->out, o);
    std::printf("wrote %s\n", lf->out.c_str());
  });
}

}  // namespace uavpursuit::apps
