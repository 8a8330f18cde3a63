#include "uavpursuit/report/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/report/training_log.h"
#include "uavpursuit/report/trajectory_csv.h"

extern char** environ;

namespace uavpursuit::report {
namespace {

namespace fs = std::filesystem;

// ------------------------------------------------------------------------------------------------
// Small parsing helpers

using csv::ParseFinite;
using csv::ParseInt;
using csv::SplitCommas;
using csv::SplitLines;
using csv::Where;

// A gnuplot single-quoted string literal ('' escapes ', no other escapes; control characters -> space).
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  out += "'";
  return out;
}

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void WritePlain(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  out.close();
  if (!out) throw std::runtime_error("plot: cannot write temporary file " + path.string());
}

// ------------------------------------------------------------------------------------------------
// Temporary directory (removed with everything in it when the scope ends)

class TempDir {
 public:
  TempDir() {
    static std::atomic<unsigned> counter{0};
    const fs::path base = fs::temp_directory_path();
    for (int attempt = 0; attempt < 100; ++attempt) {
      const auto ticks = std::chrono::steady_clock::now().time_since_epoch().count();
      const fs::path p = base / ("uavp_plot_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
                                 std::to_string(ticks % 1000000007));
      std::error_code ec;
      if (fs::create_directory(p, ec) && !ec) {
        path_ = p;
        return;
      }
    }
    throw std::runtime_error("plot: cannot create a temporary directory under " + base.string());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// ------------------------------------------------------------------------------------------------
// Running gnuplot

// gnuplot's diagnostics, squeezed onto one line: the lines that name a script line or an error.
std::string ErrorSummary(const std::string& log) {
  std::string out;
  int kept = 0;
  for (const std::string& l : SplitLines(log)) {
    if (l.find_first_not_of(" \t^") == std::string::npos) continue;
    const bool useful = l.find("line ") != std::string::npos || l.find("rror") != std::string::npos;
    if (!useful) continue;
    const size_t first = l.find_first_not_of(" \t");
    out += (kept ? " / " : "") + l.substr(first);
    if (++kept == 3) break;
  }
  return out.empty() ? "(no diagnostics)" : out;
}

void RunGnuplot(const fs::path& script, const fs::path& log) {
  if (!GnuplotAvailable()) throw std::runtime_error("gnuplot not found: run scripts/setup.sh");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::string a0 = "gnuplot", a1 = "-d", a2 = script.string();  // -d: ignore the user's ~/.gnuplot
  char* argv[] = {a0.data(), a1.data(), a2.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc == ENOENT) throw std::runtime_error("gnuplot not found: run scripts/setup.sh");
  if (rc != 0) throw std::runtime_error(std::string("cannot start gnuplot: ") + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error(std::string("waiting for gnuplot failed: ") + std::strerror(errno));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string text;
    std::ifstream in(log, std::ios::binary);
    if (in) {
      std::ostringstream os;
      os << in.rdbuf();
      text = os.str();
    }
    const std::string how = WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status))
                                              : "killed by signal " + std::to_string(WTERMSIG(status));
    throw std::runtime_error("gnuplot failed (" + how + "): " + ErrorSummary(text));
  }
}

// Why the file at `path` is not a whole PNG, synced to disk ("" if it is): missing, empty, without the PNG
// signature, or not ending in the IEND chunk (cut short).
std::string IncompletePng(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "missing";
  struct stat st;
  std::string why;
  unsigned char head[8] = {}, tail[12] = {};
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  static const unsigned char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
  if (::fstat(fd, &st) != 0 || st.st_size == 0) {
    why = "empty";
  } else if (st.st_size < 20 || ::pread(fd, head, 8, 0) != 8 || std::memcmp(head, kSignature, 8) != 0) {
    why = "not a PNG (" + std::to_string(st.st_size) + " bytes)";
  } else if (::pread(fd, tail, 12, st.st_size - 12) != 12 || std::memcmp(tail, kIend, 12) != 0) {
    why = "cut short (" + std::to_string(st.st_size) + " bytes, no IEND chunk)";
  } else if (::fsync(fd) != 0) {
    why = std::string("not written to disk (") + std::strerror(errno) + ")";
  }
  ::close(fd);
  return why;
}

// Runs `script_body` (which must render to the path in gnuplot variable OUT) and moves the PNG into place.
void RenderPng(const TempDir& dir, const std::string& script_body, const std::string& png_path) {
  const fs::path parent = fs::path(png_path).parent_path();
  if (!parent.empty()) MakeDirs(parent.string());
  std::error_code ec;
  if (png_path.empty() || fs::is_directory(png_path, ec)) throw InputError(png_path + ": output must be a file path");
  // Per process: two commands drawing one figure at once must not write into each other's image.
  const std::string tmp_png = png_path + ".tmp." + std::to_string(::getpid()) + ".png";
  {  // Where gnuplot would fail to open it (no permission, /proc), say so here: one line naming the path. The
     // probe is removed at once (gnuplot creates the file); O_NONBLOCK: a FIFO there would block the open.
    CheckRegularFile(tmp_png);
    const int fd = ::open(tmp_png.c_str(), O_WRONLY | O_CREAT | O_NONBLOCK, 0644);
    if (fd < 0) throw InputError(png_path + ": cannot write (" + std::strerror(errno) + ")");
    ::close(fd);
    std::remove(tmp_png.c_str());
  }
  const fs::path script = dir.path() / "plot.gp";
  WritePlain(script, "OUT = " + Quote(tmp_png) + "\n" + script_body);
  std::remove(tmp_png.c_str());
  const auto disk_full = [&] {
    struct statvfs fsinfo;
    const std::string where = parent.empty() ? std::string(".") : parent.string();
    return ::statvfs(where.c_str(), &fsinfo) == 0 &&
           static_cast<uint64_t>(fsinfo.f_bavail) * fsinfo.f_frsize < (uint64_t{1} << 20);
  };
  try {
    RunGnuplot(script, dir.path() / "gnuplot.log");
  } catch (...) {
    std::remove(tmp_png.c_str());
    if (disk_full()) throw InputError(png_path + ": cannot write (No space left on device)");
    throw;
  }
  // gnuplot exits 0 on a short write (a full disk): the image must be a whole PNG, on disk, before it replaces
  // the previous figure.
  if (const std::string why = IncompletePng(tmp_png); !why.empty()) {
    std::remove(tmp_png.c_str());
    throw InputError(png_path + ": gnuplot's image is " + why + (disk_full() ? " (No space left on device)" : "") +
                     "; the previous figure, if any, is kept");
  }
  if (std::rename(tmp_png.c_str(), png_path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp_png.c_str());
    throw InputError(png_path + ": cannot rename into place (" + why + ")");
  }
}

// Terminal setup shared by both figures: pngcairo if present, else libgd png.
// `scale` (image size relative to the default size) scales line widths and point sizes along with the fonts.
std::string TerminalCommands(int width, int height, int font_pt, double scale) {
  scale = std::clamp(scale, 0.4, 4.0);
  std::ostringstream g;
  g << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
    << "  set terminal pngcairo size " << width << "," << height << " enhanced font 'Sans," << font_pt << "' linewidth "
    << Num(1.5 * scale) << " pointscale " << Num(scale) << " rounded\n"
    << "} else {\n"
    << "  set terminal png size " << width << "," << height << " truecolor enhanced font 'Sans," << font_pt << "'\n"
    << "}\n"
    << "set output OUT\n"
    << "set encoding utf8\n";
  return g.str();
}

double SizeScale(int width, int height, int ref_w, int ref_h) {
  return std::sqrt(static_cast<double>(width) * height / (static_cast<double>(ref_w) * ref_h));
}

int FontPoints(int width, int height, double base_pt, int ref_w, int ref_h) {
  return std::max(8, static_cast<int>(std::lround(base_pt * SizeScale(width, height, ref_w, ref_h))));
}

void CheckSize(int w, int h, const std::string& what) {
  if (w < 200 || h < 150 || w > 20000 || h > 20000) {
    throw InputError(what + ": image size must be within 200x150 .. 20000x20000 px, got " + std::to_string(w) + "x" +
                     std::to_string(h));
  }
}

// ------------------------------------------------------------------------------------------------
// Trajectory CSV (report/trajectory_csv.h reads it; this figure needs the first version's columns only)

struct UavTrack {
  std::string name, role, end_status = "active";
  std::vector<TrajectoryCsvRow> rows;
};

// Groups one episode's rows per UAV (pursuers first, then evaders, each in order of first appearance) and
// checks the per-UAV rules: constant role, non-decreasing time, nothing after the removal row.
std::vector<UavTrack> SelectEpisode(const std::vector<TrajectoryCsvRow>& rows, const std::string& path, int episode_opt,
                                    long long* episode_out) {
  std::vector<long long> episodes;
  for (const TrajectoryCsvRow& r : rows) {
    if (std::find(episodes.begin(), episodes.end(), r.episode) == episodes.end()) episodes.push_back(r.episode);
  }
  long long episode = episode_opt;
  if (episode_opt < -1)
    throw InputError(path + ": episode must be >= 0 or -1 (first), got " + std::to_string(episode_opt));
  if (episode_opt == -1) {
    episode = episodes.front();
  } else if (std::find(episodes.begin(), episodes.end(), episode) == episodes.end()) {
    std::vector<long long> sorted = episodes;
    std::sort(sorted.begin(), sorted.end());
    std::string avail;
    const size_t shown = std::min<size_t>(sorted.size(), 20);
    for (size_t i = 0; i < shown; ++i) avail += (i ? ", " : "") + std::to_string(sorted[i]);
    if (sorted.size() > shown) avail += ", ... (" + std::to_string(sorted.size()) + " episodes)";
    throw InputError(path + ": episode " + std::to_string(episode) + " not found (available: " + avail + ")");
  }
  *episode_out = episode;

  std::vector<UavTrack> tracks;
  std::map<std::string, size_t> index;
  for (const TrajectoryCsvRow& r : rows) {
    if (r.episode != episode) continue;
    auto it = index.find(r.uav);
    if (it == index.end()) {
      it = index.emplace(r.uav, tracks.size()).first;
      tracks.push_back(UavTrack{r.uav, r.role, "active", {}});
    }
    UavTrack& tr = tracks[it->second];
    if (tr.role != r.role) {
      throw InputError(Where(path, r.line) + "uav " + r.uav + " changes role from " + tr.role + " to " + r.role);
    }
    if (tr.end_status != "active") {
      throw InputError(Where(path, r.line) + "uav " + r.uav + " has a row after its '" + tr.end_status +
                       "' row (line " + std::to_string(tr.rows.back().line) + ")");
    }
    if (!tr.rows.empty() && r.t_s < tr.rows.back().t_s) {
      throw InputError(Where(path, r.line) + "t_s of uav " + r.uav + " decreases (" + Num(tr.rows.back().t_s) + " -> " +
                       Num(r.t_s) + ")");
    }
    tr.end_status = r.status;
    tr.rows.push_back(r);
  }
  std::stable_partition(tracks.begin(), tracks.end(), [](const UavTrack& t) { return t.role == "pursuer"; });
  return tracks;
}

const char* const kPursuerColors[] = {"#1f5fa8", "#2ca02c", "#17a2b8", "#0b3d6e",
                                      "#6abf4b", "#5e9bd6", "#00695c", "#8fb3de"};
const char* const kEvaderColors[] = {"#d62728", "#ff7f0e", "#a50f15", "#e8a33d", "#e7298a", "#8c2d04"};

struct Range {
  double lo, hi;
  double span() const { return hi - lo; }
};

Range Padded(double lo, double hi, double min_span) {
  double span = hi - lo;
  if (span < min_span) {
    const double c = 0.5 * (lo + hi);
    lo = c - 0.5 * min_span;
    hi = c + 0.5 * min_span;
    span = min_span;
  }
  return {lo - 0.06 * span, hi + 0.06 * span};
}

std::string RangeCmd(const char* axis, const Range& r) {
  return std::string("set ") + axis + "range [" + Num(r.lo) + ":" + Num(r.hi) + "]\n";
}

// Ratio for a projection panel: equal scaling when sensible, clamped to [0.5, 1.2] so a flat flight does not
// become a hairline; the panel title then states the vertical exaggeration.
double PanelRatio(const Range& horiz, const Range& vert, double* exaggeration) {
  const double true_ratio = vert.span() / horiz.span();
  const double r = std::clamp(true_ratio, 0.5, 1.2);
  *exaggeration = r / true_ratio;
  return r;
}

// 1, 2, 2.5 or 5 times a power of ten, close to `raw`.
double NiceStep(double raw) {
  if (!(raw > 0)) return 1;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return p * (m < 1.5 ? 1 : m < 2.25 ? 2 : m < 3.5 ? 2.5 : m < 7.5 ? 5 : 10);
}

std::string PanelTitle(const std::string& base, double exaggeration) {
  if (std::fabs(exaggeration - 1.0) < 0.05) return base;
  char buf[64];
  std::snprintf(buf, sizeof buf, " (z scale ×%.2g)", exaggeration);
  return base + buf;
}

}  // namespace

