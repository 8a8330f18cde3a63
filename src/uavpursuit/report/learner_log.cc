#include "uavpursuit/report/learner_log.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/report/plot.h"
#include "uavpursuit/report/training_log.h"

namespace uavpursuit::report {

int LearnerLog::Column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

LearnerLog ParseLearnerLog(const std::string& text, const std::string& label) {
  const std::vector<std::string> lines = csv::SplitLines(text);
  const std::string key = kLearnerLogKeyColumns;
  if (lines.empty() || lines[0].rfind(key + ",", 0) != 0)
    throw InputError(csv::Where(label, 1) + "header must start with '" + key +
                     ",' and name at least one statistic (a learner.csv written by `train`)");
  LearnerLog log;
  const std::vector<std::string> head = csv::SplitCommas(lines[0]);
  std::set<std::string> seen;
  for (size_t c = 3; c < head.size(); ++c) {
    const std::string& n = head[c];
    bool ok = !n.empty();
    for (char ch : n) ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
    if (!ok) throw InputError(csv::Where(label, 1) + "statistic names are letters, digits and '_', got '" + n + "'");
    if (!seen.insert(n).second) throw InputError(csv::Where(label, 1) + "statistic '" + n + "' appears twice");
    log.columns.push_back(n);
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t ln = i + 1;
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = csv::SplitCommas(lines[i]);
    if (f.size() != head.size())
      throw InputError(csv::Where(label, ln) + "expected " + std::to_string(head.size()) + " comma-separated columns, got " +
                       std::to_string(f.size()));
    const int64_t ep = csv::ParseInt(f[0], label, ln, "episode", 0);
    const int64_t st = csv::ParseInt(f[1], label, ln, "env_steps", 0);
    const int64_t up = csv::ParseInt(f[2], label, ln, "updates", 0);
    if (!log.updates.empty() && (ep < log.episode.back() || st < log.env_steps.back() || up <= log.updates.back()))
      throw InputError(csv::Where(label, ln) +
                       "rows must be in training order (episode and env_steps non-decreasing, updates increasing)");
    std::vector<double> row;
    row.reserve(log.columns.size());
    for (size_t c = 3; c < f.size(); ++c)
      row.push_back(f[c] == "nan" ? std::numeric_limits<double>::quiet_NaN()
                                  : csv::ParseFinite(f[c], label, ln, head[c].c_str()));
    log.episode.push_back(ep);
    log.env_steps.push_back(st);
    log.updates.push_back(up);
    log.values.push_back(std::move(row));
  }
  return log;
}

LearnerLog ReadLearnerLog(const std::string& path) { return ParseLearnerLog(ReadFile(path), path); }

namespace {

std::string Describe(const std::string& stat) {
  if (stat == "success") return "training success %";
  if (stat == "validation") return "validation %";
  if (stat == "approx_kl" || stat == "approx_kl_last") return stat + " (log)";
  return stat;
}

}  // namespace

void PlotLearnerLogs(const std::vector<LearnerPlotInput>& runs, const std::string& png_path,
                     const LearnerPlotOptions& opt) {
  if (runs.empty()) throw InputError(png_path + ": no run given");
  if (opt.window < 1) throw InputError(png_path + ": --window must be >= 1, got " + std::to_string(opt.window));
  if (opt.success_window < 1)
    throw InputError(png_path + ": --success-window must be >= 1, got " + std::to_string(opt.success_window));
  // Every run's learner.csv, read once.
  std::vector<LearnerLog> logs;
  for (const LearnerPlotInput& run : runs) {
    const std::string lpath = run.dir + "/learner.csv";
    std::error_code ec;
    if (std::filesystem::exists(run.dir, ec) && !std::filesystem::is_directory(run.dir, ec))
      throw InputError(run.dir + ": a file; --input takes a training run's directory (the one holding learner.csv)");
    if (!PathExists(lpath))
      throw InputError(lpath + ": missing (not a training run's directory, or a run from before learner.csv: "
                       "every learner writes it)");
    logs.push_back(ReadLearnerLog(lpath));
  }
  // Without a choice: the default panels the runs can fill (validation only if every run was validated, a
  // statistic only if every learner.csv has it).
  std::vector<std::string> stats = opt.stats;
  if (stats.empty()) {
    for (const std::string& name : kDefaultLearnerPlotStats) {
      bool all = true;
      for (size_t r = 0; r < runs.size(); ++r) {
        if (name == "success") continue;
        all = all && (name == "validation" ? PathExists(runs[r].dir + "/validation.csv") : logs[r].Column(name) >= 0);
      }
      if (all) stats.push_back(name);
    }
  }
  std::vector<LinePanel> panels(stats.size());
  for (size_t k = 0; k < stats.size(); ++k) {
    panels[k].ylabel = Describe(stats[k]);
    if (stats[k] == "success" || stats[k] == "validation") panels[k].ymin = 0, panels[k].ymax = 100;
    panels[k].points = stats[k] == "validation";  // one point per validation: a lone one must show
    if (stats[k] == "approx_kl" || stats[k] == "approx_kl_last") panels[k].log_y = true;
  }
  for (size_t ri = 0; ri < runs.size(); ++ri) {
    const LearnerPlotInput& run = runs[ri];
    const std::string lpath = run.dir + "/learner.csv";
    const LearnerLog& log = logs[ri];
    // metrics.csv: episode -> env_steps (the x of `success`/`validation` on a steps axis) and the success curve.
    std::vector<TrainingLogRow> metrics;
    const std::string mpath = run.dir + "/metrics.csv";
    const bool need_metrics = opt.x_env_steps || std::count(stats.begin(), stats.end(), "success") > 0 ||
                              std::count(stats.begin(), stats.end(), "validation") > 0;
    if (need_metrics) {
      if (!PathExists(mpath)) throw InputError(mpath + ": missing (the training log of the run)");
      metrics = ReadTrainingLog(mpath);
    }
    auto x_of_episode = [&](int64_t episode) -> double {
      if (!opt.x_env_steps) return static_cast<double>(episode);
      auto it = std::lower_bound(metrics.begin(), metrics.end(), episode,
                                 [](const TrainingLogRow& r, int64_t e) { return r.episode < e; });
      if (it == metrics.end() || it->episode != episode || it->env_steps < 0)
        throw InputError(mpath + ": no env_steps for episode " + std::to_string(episode) + " (plot against episodes)");
      return static_cast<double>(it->env_steps);
    };
    for (size_t k = 0; k < stats.size(); ++k) {
      LineSeries s;
      s.label = run.label;
      if (stats[k] == "success") {
        std::vector<double> succ;
        for (const TrainingLogRow& r : metrics) succ.push_back(r.success ? 100.0 : 0.0);
        const std::vector<double> ma = MovingAverage(succ, opt.success_window);
        const size_t stride = std::max<size_t>(1, metrics.size() / 2000);
        for (size_t i = 0; i < metrics.size(); ++i) {
          if (i % stride != 0 && i + 1 != metrics.size()) continue;
          s.x.push_back(opt.x_env_steps ? static_cast<double>(metrics[i].env_steps) : metrics[i].episode);
          s.y.push_back(ma[i]);
        }
        if (opt.x_env_steps && !metrics.empty() && metrics.front().env_steps < 0)
          throw InputError(mpath + ": written before the env_steps column (plot against episodes)");
      } else if (stats[k] == "validation") {
        const std::string vpath = run.dir + "/validation.csv";
        if (!PathExists(vpath))
          throw InputError(vpath + ": missing (a run trained without `validation:`; leave out the validation panel "
                           "with --stats)");
        for (const ValidationLogRow& r : ReadValidationLog(vpath)) {
          s.x.push_back(x_of_episode(r.episode));
          s.y.push_back(100.0 * r.successes / r.episodes);
        }
      } else {
        const int c = log.Column(stats[k]);
        if (c < 0) {
          std::string have;
          for (const std::string& n : log.columns) have += (have.empty() ? "" : ", ") + n;
          throw InputError(lpath + ": no statistic '" + stats[k] + "' (it has " + have +
                           "; besides them: success, validation)");
        }
        std::vector<double> col;
        for (const std::vector<double>& row : log.values) col.push_back(row[static_cast<size_t>(c)]);
        // Moving average over rows, NaN cells skipped.
        for (size_t i = 0; i < col.size(); ++i) {
          double sum = 0;
          int n = 0;
          for (size_t j = i + 1 > static_cast<size_t>(opt.window) ? i + 1 - opt.window : 0; j <= i; ++j)
            if (std::isfinite(col[j])) sum += col[j], ++n;
          s.x.push_back(static_cast<double>(opt.x_env_steps ? log.env_steps[i] : log.episode[i]));
          s.y.push_back(n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN());
        }
      }
      panels[k].series.push_back(std::move(s));
    }
  }
  LinePlotOptions po;
  po.title = opt.title.empty() ? "Learner statistics" : opt.title;
  po.subtitle = "statistics per update" + (opt.window > 1 ? ", moving average over " + std::to_string(opt.window) +
                                                                " updates"
                                                          : std::string()) +
                (std::count(stats.begin(), stats.end(), "success") > 0
                     ? "; training success: moving average over " + std::to_string(opt.success_window) + " episodes"
                     : std::string());
  po.xlabel = opt.x_env_steps ? "environment steps (decisions summed over the training envs)" : "episode";
  po.width_px = opt.width_px;
  PlotLinePanels(panels, png_path, po);
}

}  // namespace uavpursuit::report
