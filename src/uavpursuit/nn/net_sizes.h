// Network sizes shared by every learner (no LibTorch dependency, so configs can include it cheaply).
#pragma once

namespace uavpursuit::nn {

/// Sizes of the networks of a learner (saved in checkpoints and policy headers).
struct NetSizes {
  int hidden = 64;      ///< MLP width
  int gru_hidden = 32;  ///< BiGRU hidden size per direction
};

}  // namespace uavpursuit::nn
