// A pursuit-evasion scenario: teams, UAV types, initial geometry, rules, the evader's threat table.
// Scenarios are data (scenarios/*.yaml); LoadScenario validates every key (docs/design.md "Scenario files").
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/env/comms.h"
#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::env {

using Range = std::pair<double, double>;  ///< [lo, hi], drawn uniformly per episode

/// Heading rule of one evader threat level.
enum class HeadingRule { kKeep, kFlee, kBreak };
/// Vertical rule of one evader threat level.
enum class VerticalRule { kLevel, kHold, kAway, kClimb, kDive };

/// One row of the evader's threat table (the project's Table 1).
struct ThreatLevel {
  std::string name;
  double below_m = 1e300;          ///< level applies when d < below_m (and d >= the previous level's below_m)
  HeadingRule heading = HeadingRule::kKeep;
  VerticalRule vertical = VerticalRule::kLevel;
  double gamma_deg = 0;            ///< magnitude of the climb/dive for kAway/kClimb/kDive (deg)
  double speed_mps = 50;           ///< commanded speed (m/s), clamped to the evader type
  double max_nz = 2;               ///< overload cap for this level (g), <= the evader type's max_nz
  double break_offset_deg = 90;    ///< kBreak: heading offset from the line of sight away from the pursuer (deg)
};

/// Which scripted model flies the evaders (`evader_policy.model`, env/evader.h).
enum class EvaderModelKind { kThreatTable, kGapSeeking, kLearned };

struct EvaderNet;  // env/learned_evader.h

/// Initial formation of the pursuers around the evaders' centroid.
enum class Formation { kFan, kPolygon };

struct InitialGeometry {
  // Evaders: evader j starts at evader_center_m + j * evader_spacing_m (along the evaders' common heading's
  // normal) + uniform jitter.
  double evader_center_m[3] = {0, 0, 1000};
  double evader_jitter_m[3] = {200, 200, 100};
  double evader_spacing_m = 0;         ///< lateral spacing between evaders (m)
  Range evader_heading_deg{-180, 180};
  Range evader_speed_mps{50, 60};
  // Pursuers.
  Formation formation = Formation::kFan;
  std::vector<std::string> fan_placements{"ahead", "behind"};  ///< fan: one chosen uniformly per episode
  double fan_spread_deg = 60;          ///< fan: angular width of the arc holding the pursuers (deg)
  Range distance_m{1500, 2500};        ///< distance from the evaders' centroid to each pursuer (m)
  Range altitude_offset_m{-100, 100};  ///< pursuer altitude relative to the centroid (m)
  double position_jitter_m = 50;       ///< per-pursuer horizontal jitter (m)
  Range heading_jitter_deg{-15, 15};   ///< pursuer heading relative to pointing at the centroid (deg)
  Range pursuer_speed_mps{60, 70};
};

/// Domain randomization (`randomize:` in the scenario; docs/design.md "Domain randomization"): per-episode scale
/// factors, each drawn uniformly from its [lo, hi] once per episode from the episode seed's own stream
/// (DeriveSeed(seed, kRandomizeStream) in PursuitEnv::Reset). Absent (enabled = false): no draw, every scale 1,
/// trajectories bitwise those of the file without the section.
struct Randomization {
  bool enabled = false;
  Range evader_speed_scale{1, 1};      ///< evader type min/max speed, the levels' speed_mps, initial speed
  Range evader_agility_scale{1, 1};    ///< evader type max_nz and max bank rate, the levels' max_nz caps
  Range pursuer_distance_scale{1, 1};  ///< initial distance of each pursuer from the evaders' centroid
  /// Team sizes (`pursuers: [2, 3, ...]`): the number of pursuers present, drawn uniformly from this set per
  /// episode; empty = the whole team (Scenario::num_pursuers) every episode. The env is built for
  /// num_pursuers (the largest); the others are absent (env::Status::kAbsent) for the episode. A K-pursuer
  /// episode is the one the scenario with `teams.pursuers: K` flies from the same seed, bit for bit.
  std::vector<int> pursuers;
};

