// LibTorch modules of the learners: an MLP, a bidirectional GRU over the pursuer axis written from explicit
// gate math (batched matmuls; faster than torch::nn::GRU for tiny batches through the C++ frontend, and the
// sequence length N_p is just the loop count), the BRNN-RL (BiCNet-style) actor and critic, and the MADDPG
// per-pursuer actors and centralized critics.
//
// No torch randomness: parameters are initialised by InitParameters() from the project's Rng, so a seed
// fixes the initial weights bit for bit. Modules never read env internals; they see observation tensors only.
#pragma once

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/rng.h"
#include "uavpursuit/nn/net_sizes.h"
#include "uavpursuit/nn/threads.h"

namespace uavpursuit::nn {

/// Fully connected net: in -> hidden (ReLU) x layers -> out (no output activation).
class MlpImpl : public torch::nn::Module {
 public:
  /// `widths` = {in, h1, ..., out}; at least two entries. `output_layer`: name the last layer "out" so
  /// InitParameters gives it the small output range (heads), else it is initialised like a hidden layer.
  explicit MlpImpl(const std::vector<int>& widths, bool output_layer = true);
  /// x [..., in] -> [..., out]
  torch::Tensor forward(torch::Tensor x);

 private:
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(Mlp);

/// Bidirectional GRU over axis 1 (the pursuer axis), gates computed explicitly (PyTorch's GRU equations):
///   r = s(W_ir x + b_ir + W_hr h + b_hr), z = s(W_iz x + b_iz + W_hz h + b_hz),
///   n = tanh(W_in x + b_in + r * (W_hn h + b_hn)), h' = (1 - z) * n + z * h;  h_0 = 0.
class BiGruImpl : public torch::nn::Module {
 public:
  BiGruImpl(int input, int hidden);
  /// x [B, N, input] -> [B, N, 2 * hidden] (forward-direction state, then backward-direction state).
  torch::Tensor forward(torch::Tensor x);
  /// The same over the present steps only: mask [B, N] (1 = present, 0 = absent). An absent step leaves the
  /// hidden state unchanged, as if it were removed from the sequence; its output is the state carried past it.
  torch::Tensor forward(torch::Tensor x, torch::Tensor mask);
  /// One masked sequence per receiver, each read at the receiver's own position: x [B, N, N, input] (receiver,
  /// sender), mask [B, N, N] (diagonal 1) -> [B, N, 2 * hidden], entry [b][r] = forward(x[b][r], mask[b][r])
  /// at step r (to float rounding). The forward direction of receiver r stops at step r and the backward one
  /// starts there: N(N+1)/2 instead of N^2 receiver-steps per direction.
  torch::Tensor ForwardOwnPositions(torch::Tensor x, torch::Tensor mask);
  /// The same with x given as the senders' own inputs plus what differs from them: x[b][r][s] = own[b][s]
  /// where !differs[b][r][s], else the next row of x_diff (rows in (b, r, s) order). The input projections
  /// are computed once per distinct input (a receiver usually holds the sender's current message).
  /// own [B, N, input], differs [B, N, N] bool, x_diff [K, input] (K = differs.sum()), mask [B, N, N].
  torch::Tensor ForwardOwnPositions(const torch::Tensor& own, const torch::Tensor& differs,
                                    const torch::Tensor& x_diff, const torch::Tensor& mask);
  /// Every receiver holds the same picture of its teammates (`common` [B, N, input] with presence `mask`
  /// [B, N]: sender s's message as every receiver r != s holds it) and its own current input (`own`
  /// [B, N, input]) at its own position -> [B, N, 2 * hidden], to float rounding what ForwardOwnPositions gives
  /// on that picture. One BiGRU pass over the common picture plus one step per direction at each receiver's own
  /// position (the forward state before position r is shared by every receiver >= r, the backward one by every
  /// receiver <= r): about one pass's work instead of N(N+1)/2 receiver-steps per direction. `own` may be
  /// `common` itself (the perfect channel: its projections are computed once).
  torch::Tensor ForwardCommonPicture(const torch::Tensor& common, const torch::Tensor& mask, const torch::Tensor& own);
  /// ForwardOwnPositions computing each distinct state once, for acting (no grad: the states are written in
  /// place). `table` [T, input]: the distinct inputs; `ids` (B * N * N entries in (b, r, s) order): the row of
  /// `table` receiver r holds for sender s, or -1 when it holds none (never on the diagonal). Receivers of an
  /// env whose sequences agree up to a step (the same rows held, in sender order) share the state after it, and
  /// a step a receiver does not hold leaves its state, and so its sharing, as it was: a lossless env costs one
  /// pass, a common picture of the teammates about two, distinct pictures the N(N+1)/2 receiver-steps per
  /// direction of ForwardOwnPositions. Each state row gets ForwardOwnPositions' arithmetic on the same inputs
  /// (the same values to float rounding: gemm rounds differently on different row counts).
  torch::Tensor ForwardShared(const torch::Tensor& table, const std::vector<int64_t>& ids, int64_t B, int64_t N);
  /// Input projections by table row, for ForwardSharedRows: row id's forward / backward projection is the
  /// 3 * hidden contiguous floats at fw[id] / bw[id] (rows of float32 tables the caller keeps alive; several
  /// tables may serve one call, e.g. the current messages' projections and a cache's older ones).
  struct ProjectedRows {
    std::vector<const float*> fw, bw;
  };
  /// ForwardShared on inputs already projected (float32). The first step's hidden-state product W_hh 0 + b_hh
  /// is taken as b_hh (no gemm; equal up to the sign of zeros).
  torch::Tensor ForwardSharedRows(const ProjectedRows& rows, const std::vector<int64_t>& ids, int64_t B, int64_t N);
  /// x [M, input] -> its input projections W_ih x + b_ih [M, 3 * hidden] of the forward and backward direction.
  std::pair<torch::Tensor, torch::Tensor> InputProjections(const torch::Tensor& x) const;
  /// The same written into `out_fw`, `out_bw` (contiguous [M, 3 * hidden], e.g. row ranges of a table).
  void InputProjectionsInto(const torch::Tensor& x, torch::Tensor out_fw, torch::Tensor out_bw) const;
  int hidden() const { return hidden_; }

