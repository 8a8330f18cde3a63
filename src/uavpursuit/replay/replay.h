// The interactive 3D replay (`uavpursuit replay`, docs/design.md "Replay"): one self-contained HTML file that
// plays recorded episodes (report/trajectory_csv.h) in the browser on three.js, with no network access. The
// viewer (web/viewer/: html, css, js) is compiled into the binary; three.js comes as a bundle of the parts the
// viewer uses (web/node_modules/.uavp/three-bundle.txt, made from the npm package by web/bundle.mjs, both run by
// scripts/setup.sh), inlined into every file gzip-compressed and base64-encoded.
#pragma once

#include <string>
#include <vector>

namespace uavpursuit::env {
struct Scenario;
}

namespace uavpursuit::replay {

/// One recorded file and the label the viewer shows for it (a method's name; "" = the file's stem).
struct ReplayInput {
  std::string path;
  std::string label;
};

struct ReplayOptions {
  std::string title;         ///< "" = "<scenario>, episode <e>"
  long long episode = -1;    ///< episode of every file to show; -1 = each file's first
  /// The scenario (arena, capture radius, Table 1); nullptr = `scenario_file`, else the scenario the files
  /// name, found as scenarios/<name>.yaml, scenarios/teams/<name>.yaml, or the shipped file of that `name:` in
  /// another folder of scenarios/ (FindDataPath).
  const env::Scenario* scenario = nullptr;
  std::string scenario_file;
  std::string three_dir;     ///< directory of the three.js bundle; "" = web/node_modules/.uavp (FindDataPath)
  double trail_s = 30;       ///< initial trail length (s; 0 = the whole track); the viewer changes it
  /// How several runs are shown at first (the viewer switches): "overlay" (one view, every run), "side-by-side"
  /// (one view per run, same clock) or "auto": overlay for two runs, side by side for three or more.
  std::string layout = "auto";
};

/// What a replay holds, for the command's summary line.
struct ReplaySummary {
  std::string scenario, three_version;
  int runs = 0, uavs = 0;
  double duration_s = 0;
  size_t bytes = 0;
};

/// Directory of the three.js bundle a replay inlines (`three_dir`, or web/node_modules/.uavp found from the
/// working directory or the binary's checkout) if three-bundle.txt is there, else "".
std::string FindThreeJs(const std::string& three_dir = "");

/// True when `path` is a trajectory CSV of the current version (a replay can be made of it); false for a
/// missing file or one of the first version (nine columns), without reading the rows.
bool IsReplayableTrajectory(const std::string& path);

/// The replay's HTML text. InputError "<file>:<line>: <rule>" (exit 2) on a file that is not an episode
/// recording, an episode missing from a file, files of different scenarios or team sizes, runs that do not
/// start from the same initial condition, a scenario file that does not match; std::runtime_error (exit 1)
/// when three.js is not installed (the message says to run scripts/setup.sh).
std::string BuildReplayHtml(const std::vector<ReplayInput>& inputs, const ReplayOptions& opt,
                            ReplaySummary* summary = nullptr);

/// BuildReplayHtml written atomically to `out_html`.
ReplaySummary WriteReplay(const std::vector<ReplayInput>& inputs, const std::string& out_html,
                          const ReplayOptions& opt);

}  // namespace uavpursuit::replay
