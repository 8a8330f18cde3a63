// Publication figures through gnuplot (pngcairo, falling back to the libgd "png" terminal).
//
//  - PlotTrajectory: the paper's Figures 8/10/12. A 2x2 multiplot: (a) 3D view, (b) XY, (c) XZ, (d) YZ.
//    One colour per UAV (pursuers blues/greens, evaders reds/oranges), start points (filled circles),
//    capture points (star at the evader's position on its "captured" row), crash/collision points (x).
//    Input: the simulator's trajectory CSV, header exactly
//      episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status
//  - PlotPointPanels: stacked panels of lines with error bars over categorical x positions (robustness).
//  - PlotCurves: the paper's Figures 7/9/11. Two stacked panels, (a) average reward and (b) success rate (%)
//    per episode, each a trailing moving average over `window` episodes. Several CSVs in one series are seeds
//    of one method: the mean curve is drawn with a shaded min..max band across seeds.
//    Input: metrics CSVs, header exactly
//      episode,reward,success,capture_time_s,steps,collisions
//
// Errors: a malformed or inconsistent CSV, a missing episode or a bad option throws InputError
// ("<path>:<line>: <rule>"). A missing gnuplot throws std::runtime_error("gnuplot not found: run
// scripts/setup.sh"); a failing gnuplot throws std::runtime_error with gnuplot's first error line.
// The PNG is rendered to "<png_path>.tmp.png" and renamed into place, so png_path is either the old file or
// a complete new one. Parent directories of png_path are created if missing.
#pragma once

#include <cmath>
#include <string>
#include <vector>

namespace uavpursuit::report {

struct TrajectoryPlotOptions {
  int episode = -1;  // -1 = first episode in the file
  std::string title;
  int width_px = 1600;
  int height_px = 1200;
};

/// Renders the 2x2 trajectory figure of one episode of `csv_path` into `png_path`.
void PlotTrajectory(const std::string& csv_path, const std::string& png_path, const TrajectoryPlotOptions& opt);

/// One method: several paths = several seeds (mean curve + min..max band, over the common prefix length).
struct CurveSeries {
  std::string label;  // empty = the first CSV's file stem
  std::vector<std::string> csv_paths;
};

/// The x axis of training curves: episodes, environment steps (metrics.csv env_steps: decisions summed over the
/// training envs) or the run's wall-clock seconds (wall_time.csv beside metrics.csv, interpolated per episode).
/// Seeds are averaged per episode index, with x the seeds' mean x at that index.
enum class CurveAxis { kEpisodes, kEnvSteps, kWallSeconds };

struct CurvePlotOptions {
  /// Trailing moving-average window in episodes (>= 1); 0: the paper's 1000, or a twentieth of the shortest
  /// run when that is shorter (a 40-episode run smoothed over 1000 is a running mean from its first episode).
  int window = 0;
  CurveAxis x_axis = CurveAxis::kEpisodes;
  std::string title;
  int width_px = 1400;
  int height_px = 1000;
};

/// Renders the reward / success-rate training curves of all `series` into `png_path`.
void PlotCurves(const std::vector<CurveSeries>& series, const std::string& png_path, const CurvePlotOptions& opt);

/// One line of a categorical plot: y[k] at x position k with an error bar lo[k]..hi[k] (NaN y: no point).
struct PointSeries {
  std::string label;
  std::vector<double> y, lo, hi;
};

/// One panel of PlotPointPanels.
struct PointPanel {
  std::string ylabel;
  std::vector<PointSeries> series;
  double ymin = NAN, ymax = NAN;  // NaN: autoscale
};

struct PointPlotOptions {
  std::string title;
  std::string xlabel;
  std::vector<std::string> xticks;  // one label per x position (every series has this many points)
  int width_px = 1400;
  int height_px = 1000;
};

/// Stacked panels (a), (b), ... sharing a categorical x axis: one line with error bars per series (series
/// slightly offset sideways so their bars do not hide each other). Robustness figures (study/robustness.h).
void PlotPointPanels(const std::vector<PointPanel>& panels, const std::string& png_path, const PointPlotOptions& opt);

/// One line of a numeric-x panel: y[k] at x[k] (a NaN y leaves a gap).
struct LineSeries {
  std::string label;
  std::vector<double> x, y;
};

/// One panel of PlotLinePanels.
struct LinePanel {
  std::string ylabel;
  std::vector<LineSeries> series;
  double ymin = NAN, ymax = NAN;  // NaN: autoscale
  bool log_y = false;             // logarithmic y axis (non-positive values are left out)
  bool points = false;            // a marker at each point (sparse series: one validation is one point), and
                                  // room above ymax so that points on it are not hidden by the frame
};

struct LinePlotOptions {
  std::string title, subtitle, xlabel;
  int width_px = 1400;
  int height_px = 0;  // 0: 250 px per panel plus 260 px of titles, key and x label
};

/// Stacked panels (a), (b), ... sharing a numeric x axis; a series label has the same colour in every panel and
/// one key entry (above the panels). Learner statistics (`plot learner`).
void PlotLinePanels(const std::vector<LinePanel>& panels, const std::string& png_path, const LinePlotOptions& opt);

/// A heat map: one cell per (row, column), coloured by value[r][c] on [vmin, vmax] (white to dark blue),
/// annotated with label[r][c] (a NaN value: a grey cell with its label, e.g. "refused"). Transfer tables of the
/// study report (trained on one scenario, evaluated on others: study/study_report.h).
struct HeatMapOptions {
  std::string title;
  std::string xlabel, ylabel;
  std::vector<std::string> rows, columns;  // labels, top to bottom and left to right
  double vmin = 0, vmax = 100;
  std::string value_label = "success rate (%)";
  int width_px = 1400;
  int height_px = 800;
};
void PlotHeatMap(const std::vector<std::vector<double>>& value, const std::vector<std::vector<std::string>>& label,
                 const std::string& png_path, const HeatMapOptions& opt);

/// Trailing moving average: y[i] = mean(x[max(0, i-window+1) .. i]). O(n). window < 1 -> InputError.
std::vector<double> MovingAverage(const std::vector<double>& x, int window);

/// True if a `gnuplot` executable is on PATH.
bool GnuplotAvailable();

}  // namespace uavpursuit::report