 private:
  // One GRU step: gx [.., 3H] the input projection, h [.., H] -> h'. The arithmetic of every recurrence here.
  torch::Tensor Cell(const torch::Tensor& gx, const torch::Tensor& h, const torch::Tensor& w_hh_t,
                     const torch::Tensor& b_hh) const;
  // keep: [B, N, 1] bool (present steps) or undefined (every step present: the unmasked arithmetic).
  torch::Tensor Direction(const torch::Tensor& gi, const torch::Tensor& w_hh, const torch::Tensor& b_hh,
                          bool reverse, const torch::Tensor& keep);
  torch::Tensor Both(const torch::Tensor& x, const torch::Tensor& keep);
  // Both() without a mask when no gradient is wanted (acting, a TD target), each step in place: Direction's
  // values (bit for bit with one or two intra-op threads at the shipped width; modules.cc).
  torch::Tensor BothNoGrad(const torch::Tensor& x);
  // One step of G rows by pointer, in place (ForwardSharedRows and BothNoGrad); modules.cc.
  static void GruStepInPlace(const std::vector<const float*>& gx, const std::vector<const float*>* h,
                             const std::vector<float*>& out, const torch::Tensor& w_hh_t, const torch::Tensor& b_hh,
                             const torch::Tensor& h_buf, const torch::Tensor& gh_buf, int64_t H);
  int hidden_;
  // Weights are [3H, in] / [3H, H] (rows: r, z, n), biases [3H]; fw = forward direction, bw = backward.
  torch::Tensor w_ih_fw_, w_hh_fw_, b_ih_fw_, b_hh_fw_;
  torch::Tensor w_ih_bw_, w_hh_bw_, b_ih_bw_, b_hh_bw_;
};
TORCH_MODULE(BiGru);

/// What a decentralized BRNN-RL actor computed for its senders' current messages in its last `decisions` calls,
/// kept for the copies of them that receivers hold later (a latency, a lost link under fallback `last`): the
/// BiGRU input projections of each sender's encoded message. A held copy equal (every float) to what the same
/// stream's sender sent in one of those calls takes that call's projections instead of being encoded and
/// projected again -- the message as it was computed when it was sent. Streams (one per env row, e.g. the
/// episode's seed) tell apart the envs of a batch whose rows move as episodes end. Values equal a fresh
/// computation to float rounding (gemm rounds a row differently with the rows beside it), and the results are
/// a function of the calls made through the cache: one cache per acting sequence that must repeat itself (an
/// evaluation worker's policy clone), never shared across independent sequences. Any change of the actor's
/// weights (version counters) empties it. Acting only (no grad). Not thread-safe.
class SentMessageCache {
 public:
  explicit SentMessageCache(int decisions = 12) : capacity_(std::max(1, decisions)) {}
  /// Held older copies found in the cache / encoded afresh, since construction.
  int64_t hits() const { return hits_; }
  int64_t misses() const { return misses_; }