// ==================================================================================================

bool GnuplotAvailable() {
  const char* path_env = std::getenv("PATH");
  if (path_env == nullptr) return false;
  std::string paths = path_env;
  size_t pos = 0;
  while (pos <= paths.size()) {
    size_t c = paths.find(':', pos);
    if (c == std::string::npos) c = paths.size();
    std::string dir = paths.substr(pos, c - pos);
    if (dir.empty()) dir = ".";
    const std::string cand = dir + "/gnuplot";
    struct stat st;
    if (::stat(cand.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(cand.c_str(), X_OK) == 0) return true;
    pos = c + 1;
  }
  return false;
}

std::vector<double> MovingAverage(const std::vector<double>& x, int window) {
  if (window < 1) throw InputError("moving-average window must be >= 1, got " + std::to_string(window));
  std::vector<double> y(x.size());
  long double sum = 0;
  const size_t w = static_cast<size_t>(window);
  for (size_t i = 0; i < x.size(); ++i) {
    sum += x[i];
    if (i >= w) sum -= x[i - w];
    const size_t n = std::min(i + 1, w);
    y[i] = static_cast<double>(sum / static_cast<long double>(n));
  }
  return y;
}

void PlotTrajectory(const std::string& csv_path, const std::string& png_path, const TrajectoryPlotOptions& opt) {
  CheckSize(opt.width_px, opt.height_px, png_path);
  const std::vector<TrajectoryCsvRow> rows = ReadTrajectoryCsv(csv_path, TrajectoryCsvVersions::kCurrentOrV1);
  long long episode = 0;
  const std::vector<UavTrack> tracks = SelectEpisode(rows, csv_path, opt.episode, &episode);

  TempDir dir;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300, zmin = 1e300, zmax = -1e300;
  std::ostringstream starts, captures, crashes;
  bool any_capture = false, any_crash = false;
  std::vector<std::string> colors;
  size_t np = 0, ne = 0;
  for (size_t k = 0; k < tracks.size(); ++k) {
    const UavTrack& tr = tracks[k];
    colors.push_back(tr.role == "pursuer" ? kPursuerColors[np++ % std::size(kPursuerColors)]
                                          : kEvaderColors[ne++ % std::size(kEvaderColors)]);
    std::ostringstream data;
    for (const TrajectoryCsvRow& r : tr.rows) {
      data << Num(r.x_m) << ' ' << Num(r.y_m) << ' ' << Num(r.z_m) << ' ' << Num(r.t_s) << '\n';
      xmin = std::min(xmin, r.x_m), xmax = std::max(xmax, r.x_m);
      ymin = std::min(ymin, r.y_m), ymax = std::max(ymax, r.y_m);
      zmin = std::min(zmin, r.z_m), zmax = std::max(zmax, r.z_m);
    }
    WritePlain(dir.path() / ("uav" + std::to_string(k) + ".dat"), data.str());
    const TrajectoryCsvRow& first = tr.rows.front();
    const TrajectoryCsvRow& last = tr.rows.back();
    starts << Num(first.x_m) << ' ' << Num(first.y_m) << ' ' << Num(first.z_m) << ' ' << k << '\n';
    if (tr.end_status == "captured") {
      captures << Num(last.x_m) << ' ' << Num(last.y_m) << ' ' << Num(last.z_m) << '\n';
      any_capture = true;
    } else if (tr.end_status == "crashed" || tr.end_status == "collided") {
      crashes << Num(last.x_m) << ' ' << Num(last.y_m) << ' ' << Num(last.z_m) << '\n';
      any_crash = true;
    }
  }
  const fs::path starts_f = dir.path() / "starts.dat", captures_f = dir.path() / "captures.dat",
                 crashes_f = dir.path() / "crashes.dat";
  WritePlain(starts_f, starts.str());
  WritePlain(captures_f, captures.str());
  WritePlain(crashes_f, crashes.str());

  // Ranges: XY square (equal scaling), z padded on its own.
  const double xy_span = std::max({xmax - xmin, ymax - ymin, 1.0});
  const Range xr = Padded(0.5 * (xmin + xmax) - 0.5 * xy_span, 0.5 * (xmin + xmax) + 0.5 * xy_span, 1.0);
  const Range yr = Padded(0.5 * (ymin + ymax) - 0.5 * xy_span, 0.5 * (ymin + ymax) + 0.5 * xy_span, 1.0);
  const Range zr = Padded(zmin, zmax, std::max(1.0, 0.05 * xy_span));
  // The 3D view's z axis keeps its own range but starts at the ground when the flight is close to it.
  Range zr3 = zr;
  if (zmin >= 0 && zmin < 0.5 * (zmax - zmin + 1.0)) zr3.lo = 0;

  const int font = FontPoints(opt.width_px, opt.height_px, 15, 1600, 1200);
  std::ostringstream g;
  g << TerminalCommands(opt.width_px, opt.height_px, font, SizeScale(opt.width_px, opt.height_px, 1600, 1200));
  g << "set datafile separator whitespace\n"
    << "set termoption noenhanced\n"
    << "set grid lc rgb '#d0d0d0' lw 0.8\n"
    << "set border lw 1.2\n"
    << "set tics out nomirror\n"
    << "set xtics mirror\nset ytics mirror\n"
    << "set key noautotitle\n";
  // Shared plot fragments. Markers: start = filled circle in the UAV's colour; capture = black star; crash = x.
  auto marker_entries = [&](const std::string& cols) {
    std::ostringstream m;
    for (size_t k = 0; k < tracks.size(); ++k) {
      m << ", " << Quote(starts_f.string()) << " every ::" << k << "::" << k << " using " << cols
        << " with points pt 7 ps 1.6 lc rgb '" << colors[k] << "' notitle";
    }
    if (any_capture) {
      m << ", " << Quote(captures_f.string()) << " using " << cols
        << " with points pt 3 ps 3.2 lw 2.5 lc rgb 'black' notitle";
    }
    if (any_crash) {
      m << ", " << Quote(crashes_f.string()) << " using " << cols
        << " with points pt 2 ps 2.6 lw 3 lc rgb '#444444' notitle";
    }
    return m.str();
  };
  // Ground shadows for the 3D view: each track projected on the floor of the box, thin and translucent.
  auto shadow_entries = [&]() {
    std::ostringstream m;
    for (size_t k = 0; k < tracks.size(); ++k) {
      m << Quote((dir.path() / ("uav" + std::to_string(k) + ".dat")).string()) << " using 1:2:(" << Num(zr3.lo)
        << ") with lines lw 1.2 lc rgb '#a0" << colors[k].substr(1) << "' notitle, ";
    }
    return m.str();
  };
  auto track_entries = [&](const std::string& cols, bool titled) {
    std::ostringstream m;
    for (size_t k = 0; k < tracks.size(); ++k) {
      m << (k ? ", " : "") << Quote((dir.path() / ("uav" + std::to_string(k) + ".dat")).string()) << " using " << cols
        << " with lines lw 2.2 lc rgb '" << colors[k] << "' "
        << (titled ? "title " + Quote(tracks[k].name) : std::string("notitle"));
    }
    return m.str();
  };

  const std::string title = opt.title.empty() ? "Trajectories, episode " + std::to_string(episode) : opt.title;

  // Layout (pixels -> screen fractions). Top strip: title + legend. Top row: 3D view and the square XY panel.
  // Bottom row: XZ and YZ, whose height follows their aspect ratio; spare height is split between the rows.
  const double W = opt.width_px, H = opt.height_px, fp = font;
  // Legend (one key, on the 3D panel, drawn in the strip under the title): the UAV names in the first row(s),
  // the marker symbols in the last row. gnuplot fills keys column by column, so the grid is emitted column-major
  // with invisible spacer entries.
  std::vector<std::string> marker_keys = {"1/0 with points pt 7 ps 1.6 lc rgb 'black' title 'start'"};
  if (any_capture) marker_keys.push_back("1/0 with points pt 3 ps 3.2 lw 2.5 lc rgb 'black' title 'capture'");
  if (any_crash) marker_keys.push_back("1/0 with points pt 2 ps 2.6 lw 3 lc rgb '#444444' title 'crash/collision'");
  size_t max_name = 15;  // "crash/collision"
  for (const UavTrack& t : tracks) max_name = std::max(max_name, t.name.size());
  // gnuplot sizes key columns as (longest title + samplen + 2 + width) character cells of ~0.96 font size.
  const double key_col_px = 0.96 * fp * (static_cast<double>(max_name) + 2.5 + 2.0);
  const size_t fit_cols = std::max<size_t>(marker_keys.size(), static_cast<size_t>(0.95 * W / key_col_px));
  const size_t key_cols = std::max(marker_keys.size(), std::min(tracks.size(), fit_cols));
  const size_t uav_rows = (tracks.size() + key_cols - 1) / key_cols;
  const size_t key_rows = uav_rows + 1;
  std::string key_grid;
  for (size_t c = 0; c < key_cols; ++c) {
    for (size_t r = 0; r < key_rows; ++r) {
      const size_t u = r * key_cols + c;
      if (r + 1 == key_rows) {
        key_grid += ", " + (c < marker_keys.size() ? marker_keys[c] : "1/0 with lines lc rgb 'white' title ' '");
      } else if (u < tracks.size()) {
        key_grid += ", 1/0 with lines lw 2.2 lc rgb '" + colors[u] + "' title " + Quote(tracks[u].name);
      } else {
        key_grid += ", 1/0 with lines lc rgb 'white' title ' '";
      }
    }
  }
  const double row_px = fp * 1.6;
  const double title_px = fp * 2.4, key_px = key_rows * row_px + fp * 0.5;
  const double strip_px = title_px + key_px + fp * 0.4;
  // The legend has a row per key_cols UAVs: past a point it leaves the panels no room (gnuplot then fails
  // with "Illegal value for size"). An env holds at most 32 UAVs, far below it at the default size.
  if (strip_px > 0.5 * H)
    throw InputError(csv_path + ": " + std::to_string(tracks.size()) + " UAVs in episode " +
                     std::to_string(episode) + " do not fit one figure's legend at " + std::to_string(opt.width_px) +
                     "x" + std::to_string(opt.height_px) + " px");
  double exag = 1.0;
  const double ratio_z = PanelRatio(xr, zr, &exag);  // xr and yr have the same span, so XZ and YZ share it
  const double plot_w_px = 0.5 * W - fp * 8.5, vm_px = fp * 6.2;
  double top_px = plot_w_px + vm_px, bottom_px = ratio_z * plot_w_px + vm_px;
  const double avail_px = H - strip_px;
  if (top_px + bottom_px > avail_px) {
    const double k = avail_px / (top_px + bottom_px);
    top_px *= k;
    bottom_px *= k;
  } else {
    const double extra = avail_px - top_px - bottom_px;
    top_px += 0.5 * extra;
    bottom_px += 0.5 * extra;
  }
  const double top_h = top_px / H, bottom_h = bottom_px / H;

  g << "set multiplot\n";
  g << "set label 1 " << Quote(title) << " at screen 0.5, screen " << Num(1.0 - 0.5 * title_px / H)
    << " center font 'Sans," << font + 4 << "'\n";

  // (a) 3D view; it carries the figure's single legend, placed in the strip under the title.
  const double xy_step = NiceStep(xr.span() / 4.0), z_step = NiceStep(zr3.span() / 4.0);
  g << "set origin 0, " << Num(bottom_h) << "\nset size 0.5, " << Num(top_h) << "\n"
    << "set title '(a) 3D view' offset 0,-3\n"
    << "set view 60, 35, 1.18, 1.05\nset view equal xy\nset xyplane at " << Num(zr3.lo) << "\n"
    << RangeCmd("x", xr) << RangeCmd("y", yr) << RangeCmd("z", zr3) << "set xtics " << Num(xy_step)
    << " offset 0,-0.2\nset ytics " << Num(xy_step) << " offset 0,-0.2\n"
    << "set ztics " << Num(z_step) << "\n"
    << "set xlabel 'x east (m)' offset 0,-0.6 rotate parallel\nset ylabel 'y north (m)' offset 0,-0.6 rotate parallel\n"
    << "set zlabel 'z up (m)' rotate parallel offset -1,0\n"
    << "set key at screen 0.5, screen " << Num(1.0 - (title_px + 0.5 * key_px) / H)
    << " center center horizontal Left reverse maxrows " << key_rows << " samplen 2.5 spacing 1.3 width 0\n"
    << "splot " << shadow_entries() << track_entries("1:2:3", false) << marker_entries("1:2:3") << key_grid << "\n";
  g << "unset label 1\nunset key\nunset zlabel\nunset ztics\n"
    << "set xtics autofreq offset 0,0\nset ytics autofreq offset 0,0\n"
    << "set xlabel offset 0,0 norotate\nset ylabel offset 0,0 rotate\nset title offset 0,0\n";

  // (b)-(d) projections
  struct Proj {
    const char* name;
    const char* cols;
    const char* xl;
    const char* yl;
    Range h, v;
    bool equal;  // strict equal scaling (XY)
    double ox, oy, h_frac;
  };
  const Proj projs[] = {
      {"(b) XY projection", "1:2", "x east (m)", "y north (m)", xr, yr, true, 0.5, bottom_h, top_h},
      {"(c) XZ projection", "1:3", "x east (m)", "z up (m)", xr, zr, false, 0.0, 0.0, bottom_h},
      {"(d) YZ projection", "2:3", "y north (m)", "z up (m)", yr, zr, false, 0.5, 0.0, bottom_h},
  };
  for (const Proj& p : projs) {
    g << "set origin " << Num(p.ox) << ", " << Num(p.oy) << "\nset size ratio " << Num(p.equal ? -1.0 : ratio_z)
      << " 0.5, " << Num(p.h_frac) << "\n"
      << "set title " << Quote(p.equal ? std::string(p.name) : PanelTitle(p.name, exag)) << "\n"
      << "set xlabel " << Quote(p.xl) << "\nset ylabel " << Quote(p.yl) << "\n"
      << "set xrange [" << Num(p.h.lo) << ":" << Num(p.h.hi) << "]\n"
      << "set yrange [" << Num(p.v.lo) << ":" << Num(p.v.hi) << "]\n"
      << "set xtics " << Num(NiceStep(p.h.span() / 6.0)) << "\n"
      << "set ytics " << Num(NiceStep(p.v.span() / (p.equal ? 6.0 : 4.0))) << "\n"
      << "plot " << track_entries(p.cols, false) << marker_entries(p.cols) << "\n";
  }
  g << "unset multiplot\nset output\n";
  RenderPng(dir, g.str(), png_path);
}

// ==================================================================================================

namespace {

struct Metrics {
  std::vector<double> episode, reward, success;
};

// wall_time.csv beside a metrics.csv ("episode,wall_s", strictly increasing episodes): the wall time at each of
// `episodes`, linearly interpolated between recorded rows (a resumed run may miss rows; before the first row the
// line from (0, 0)). InputError naming the file if it is missing or malformed.
std::vector<double> WallSecondsAt(const std::string& metrics_path, const std::vector<double>& episodes) {
  const std::string path = (fs::path(metrics_path).parent_path() / "wall_time.csv").string();
  if (!PathExists(path))
    throw InputError(path + ": missing (--x wall needs the wall_time.csv that `train` writes beside metrics.csv)");
  const std::vector<std::string> lines = csv::SplitLines(ReadFile(path));
  if (lines.empty() || lines[0] != "episode,wall_s")
    throw InputError(csv::Where(path, 1) + "header must be exactly 'episode,wall_s'");
  std::vector<double> ep{0}, wall{0};
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = csv::SplitCommas(lines[i]);
    if (f.size() != 2) throw InputError(csv::Where(path, i + 1) + "expected 2 comma-separated columns");
    const double e = static_cast<double>(csv::ParseInt(f[0], path, i + 1, "episode", 1));
    const double w = csv::ParseFinite(f[1], path, i + 1, "wall_s");
    if (e <= ep.back() || w < wall.back())
      throw InputError(csv::Where(path, i + 1) + "episodes must increase and wall_s must not decrease");
    ep.push_back(e);
    wall.push_back(w);
  }
  if (ep.size() < 2) throw InputError(path + ": no data rows after the header");
  std::vector<double> out;
  out.reserve(episodes.size());
  size_t k = 1;
  for (double e : episodes) {
    while (k + 1 < ep.size() && ep[k] < e) ++k;
    const double t = (e - ep[k - 1]) / (ep[k] - ep[k - 1]);  // past the last row: extrapolated at the last slope
    out.push_back(wall[k - 1] + t * (wall[k] - wall[k - 1]));
  }
  return out;
}

// The curves of one metrics.csv (eval/training_log.h checks the file); success in percent; `episode` holds the
// x coordinate of `axis`.
Metrics ReadMetricsCsv(const std::string& path, CurveAxis axis) {
  Metrics m;
  for (const report::TrainingLogRow& r : report::ReadTrainingLog(path)) {
    if (axis == CurveAxis::kEnvSteps && r.env_steps < 0)
      throw InputError(path + ": episode " + std::to_string(r.episode) +
                       " has no env_steps (a file written before that column): plot it against episodes");
    m.episode.push_back(axis == CurveAxis::kEnvSteps ? static_cast<double>(r.env_steps)
                                                     : static_cast<double>(r.episode));
    m.reward.push_back(r.reward);
    m.success.push_back(r.success ? 100.0 : 0.0);
  }
  if (m.episode.empty()) throw InputError(path + ": no data rows after the header");
  if (axis == CurveAxis::kWallSeconds) m.episode = WallSecondsAt(path, m.episode);
  return m;
}

const char* const kSeriesColors[] = {"#1f5fa8", "#d62728", "#2ca02c", "#ff7f0e",
                                     "#6a3d9a", "#17a2b8", "#8c564b", "#e7298a"};

}  // namespace

