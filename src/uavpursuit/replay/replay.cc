#include "uavpursuit/replay/replay.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/names.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/report/trajectory_csv.h"
#include "uavpursuit/replay/assets.h"

namespace uavpursuit::replay {
namespace fs = std::filesystem;

namespace {

// The three.js bundle a replay inlines: made by web/bundle.mjs (scripts/setup.sh, after `npm ci`) from the
// three.js package, only the parts the viewer uses, as one classic script setting the global `__uavpThree`,
// gzip-compressed and base64-encoded (the page inflates it with DecompressionStream). Line 1:
// "/* uavpursuit replay: three.js <version> (...), exports <Name>,<Name>,... */"; line 2: the base64.
const char* const kThreeBundle = "three-bundle.txt";
const char* const kBundleTag = "/* uavpursuit replay: three.js ";

std::string Base64(const void* data, size_t n) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (size_t i = 0; i < n; i += 3) {
    const uint32_t b = (uint32_t{p[i]} << 16) | (i + 1 < n ? uint32_t{p[i + 1]} << 8 : 0) | (i + 2 < n ? p[i + 2] : 0);
    out += kAlphabet[(b >> 18) & 63];
    out += kAlphabet[(b >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(b >> 6) & 63] : '=';
    out += i + 2 < n ? kAlphabet[b & 63] : '=';
  }
  return out;
}

// Replaces every `from` in `s` by `to`; returns how many.
int ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  int n = 0;
  for (size_t pos = s->find(from); pos != std::string::npos; pos = s->find(from, pos + to.size())) {
    s->replace(pos, from.size(), to);
    ++n;
  }
  return n;
}

// Text placed inside a <script> element must not close it or open an HTML comment; in JavaScript source
// these sequences only occur in strings, regular expressions and comments, where "<\/" and "<\!" mean the same.
std::string ScriptSafe(std::string s) {
  ReplaceAll(&s, "</script", "<\\/script");
  ReplaceAll(&s, "</SCRIPT", "<\\/SCRIPT");
  ReplaceAll(&s, "<!--", "<\\!--");
  return s;
}

// Fills the {{NAME}} placeholders of the page template in one pass (inserted text is never rescanned).
std::string FillTemplate(const std::string& tpl, const std::map<std::string, std::string>& values) {
  std::string out;
  size_t pos = 0;
  for (;;) {
    const size_t a = tpl.find("{{", pos);
    if (a == std::string::npos) break;
    const size_t b = tpl.find("}}", a);
    UAVP_CHECK(b != std::string::npos);
    const auto it = values.find(tpl.substr(a + 2, b - a - 2));
    if (it == values.end()) throw std::logic_error("replay template: unknown placeholder " + tpl.substr(a, b + 2 - a));
    out.append(tpl, pos, a - pos);
    out += it->second;
    pos = b + 2;
  }
  out.append(tpl, pos, std::string::npos);
  return out;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// One UAV's track in one run.
struct Track {
  std::string name, role, end_status = "active";
  std::vector<const report::TrajectoryCsvRow*> rows;
};

// One input file's episode: tracks in the file's order, pursuers first.
struct Run {
  std::string label, path;
  long long episode = 0;
  std::vector<Track> tracks;
};

Run SelectRun(const ReplayInput& in, const std::vector<report::TrajectoryCsvRow>& rows, long long episode_opt) {
  Run run;
  run.path = in.path;
  run.label = in.label.empty() ? fs::path(in.path).stem().string() : in.label;
  run.episode = episode_opt < 0 ? rows.front().episode : episode_opt;
  std::map<std::string, size_t> index;
  for (const report::TrajectoryCsvRow& r : rows) {
    if (r.episode != run.episode) continue;
    auto it = index.find(r.uav);
    if (it == index.end()) {
      it = index.emplace(r.uav, run.tracks.size()).first;
      run.tracks.push_back(Track{r.uav, r.role, "active", {}});
    }
    Track& tr = run.tracks[it->second];
    const std::string where = in.path + ":" + std::to_string(r.line) + ": ";
    if (tr.role != r.role) throw InputError(where + "uav " + r.uav + " changes role from " + tr.role + " to " + r.role);
    if (tr.end_status != "active") {
      throw InputError(where + "uav " + r.uav + " has a row after its '" + tr.end_status + "' row (line " +
                       std::to_string(tr.rows.back()->line) + ")");
    }
    if (!tr.rows.empty() && !(r.t_s > tr.rows.back()->t_s))
      throw InputError(where + "t_s of uav " + r.uav + " must increase from row to row");
    tr.end_status = r.status;
    tr.rows.push_back(&r);
  }
  if (run.tracks.empty()) {
    std::vector<long long> eps;
    for (const auto& r : rows)
      if (eps.empty() || eps.back() != r.episode) eps.push_back(r.episode);
    std::sort(eps.begin(), eps.end());
    eps.erase(std::unique(eps.begin(), eps.end()), eps.end());
    std::string avail;
    for (size_t i = 0; i < std::min<size_t>(eps.size(), 10); ++i) avail += (i ? ", " : "") + std::to_string(eps[i]);
    if (eps.size() > 10) avail += ", ... (" + std::to_string(eps.size()) + " episodes)";
    throw InputError(in.path + ": episode " + std::to_string(run.episode) + " not found (available: " + avail + ")");
  }
  std::stable_partition(run.tracks.begin(), run.tracks.end(), [](const Track& t) { return t.role == "pursuer"; });
  return run;
}

// The shipped scenario file (under scenarios/, any folder, in path order) whose `name:` is `name`; "" if none.
std::string FindShippedScenarioNamed(const std::string& name) {
  namespace fs = std::filesystem;
  const std::string root = FindDataPath("scenarios");
  if (!fs::is_directory(root)) return "";
  std::vector<std::string> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file() && it->path().extension() == ".yaml") files.push_back(it->path().string());
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) {
    try {  // the file's own top-level name: (LoadScenario then validates the whole file)
      const YAML::Node n = config::LoadYamlFile(f).node()["name"];
      if (n && n.IsScalar() && n.Scalar() == name) return f;
    } catch (const std::exception&) {  // a file that does not read is not the one named
    }
  }
  return "";
}

