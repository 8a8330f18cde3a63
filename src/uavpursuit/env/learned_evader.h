// A learned evader (docs/design.md "Evader models"): a small tanh MLP from the evader's view of the game to
// its heading, flight-path angle and speed, behind the EvaderModel interface. Its weights are data -- an
// evader file (JSON with a checksum, written by `uavpursuit train-evader`, study/evader_training.h) that a
// scenario names (`evader_policy: {model: learned, weights: FILE}`) -- so a learned evader runs wherever a
// scripted one does (eval, experiment, demo, robustness) against any pursuer method.
//
// Input (kLearnedEvaderInputs floats, team-size independent): the evader's own block (position x/A, y/A, altitude
// fraction, speed / pursuer top speed, flight-path angle / its limit, cos and sin of the heading) and, for the
// kLearnedEvaderThreats nearest live pursuers in order of distance, a block in the evader's heading frame (line of
// sight x, y, z, distance / (2 * largest initial distance), relative velocity x, y, z / pursuer top speed,
// present flag; zeros when fewer pursuers are alive). Output a in (-1, 1)^3: heading = the direction away from
// the nearest pursuer turned by a0 * 180 deg; flight-path angle = a1 * 0.9 * max_gamma; speed = the type's
// min + (a2 + 1) / 2 * (max - min) of this episode's evader type. The threat table still gives the level (for
// the records) and the wall, floor and ceiling handling (the same blending as the scripted models), so a
// learned evader cannot leave the arena or fly into the ground by its own choice.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "uavpursuit/env/evader.h"

namespace uavpursuit::env {

inline constexpr int kLearnedEvaderOwn = 7;
inline constexpr int kLearnedEvaderThreats = 3;
inline constexpr int kLearnedEvaderThreatBlock = 8;
inline constexpr int kLearnedEvaderInputs = kLearnedEvaderOwn + kLearnedEvaderThreats * kLearnedEvaderThreatBlock;
inline constexpr int kLearnedEvaderOutputs = 3;

/// The network: features -> hidden (tanh) -> 3 (tanh). Weights flat, row-major: W1 [hidden x F], b1 [hidden],
/// W2 [3 x hidden], b2 [3].
struct EvaderNet {
  int hidden = 16;
  std::vector<double> w;
  /// Number of weights of a net with `hidden` units.
  static int NumWeights(int hidden) {
    return hidden * kLearnedEvaderInputs + hidden + kLearnedEvaderOutputs * hidden + kLearnedEvaderOutputs;
  }
  /// a = net(f) for f [kLearnedEvaderInputs]; a [kLearnedEvaderOutputs].
  void Forward(const double* f, double* a) const;
};

/// What an evader file holds besides the weights (provenance, shown by eval and the report).
struct EvaderFileInfo {
  std::string trained_on;       ///< scenario name
  std::string trained_against;  ///< the pursuer method (rule spec or policy file)
  std::string command;          ///< the command line that wrote it
  std::string revision;         ///< build revision
};

/// Reads an evader file; InputError "<path>: ..." naming the key and the rule (or "corrupted" on a checksum
/// mismatch). `info` may be null.
EvaderNet LoadEvaderFile(const std::string& path, EvaderFileInfo* info = nullptr);
/// Writes one atomically with its checksum.
void SaveEvaderFile(const std::string& path, const EvaderNet& net, const EvaderFileInfo& info);

/// The features of evader `k` (an index into state.uav) as the learned evader sees them.
void LearnedEvaderFeatures(const Scenario& sc, const EnvState& state, int k, double* f);

/// Flies the scenario's evader net (Scenario::evader_net; an internal error without one).
class LearnedEvader final : public EvaderModel {
 public:
  sim::AutopilotCommand Command(const Scenario& sc, const EnvState& state, int k, int* level) const override;
};

}  // namespace uavpursuit::env
