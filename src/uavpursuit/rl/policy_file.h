// Trained-policy files (DIR/policy.pt): a torch archive holding a JSON header (format, algo, scenario,
// N_p, N_e, obs dim, network sizes) and the actor weights. LoadPolicyFile validates the header against the
// scenario and returns a deterministic batched PursuerPolicy. The file ends in a checksum footer
// (common/integrity.h), verified on every read; a file beside a manifest.json that records its SHA-256
// (the shipped models/) is checked against it too.
#pragma once

#include <memory>
#include <string>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/nn/net_sizes.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace torch::nn {
class Module;
}

namespace uavpursuit::rl {

/// What a policy file declares about itself.
struct PolicyHeader {
  std::string algo;      ///< the registered learned method that trained it (policy/registry.h)
  std::string scenario;  ///< scenario name it was trained on (provenance; not checked on load)
  int num_pursuers = 0, num_evaders = 0, obs_dim = 0;
  nn::NetSizes net;
  /// The actor's output is a residual on the heuristic's action (TrainConfig::residual_on_heuristic).
  bool residual_on_heuristic = false;
  /// ... or on the intercept command (TrainConfig::residual_on_intercept).
  bool residual_on_intercept = false;
  /// ... or on any state rule by spec (TrainConfig::residual_on, policy/residual.h), with the actor's weight.
  std::string residual_on = "";
  double residual_scale = 1.0;
};

/// The rule a policy's actions are residual on ("heuristic", "intercept", residual_on's spec), or "".
std::string ResidualRuleSpec(const PolicyHeader& h);

/// Writes `actor` (a BrnnActor or MaddpgActor matching `header`) atomically to `path`.
void SavePolicyFile(const std::string& path, const PolicyHeader& header, torch::nn::Module& actor);

/// Loads a policy file for scenario `sc`. What must match is the per-agent layout, not the scenario: the number
/// of evaders (the local observation, own + evader blocks) always; the number of pursuers only for a method
/// that is not team-size independent (MADDPG's networks are sized for N; BRNN-RL runs on any N). The header's
/// `scenario` records where it was trained. Missing/corrupt file (a checksum or manifest mismatch: "<path>:
/// corrupted ..."), unknown algo or a layout mismatch -> InputError("<path>: <key>: <reason>"). A file from
/// before checksums loads with a one-line warning.
std::unique_ptr<policy::PursuerPolicy> LoadPolicyFile(const std::string& path, const env::Scenario& sc);

/// Reads only the header (same errors as LoadPolicyFile for missing/corrupt files).
PolicyHeader ReadPolicyHeader(const std::string& path);

}  // namespace uavpursuit::rl