// The scenario the files name: the one given, else scenarios/<name>.yaml, scenarios/teams/<name>.yaml, or the
// shipped file of that name in another folder of scenarios/.
env::Scenario ResolveScenario(const std::string& name, const ReplayOptions& opt, const std::string& first_file) {
  if (opt.scenario != nullptr) return *opt.scenario;
  std::string path = opt.scenario_file;
  if (path.empty()) {
    // The name becomes a path: one that is not a scenario name (e.g. "../x") is refused, not followed.
    if (const std::string why = NameProblem(name); !why.empty())
      throw InputError(first_file + ": scenario = " + name + ": " + why + " (give the scenario's file with --scenario)");
    for (const std::string& cand : {"scenarios/" + name + ".yaml", "scenarios/teams/" + name + ".yaml"}) {
      const std::string p = FindDataPath(cand);
      if (PathExists(p)) {
        path = p;
        break;
      }
    }
    if (path.empty()) path = FindShippedScenarioNamed(name);  // hard/, randomized/, evaders/: by its name: line
    if (path.empty()) {
      throw InputError(first_file + ": scenario '" + name +
                       "' is not a shipped scenario (no file under scenarios/ has that name): give its file with "
                       "--scenario");
    }
  }
  env::Scenario sc = env::LoadScenario(path);
  if (sc.name != name) {
    throw InputError(path + ": name '" + sc.name + "' is not the scenario '" + name + "' the recording " + first_file +
                     " names");
  }
  return sc;
}