void PlotCurves(const std::vector<CurveSeries>& series, const std::string& png_path, const CurvePlotOptions& options) {
  if (options.window < 0)
    throw InputError(png_path + ": moving-average window must be >= 1 (or 0: automatic), got " +
                     std::to_string(options.window));
  CurvePlotOptions opt = options;
  if (opt.window == 0) {  // automatic: 1000, or a twentieth of the shortest run
    size_t shortest = static_cast<size_t>(-1);
    for (const CurveSeries& s : series)
      for (const std::string& p : s.csv_paths) shortest = std::min(shortest, ReadMetricsCsv(p, CurveAxis::kEpisodes).episode.size());
    opt.window = static_cast<int>(std::clamp<size_t>(shortest == static_cast<size_t>(-1) ? 1000 : shortest / 20, 1, 1000));
  }
  CheckSize(opt.width_px, opt.height_px, png_path);
  if (series.empty()) throw InputError(png_path + ": no curve series given");
  for (const CurveSeries& s : series) {
    if (s.csv_paths.empty()) throw InputError(png_path + ": series '" + s.label + "' has no metrics CSV");
  }

  TempDir dir;
  struct Prepared {
    std::string label, color, file;
    size_t seeds;
  };
  std::vector<Prepared> prepared;
  bool any_band = false;
  double ep_lo = 1e300, ep_hi = -1e300;
  for (size_t si = 0; si < series.size(); ++si) {
    const CurveSeries& s = series[si];
    std::vector<Metrics> seeds;
    size_t n = static_cast<size_t>(-1);
    for (const std::string& p : s.csv_paths) {
      seeds.push_back(ReadMetricsCsv(p, opt.x_axis));
      n = std::min(n, seeds.back().episode.size());
    }
    std::vector<std::vector<double>> rew, suc;
    for (Metrics& m : seeds) {
      m.reward.resize(n);
      m.success.resize(n);
      rew.push_back(MovingAverage(m.reward, opt.window));
      suc.push_back(MovingAverage(m.success, opt.window));
    }
    // x per episode index: the seeds' mean (episodes: the same for every seed).
    std::vector<double> ep(n, 0.0);
    for (const Metrics& m : seeds)
      for (size_t i = 0; i < n; ++i) ep[i] += m.episode[i] / static_cast<double>(seeds.size());
    // Long runs: keep at most ~4000 points per curve (the curves are smoothed; the last point is always kept).
    const size_t stride = std::max<size_t>(1, n / 4000);
    std::ostringstream data;
    data << "# episode reward_mean reward_min reward_max success_mean success_min success_max\n";
    for (size_t i = 0; i < n; ++i) {
      if (i % stride != 0 && i + 1 != n) continue;
      double rs = 0, rmin = 1e300, rmax = -1e300, ss = 0, smin = 1e300, smax = -1e300;
      for (size_t k = 0; k < seeds.size(); ++k) {
        rs += rew[k][i], rmin = std::min(rmin, rew[k][i]), rmax = std::max(rmax, rew[k][i]);
        ss += suc[k][i], smin = std::min(smin, suc[k][i]), smax = std::max(smax, suc[k][i]);
      }
      const double ns = static_cast<double>(seeds.size());
      data << Num(ep[i]) << ' ' << Num(rs / ns) << ' ' << Num(rmin) << ' ' << Num(rmax) << ' ' << Num(ss / ns) << ' '
           << Num(smin) << ' ' << Num(smax) << '\n';
    }
    ep_lo = std::min(ep_lo, ep.front());
    ep_hi = std::max(ep_hi, ep[n - 1]);
    const std::string file = (dir.path() / ("series" + std::to_string(si) + ".dat")).string();
    WritePlain(file, data.str());
    std::string label = s.label.empty() ? fs::path(s.csv_paths.front()).stem().string() : s.label;
    if (seeds.size() > 1) {
      label += " (mean of " + std::to_string(seeds.size()) + " seeds)";
      any_band = true;
    }
    prepared.push_back({label, kSeriesColors[si % std::size(kSeriesColors)], file, seeds.size()});
  }

  auto plot_cmd = [&](int mean_col, bool titled) {
    std::ostringstream p;
    p << "plot ";
    bool first = true;
    for (const Prepared& s : prepared) {  // bands first so every mean line is drawn on top of every band
      if (s.seeds < 2) continue;
      p << (first ? "" : ", ") << Quote(s.file) << " using 1:" << mean_col + 1 << ":" << mean_col + 2
        << " with filledcurves fc rgb '" << s.color << "' fs transparent solid 0.22 noborder notitle";
      first = false;
    }
    for (const Prepared& s : prepared) {
      p << (first ? "" : ", ") << Quote(s.file) << " using 1:" << mean_col << " with lines lw 2.2 lc rgb '" << s.color
        << "' " << (titled ? "title " + Quote(s.label) : std::string("notitle"));
      first = false;
    }
    if (titled && any_band)
      p << ", 1/0 with filledcurves fc rgb '#808080' fs transparent solid 0.3 noborder title 'band: min..max over "
           "seeds'";
    return p.str();
  };

  const int font = FontPoints(opt.width_px, opt.height_px, 15, 1400, 1000);
  const std::string smooth =
      opt.window == 1 ? "no smoothing" : "moving average over " + std::to_string(opt.window) + " episodes";
  const std::string title = opt.title.empty() ? "Training curves" : opt.title;

  // Layout in pixels: title, subtitle, legend strip, panel (a), gap, panel (b), x label.
  const double W = opt.width_px, H = opt.height_px, fp = font;
  size_t max_label = any_band ? 25 : 0;  // "band: min..max over seeds"
  for (const Prepared& s : prepared) max_label = std::max(max_label, s.label.size());
  const size_t n_keys = prepared.size() + (any_band ? 1 : 0);
  // gnuplot sizes key columns as (longest title + samplen + width) character cells of ~0.96 font size, which
  // overestimates proportional text (~0.7); a negative `width` takes back part of that. Columns must fit the plot.
  const int key_width_adj = -static_cast<int>(0.1 * static_cast<double>(max_label));
  const double key_col_px = 0.96 * fp * (static_cast<double>(max_label) + 2.5 + 1.0 + key_width_adj);
  const double plot_w_px = W - fp * 7.8 - fp * 3.0;
  const size_t key_cols = std::max<size_t>(1, std::min<size_t>(n_keys, static_cast<size_t>(plot_w_px / key_col_px)));
  const size_t key_rows = (n_keys + key_cols - 1) / key_cols;
  const double row_px = fp * 1.45;
  const double key_top_px = fp * 4.6, key_px = key_rows * row_px + fp * 0.4;
  const double top_px = key_top_px + key_px + fp * 1.3, gap_px = fp * 2.2, bottom_px = fp * 6.2;
  const double panel_px = std::max(fp * 4, 0.5 * (H - top_px - gap_px - bottom_px));
  auto sy = [&](double px_from_top) { return Num(1.0 - px_from_top / H); };
  std::ostringstream g;
  g << TerminalCommands(opt.width_px, opt.height_px, font, SizeScale(opt.width_px, opt.height_px, 1400, 1000))
    << "set datafile separator whitespace\n"
    << "set termoption noenhanced\n"
    << "set grid lc rgb '#d0d0d0' lw 0.8\n"
    << "set border lw 1.2\nset tics out nomirror\nset xtics mirror\nset ytics mirror\n"
    << "set xrange [" << Num(ep_lo) << ":" << (ep_hi > ep_lo ? "*" : Num(ep_lo + 1)) << "]\n"
    << "set multiplot\n"
    << "set label 1 " << Quote(title) << " at screen 0.5, screen " << sy(fp * 1.5) << " center font 'Sans," << font + 4
    << "'\n"
    << "set label 2 " << Quote("(" + smooth + ")") << " at screen 0.5, screen " << sy(fp * 3.3) << " center\n"
    << "set lmargin at screen " << Num(fp * 7.8 / W) << "\nset rmargin at screen " << Num(1.0 - fp * 3.0 / W) << "\n"
    << "set key at screen 0.5, screen " << sy(key_top_px + 0.5 * key_px) << " center center horizontal Left reverse"
    << " maxrows " << key_rows << " samplen 2.5 spacing 1.15 width " << key_width_adj << "\n"
    << "set tmargin at screen " << sy(top_px) << "\nset bmargin at screen " << sy(top_px + panel_px) << "\n"
    << "set format x ''\nunset xlabel\n"
    << "set ylabel 'average reward'\nset autoscale y\n"
    << "set label 3 '(a)' at graph 0.012, graph 0.92 left font 'Sans," << font + 1 << "'\n"
    << plot_cmd(2, true) << "\n"
    << "unset label 1\nunset label 2\nunset key\n"
    << "set tmargin at screen " << sy(top_px + panel_px + gap_px) << "\nset bmargin at screen "
    << sy(top_px + 2 * panel_px + gap_px) << "\n"
    << "set format x '" << (opt.x_axis == CurveAxis::kEnvSteps ? "%.1s%c" : "%.0f") << "'\nset xlabel "
    << Quote(opt.x_axis == CurveAxis::kEpisodes   ? "episode"
             : opt.x_axis == CurveAxis::kEnvSteps ? "environment steps (decisions summed over the training envs)"
                                                  : "wall-clock time of the run (s)")
    << "\n"
    << "set ylabel 'success rate (%)'\nset yrange [0:100]\nset ytics 0, 20, 100\n"
    << "set label 3 '(b)'\n"
    << plot_cmd(5, false) << "\n"
    << "unset multiplot\nset output\n";
  RenderPng(dir, g.str(), png_path);
}

