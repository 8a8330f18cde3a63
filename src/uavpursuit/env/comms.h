// The communication channel between pursuers (docs/design.md "Communication"): what each pursuer holds of
// its teammates when links drop packets, lag or run out of range.
//
// Every decision, each active pursuer broadcasts one message: its local observation (own block + evader
// blocks, env/spaces.h LocalObservationDim floats) stamped with the decision it was sent at. Each directed link
// sender -> receiver delivers it or not (i.i.d. or Gilbert-Elliott loss, range), after a latency of k decisions
// (fixed or drawn per message). A receiver keeps, per teammate, the newest message that reached it; it uses it
// while its age is at most max_age_s (fallback `last`) or only in the decision it arrived (fallback `none`).
// Teammate information anywhere -- the teammate blocks of an observation, the BRNN-RL actor's communication
// layer, a cooperative rule's picture of its team -- comes from these held messages; own-ship and evader
// sensing do not go through the channel.
//
// A scenario without a `comms:` section has the perfect channel of the paper (CommsConfig::enabled = false):
// no channel state, every teammate's true current state, results bit-identical to the versions before the
// channel existed. Every draw comes from the env's channel stream, seeded from the episode seed: the same seed
// gives the same losses whatever the thread count.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::config {
class MapReader;
}

namespace uavpursuit::env {

enum class CommsFallback { kLast, kNone };

/// The `comms:` section of a scenario (every key optional):
///   loss: 0.2                  i.i.d. loss probability per link per message
///   burst: {p_good_bad: 0.05, p_bad_good: 0.3, loss_good: 0, loss_bad: 0.9}   Gilbert-Elliott loss (replaces
///                              `loss`): per link a two-state Markov chain stepped once per decision
///   latency_s: 0.5 | [0.25, 0.75]   delivery delay, rounded to whole decisions (a range: uniform per message)
///   range_m: 1000              no link beyond this distance at sending time (.inf: unlimited)
///   fallback: last | none      what a receiver uses when nothing arrives this decision
///   max_age_s: 2               `last`: a held message older than this is dropped
struct CommsConfig {
  bool enabled = false;  ///< false: the perfect, implicit channel (no `comms:` section)
  double loss = 0;
  bool bursty = false;
  double p_good_bad = 0, p_bad_good = 1, loss_good = 0, loss_bad = 1;
  std::pair<double, double> latency_s{0, 0};
  double range_m = std::numeric_limits<double>::infinity();
  CommsFallback fallback = CommsFallback::kLast;
  double max_age_s = 2.0;

  /// Latency bounds in decisions (rounded to the nearest whole decision).
  int MinLatency(double decision_interval_s) const;
  int MaxLatency(double decision_interval_s) const;
  /// One line for reports: "loss 20 %, latency 0.5 s, range 1000 m, fallback last (max age 2 s)"; "perfect".
  std::string Describe() const;
};

/// Reads a `comms:` map; InputError "<label>: comms.<key>: <rule>" on an unknown key or a value outside its
/// range (probabilities in [0, 1], latency and range >= 0, latency lo <= hi). The result has enabled = true.
/// `base` supplies the values of absent keys (command-line overrides merge over the scenario's section).
CommsConfig ReadCommsConfig(const config::MapReader& m, const CommsConfig& base = {});

/// Parses a command-line channel override: "perfect" (the implicit channel), or a YAML flow map merged over
/// `base` key by key ("{loss: 0.2, latency_s: 0.5}"; the braces may be left out: "loss: 0.2, range_m: 1000").
/// Errors: InputError "<label>: comms.<key>: <rule>".
CommsConfig ParseCommsOverride(const std::string& text, const CommsConfig& base, const std::string& label);

/// YAML flow-map text of a config ("perfect" when disabled): round-trips through ParseCommsOverride.
/// `exact` false: numbers at 6 significant digits, as written before (to recognise such records).
std::string CommsToYaml(const CommsConfig& c, bool exact = true);

/// One message as a receiver holds it.
struct HeldMessage {
  int sent = -1;           ///< decision it was sent at; -1: nothing held
  sim::UavState uav;       ///< the sender's state at sending (what its own block encodes, in full precision)
};

/// Per-env channel state: part of EnvState (copied with it, saved in training checkpoints).
struct CommState {
  int num_pursuers = 0, local_dim = 0, depth = 1;  ///< depth = max latency + 1 (history ring length)
  Rng rng;                                         ///< the channel stream of this episode
  // Sender history ring, slot = decision % depth: state, local observation, sending decision.
  std::vector<sim::UavState> hist_uav;   ///< [depth * N]
  std::vector<float> hist_local;         ///< [depth * N * L]
  std::vector<int> hist_sent;            ///< [depth]
  std::vector<int> arrival;              ///< [N * N * depth]: link (s * N + r), ring slot -> arrival decision, -1 none
  std::vector<uint8_t> bad;              ///< [N * N] Gilbert-Elliott state per link (1 = bad)
  std::vector<HeldMessage> held;         ///< [N * N] link s -> r: index r * N + s
  std::vector<float> held_local;         ///< [N * N * L], same indexing
  std::vector<int> arrived_at;           ///< [N * N] decision the held message arrived
  int now = -1;                          ///< decision of the last exchange

  /// The held message of `sender` at `receiver` if usable now under `cfg` (age limit, fallback), else nullptr.
  const HeldMessage* Usable(const CommsConfig& cfg, double decision_interval_s, int receiver, int sender) const;
  /// Its local observation (L floats); valid when Usable() is not nullptr.
  const float* HeldLocal(int receiver, int sender) const {
    return held_local.data() + (static_cast<size_t>(receiver) * num_pursuers + sender) * local_dim;
  }
  /// Age in decisions of a usable message.
  int Age(int receiver, int sender) const { return now - held[static_cast<size_t>(receiver) * num_pursuers + sender].sent; }
};

/// Fraction written into a teammate block's kRelPresent for a message `age_s` old: 1 / (1 + age_s).
inline float Freshness(double age_s) { return static_cast<float>(1.0 / (1.0 + age_s)); }

}  // namespace uavpursuit::env