 private:
  friend class BrnnActorImpl;
  struct Decision {
    std::vector<uint64_t> streams;  // stream of env row b
    torch::Tensor own;              // [B * N, L] the senders' current messages (a copy)
    torch::Tensor gx_fw, gx_bw;     // [B * N, 3G] their input projections
  };
  size_t capacity_;
  std::vector<Decision> ring_;  // newest first
  std::vector<std::pair<const void*, uint32_t>> weights_;  // (data, version) of the parameters the values used
  int64_t n_ = 0, l_ = 0, hits_ = 0, misses_ = 0;
};

/// BRNN-RL actor: shared per-pursuer encoder on the local observation slice [.., :local_dim] (own + evader
/// blocks), a communication layer over pursuers (sizes.comm: the BiGRU; CommNet-style mean of the teammates'
/// encodings through a linear layer and tanh; or none: the BiGRU on the pursuer alone), shared per-pursuer
/// head on cat(encoding, communication), tanh. Parameters do not depend on N_p.
class BrnnActorImpl : public torch::nn::Module {
 public:
  BrnnActorImpl(int local_dim, NetSizes sizes);
  /// obs [B, N, D] with D >= local_dim -> actions [B, N, 3] in (-1, 1). One pass over the whole team: every
  /// pursuer communicates with every other one (the perfect channel; centralized execution).
  torch::Tensor forward(torch::Tensor obs);
  /// Decentralized execution: msgs [B, N, N, L] (receiver, sender; local observations, L = local_dim), mask
  /// [B, N, N] (1 = the receiver holds a usable message of the sender; the diagonal, its own observation, 1)
  /// -> actions [B, N, 3]. Receiver r encodes the messages it holds, runs the communication layer over them
  /// (the BiGRU masked, senders in index order) and takes its own position; the head sees cat(e_r, c_r).
  /// All-ones mask with msgs[b][r][s] = pursuer s's local observation: forward(obs) to float rounding.
  torch::Tensor ForwardDecentralized(torch::Tensor msgs, torch::Tensor mask);
  /// The same acting through `cache` (no grad; see SentMessageCache), `streams` [B] naming each env row's
  /// message stream. With grad enabled, or a mean / no communication layer, the cache is not used.
  torch::Tensor ForwardDecentralized(torch::Tensor msgs, torch::Tensor mask, SentMessageCache* cache,
                                     const std::vector<uint64_t>& streams);
  /// The same when every held message is the sender's current local observation (training with message
  /// dropout): obs [B, N, D], mask [B, N, N]; each observation is encoded once.
  torch::Tensor ForwardMasked(torch::Tensor obs, torch::Tensor mask);
  /// forward() and ForwardDecentralized() before the final tanh (a stochastic policy's pre-squash mean, MAPPO):
  /// forward(obs) == tanh(ForwardRaw(obs)) bit for bit.
  torch::Tensor ForwardRaw(torch::Tensor obs);
  torch::Tensor ForwardDecentralizedRaw(torch::Tensor msgs, torch::Tensor mask);
  int local_dim() const { return local_dim_; }
  CommLayer comm() const { return comm_; }