void PlotPointPanels(const std::vector<PointPanel>& panels, const std::string& png_path, const PointPlotOptions& opt) {
  CheckSize(opt.width_px, opt.height_px, png_path);
  if (panels.empty()) throw InputError(png_path + ": no panels given");
  const size_t n = opt.xticks.size();
  if (n == 0) throw InputError(png_path + ": no x positions given");
  for (const PointPanel& p : panels)
    for (const PointSeries& s : p.series)
      if (s.y.size() != n || s.lo.size() != n || s.hi.size() != n)
        throw InputError(png_path + ": series '" + s.label + "' has not one value per x position");
  TempDir dir;
  const int font = FontPoints(opt.width_px, opt.height_px, 15, 1400, 1000);
  std::ostringstream g;
  g << TerminalCommands(opt.width_px, opt.height_px, font, SizeScale(opt.width_px, opt.height_px, 1400, 1000))
    << "set datafile separator whitespace\nset datafile missing 'NaN'\n"
    << "set termoption noenhanced\n"
    << "set grid lc rgb '#d0d0d0' lw 0.8\n"
    << "set border lw 1.2\nset tics out nomirror\n"
    << "set xrange [-0.5:" << Num(static_cast<double>(n) - 0.5) << "]\n"
    << "set xtics (";
  for (size_t k = 0; k < n; ++k) g << (k ? ", " : "") << Quote(opt.xticks[k]) << " " << k;
  g << ")\n"
    << "set key outside right top vertical Left reverse samplen 2.5\n"
    << "set lmargin 11\n"
    << "set multiplot layout " << panels.size() << ",1 title " << Quote(opt.title) << " font 'Sans," << font + 3
    << "'\n";
  const char* letters = "abcdefgh";
  for (size_t pi = 0; pi < panels.size(); ++pi) {
    const PointPanel& p = panels[pi];
    g << "set ylabel " << Quote(p.ylabel) << "\n";
    if (std::isfinite(p.ymin) && std::isfinite(p.ymax)) {
      g << "set yrange [" << Num(p.ymin) << ":" << Num(p.ymax) << "]\n";
    } else {
      g << "set autoscale y\n";
    }
    g << "set xlabel " << Quote(pi + 1 == panels.size() ? opt.xlabel : std::string()) << "\n";
    g << "set label 3 '(" << letters[pi % 8] << ")' at graph 0.012, graph 0.93 left font 'Sans," << font + 1 << "'\n";
    std::ostringstream plot;
    plot << "plot ";
    bool any = false;
    const double ns = static_cast<double>(p.series.size());
    for (size_t si = 0; si < p.series.size(); ++si) {
      const PointSeries& s = p.series[si];
      std::ostringstream data;
      for (size_t k = 0; k < n; ++k) {
        const double x = static_cast<double>(k) + (static_cast<double>(si) - 0.5 * (ns - 1)) * 0.06;
        const bool ok = std::isfinite(s.y[k]);
        data << Num(x) << ' ' << (ok ? Num(s.y[k]) : "NaN") << ' '
             << (ok && std::isfinite(s.lo[k]) ? Num(s.lo[k]) : ok ? Num(s.y[k]) : "NaN") << ' '
             << (ok && std::isfinite(s.hi[k]) ? Num(s.hi[k]) : ok ? Num(s.y[k]) : "NaN") << '\n';
      }
      const std::string file = (dir.path() / ("p" + std::to_string(pi) + "s" + std::to_string(si) + ".dat")).string();
      WritePlain(file, data.str());
      plot << (any ? ", " : "") << Quote(file) << " using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.1 lc rgb '"
           << kSeriesColors[si % std::size(kSeriesColors)] << "' title " << Quote(s.label);
      any = true;
    }
    if (!any) plot << "NaN notitle";
    g << plot.str() << "\n";
  }
  g << "unset multiplot\nset output\n";
  RenderPng(dir, g.str(), png_path);
}