std::string ReadAsset(const std::string& dir, const char* rel) {
  const std::string p = dir + "/" + rel;
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("replay: cannot read " + p + ": run scripts/setup.sh (npm ci in web/)");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json TrackJson(const Track& tr, const env::Scenario& sc, const std::string& path) {
  // Per row: t, x, y, z, v, gamma, psi, bank, distance to target (Float32; NaN = no target), the threat level
  // index (Uint8; 255 = none) and the link mask (Uint32), each a little-endian base64 array.
  std::vector<float> f;
  std::vector<uint8_t> threat;
  std::vector<uint32_t> links;
  f.reserve(tr.rows.size() * 9);
  for (const report::TrajectoryCsvRow* r : tr.rows) {
    for (double v : {r->t_s, r->x_m, r->y_m, r->z_m, r->v_mps, r->gamma_deg, r->psi_deg, r->bank_deg, r->target_dist_m})
      f.push_back(static_cast<float>(v));
    uint8_t lvl = 255;
    for (size_t l = 0; l < sc.threat_levels.size(); ++l)
      if (!r->threat.empty() && sc.threat_levels[l].name == r->threat) lvl = static_cast<uint8_t>(l);
    if (!r->threat.empty() && lvl == 255) {
      throw InputError(path + ":" + std::to_string(r->line) + ": threat: '" + r->threat + "' is not one of scenario " +
                       sc.name + "'s levels");
    }
    threat.push_back(lvl);
    links.push_back(static_cast<uint32_t>(r->links));
  }
  static_assert(sizeof(float) == 4, "Float32");
  nlohmann::json j;
  j["name"] = tr.name;
  j["role"] = tr.role;
  j["end"] = tr.end_status;
  j["n"] = tr.rows.size();
  j["f"] = Base64(f.data(), f.size() * sizeof(float));
  j["threat"] = Base64(threat.data(), threat.size());
  j["links"] = Base64(links.data(), links.size() * sizeof(uint32_t));
  return j;
}

// Removal events of a run: captures (with the nearest pursuer at that time: the one that made it), ground
// impacts, collisions (the pair that collided at the same time is one event).
nlohmann::json EventsJson(const Run& run) {
  nlohmann::json ev = nlohmann::json::array();
  std::vector<bool> done(run.tracks.size(), false);
  for (size_t k = 0; k < run.tracks.size(); ++k) {
    const Track& tr = run.tracks[k];
    if (tr.end_status == "active" || done[k]) continue;
    const report::TrajectoryCsvRow& last = *tr.rows.back();
    nlohmann::json e{{"t", last.t_s}, {"uav", tr.name}, {"x", last.x_m}, {"y", last.y_m}, {"z", last.z_m}};
    if (tr.end_status == "captured") {
      e["type"] = "capture";
      double best = 1e300;
      for (const Track& p : run.tracks) {
        if (p.role != "pursuer") continue;
        for (const report::TrajectoryCsvRow* r : p.rows) {
          if (r->t_s != last.t_s) continue;
          const double d = std::hypot(r->x_m - last.x_m, r->y_m - last.y_m, r->z_m - last.z_m);
          if (d < best) {
            best = d;
            e["by"] = p.name;
          }
        }
      }
    } else if (tr.end_status == "crashed") {
      e["type"] = "ground";
    } else {
      e["type"] = "collision";
      for (size_t m = k + 1; m < run.tracks.size(); ++m) {
        const Track& o = run.tracks[m];
        if (!done[m] && o.end_status == "collided" && o.rows.back()->t_s == last.t_s) {
          e["with"] = o.name;
          done[m] = true;
          break;
        }
      }
    }
    done[k] = true;
    ev.push_back(e);
  }
  std::stable_sort(ev.begin(), ev.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["t"].get<double>() < b["t"].get<double>();
  });
  return ev;
}