/// The scale factors one episode drew (all 1 without randomization); EnvState::draw.
struct EpisodeDraw {
  double evader_speed_scale = 1;
  double evader_agility_scale = 1;
  double pursuer_distance_scale = 1;
  int pursuers = 0;  ///< pursuers present this episode (Randomization::pursuers); 0 = the whole team
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;  ///< file it was loaded from (for messages)
  /// SHA-256 (hex) of the file's content (config::CanonicalYaml: comments, spacing and key order do not count)
  /// and, for a learned evader, of its weights file. A run records it: `train --resume` and an experiment's
  /// re-run refuse a scenario edited since (a robustness cell is evaluated again).
  std::string content_digest;
  int num_pursuers = 3;
  int num_evaders = 1;
  sim::UavType pursuer_type;
  sim::UavType evader_type;
  // Time.
  double dt_s = 0.05;                ///< integration step (s)
  double decision_interval_s = 0.25; ///< policy decision period (s), a multiple of dt_s
  double time_limit_s = 120;         ///< episode time limit (s); reaching it is a timeout
  // Rules.
  double capture_radius_m = 30;
  double collision_radius_m = 5;
  bool remove_collided = true;       ///< collided pursuers leave the game
  double altitude_floor_m = 0;       ///< ground: below it a UAV has crashed
  double arena_half_width_m = 6000;  ///< |x|,|y| bound the evaders stay inside; also the observation scale
  double arena_ceiling_m = 4000;     ///< altitude scale for observations and the evaders' ceiling
  // Evaders' threat table, ordered by ascending below_m; the last has below_m = inf.
  std::vector<ThreatLevel> threat_levels;
  double evader_wall_margin_m = 800;   ///< evaders steer back inside when closer than this to a wall/floor/ceiling
  /// `evader_policy.model: threat_table | gap_seeking | learned` (default threat_table, the paper's Table 1).
  EvaderModelKind evader_model = EvaderModelKind::kThreatTable;
  /// learned: the net of the evader file `evader_policy.weights` (relative to the scenario file's folder).
  std::shared_ptr<const EvaderNet> evader_net;
  std::string evader_weights_path;  ///< that file, as resolved (for messages and records)
  /// gap_seeking: pursuers within this distance are the threats whose angular gaps the evader flies into (m).
  double evader_gap_radius_m = 4000;
  // Initial conditions.
  InitialGeometry init;
  // Autopilot gains shared by every UAV.
  double autopilot_turn_gain_ps = 1.5;  ///< commanded turn rate per rad of direction error (1/s)
  double autopilot_speed_gain_ps = 0.5; ///< speed-hold gain (1/s)
  // The pursuers' communication channel (`comms:`; absent = the perfect channel, env/comms.h).
  CommsConfig comms;
  // Per-episode scale factors (`randomize:`; absent = none).
  Randomization randomize;

  int substeps() const { return static_cast<int>(decision_interval_s / dt_s + 0.5); }
  int max_decisions() const { return static_cast<int>(time_limit_s / decision_interval_s + 0.5); }
};

/// content_digest's form: "c1-<SHA-256 hex>". A digest recorded in another form (an earlier or later
/// definition) says nothing about this one: SameContent takes it, like no record, as not checkable.
inline constexpr char kContentDigestVersion[] = "c1-";
/// Whether a recorded digest allows `now`: equal, or not of this version (empty, older) — only a digest of
/// this version that differs is an edit.
bool SameContent(const std::string& recorded, const std::string& now);
/// The digest of a learned evader's net (its hidden size and weights; not the file's provenance fields).
std::string EvaderNetDigest(const EvaderNet& net);

/// The files content_digest covers, for messages: "<source_path>", or "<source_path> (or its evader weights
/// <file>)" for a learned evader.
std::string ContentFiles(const Scenario& sc);

/// The evader a scenario flies, by what it is: its model, and a learned one's net (EvaderNetDigest).
std::string EffectiveEvader(const Scenario& sc);

/// The content digest of what an evaluation flew: `sc.content_digest` when its channel and evader are the
/// file's (`file_channel`: CommsToYaml of the file's channel, `file_evader`: EffectiveEvader of the file's),
/// else a digest of that content with the channel and evader that replaced them (`eval --comms / --evader`,
/// the Python API's comms=), so that episodes files of two channels are told apart.
std::string FlownDigest(const Scenario& sc, const std::string& file_channel, const std::string& file_evader);

/// Loads and validates a scenario file. Throws InputError("<file>: <key>: <rule>") on any problem.
Scenario LoadScenario(const std::string& path);
/// Same, from YAML text (tests).
Scenario ParseScenario(const std::string& yaml_text, const std::string& label);

/// The evader type of an episode with scale factors `d`: min/max speed times the speed scale, max_nz and the
/// max bank rate times the agility scale (the other limits unchanged). `d` all 1 returns sc.evader_type exactly.
sim::UavType ScaledEvaderType(const Scenario& sc, const EpisodeDraw& d);

/// `evader_policy.model`'s name of an evader model kind: threat_table, gap_seeking, learned.
const char* ToString(EvaderModelKind k);

/// Name of the heading/vertical rule for Table 1 printing.
const char* ToString(HeadingRule r);
const char* ToString(VerticalRule r);

}  // namespace uavpursuit::env
