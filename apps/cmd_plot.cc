// `uavpursuit plot trajectory|curves`: the paper's figures via gnuplot.
#include <cstdio>

#include "apps/commands.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/report/plot.h"

namespace uavpursuit::apps {

void RegisterPlot(CLI::App& app) {
  CLI::App* plot = app.add_subcommand("plot", "Draw figures: 'trajectory' (3D + XY/XZ/YZ) or 'curves' (training)");
  plot->require_subcommand(1);

  struct TrajFlags {
    std::string input, out, title;
    int episode = -1;
  };
  auto tf = std::make_shared<TrajFlags>();
  CLI::App* t = plot->add_subcommand(
      "trajectory", "The paper's trajectory figure from `eval --record` output: (a) 3D view, (b) XY, (c) XZ,\n"
                    "(d) YZ projections; one colour per UAV, start points and capture points marked.");
  t->add_option("--input", tf->input, "Trajectory CSV written by `uavpursuit eval --record`")->required();
  t->add_option("--out", tf->out, "Output PNG")->required();
  t->add_option("--episode", tf->episode, "Episode to draw (-1 = first in the file)")->capture_default_str();
  t->add_option("--title", tf->title, "Figure title");
  t->callback([tf] {
    report::TrajectoryPlotOptions o;
    o.episode = tf->episode;
    o.title = tf->title;
    report::PlotTrajectory(tf->input, tf->out, o);
    std::printf("wrote %s\n", tf->out.c_str());
  });

  struct CurveFlags {
    std::vector<std::string> inputs, labels;
    std::string out, title;
    int window = 1000;
    std::string x = "episodes";
  };
  auto cf = std::make_shared<CurveFlags>();
  CLI::App* c = plot->add_subcommand(
      "curves", "Training curves (the paper's Figs. 7/9/11): average reward and success rate per episode,\n"
                "moving average over --window episodes. Several --input files with the same --label are seeds\n"
                "of one method and are drawn as mean with a band; otherwise each input is its own curve.");
  c->add_option("--input", cf->inputs, "metrics.csv files (or run directories holding metrics.csv)")->required();
  c->add_option("--label", cf->labels, "One label per --input (default: the file's directory name)");
  c->add_option("--window", cf->window, "Moving-average window (episodes)")->capture_default_str();
  c->add_option("--x", cf->x,
                "x axis: episodes, steps (environment steps: decisions summed over the training envs, metrics.csv\n"
                "env_steps) or wall (the run's wall-clock seconds, wall_time.csv beside metrics.csv); seeds are\n"
                "averaged per episode index at their mean x")
      ->check(CLI::IsMember({"episodes", "steps", "wall"}))
      ->capture_default_str();
  c->add_option("--out", cf->out, "Output PNG")->required();
  c->add_option("--title", cf->title, "Figure title");
  c->callback([cf] {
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
    report::CurvePlotOptions o;
    o.window = cf->window;
    o.title = cf->title;
    o.x_axis = cf->x == "steps" ? report::CurveAxis::kEnvSteps
               : cf->x == "wall" ? report::CurveAxis::kWallSeconds
                                 : report::CurveAxis::kEpisodes;
    report::PlotCurves(series, cf->out, o);
    std::printf("wrote %s\n", cf->out.c_str());
  });
}

}  // namespace uavpursuit::apps
