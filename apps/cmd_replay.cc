// `uavpursuit replay`: recorded episodes (eval --record) as one self-contained interactive 3D HTML file
// (replay/replay.h; docs/design.md "Replay").
#include <cstdio>
#include <cctype>
#include <filesystem>

#include "apps/commands.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/replay/replay.h"

namespace uavpursuit::apps {

void RegisterReplay(CLI::App& app) {
  struct Flags {
    std::vector<std::string> inputs, labels;
    std::string out, title, scenario, layout = "auto";
    long long episode = -1;
    double trail_s = 30;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand(
      "replay",
      "Interactive 3D replay of recorded episodes: one self-contained HTML file (three.js inlined, no network\n"
      "needed) to open in a browser. Several --input files (e.g. methods evaluated with the same --seed) play\n"
      "on one clock, overlaid in one view or side by side (one view per run, cameras linked or each following\n"
      "its own UAV); they must come from one scenario and start from the same initial condition.\n"
      "The viewer: ground grid, arena bounds, UAVs oriented along their velocity, trails (threat-coloured for\n"
      "evaders), capture/collision/ground-impact markers, capture radius, links between pursuers whose message\n"
      "got through; play/pause, speed 0.25x-16x, scrubbing, step by decision; orbit, follow a UAV, XY/XZ/YZ\n"
      "views; per-UAV speed, flight-path angle, bank, distance to target, threat level. Keys: space play,\n"
      "left/right step, +/- speed, 1-4 views, f follow next, s overlay/side by side, k link cameras, t trail\n"
      "length, l links, h help. The page address takes ?layout=overlay|side-by-side&link=0&view=xy.\n"
      "Needs three.js from scripts/setup.sh (npm ci in web/).");
  c->add_option("--input", f->inputs, "Trajectory CSV written by `uavpursuit eval --record` (repeatable)")->required()->check(kNotEmpty);
  c->add_option("--label", f->labels, "One label per --input (default: the file's name without .csv)");
  c->add_option("--out", f->out, "Output HTML file")->required()->check(kNotEmpty);
  c->add_option("--episode", f->episode, "Episode of every file to show (-1 = each file's first)")
      ->capture_default_str();
  c->add_option("--scenario", f->scenario,
                "Scenario file (default: the shipped file of the scenario the recording names: scenarios/<name>.yaml,\n"
                "scenarios/teams/<name>.yaml, or the file of that name: in another folder of scenarios/)")->check(kNotEmpty)->transform(kDataPath);
  c->add_option("--trail", f->trail_s, "Initial trail length in seconds (0 = whole track)")->capture_default_str();
  c->add_option("--title", f->title, "Page title (default: scenario and episode)");
  c->add_option("--layout", f->layout,
                "How several runs show at first: overlay (one view: where the runs part from the shared start),\n"
                "side-by-side (one view per run, same clock), auto (overlay for two runs, side by side for three\n"
                "or more); the page switches with the 'runs' menu or the s key")
      ->capture_default_str();
  c->callback([f] {
    if (!f->labels.empty() && f->labels.size() != f->inputs.size())
      throw InputError("--label: give one label per --input (" + std::to_string(f->inputs.size()) + ")");
    for (const std::string& input : f->inputs) RefuseOutputOverInput("--out", f->out, {{"--input", input}});
    RefuseOutputOverInput("--out", f->out, {{"--scenario", f->scenario}});
    {
      std::string ext = std::filesystem::path(f->out).extension().string();
      for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if (ext != ".html" && ext != ".htm")
        throw InputError("--out " + f->out + ": must name a .html file (the replay is a self-contained web page)");
    }
    std::vector<replay::ReplayInput> in;
    for (size_t i = 0; i < f->inputs.size(); ++i) in.push_back({f->inputs[i], f->labels.empty() ? "" : f->labels[i]});
    replay::ReplayOptions o;
    o.title = f->title;
    o.episode = f->episode;
    o.scenario_file = f->scenario;
    o.trail_s = f->trail_s;
    o.layout = f->layout;
    const replay::ReplaySummary s = replay::WriteReplay(in, f->out, o);
    std::printf("wrote %s (%s, %d run%s, %d UAVs, %.2f s, three.js %s, %.0f kB)\n", f->out.c_str(), s.scenario.c_str(),
                s.runs, s.runs == 1 ? "" : "s", s.uavs, s.duration_s, s.three_version.c_str(), s.bytes / 1000.0);
  });
}

}  // namespace uavpursuit::apps