void PlotLinePanels(const std::vector<LinePanel>& panels, const std::string& png_path, const LinePlotOptions& opt) {
  if (panels.empty()) throw InputError(png_path + ": no panels given");
  const int height = opt.height_px > 0 ? opt.height_px : 260 + 250 * static_cast<int>(panels.size());
  CheckSize(opt.width_px, height, png_path);
  // One colour per distinct label, in order of first appearance.
  std::vector<std::string> labels;
  for (const LinePanel& p : panels)
    for (const LineSeries& s : p.series) {
      if (s.x.size() != s.y.size())
        throw InputError(png_path + ": series '" + s.label + "' has not one y per x");
      if (std::find(labels.begin(), labels.end(), s.label) == labels.end()) labels.push_back(s.label);
    }
  auto color = [&](const std::string& label) {
    const size_t i = static_cast<size_t>(std::find(labels.begin(), labels.end(), label) - labels.begin());
    return std::string(kSeriesColors[i % std::size(kSeriesColors)]);
  };
  double x_lo = 1e300, x_hi = -1e300;
  for (const LinePanel& p : panels)
    for (const LineSeries& s : p.series)
      for (double x : s.x)
        if (std::isfinite(x)) x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
  if (x_lo > x_hi) x_lo = 0, x_hi = 1;
  if (x_hi <= x_lo) x_hi = x_lo + 1;

  TempDir dir;
  const int font = FontPoints(opt.width_px, height, 14, 1400, 1000);
  const double H = height, fp = font;
  size_t longest = 0;
  for (const std::string& l : labels) longest = std::max(longest, l.size());
  const double per_row = longest > 28 ? 1.0 : 3.0;  // long labels: gnuplot stacks the key entries
  const double key_rows = std::ceil(static_cast<double>(labels.size()) / per_row);
  const double top_px = fp * (opt.subtitle.empty() ? 3.4 : 5.0) + key_rows * fp * 1.5 + fp * 0.8;
  const double bottom_px = fp * 6.0, gap_px = fp * 1.2;
  const double n = static_cast<double>(panels.size());
  const double panel_px = std::max(fp * 3, (H - top_px - bottom_px - gap_px * (n - 1)) / n);
  auto sy = [&](double px_from_top) { return Num(1.0 - px_from_top / H); };
  std::ostringstream g;
  g << TerminalCommands(opt.width_px, height, font, SizeScale(opt.width_px, height, 1400, 1000))
    << "set datafile separator whitespace\nset datafile missing 'NaN'\n"
    << "set termoption noenhanced\n"
    << "set grid lc rgb '#d0d0d0' lw 0.8\n"
    << "set border lw 1.2\nset tics out nomirror\nset xtics mirror\nset ytics mirror\n"
    << "set xrange [" << Num(x_lo) << ":" << Num(x_hi) << "]\n"
    << "set lmargin at screen " << Num(fp * 10.5 / opt.width_px) << "\nset rmargin at screen "
    << Num(1.0 - fp * 3.0 / opt.width_px) << "\n"
    << "set multiplot\n"
    << "set label 1 " << Quote(opt.title) << " at screen 0.5, screen " << sy(fp * 1.5) << " center font 'Sans,"
    << font + 3 << "'\n";
  if (!opt.subtitle.empty()) g << "set label 2 " << Quote(opt.subtitle) << " at screen 0.5, screen " << sy(fp * 3.2) << " center\n";
  g << "set key at screen 0.5, screen " << sy(top_px - fp * 0.5) << " center bottom horizontal Left reverse maxcols 3"
    << " samplen 2.5 spacing 1.15\n";
  const char* letters = "abcdefghijklmnop";
  for (size_t pi = 0; pi < panels.size(); ++pi) {
    const LinePanel& p = panels[pi];
    const double top = top_px + static_cast<double>(pi) * (panel_px + gap_px);
    const bool last = pi + 1 == panels.size();
    g << "set tmargin at screen " << sy(top) << "\nset bmargin at screen " << sy(top + panel_px) << "\n"
      << "set ylabel " << Quote(p.ylabel) << "\n"
      << (p.log_y ? "set logscale y\nset format y '%g'\n" : "unset logscale y\nset format y '% h'\n");
    bool drawable = false;  // a panel with no finite point (a statistic that is all NaN) would fail gnuplot
    for (const LineSeries& s : p.series)
      for (size_t k = 0; k < s.x.size() && !drawable; ++k)
        drawable = std::isfinite(s.x[k]) && std::isfinite(s.y[k]) && (!p.log_y || s.y[k] > 0);
    if (!drawable)
      g << "unset logscale y\nset yrange [0:1]\nset ytics 0, 0.5, 1\n"
        << "set label 4 'no finite values' at graph 0.5, graph 0.5 center\n";
    else if (std::isfinite(p.ymin) && std::isfinite(p.ymax))
      g << "set yrange [" << Num(p.ymin) << ":" << Num(p.points ? p.ymax + 0.05 * (p.ymax - p.ymin) : p.ymax)
        << "]\nset ytics " << Num(p.ymin) << ", " << Num(NiceStep((p.ymax - p.ymin) / 4)) << ", " << Num(p.ymax) << "\n";
    else g << "set autoscale y\nset ytics autofreq\n";
    g << (last ? "set format x '%g'\nset xlabel " + Quote(opt.xlabel) + "\n" : std::string("set format x ''\nunset xlabel\n"))
      << "set label 3 '(" << letters[pi % 16] << ")' at graph 0.008, graph 0.88 left font 'Sans," << font + 1 << "'\n";
    std::ostringstream plot;
    plot << "plot ";
    bool any = false;
    std::vector<std::string> keyed;
    for (size_t si = 0; si < p.series.size(); ++si) {
      const LineSeries& s = p.series[si];
      std::ostringstream data;
      for (size_t k = 0; k < s.x.size(); ++k) {
        const bool ok = std::isfinite(s.x[k]) && std::isfinite(s.y[k]) && (!p.log_y || s.y[k] > 0);
        data << Num(s.x[k]) << ' ' << (ok ? Num(s.y[k]) : "NaN") << '\n';
      }
      const std::string file = (dir.path() / ("l" + std::to_string(pi) + "s" + std::to_string(si) + ".dat")).string();
      WritePlain(file, data.str());
      const bool titled = pi == 0 && std::find(keyed.begin(), keyed.end(), s.label) == keyed.end();
      if (titled) keyed.push_back(s.label);
      plot << (any ? ", " : "") << Quote(file) << " using 1:2 with " << (p.points ? "linespoints pt 7 ps 0.9" : "lines")
           << " lw 2 lc rgb '" << color(s.label) << "' "
           << (titled ? "title " + Quote(s.label) : std::string("notitle"));
      any = true;
    }
    // Labels first seen below the first panel still get their key entry there.
    if (pi == 0)
      for (const std::string& l : labels)
        if (std::find(keyed.begin(), keyed.end(), l) == keyed.end()) {
          plot << (any ? ", " : "") << "NaN with lines lw 2 lc rgb '" << color(l) << "' title " << Quote(l);
          any = true;
        }
    if (!any) plot << "NaN notitle";
    g << plot.str() << "\n" << (drawable ? "" : "unset label 4\n");
    if (pi == 0) g << "unset label 1\nunset label 2\nunset key\n";
  }
  g << "unset multiplot\nset output\n";
  RenderPng(dir, g.str(), png_path);
}

