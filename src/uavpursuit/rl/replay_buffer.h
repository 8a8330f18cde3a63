// Uniform experience replay over joint multi-pursuer transitions, stored in flat preallocated tensors.
// Sampling draws indices from the buffer's own seeded Rng (no torch randomness), so a seed and the insertion
// history fix every batch; the Rng state and the contents go into checkpoints.
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/spaces.h"

namespace uavpursuit::rl {

/// One sampled minibatch. Shapes: obs/next_obs [B, N, D], act [B, N, 3], rew [B, N], terminated [B]; with held
/// messages (ReplayBuffer::KeepMessages) also msgs [B, N, N, L] and mask [B, N, N], else undefined.
struct Batch {
  torch::Tensor obs, act, rew, next_obs, terminated;
  torch::Tensor msgs, mask;
};

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int num_pursuers, int obs_dim, uint64_t seed);
  /// Also keeps, per transition, the messages each pursuer held when it acted: msgs [N, N, local_dim] (receiver,
  /// sender, the sender's local observation as held) and mask [N, N] (1 = held), env::PursuitEnv::
  /// ReceivedMessages' layout. Call before the first Add. Costs N * N * (local_dim + 1) floats per transition.
  void KeepMessages(int local_dim);
  bool keeps_messages() const { return msg_dim_ > 0; }

  /// Appends `n` transitions from flat arrays: obs/next_obs [n, N, D], act [n, N, 3], rew [n, N],
  /// terminated [n] (1 = no bootstrap). Overwrites the oldest entries when full.
  /// msgs [n, N, N, L] and mask [n, N, N]: required when keeps_messages(), ignored otherwise.
  void Add(int n, const float* obs, const float* act, const float* rew, const float* next_obs,
           const float* terminated, const float* msgs = nullptr, const float* mask = nullptr);
  /// Uniform sample of `batch` transitions (with replacement). Requires size() >= 1.
  Batch Sample(int batch);
  /// The index sequence Sample would use (advances the Rng identically); for tests.
  std::vector<int64_t> SampleIndices(int batch);

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

  /// Checkpoint: contents [0, size) plus head and size (the Rng state is saved by the caller via rng()).
  void Save(torch::serialize::OutputArchive& a) const;
  /// Restores what Save wrote; throws InputError if shapes disagree with this buffer.
  void Load(torch::serialize::InputArchive& a, const std::string& what);

 private:
  /// Floats per row of the tensors the constructor allocates (obs, next_obs, actions, rewards, done).
  double FloatsPerRow() const { return 2.0 * n_p_ * obs_dim_ + n_p_ * (env::kActionDim + 1) + 1; }
  int capacity_, n_p_, obs_dim_;
  int msg_dim_ = 0;  // local_dim when keeping messages, else 0
  int head_ = 0, size_ = 0;
  Rng rng_;
  torch::Tensor obs_, act_, rew_, next_obs_, term_;  // [C, N, D], [C, N, 3], [C, N], [C, N, D], [C]
  torch::Tensor msgs_, mask_;                        // [C, N, N, L], [C, N, N] (KeepMessages only)
};

}  // namespace uavpursuit::rl