 private:
  // e_own [B, N, H] (each sender's encoding of its current message), differs [B, N, N] bool (the receiver
  // holds another message of that sender), e_diff [differs.sum(), H] their encodings in (b, r, s) order,
  // mask [B, N, N] -> pre-tanh actions [B, N, 3].
  // ForwardDecentralizedRaw's two differentiable ways (with grad: the updates), on msgs [B, N, N, L], mask,
  // own = OwnPositions(msgs), e_own its encodings -> pre-tanh actions: envs whose receivers hold a common
  // picture of the team through the BiGRU's ForwardCommonPicture, the rest through PerReceiver; PerReceiver:
  // one recurrence per receiver.
  torch::Tensor CommonOrPerReceiver(const torch::Tensor& msgs, const torch::Tensor& mask, const torch::Tensor& own,
                                    const torch::Tensor& e_own);
  torch::Tensor PerReceiver(const torch::Tensor& msgs, const torch::Tensor& mask, const torch::Tensor& own,
                            const torch::Tensor& e_own);
  torch::Tensor Decentralized(const torch::Tensor& e_own, const torch::Tensor& differs, const torch::Tensor& e_diff,
                              const torch::Tensor& mask);
  // Acting (no grad), BiGRU, N > 1: each distinct message of a sender encoded once and the BiGRU through
  // ForwardShared, whatever mix of pictures the batch holds; undefined when a receiver lacks its own message
  // (the diagonal of `mask` 0: left to CommonOrPerReceiver).
  torch::Tensor SharedPictures(const torch::Tensor& msgs, const torch::Tensor& mask, const torch::Tensor& e_own,
                               SentMessageCache* cache = nullptr, const std::vector<uint64_t>* streams = nullptr);
  // SharedPictures' input projections through `cache`: rows b * N + s the current messages', rows B * N + j
  // the older copy reps[j]'s (reps: their (b, r, s) positions in msgs), encoded afresh or taken from the cache;
  // records this call's sent messages in the cache. `m`: msgs as float32, contiguous. `keep` receives every
  // tensor the rows point into that the cache may not hold for the call (its own tables, the misses', a
  // decision the record pushed out of the cache).
  BiGruImpl::ProjectedRows CachedProjections(const torch::Tensor& m, const torch::Tensor& e_own,
                                             const std::vector<int64_t>& reps, SentMessageCache& cache,
                                             const std::vector<uint64_t>& streams, std::vector<torch::Tensor>* keep);
  torch::Tensor ForwardDecentralizedRaw(torch::Tensor msgs, torch::Tensor mask, SentMessageCache* cache,
                                        const std::vector<uint64_t>* streams);
  int local_dim_;
  CommLayer comm_;
  Mlp encoder_{nullptr}, head_{nullptr};
  BiGru gru_{nullptr};             // bigru, none
  torch::nn::Linear mean_{nullptr};  // mean
};
TORCH_MODULE(BrnnActor);

/// BRNN-RL critic: per-pursuer encoding of (obs_i, a_i), BiGRU over pursuers, per-pursuer Q head.
class BrnnCriticImpl : public torch::nn::Module {
 public:
  BrnnCriticImpl(int obs_dim, NetSizes sizes);
  /// obs [B, N, D], act [B, N, 3] -> Q [B, N].
  torch::Tensor forward(torch::Tensor obs, torch::Tensor act);
  /// Per-receiver masked BiGRU (message dropout): Q_r from the BiGRU over the encodings of the pursuers
  /// receiver r keeps, mask [B, N, N] (receiver, sender; diagonal 1). All ones: forward() to float rounding.
  torch::Tensor ForwardMasked(torch::Tensor obs, torch::Tensor act, torch::Tensor mask);

 private:
  Mlp encoder_{nullptr}, head_{nullptr};
  BiGru gru_{nullptr};
};
TORCH_MODULE(BrnnCritic);

/// The MAPPO baseline's actor: one MLP shared by every pursuer on its own full observation (D, teammate blocks
/// included; with a channel that is not perfect those blocks hold the received messages), D -> hidden -> hidden
/// -> 3. Sized for the team (D depends on N_p).
class SharedMlpActorImpl : public torch::nn::Module {
 public:
  SharedMlpActorImpl(int obs_dim, NetSizes sizes);
  /// obs [B, N, D] -> actions [B, N, 3] in (-1, 1): tanh(ForwardRaw(obs)), the policy's deterministic action.
  torch::Tensor forward(torch::Tensor obs);
  /// obs [B, N, D] -> pre-tanh action mean [B, N, 3].
  torch::Tensor ForwardRaw(torch::Tensor obs);