void PlotHeatMap(const std::vector<std::vector<double>>& value, const std::vector<std::vector<std::string>>& label,
                 const std::string& png_path, const HeatMapOptions& opt) {
  CheckSize(opt.width_px, opt.height_px, png_path);
  const size_t nr = opt.rows.size(), nc = opt.columns.size();
  if (nr == 0 || nc == 0) throw InputError(png_path + ": a heat map needs at least one row and one column");
  if (value.size() != nr || label.size() != nr) throw InputError(png_path + ": not one value row per row label");
  for (size_t r = 0; r < nr; ++r)
    if (value[r].size() != nc || label[r].size() != nc)
      throw InputError(png_path + ": row '" + opt.rows[r] + "' has not one value per column");
  if (!(opt.vmax > opt.vmin)) throw InputError(png_path + ": heat map range must have vmax > vmin");
  TempDir dir;
  const int font = FontPoints(opt.width_px, opt.height_px, 14, 1400, 800);
  // Cells: x = column, y = row counted from the top (the first row label at the top).
  std::ostringstream cells, missing, text;
  for (size_t r = 0; r < nr; ++r) {
    const double y = static_cast<double>(nr - 1 - r);
    for (size_t c = 0; c < nc; ++c) {
      const double v = value[r][c];
      if (std::isfinite(v)) cells << c << ' ' << Num(y) << ' ' << Num(std::clamp(v, opt.vmin, opt.vmax)) << '\n';
      else missing << c << ' ' << Num(y) << '\n';
      // Dark cells get white text (past 60 % of the range).
      const bool dark = std::isfinite(v) && (v - opt.vmin) > 0.6 * (opt.vmax - opt.vmin);
      std::string t = label[r][c];  // a data-file string: double-quoted, no quotes or newlines inside
      for (char& ch : t)
        if (ch == '"' || ch == '\n' || ch == '\r') ch = '\'';
      text << c << ' ' << Num(y) << ' ' << (dark ? 1 : 0) << " \"" << t << "\"\n";
    }
  }
  const std::string fcells = (dir.path() / "cells.dat").string(), fmiss = (dir.path() / "missing.dat").string(),
                    ftext = (dir.path() / "text.dat").string();
  WritePlain(fcells, cells.str().empty() ? "NaN NaN NaN\n" : cells.str());
  WritePlain(fmiss, missing.str().empty() ? "NaN NaN\n" : missing.str());
  WritePlain(ftext, text.str());
  std::ostringstream g;
  g << TerminalCommands(opt.width_px, opt.height_px, font, SizeScale(opt.width_px, opt.height_px, 1400, 800))
    << "set datafile separator whitespace\nset datafile missing 'NaN'\n"
    << "set termoption noenhanced\n"
    << "set title " << Quote(opt.title) << " font 'Sans," << font + 2 << "'\n"
    << "set xlabel " << Quote(opt.xlabel) << "\nset ylabel " << Quote(opt.ylabel) << "\n"
    << "set xrange [-0.5:" << Num(static_cast<double>(nc) - 0.5) << "]\n"
    << "set yrange [-0.5:" << Num(static_cast<double>(nr) - 0.5) << "]\n"
    << "set tics out nomirror scale 0\nset border lw 1.0\n"
    << "set xtics (";
  for (size_t c = 0; c < nc; ++c) g << (c ? ", " : "") << Quote(opt.columns[c]) << " " << c;
  g << ")\nset ytics (";
  for (size_t r = 0; r < nr; ++r) g << (r ? ", " : "") << Quote(opt.rows[r]) << " " << (nr - 1 - r);
  g << ")\n"
    << "set palette defined (0 '#f7fbff', 0.5 '#6baed6', 1 '#08306b')\n"
    << "set cbrange [" << Num(opt.vmin) << ":" << Num(opt.vmax) << "]\n"
    << "set cblabel " << Quote(opt.value_label) << "\n"
    << "set lmargin 16\n"
    << "plot " << Quote(fcells) << " using 1:2:(0.5):(0.5):3 with boxxyerror fs solid 1.0 noborder lc palette notitle, \\\n"
    << "  " << Quote(fmiss) << " using 1:2:(0.5):(0.5) with boxxyerror fs solid 1.0 noborder lc rgb '#cccccc' notitle, \\\n"
    << "  " << Quote(ftext) << " using 1:2:4:($3 > 0 ? 0xffffff : 0x000000) with labels tc rgb variable font 'Sans,"
    << font << "' notitle\n"
    << "set output\n";
  RenderPng(dir, g.str(), png_path);
}

}  // namespace uavpursuit::report