// True when every message got through in every decision of every run (the perfect channel): each pursuer's
// link mask has the bit of every other pursuer that is in the game at that decision (a row at the same time
// that is not its removal row). The viewer then starts with the links hidden: they would add nothing.
bool EveryLinkUp(const std::vector<Run>& runs) {
  for (const Run& run : runs) {
    std::vector<const Track*> ps;
    for (const Track& t : run.tracks)
      if (t.role == "pursuer") ps.push_back(&t);
    std::vector<std::map<double, bool>> alive(ps.size());  // per pursuer: time -> in the game at that decision
    for (size_t b = 0; b < ps.size(); ++b) {
      for (size_t i = 0; i < ps[b]->rows.size(); ++i)
        alive[b][ps[b]->rows[i]->t_s] = !(i + 1 == ps[b]->rows.size() && ps[b]->end_status != "active");
    }
    for (size_t a = 0; a < ps.size(); ++a) {
      for (size_t i = 0; i < ps[a]->rows.size(); ++i) {
        if (i + 1 == ps[a]->rows.size() && ps[a]->end_status != "active") continue;
        const report::TrajectoryCsvRow& r = *ps[a]->rows[i];
        for (size_t b = 0; b < ps.size() && b < 64; ++b) {
          if (b == a) continue;
          const auto it = alive[b].find(r.t_s);
          if (it != alive[b].end() && it->second && !((static_cast<uint64_t>(r.links) >> b) & 1u)) return false;
        }
      }
    }
  }
  return true;
}

}  // namespace

std::string FindThreeJs(const std::string& three_dir) {
  const std::string dir = three_dir.empty() ? FindDataPath("web/node_modules/.uavp") : three_dir;
  std::error_code ec;
  return fs::is_regular_file(dir + "/" + kThreeBundle, ec) ? dir : "";
}

bool IsReplayableTrajectory(const std::string& path) {
  std::ifstream in(path);
  std::string header;
  if (!in || !std::getline(in, header)) return false;
  if (!header.empty() && header.back() == '\r') header.pop_back();
  return header == report::kTrajectoryCsvHeader;
}