 private:
  Mlp net_{nullptr};
};
TORCH_MODULE(SharedMlpActor);

/// MAPPO's centralized value function V_i(s): one MLP shared by the pursuers on the concatenated team
/// observation rotated so pursuer i's own observation comes first ([obs_i, obs_i+1, ..., obs_i-1]: the global
/// state from i's point of view, MAPPO's agent-specific global state), N*D -> 2*hidden -> hidden -> 1.
class TeamValueImpl : public torch::nn::Module {
 public:
  TeamValueImpl(int num_pursuers, int obs_dim, NetSizes sizes);
  /// obs [B, N, D] -> V [B, N].
  torch::Tensor forward(torch::Tensor obs);

 private:
  int num_pursuers_;
  Mlp net_{nullptr};
};
TORCH_MODULE(TeamValue);

/// x [B, N, N, C] -> [B, N, C]: entry [b][r][r] (each receiver's own position).
torch::Tensor OwnPositions(const torch::Tensor& x);

/// MADDPG actors: one independent MLP per pursuer on its own full observation (D).
class MaddpgActorImpl : public torch::nn::Module {
 public:
  MaddpgActorImpl(int num_pursuers, int obs_dim, NetSizes sizes);
  /// obs [B, N, D] -> actions [B, N, 3] in (-1, 1).
  torch::Tensor forward(torch::Tensor obs);

 private:
  std::vector<Mlp> nets_;
};
TORCH_MODULE(MaddpgActor);

/// MADDPG centralized critics: critic i sees all observations and all actions and returns Q_i.
class MaddpgCriticImpl : public torch::nn::Module {
 public:
  MaddpgCriticImpl(int num_pursuers, int obs_dim, NetSizes sizes);
  /// obs [B, N, D], act [B, N, 3] -> Q [B, N].
  torch::Tensor forward(torch::Tensor obs, torch::Tensor act);
  /// MADDPG's actor objective: column i is Q_i(obs, act with pursuer i's action replaced by policy_act's).
  /// Critic i runs on its own joint input only; the same values as forward() on N stacked copies of the
  /// batch (one per replaced pursuer) to float rounding, at 1/N of the arithmetic.
  /// obs [B, N, D], act, policy_act [B, N, 3] -> [B, N].
  torch::Tensor ForwardOwnActionReplaced(torch::Tensor obs, torch::Tensor act, torch::Tensor policy_act);

 private:
  std::vector<Mlp> nets_;
};
TORCH_MODULE(MaddpgCritic);

/// Initialises every parameter from `rng` in named_parameters() order: weights U(+-1/sqrt(fan_in)), biases 0;
/// parameters whose name contains "out." (final layers) U(+-final_scale).
void InitParameters(torch::nn::Module& m, Rng& rng, double final_scale = 3e-3);

/// Copies `src`'s parameters into `dst` (same architecture).
void HardUpdate(torch::nn::Module& dst, const torch::nn::Module& src);
/// dst <- (1 - tau) * dst + tau * src, in place.
void SoftUpdate(torch::nn::Module& dst, const torch::nn::Module& src, double tau);
/// Total number of scalar parameters.
int64_t CountParameters(const torch::nn::Module& m);

/// "[2, 3] Float": a tensor's sizes and dtype, for messages.
std::string ShapeText(const torch::Tensor& t);
/// Throws std::runtime_error naming `what` unless `t` is a dense CPU tensor lying within its storage (a
/// pickle's tensor record carries its own offset and strides, which LibTorch 1.13 takes unchecked: a bias at
/// offset 54 of a 12-float storage loaded and was read out of bounds; fuzz_policy_file, finding 9).
void CheckDense(const torch::Tensor& t, const std::string& what);

/// Module::load, checked: LibTorch replaces each parameter and buffer by the archive's tensor (Tensor::set_)
/// whatever its shape, so the weights of another architecture load silently and fail (or compute nonsense)
/// later; found by fuzz_policy_file (docs/integrity.md, finding 7). Throws std::runtime_error naming the first
/// tensor whose shape or dtype differs from what `m` was built with or that is not dense (CheckDense; `m` is
/// then left as LibTorch loaded it).
void LoadChecked(torch::nn::Module& m, torch::serialize::InputArchive& archive);
/// Optimizer::load, checked: each Adam moment of a parameter has that parameter's shape and dtype (a moment
/// of another shape would broadcast or throw inside the next step), and is dense. Throws std::runtime_error.
void LoadChecked(torch::optim::Adam& opt, torch::serialize::InputArchive& archive);


}  // namespace uavpursuit::nn
