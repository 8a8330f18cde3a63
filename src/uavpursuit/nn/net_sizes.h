// Network sizes shared by every learner (no LibTorch dependency, so configs can include it cheaply).
#pragma once

#include <string>

namespace uavpursuit::nn {

/// The BRNN-RL actor's communication layer (training-config key comm_layer; policy-file header key of the
/// same name, absent = bigru): the BiGRU over the pursuers (the paper), CommNet-style mean pooling of the
/// teammates' encodings, or none (each pursuer alone: no teammate information). The critic keeps its BiGRU.
enum class CommLayer { kBiGru, kMean, kNone };

inline const char* CommLayerName(CommLayer c) {
  return c == CommLayer::kMean ? "mean" : c == CommLayer::kNone ? "none" : "bigru";
}
/// false if `name` is not one of bigru, mean, none.
inline bool ParseCommLayer(const std::string& name, CommLayer* out) {
  for (CommLayer c : {CommLayer::kBiGru, CommLayer::kMean, CommLayer::kNone}) {
    if (name == CommLayerName(c)) {
      *out = c;
      return true;
    }
  }
  return false;
}

/// Sizes (and the communication layer) of the networks of a learner (saved in checkpoints and policy headers).
struct NetSizes {
  int hidden = 64;      ///< MLP width
  int gru_hidden = 32;  ///< BiGRU hidden size per direction (and the width of every communication layer's output / 2)
  CommLayer comm = CommLayer::kBiGru;  ///< the BRNN-RL actor's communication layer (MADDPG has none)
};

}  // namespace uavpursuit::nn