std::string BuildReplayHtml(const std::vector<ReplayInput>& inputs, const ReplayOptions& opt,
                            ReplaySummary* summary) {
  if (inputs.empty()) throw InputError("replay: give at least one --input");
  if (opt.episode < -1) throw InputError("--episode " + std::to_string(opt.episode) + ": must be >= 0 (or -1: first)");
  if (!(opt.trail_s >= 0) || !std::isfinite(opt.trail_s))
    throw InputError("--trail " + std::to_string(opt.trail_s) + ": must be a finite number of seconds >= 0");
  if (opt.layout != "auto" && opt.layout != "overlay" && opt.layout != "side-by-side")
    throw InputError("--layout '" + opt.layout + "': must be auto, overlay or side-by-side");
  // Every file read and checked before anything else is looked for: bad input is reported as such.
  std::vector<std::vector<report::TrajectoryCsvRow>> files;
  std::vector<Run> runs;
  for (const ReplayInput& in : inputs) files.push_back(report::ReadTrajectoryCsv(in.path));
  for (size_t i = 0; i < inputs.size(); ++i) runs.push_back(SelectRun(inputs[i], files[i], opt.episode));
  const std::string scenario_name = files.front().front().scenario;
  for (size_t i = 1; i < inputs.size(); ++i) {
    const report::TrajectoryCsvRow& r = files[i].front();
    if (r.scenario != scenario_name) {
      throw InputError(inputs[i].path + ":" + std::to_string(r.line) + ": scenario '" + r.scenario + "' differs from '" +
                       scenario_name + "' of " + inputs[0].path + " (a replay overlays runs of one scenario)");
    }
  }
  const env::Scenario sc = ResolveScenario(scenario_name, opt, inputs[0].path);
  // Same team and the same initial condition in every run (the runs share one clock and one start).
  for (const Run& run : runs) {
    int np = 0, ne = 0;
    for (const Track& t : run.tracks) (t.role == "pursuer" ? np : ne)++;
    // A scenario whose team size is drawn per episode (`randomize: pursuers:`) flies any of its sizes.
    const auto& sizes = sc.randomize.pursuers;
    const bool np_ok = np == sc.num_pursuers || std::find(sizes.begin(), sizes.end(), np) != sizes.end();
    if (!np_ok || ne != sc.num_evaders) {
      throw InputError(run.path + ": episode " + std::to_string(run.episode) + " has " + std::to_string(np) + " pursuers and " +
                       std::to_string(ne) + " evaders, scenario " + sc.name + " has " + std::to_string(sc.num_pursuers) +
                       " and " + std::to_string(sc.num_evaders));
    }
  }
  for (size_t i = 1; i < runs.size(); ++i) {
    for (const Track& t : runs[i].tracks) {
      const auto it = std::find_if(runs[0].tracks.begin(), runs[0].tracks.end(),
                                   [&](const Track& u) { return u.name == t.name; });
      const report::TrajectoryCsvRow& a = *t.rows.front();
      if (it == runs[0].tracks.end()) {
        throw InputError(runs[i].path + ":" + std::to_string(a.line) + ": uav " + t.name + " is not in " + runs[0].path);
      }
      const report::TrajectoryCsvRow& b = *it->rows.front();
      if (a.t_s != b.t_s || std::hypot(a.x_m - b.x_m, a.y_m - b.y_m, a.z_m - b.z_m) > 0.01) {
        throw InputError(runs[i].path + ":" + std::to_string(a.line) + ": episode " + std::to_string(runs[i].episode) +
                         " does not start from the initial condition of " + runs[0].path + " episode " +
                         std::to_string(runs[0].episode) + " (" + t.name + " starts elsewhere): overlaid runs must "
                         "share the start (the same eval --seed and episode)");
      }
    }
  }
  const std::string three = FindThreeJs(opt.three_dir);
  if (three.empty()) {
    throw std::runtime_error(
        "replay: three.js is not installed (looked for " +
        (opt.three_dir.empty() ? std::string("web/node_modules/.uavp/") : opt.three_dir + "/") + kThreeBundle +
        " in the working directory and the checkout): run scripts/setup.sh (`npm ci` and web/bundle.mjs in web/)");
  }
  // The bundle names its three.js version and exports on its first line: every `THREE.Name` of the viewer
  // compiled into this binary must be among them (a bundle made for another viewer is refused).
  std::string bundle = ReadAsset(three, kThreeBundle);
  while (!bundle.empty() && (bundle.back() == '\n' || bundle.back() == '\r')) bundle.pop_back();
  const size_t nl = bundle.find('\n');
  const std::string first = bundle.substr(0, nl);
  const size_t ex = first.find("), exports ");
  const bool base64 = nl != std::string::npos && nl + 1 < bundle.size() &&
                      bundle.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/=",
                                               nl + 1) == std::string::npos;
  if (first.rfind(kBundleTag, 0) != 0 || ex == std::string::npos || first.size() < 3 ||
      first.compare(first.size() - 3, 3, " */") != 0 || !base64) {
    throw std::runtime_error("replay: " + three + "/" + kThreeBundle +
                             " is not a three.js bundle of web/bundle.mjs: run scripts/setup.sh");
  }
  const std::string head = first.substr(std::strlen(kBundleTag));
  const std::string three_version = head.substr(0, head.find(' '));
  std::string exports = "," + first.substr(ex + 11, first.size() - 3 - (ex + 11)) + ",";
  const std::string js = kViewerJs;
  for (size_t p = js.find("THREE."); p != std::string::npos; p = js.find("THREE.", p + 6)) {
    if (p > 0 && (std::isalnum(static_cast<unsigned char>(js[p - 1])) || js[p - 1] == '_' || js[p - 1] == '$')) continue;
    size_t e = p + 6;
    while (e < js.size() && (std::isalnum(static_cast<unsigned char>(js[e])) || js[e] == '_' || js[e] == '$')) ++e;
    const std::string name = js.substr(p + 6, e - p - 6);
    if (!name.empty() && exports.find("," + name + ",") == std::string::npos) {
      throw std::runtime_error("replay: the three.js bundle in " + three + " lacks " + name +
                               ", which this viewer uses (made for another version): run scripts/setup.sh");
    }
  }

  nlohmann::json data;
  data["scenario"] = {{"name", sc.name},
                      {"capture_radius_m", sc.capture_radius_m},
                      {"collision_radius_m", sc.collision_radius_m},
                      {"arena_half_width_m", sc.arena_half_width_m},
                      {"floor_m", sc.altitude_floor_m},
                      {"ceiling_m", sc.arena_ceiling_m},
                      {"decision_interval_s", sc.decision_interval_s},
                      {"time_limit_s", sc.time_limit_s}};
  nlohmann::json levels = nlohmann::json::array();
  for (const env::ThreatLevel& l : sc.threat_levels)
    levels.push_back({{"name", l.name}, {"below_m", std::isfinite(l.below_m) && l.below_m < 1e299 ? nlohmann::json(l.below_m) : nlohmann::json(nullptr)}});
  data["scenario"]["levels"] = levels;
  double duration = 0;
  int uavs = 0;
  nlohmann::json jr = nlohmann::json::array();
  for (const Run& run : runs) {
    nlohmann::json r{{"label", run.label}, {"file", fs::path(run.path).filename().string()}, {"episode", run.episode}};
    nlohmann::json tracks = nlohmann::json::array();
    for (const Track& t : run.tracks) {
      tracks.push_back(TrackJson(t, sc, run.path));
      duration = std::max(duration, t.rows.back()->t_s);
      ++uavs;
    }
    r["uavs"] = tracks;
    r["events"] = EventsJson(run);
    jr.push_back(r);
  }
  data["runs"] = jr;
  data["trail_s"] = opt.trail_s;
  data["layout"] = opt.layout != "auto" ? opt.layout : runs.size() >= 3 ? "side-by-side" : "overlay";
  data["perfect_channel"] = EveryLinkUp(runs);
  data["three_version"] = three_version;
  const std::string title = opt.title.empty()
                                ? sc.name + ", episode " + std::to_string(runs.front().episode) +
                                      (runs.size() > 1 ? " (" + std::to_string(runs.size()) + " runs)" : "")
                                : opt.title;
  data["title"] = title;
  std::string json = DumpJson(data);
  ReplaceAll(&json, "<", "\\u003c");  // only inside strings in JSON: keeps the element closed

  const std::string html = FillTemplate(kViewerHtml, {{"TITLE", HtmlEscape(title)},
                                                      {"CSS", kViewerCss},
                                                      {"THREE_VERSION", HtmlEscape(three_version)},
                                                      {"THREE_BUNDLE", ScriptSafe(bundle)},  // a comment, base64
                                                      {"DATA", json},
                                                      {"VIEWER_JS", ScriptSafe(kViewerJs)}});
  if (summary != nullptr) {
    summary->scenario = sc.name;
    summary->three_version = three_version;
    summary->runs = static_cast<int>(runs.size());
    summary->uavs = uavs;
    summary->duration_s = duration;
    summary->bytes = html.size();
  }
  return html;
}

ReplaySummary WriteReplay(const std::vector<ReplayInput>& inputs, const std::string& out_html,
                          const ReplayOptions& opt) {
  ReplaySummary s;
  const std::string html = BuildReplayHtml(inputs, opt, &s);
  const fs::path parent = fs::path(out_html).parent_path();
  if (!parent.empty()) MakeDirs(parent.string());
  WriteFileAtomic(out_html, html);
  return s;
}

}  // namespace uavpursuit::replay
