#include "uavpursuit/env/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/names.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/learned_evader.h"

namespace uavpursuit::env {
namespace {

using config::Fmt;
using config::MapReader;

// A path a scenario names: relative ones are relative to the scenario file's folder.
std::string ResolveBeside(const std::string& path, const std::string& scenario_file) {
  if (path.empty() || path[0] == '/') return path;
  const size_t slash = scenario_file.rfind('/');
  return slash == std::string::npos ? path : scenario_file.substr(0, slash + 1) + path;
}
constexpr double kDeg = 3.14159265358979323846 / 180.0;

sim::UavType ReadUavType(const MapReader& m) {
  sim::UavType t;
  t.min_speed_mps = m.Positive("min_speed_mps");
  t.max_speed_mps = m.Positive("max_speed_mps");
  if (!(t.max_speed_mps > t.min_speed_mps))
    m.Fail("max_speed_mps", t.max_speed_mps, "must be > min_speed_mps (" + Fmt(t.min_speed_mps) + ")");
  t.min_nx = m.InRange("min_nx", -10, -1e-9);
  t.max_nx = m.InRange("max_nx", 1e-9, 10);
  t.max_nz = m.InRange("max_nz", 1.01, 20);
  t.max_bank_rad = m.InRange("max_bank_deg", 1, 89) * kDeg;
  t.max_gamma_rad = m.InRange("max_gamma_deg", 1, 80) * kDeg;
  t.max_bank_rate_rps = m.InRange("max_bank_rate_dps", 1, 1000) * kDeg;
  m.CheckNoUnknownKeys();
  std::string err;
  if (!sim::IsValid(t, &err)) throw InputError(m.file() + ": " + m.KeyPath("") + err);
  return t;
}

Range ReadRange(const MapReader& m, const std::string& key, double lo, double hi) {
  const Range r = m.Range(key);
  if (r.first < lo || r.second > hi)
    m.Fail(key, "[" + Fmt(r.first) + ", " + Fmt(r.second) + "]", "must lie within [" + Fmt(lo) + ", " + Fmt(hi) + "]");
  return r;
}

HeadingRule ReadHeading(const MapReader& m) {
  const std::string s = m.Enum("heading", {"keep", "flee", "break"});
  return s == "keep" ? HeadingRule::kKeep : s == "flee" ? HeadingRule::kFlee : HeadingRule::kBreak;
}
VerticalRule ReadVertical(const MapReader& m) {
  const std::string s = m.Enum("vertical", {"level", "hold", "away", "climb", "dive"});
  if (s == "level") return VerticalRule::kLevel;
  if (s == "hold") return VerticalRule::kHold;
  if (s == "away") return VerticalRule::kAway;
  return s == "climb" ? VerticalRule::kClimb : VerticalRule::kDive;
}

// `randomize:` (docs/design.md "Domain randomization"). Each key optional, at least one; every scale > 0 and
// the scaled scenario valid at both ends of its range.
Randomization ReadRandomization(const MapReader& m, const Scenario& s) {
  Randomization r;
  r.enabled = true;
  const char* kKeys[] = {"evader_speed_scale", "evader_agility_scale", "pursuer_distance_scale"};
  Range* ranges[] = {&r.evader_speed_scale, &r.evader_agility_scale, &r.pursuer_distance_scale};
  bool any = false;
  for (int q = 0; q < 3; ++q) {
    if (!m.Has(kKeys[q])) continue;
    any = true;
    const Range v = m.Range(kKeys[q]);
    const std::string shown = "[" + Fmt(v.first) + ", " + Fmt(v.second) + "]";
    if (!(v.first > 0)) m.Fail(kKeys[q], shown, "scales must be > 0");
    if (!(v.second <= 100)) m.Fail(kKeys[q], shown, "scales must be <= 100");
    *ranges[q] = v;
  }
  if (m.Has("pursuers")) {
    any = true;
    const std::vector<double> v = m.Doubles("pursuers", -1);
    std::string shown = "[";
    for (size_t i = 0; i < v.size(); ++i) shown += (i ? ", " : "") + Fmt(v[i]);
    shown += "]";
    for (const double k : v) {
      if (!(k == std::floor(k)) || k < 1 || k > s.num_pursuers)
        m.Fail("pursuers", shown,
               "each team size must be an integer in [1, teams.pursuers = " + std::to_string(s.num_pursuers) +
                   "] (the env is built for teams.pursuers; the others sit out)");
      const int ki = static_cast<int>(k);
      if (std::find(r.pursuers.begin(), r.pursuers.end(), ki) != r.pursuers.end())
        m.Fail("pursuers", shown, "team sizes must be distinct");
      r.pursuers.push_back(ki);
    }
  }
  m.CheckNoUnknownKeys();
  if (!any)
    throw InputError(m.file() +
                     ": randomize: must set at least one of evader_speed_scale, evader_agility_scale, "
                     "pursuer_distance_scale, pursuers (or leave the section out)");
  // The scaled evader type must be a valid type at both ends of the ranges.
  for (int q = 0; q < 2; ++q) {
    const Range& v = *ranges[q];
    for (const double scale : {v.first, v.second}) {
      EpisodeDraw d;
      (q == 0 ? d.evader_speed_scale : d.evader_agility_scale) = scale;
      std::string err;
      if (!sim::IsValid(ScaledEvaderType(s, d), &err))
        m.Fail(kKeys[q], "[" + Fmt(v.first) + ", " + Fmt(v.second) + "]",
               "at scale " + Fmt(scale) + " evader_type." + err);
    }
  }
  double min_level_nz = 1e300;
  for (const ThreatLevel& l : s.threat_levels) min_level_nz = std::min(min_level_nz, l.max_nz);
  if (!(r.evader_agility_scale.first * min_level_nz >= 1.0))
    m.Fail("evader_agility_scale", r.evader_agility_scale.first,
           "min times the smallest level max_nz (" + Fmt(min_level_nz) + ") must be >= 1 (level flight)");
  if (!(r.pursuer_distance_scale.first * s.init.distance_m.first > s.capture_radius_m))
    m.Fail("pursuer_distance_scale", r.pursuer_distance_scale.first,
           "min times initial.pursuers.distance_m min (" + Fmt(s.init.distance_m.first) +
               ") must be > rules.capture_radius_m (" + Fmt(s.capture_radius_m) + ")");
  return r;
}

// The largest and smallest cos(t) for t in [a, b] (radians); sin(t) = cos(t - pi/2).
struct CosBounds {
  double lo = 1, hi = -1;
  void Add(double a, double b) {
    constexpr double kTwoPi = 2 * 3.14159265358979323846;
    if (b - a >= kTwoPi) {
      lo = -1, hi = 1;
      return;
    }
    hi = std::max({hi, std::cos(a), std::cos(b)});
    lo = std::min({lo, std::cos(a), std::cos(b)});
    if (std::ceil(a / kTwoPi) * kTwoPi <= b) hi = 1;                // a multiple of 2 pi inside: cos = 1
    if (std::ceil(a / kTwoPi - 0.5) * kTwoPi + 0.5 * kTwoPi <= b) lo = -1;  // an odd multiple of pi: -1
  }
  double MaxAbs() const { return std::max(std::fabs(lo), std::fabs(hi)); }
};

// Every start the initial geometry can draw lies inside the arena: a pursuer placed 200 km outside a 6 km
// arena started an episode of nothing (and its observations far outside their scale). Exact for the
// continuous draws (the headings a range allows, every bearing of the fan's arc; PlaceInitial), so a narrow
// heading range near a wall is not refused for starts it cannot draw.
void CheckStartsInsideArena(const MapReader& init, const Scenario& s) {
  const InitialGeometry& g = s.init;
  const double A = s.arena_half_width_m;
  constexpr double kHalfPi = 0.5 * 3.14159265358979323846;
  const double h_lo = g.evader_heading_deg.first * kDeg, h_hi = g.evader_heading_deg.second * kDeg;
  // Axis 0 (x) goes with cos of a bearing, axis 1 (y) with sin; the evaders' lateral offset is along the
  // heading's normal (-sin, cos).
  CosBounds heading[2];
  heading[0].Add(h_lo, h_hi);
  heading[1].Add(h_lo - kHalfPi, h_hi - kHalfPi);
  const double lateral = 0.5 * (s.num_evaders - 1) * g.evader_spacing_m;  // the evaders' centroid is the centre's
  const MapReader ev = init.Map("evaders");
  for (int k = 0; k < 2; ++k) {
    const double reach = std::fabs(g.evader_center_m[k]) + g.evader_jitter_m[k] + lateral * heading[1 - k].MaxAbs();
    if (!(reach < A))
      ev.Fail("spacing_m", g.evader_spacing_m,
              "the evaders' starts (center_m +- jitter_m +- (evaders - 1)/2 x spacing_m across their heading, up to " +
                  Fmt(reach) + " m from the middle) must lie inside the arena (|x|, |y| < arena.half_width_m = " +
                  Fmt(A) + ")");
  }
  // The pursuers' bearings from the evaders' centroid: the fan's arc around each placement's side, or any.
  CosBounds bearing[2];
  if (g.formation == Formation::kFan) {
    // A team of one has no spread: its pursuer flies at the placement's bearing (PlaceInitial).
    const double half = s.num_pursuers > 1 ? 0.5 * g.fan_spread_deg * kDeg : 0.0;
    for (const std::string& place : g.fan_placements) {
      const double off = place == "behind" ? 2 * kHalfPi : 0.0;
      bearing[0].Add(h_lo + off - half, h_hi + off + half);
      bearing[1].Add(h_lo + off - half - kHalfPi, h_hi + off + half - kHalfPi);
    }
  } else {
    bearing[0].Add(0, 8 * kHalfPi);  // any bearing (a polygon turned at random)
    bearing[1].Add(0, 8 * kHalfPi);
  }
  const MapReader pu = init.Map("pursuers");
  const double d_max = g.distance_m.second * s.randomize.pursuer_distance_scale.second;
  const double scale = s.randomize.pursuer_distance_scale.second;
  for (int k = 0; k < 2; ++k) {
    const CosBounds& b = bearing[k];
    const double slack = g.evader_jitter_m[k] + g.position_jitter_m;
    // Bearings pointing away from a side bound it at distance 0, not at distance_m's min: the training
    // curriculum (curriculum.start_fraction) and a randomized scale shorten the distances.
    const double hi = g.evader_center_m[k] + slack + (b.hi > 0 ? d_max * b.hi : 0.0);
    const double lo = g.evader_center_m[k] - slack + (b.lo < 0 ? d_max * b.lo : 0.0);
    const double reach = std::max(std::fabs(hi), std::fabs(lo));
    if (!(hi < A && lo > -A))
      pu.Fail("distance_m", g.distance_m.second,
              "the farthest pursuer start (the evaders' center_m +- jitter_m, then distance_m" +
                  std::string(scale != 1 ? " x randomize.pursuer_distance_scale" : "") +
                  " along the formation's bearings + position_jitter_m: up to " + Fmt(reach) +
                  " m from the middle) must lie inside the arena (|x|, |y| < arena.half_width_m = " + Fmt(A) + ")");
  }
  const double lo = g.evader_center_m[2] - g.evader_jitter_m[2] + g.altitude_offset_m.first;
  const double hi = g.evader_center_m[2] + g.evader_jitter_m[2] + g.altitude_offset_m.second;
  if (!(lo > s.altitude_floor_m && hi < s.arena_ceiling_m))
    pu.Fail("altitude_offset_m", "[" + Fmt(g.altitude_offset_m.first) + ", " + Fmt(g.altitude_offset_m.second) + "]",
            "the pursuers' start altitudes (the evaders' center_m altitude +- jitter_m, plus altitude_offset_m: " +
                Fmt(lo) + " to " + Fmt(hi) + " m) must lie strictly between arena.altitude_floor_m (" +
                Fmt(s.altitude_floor_m) + ") and arena.ceiling_m (" + Fmt(s.arena_ceiling_m) + ")");
}

Scenario Read(const MapReader& root) {
  Scenario s;
  s.source_path = root.file();
  s.name = root.String("name");
  if (const std::string why = NameProblem(s.name); !why.empty()) root.Fail("name", "", why);
  s.description = root.String("description", "");

  const MapReader teams = root.Map("teams");
  s.num_pursuers = teams.Int("pursuers");
  if (s.num_pursuers < 1 || s.num_pursuers > 16) teams.Fail("pursuers", s.num_pursuers, "must be in [1, 16]");
  s.num_evaders = teams.Int("evaders");
  if (s.num_evaders < 1 || s.num_evaders > 8) teams.Fail("evaders", s.num_evaders, "must be in [1, 8]");
  teams.CheckNoUnknownKeys();

  const MapReader time = root.Map("time");
  s.dt_s = time.InRange("dt_s", 1e-4, 1.0);
  s.decision_interval_s = time.Positive("decision_interval_s");
  if (!(s.decision_interval_s > s.dt_s))
    time.Fail("decision_interval_s", s.decision_interval_s, "must be > dt_s (" + Fmt(s.dt_s) + ")");
  const double ratio = s.decision_interval_s / s.dt_s;
  if (std::fabs(ratio - std::round(ratio)) > 1e-6)
    time.Fail("decision_interval_s", s.decision_interval_s, "must be an integer multiple of dt_s (" + Fmt(s.dt_s) + ")");
  s.time_limit_s = time.Positive("time_limit_s");
  if (!(s.time_limit_s >= s.decision_interval_s) || s.time_limit_s > 36000)
    time.Fail("time_limit_s", s.time_limit_s, "must be in [decision_interval_s, 36000]");
  time.CheckNoUnknownKeys();

  const MapReader rules = root.Map("rules");
  s.capture_radius_m = rules.Positive("capture_radius_m");
  s.collision_radius_m = rules.InRange("collision_radius_m", 0, 1e4);
  s.remove_collided = rules.Bool("remove_collided");
  rules.CheckNoUnknownKeys();

  const MapReader arena = root.Map("arena");
  // Bounds no arena needs more than (a 2000 km square, altitudes within 100 km): beyond them positions lose
  // the float precision the observation keeps.
  s.arena_half_width_m = arena.InRange("half_width_m", 1, 1e6);
  s.altitude_floor_m = arena.InRange("altitude_floor_m", -1e5, 1e5);
  s.arena_ceiling_m = arena.InRange("ceiling_m", -1e5, 1e5);
  if (!(s.arena_ceiling_m >= s.altitude_floor_m + 100))
    arena.Fail("ceiling_m", s.arena_ceiling_m, "must be >= altitude_floor_m + 100 (" + Fmt(s.altitude_floor_m + 100) +
                                                   "; pursuer starts are kept 50 m from the floor and the ceiling)");
  arena.CheckNoUnknownKeys();

  s.pursuer_type = ReadUavType(root.Map("pursuer_type"));
  s.evader_type = ReadUavType(root.Map("evader_type"));

  const MapReader ap = root.Map("autopilot");
  s.autopilot_turn_gain_ps = ap.InRange("turn_gain_ps", 0.01, 100);
  s.autopilot_speed_gain_ps = ap.InRange("speed_gain_ps", 0.01, 100);
  ap.CheckNoUnknownKeys();

  // Initial geometry.
  const MapReader init = root.Map("initial");
  {
    const MapReader ev = init.Map("evaders");
    const auto c = ev.Doubles("center_m", 3);
    const auto j = ev.Doubles("jitter_m", 3);
    for (int k = 0; k < 3; ++k) {
      s.init.evader_center_m[k] = c[k];
      if (!(j[k] >= 0)) ev.Fail("jitter_m", j[k], "every component must be >= 0");
      s.init.evader_jitter_m[k] = j[k];
    }
    for (int k = 0; k < 2; ++k)
      if (!(std::fabs(c[k]) + j[k] < s.arena_half_width_m))
        ev.Fail("center_m", c[k], "x and y +- jitter must lie inside the arena (|.| < arena.half_width_m = " +
                                      Fmt(s.arena_half_width_m) + ")");
    if (c[2] - j[2] <= s.altitude_floor_m || c[2] + j[2] >= s.arena_ceiling_m)
      ev.Fail("center_m", c[2], "altitude +- jitter must lie strictly between arena.altitude_floor_m and arena.ceiling_m");
    s.init.evader_spacing_m = ev.InRange("spacing_m", 0, 1e5);
    s.init.evader_heading_deg = ReadRange(ev, "heading_deg", -360, 360);
    s.init.evader_speed_mps = ReadRange(ev, "speed_mps", s.evader_type.min_speed_mps, s.evader_type.max_speed_mps);
    ev.CheckNoUnknownKeys();
  }
  {
    const MapReader pu = init.Map("pursuers");
    const std::string f = pu.Enum("formation", {"fan", "polygon"});
    s.init.formation = f == "fan" ? Formation::kFan : Formation::kPolygon;
    if (s.init.formation == Formation::kFan) {
      s.init.fan_placements = pu.Strings("fan_placements");
      for (const auto& p : s.init.fan_placements)
        if (p != "ahead" && p != "behind") pu.Fail("fan_placements", p, "each entry must be 'ahead' or 'behind'");
      s.init.fan_spread_deg = pu.InRange("fan_spread_deg", 0, 359);
    }
    s.init.distance_m = ReadRange(pu, "distance_m", 0, 1e6);
    if (s.init.distance_m.first <= s.capture_radius_m)
      pu.Fail("distance_m", s.init.distance_m.first, "minimum must be > rules.capture_radius_m (" + Fmt(s.capture_radius_m) + ")");
    s.init.altitude_offset_m = ReadRange(pu, "altitude_offset_m", -1e5, 1e5);
    s.init.position_jitter_m = pu.InRange("position_jitter_m", 0, 1e5);
    s.init.heading_jitter_deg = ReadRange(pu, "heading_jitter_deg", -180, 180);
    s.init.pursuer_speed_mps = ReadRange(pu, "speed_mps", s.pursuer_type.min_speed_mps, s.pursuer_type.max_speed_mps);
    pu.CheckNoUnknownKeys();
  }
  init.CheckNoUnknownKeys();

  // The evaders' threat table.
  const MapReader ep = root.Map("evader_policy");
  s.evader_wall_margin_m = ep.InRange("wall_margin_m", 0, 1e5);
  if (ep.Has("model")) {
    const std::string model = ep.Enum("model", {"threat_table", "gap_seeking", "learned"});
    s.evader_model = model == "gap_seeking" ? EvaderModelKind::kGapSeeking
                     : model == "learned"   ? EvaderModelKind::kLearned
                                            : EvaderModelKind::kThreatTable;
  }
  if (s.evader_model == EvaderModelKind::kLearned) {
    if (!ep.Has("weights"))
      ep.Fail("model", "learned", "needs evader_policy.weights: an evader file (uavpursuit train-evader)");
    s.evader_weights_path = ResolveBeside(ep.String("weights"), root.file());
    try {
      s.evader_net = std::make_shared<const EvaderNet>(LoadEvaderFile(s.evader_weights_path));
    } catch (const InputError& e) {
      throw InputError(root.file() + ": " + ep.KeyPath("weights") + ": " + e.what());
    }
  } else if (ep.Has("weights")) {
    ep.Fail("weights", ep.String("weights"), "only for model: learned");
  }
  s.evader_gap_radius_m = ep.InRange("gap_radius_m", 1, 1e6, s.evader_gap_radius_m);
  const auto levels = ep.MapList("levels");
  double prev = 0;
  for (size_t i = 0; i < levels.size(); ++i) {
    const MapReader& l = levels[i];
    ThreatLevel t;
    t.name = l.String("name");
    if (const std::string why = NameProblem(t.name); !why.empty()) l.Fail("name", "", why);
    for (const ThreatLevel& before : s.threat_levels)
      if (before.name == t.name) l.Fail("name", t.name, "another level has this name (a level's name tells it apart)");
    t.below_m = l.Double("below_m");
    if (!(t.below_m > prev)) l.Fail("below_m", t.below_m, "must be > 0 and > the previous level's below_m (" + Fmt(prev) + ")");
    prev = t.below_m;
    t.heading = ReadHeading(l);
    t.vertical = ReadVertical(l);
    t.gamma_deg = l.InRange("gamma_deg", 0, s.evader_type.max_gamma_rad / kDeg);
    t.speed_mps = l.InRange("speed_mps", s.evader_type.min_speed_mps, s.evader_type.max_speed_mps);
    t.max_nz = l.InRange("max_nz", 1.0, s.evader_type.max_nz);
    t.break_offset_deg = l.InRange("break_offset_deg", 0, 180, 90);
    l.CheckNoUnknownKeys();
    s.threat_levels.push_back(t);
  }
  if (std::isfinite(s.threat_levels.back().below_m))
    levels.back().Fail("below_m", s.threat_levels.back().below_m, "the last level must have below_m: .inf (it covers every distance)");
  ep.CheckNoUnknownKeys();

  if (root.Has("comms")) s.comms = ReadCommsConfig(root.Map("comms"));
  if (root.Has("randomize")) s.randomize = ReadRandomization(root.Map("randomize"), s);
  CheckStartsInsideArena(init, s);

  root.CheckNoUnknownKeys();
  // What the file says, not how: comments, spacing and key order do not count; a learned evader's weights do.
  std::string content = config::CanonicalYaml(root.node());
  if (s.evader_model == EvaderModelKind::kLearned) content += "\nevader_weights " + EvaderNetDigest(*s.evader_net);
  s.content_digest = kContentDigestVersion + Sha256Hex(content);
  return s;
}

}  // namespace

sim::UavType ScaledEvaderType(const Scenario& sc, const EpisodeDraw& d) {
  sim::UavType t = sc.evader_type;
  t.min_speed_mps *= d.evader_speed_scale;
  t.max_speed_mps *= d.evader_speed_scale;
  t.max_nz *= d.evader_agility_scale;
  t.max_bank_rate_rps *= d.evader_agility_scale;
  return t;
}

const char* ToString(EvaderModelKind k) {
  switch (k) {
    case EvaderModelKind::kThreatTable: return "threat_table";
    case EvaderModelKind::kGapSeeking: return "gap_seeking";
    case EvaderModelKind::kLearned: return "learned";
  }
  return "?";
}

const char* ToString(HeadingRule r) {
  switch (r) {
    case HeadingRule::kKeep: return "keep course";
    case HeadingRule::kFlee: return "turn away from line of sight";
    case HeadingRule::kBreak: return "break turn";
  }
  return "?";
}
const char* ToString(VerticalRule r) {
  switch (r) {
    case VerticalRule::kLevel: return "level off";
    case VerticalRule::kHold: return "hold flight-path angle";
    case VerticalRule::kAway: return "climb/dive away from pursuer";
    case VerticalRule::kClimb: return "climb";
    case VerticalRule::kDive: return "dive";
  }
  return "?";
}

bool SameContent(const std::string& recorded, const std::string& now) {
  const size_t n = std::strlen(kContentDigestVersion);
  return recorded == now || recorded.compare(0, n, kContentDigestVersion) != 0;
}

std::string EffectiveEvader(const Scenario& sc) {
  return std::string(ToString(sc.evader_model)) + (sc.evader_net ? " " + EvaderNetDigest(*sc.evader_net) : "");
}

std::string FlownDigest(const Scenario& sc, const std::string& file_channel, const std::string& file_evader) {
  const std::string channel = CommsToYaml(sc.comms), evader = EffectiveEvader(sc);
  if (channel == file_channel && evader == file_evader) return sc.content_digest;
  return kContentDigestVersion + Sha256Hex(sc.content_digest + "\nevader " + evader + "\ncomms " + channel);
}

std::string EvaderNetDigest(const EvaderNet& net) {
  std::string text = "hidden " + std::to_string(net.hidden);
  for (const double w : net.w) text += " " + config::FmtExact(w);
  return Sha256Hex(text);
}

std::string ContentFiles(const Scenario& sc) {
  if (sc.evader_model != EvaderModelKind::kLearned) return sc.source_path;
  return sc.source_path + " (or its evader weights " + sc.evader_weights_path + ")";
}

Scenario LoadScenario(const std::string& path) { return Read(config::LoadYamlFile(path)); }
Scenario ParseScenario(const std::string& yaml_text, const std::string& label) {
  return Read(config::ParseYaml(yaml_text, label));
}

}  // namespace uavpursuit::env
