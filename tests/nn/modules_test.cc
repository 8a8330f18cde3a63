// Shapes, the explicit-gate BiGRU against torch::nn::GRU, communication, gradient flow, parameter counts.
#include "uavpursuit/nn/modules.h"

#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "uavpursuit/env/pursuit_env.h"

namespace uavpursuit::nn {
namespace {

torch::Tensor RandomObs(int64_t B, int64_t N, int64_t D, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> v(static_cast<size_t>(B * N * D));
  for (float& x : v) x = static_cast<float>(rng.Uniform(-1, 1));
  return torch::from_blob(v.data(), {B, N, D}, torch::kFloat32).clone();
}

// A BiGRU with seeded weights and non-zero biases (linspace over [lo, hi]), so every term of the gate
// equations is exercised.
BiGru GruWithBiases(int input, int hidden, uint64_t seed, double lo, double hi) {
  BiGru gru(input, hidden);
  Rng rng(seed);
  InitParameters(*gru, rng);
  torch::NoGradGuard g;
  for (auto& p : gru->parameters())
    if (p.dim() == 1) p.copy_(torch::linspace(lo, hi, p.numel()));
  return gru;
}

TEST(ModulesTest, ShapesForOneToEightPursuers) {
  const int n_e = 2;
  const NetSizes sizes{32, 16};
  for (int n = 1; n <= 8; ++n) {
    const int D = env::ObservationDim(n, n_e);
    Rng rng(n);
    BrnnActor actor(env::LocalObservationDim(n_e), sizes);
    BrnnCritic critic(D, sizes);
    MaddpgActor mactor(n, D, sizes);
    MaddpgCritic mcritic(n, D, sizes);
    InitParameters(*actor, rng);
    const torch::Tensor obs = RandomObs(5, n, D, 7);
    const torch::Tensor a = actor->forward(obs);
    EXPECT_EQ(a.sizes(), (std::vector<int64_t>{5, n, 3})) << "n=" << n;
    EXPECT_LE(a.abs().max().item<float>(), 1.0f);
    EXPECT_EQ(critic->forward(obs, a).sizes(), (std::vector<int64_t>{5, n}));
    EXPECT_EQ(mactor->forward(obs).sizes(), (std::vector<int64_t>{5, n, 3}));
    EXPECT_EQ(mcritic->forward(obs, a).sizes(), (std::vector<int64_t>{5, n}));
  }
}

TEST(ModulesTest, ActorParameterCountIndependentOfPursuers) {
  const NetSizes sizes;
  const int64_t p3 = CountParameters(*BrnnActor(env::LocalObservationDim(1), sizes));
  const int64_t p8 = CountParameters(*BrnnActor(env::LocalObservationDim(1), sizes));
  EXPECT_EQ(p3, p8);
  // And the same actor runs on 3 and on 8 pursuers (the local slice does not depend on N_p).
  BrnnActor actor(env::LocalObservationDim(1), sizes);
  EXPECT_EQ(actor->forward(RandomObs(2, 3, env::ObservationDim(3, 1), 1)).size(1), 3);
  EXPECT_EQ(actor->forward(RandomObs(2, 8, env::ObservationDim(8, 1), 1)).size(1), 8);
  // MADDPG actors grow with N_p.
  EXPECT_LT(CountParameters(*MaddpgActor(3, env::ObservationDim(3, 1), sizes)),
            CountParameters(*MaddpgActor(8, env::ObservationDim(8, 1), sizes)));
}

TEST(ModulesTest, BiGruMatchesTorchGru) {
  const int I = 6, H = 5;
  BiGru mine = GruWithBiases(I, H, 3, -0.5, 0.5);
  torch::nn::GRU ref(torch::nn::GRUOptions(I, H).batch_first(true).bidirectional(true));
  {
    torch::NoGradGuard g;
    auto mp = mine->named_parameters();
    auto rp = ref->named_parameters();
    rp["weight_ih_l0"].copy_(mp["w_ih_fw"]);
    rp["weight_hh_l0"].copy_(mp["w_hh_fw"]);
    rp["bias_ih_l0"].copy_(mp["b_ih_fw"]);
    rp["bias_hh_l0"].copy_(mp["b_hh_fw"]);
    rp["weight_ih_l0_reverse"].copy_(mp["w_ih_bw"]);
    rp["weight_hh_l0_reverse"].copy_(mp["w_hh_bw"]);
    rp["bias_ih_l0_reverse"].copy_(mp["b_ih_bw"]);
    rp["bias_hh_l0_reverse"].copy_(mp["b_hh_bw"]);
  }
  const torch::Tensor x0 = RandomObs(4, 7, I, 11);
  const torch::Tensor x_ref = x0.clone().set_requires_grad(true), x_mine = x0.clone().set_requires_grad(true);
  const torch::Tensor want = std::get<0>(ref->forward(x_ref));
  const torch::Tensor got = mine->forward(x_mine);
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_LT((got - want).abs().max().item<float>(), 1e-5f);
  // Gradients too (the recurrence runs both directions as one batch): a weighted sum so every output matters.
  const torch::Tensor wts = RandomObs(4, 7, 2 * H, 12);
  (want * wts).sum().backward();
  (got * wts).sum().backward();
  EXPECT_LT((x_mine.grad() - x_ref.grad()).abs().max().item<float>(), 1e-5f);
  {
    auto mp = mine->named_parameters();
    auto rp = ref->named_parameters();
    const std::pair<const char*, const char*> names[] = {
        {"w_ih_fw", "weight_ih_l0"},         {"w_hh_fw", "weight_hh_l0"},         {"b_ih_fw", "bias_ih_l0"},
        {"b_hh_fw", "bias_hh_l0"},           {"w_ih_bw", "weight_ih_l0_reverse"}, {"w_hh_bw", "weight_hh_l0_reverse"},
        {"b_ih_bw", "bias_ih_l0_reverse"},   {"b_hh_bw", "bias_hh_l0_reverse"}};
    for (const auto& [m, r] : names) {
      ASSERT_TRUE(mp[m].grad().defined()) << m;
      EXPECT_LT((mp[m].grad() - rp[r].grad()).abs().max().item<float>(), 1e-5f) << m;
      EXPECT_GT(mp[m].grad().abs().sum().item<float>(), 0.0f) << m;
    }
  }
}

// Acting (no grad) runs the recurrence's steps in place (BiGru::BothNoGrad): the values of the op-by-op path the
// updates differentiate, bit for bit at the shipped width (32: torch's vector kernels cover every element either
// way) and to float rounding at an odd one (5: a row's tail may take the scalar kernel in one path only).
TEST(ModulesTest, BiGruWithoutGradGivesTheGradPathsValues) {
  for (const int H : {32, 5}) {
    BiGru gru = GruWithBiases(7, H, 13, -0.4, 0.6);
    for (const int N : {1, 2, 5, 8}) {
      for (const int B : {1, 3, 17}) {
        const torch::Tensor x = RandomObs(B, N, 7, 100 + static_cast<uint64_t>(N * B));
        const torch::Tensor with_grad = gru->forward(x);
        ASSERT_TRUE(with_grad.requires_grad());
        torch::Tensor no_grad, inference;
        {
          torch::NoGradGuard g;
          no_grad = gru->forward(x);
        }
        {
          c10::InferenceMode guard;
          inference = gru->forward(x);
        }
        ASSERT_EQ(no_grad.sizes(), with_grad.sizes());
        if (H == 32) {
          EXPECT_TRUE(torch::equal(no_grad, with_grad.detach())) << "N=" << N << " B=" << B;
        } else {
          EXPECT_LT((no_grad - with_grad.detach()).abs().max().item<float>(), 1e-6f) << "N=" << N << " B=" << B;
        }
        EXPECT_TRUE(torch::equal(inference, no_grad));
      }
    }
  }
}

TEST(ModulesTest, ActorCommunicatesAcrossPursuers) {
  const int n = 4, D = env::ObservationDim(n, 1);
  BrnnActor actor(env::LocalObservationDim(1), NetSizes{32, 16});
  Rng rng(5);
  InitParameters(*actor, rng, /*final_scale=*/0.3);
  torch::Tensor obs = RandomObs(1, n, D, 2);
  const torch::Tensor a0 = actor->forward(obs);
  // Changing only the last pursuer's local observation changes the first pursuer's action (via the BiGRU).
  obs.select(1, n - 1).narrow(1, 0, env::LocalObservationDim(1)).mul_(-1.0);
  const torch::Tensor a1 = actor->forward(obs);
  EXPECT_GT((a1.select(1, 0) - a0.select(1, 0)).abs().max().item<float>(), 1e-6f);
}

TEST(ModulesTest, GradientsReachTheBiGru) {
  const int n = 3, D = env::ObservationDim(n, 1);
  const NetSizes sizes{32, 16};
  BrnnActor actor(env::LocalObservationDim(1), sizes);
  BrnnCritic critic(D, sizes);
  Rng rng(9);
  InitParameters(*actor, rng);
  InitParameters(*critic, rng);
  const torch::Tensor obs = RandomObs(8, n, D, 4);
  const torch::Tensor loss = -critic->forward(obs, actor->forward(obs)).mean();
  loss.backward();
  int checked = 0;
  for (auto& kv : actor->named_parameters()) {
    if (kv.key().find("gru.w_") == std::string::npos) continue;
    ASSERT_TRUE(kv.value().grad().defined()) << kv.key();
    EXPECT_GT(kv.value().grad().abs().sum().item<float>(), 0.0f) << kv.key();
    ++checked;
  }
  EXPECT_EQ(checked, 4);  // w_ih/w_hh of both directions
}

// MADDPG's actor objective: each critic on its own replaced-action batch gives the values, and the gradients
// with respect to the policy's actions, of the formulation that stacks N copies of the batch through every
// critic (the training code before this path existed), at the training shapes (batch 256). Equal to float
// rounding, not bit for bit: OpenBLAS blocks a 256-row GEMM differently from an N*256-row one (measured
// differences ~3e-8 in Q, ~4e-9 in the gradients).
TEST(ModulesTest, MaddpgOwnActionReplacedEqualsStackedCopies) {
  for (const auto& [n, n_e] : {std::pair{3, 1}, std::pair{5, 2}}) {
    const int64_t B = 256, D = env::ObservationDim(n, n_e);
    MaddpgCritic critic(n, static_cast<int>(D), NetSizes{});
    Rng rng(11);
    InitParameters(*critic, rng, /*final_scale=*/0.1);
    const torch::Tensor obs = RandomObs(B, n, D, 5);
    const torch::Tensor act = RandomObs(B, n, env::kActionDim, 6);
    const torch::Tensor pol0 = RandomObs(B, n, env::kActionDim, 7);

    const torch::Tensor pol_new = pol0.clone().set_requires_grad(true);
    const torch::Tensor q_new = critic->ForwardOwnActionReplaced(obs, act, pol_new);
    q_new.sum().backward();

    const torch::Tensor pol_old = pol0.clone().set_requires_grad(true);
    std::vector<torch::Tensor> acts, qs;
    for (int64_t i = 0; i < n; ++i) {
      const torch::Tensor onehot = torch::zeros({1, n, 1}).index_fill_(1, torch::tensor({i}), 1.0);
      acts.push_back(act * (1.0 - onehot) + pol_old * onehot);
    }
    const torch::Tensor q_all = critic->forward(obs.repeat({n, 1, 1}), torch::cat(acts, 0));  // [n*B, n]
    for (int64_t i = 0; i < n; ++i) qs.push_back(q_all.narrow(0, i * B, B).select(1, i));
    const torch::Tensor q_old = torch::stack(qs, 1);
    q_old.sum().backward();

    ASSERT_EQ(q_new.sizes(), (std::vector<int64_t>{B, n}));
    const auto close = [](const torch::Tensor& x, const torch::Tensor& y) {
      return (x - y).abs().max().item<float>() <= 1e-6f * (1.0f + y.abs().max().item<float>());
    };
    EXPECT_TRUE(close(q_new, q_old)) << "n=" << n << " max diff " << (q_new - q_old).abs().max().item<float>();
    EXPECT_TRUE(close(pol_new.grad(), pol_old.grad()))
        << "n=" << n << " max diff " << (pol_new.grad() - pol_old.grad()).abs().max().item<float>();
    EXPECT_GT(pol_new.grad().abs().sum().item<float>(), 0.0f);
    // Column i depends on pursuer i's policy action only.
    const torch::Tensor pol_other = pol0.clone();
    pol_other.select(1, 0).add_(0.5);
    const torch::Tensor q_moved = critic->ForwardOwnActionReplaced(obs, act, pol_other);
    EXPECT_FALSE(torch::equal(q_moved.select(1, 0), q_new.select(1, 0)));
    for (int64_t i = 1; i < n; ++i) EXPECT_TRUE(torch::equal(q_moved.select(1, i), q_new.select(1, i))) << i;
  }
}

TEST(ModulesTest, InitIsSeededAndSoftUpdateMoves) {
  const NetSizes sizes{16, 8};
  BrnnActor a(env::LocalObservationDim(1), sizes), b(env::LocalObservationDim(1), sizes);
  Rng r1(42), r2(42);
  InitParameters(*a, r1);
  InitParameters(*b, r2);
  const torch::Tensor obs = RandomObs(3, 3, env::ObservationDim(3, 1), 1);
  EXPECT_TRUE(torch::equal(a->forward(obs), b->forward(obs)));
  BrnnActor c(env::LocalObservationDim(1), sizes);
  Rng r3(43);
  InitParameters(*c, r3);
  const auto pa = a->parameters(), pc = c->parameters();
  const float before = (pa[0] - pc[0]).abs().sum().item<float>();
  SoftUpdate(*a, *c, 0.5);
  EXPECT_NEAR((pa[0] - pc[0]).abs().sum().item<float>(), 0.5f * before, 1e-4f * before);
  HardUpdate(*a, *c);
  EXPECT_TRUE(torch::equal(a->forward(obs), c->forward(obs)));
}

// ---- masked BiGRU and decentralized execution ----

// Pursuers [0, N) without `drop` (dim 1).
torch::Tensor Without(const torch::Tensor& x, int64_t drop) {
  std::vector<int64_t> keep;
  for (int64_t i = 0; i < x.size(1); ++i)
    if (i != drop) keep.push_back(i);
  return x.index_select(1, torch::tensor(keep));
}

// What ReceivedMessages gives on a perfect channel: msgs[b][r][s] = pursuer s's local observation.
torch::Tensor Replicated(const torch::Tensor& obs, int64_t L) {
  const int64_t B = obs.size(0), N = obs.size(1);
  return obs.narrow(2, 0, L).unsqueeze(1).expand({B, N, N, L}).contiguous();
}

float MaxDiff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<float>(); }

BrnnActor TestActor(CommLayer comm, uint64_t seed) {
  BrnnActor actor(env::LocalObservationDim(1), NetSizes{32, 16, comm});
  Rng rng(seed);
  InitParameters(*actor, rng, /*final_scale=*/0.3);
  return actor;
}

const CommLayer kCommLayers[] = {CommLayer::kBiGru, CommLayer::kMean, CommLayer::kNone};

TEST(ModulesTest, MaskedBiGruStepIsRemovedFromTheSequence) {
  const int I = 6, H = 5, B = 4, N = 5;
  BiGru gru = GruWithBiases(I, H, 3, -0.5, 0.5);
  const torch::Tensor x = RandomObs(B, N, I, 8);
  // All present: exactly the unmasked forward.
  EXPECT_TRUE(torch::equal(gru->forward(x, torch::ones({B, N})), gru->forward(x)));
  for (int64_t drop : {0, 2, 4}) {
    torch::Tensor mask = torch::ones({B, N});
    mask.select(1, drop).fill_(0.0);
    const torch::Tensor masked = gru->forward(x, mask);
    const torch::Tensor removed = gru->forward(Without(x, drop));
    EXPECT_LT(MaxDiff(Without(masked, drop), removed), 1e-6f) << "drop " << drop;
  }
}

TEST(ModulesTest, BiGruOwnPositionsEqualsOneSequencePerReceiver) {
  const int I = 6, H = 5, B = 3;
  BiGru gru(I, H);
  Rng rng(4);
  InitParameters(*gru, rng);
  for (const int N : {1, 3, 5}) {
    const torch::Tensor x = RandomObs(B * N, N, I, 9).view({B, N, N, I});
    torch::Tensor mask = (RandomObs(B, N, N, 10) > 0).to(torch::kFloat32);
    mask = torch::max(mask, torch::eye(N).unsqueeze(0));  // own position present
    const torch::Tensor rows = gru->forward(x.reshape({B * N, N, I}), mask.reshape({B * N, N})).view({B, N, N, -1});
    EXPECT_LT(MaxDiff(gru->ForwardOwnPositions(x, mask), OwnPositions(rows)), 1e-6f) << "N=" << N;
  }
}

TEST(ModulesTest, DecentralizedEqualsSinglePassOnAPerfectChannel) {
  for (const CommLayer comm : kCommLayers) {
    for (const int n : {3, 5}) {
      BrnnActor actor = TestActor(comm, 5);
      const torch::Tensor obs = RandomObs(7, n, env::ObservationDim(n, 1), 2);
      const int L = env::LocalObservationDim(1);
      const torch::Tensor single = actor->forward(obs);
      EXPECT_LT(MaxDiff(actor->ForwardDecentralized(Replicated(obs, L), torch::ones({7, n, n})), single), 1e-5f)
          << CommLayerName(comm) << " n=" << n;
      EXPECT_LT(MaxDiff(actor->ForwardMasked(obs, torch::ones({7, n, n})), single), 1e-5f) << CommLayerName(comm);
    }
  }
}

// Receivers holding different messages of the same sender (older ones): receiver r acts as the single pass
// does on the team as r holds it.
TEST(ModulesTest, DecentralizedReceiverActsOnItsOwnPictureOfTheTeam) {
  const int n = 4, L = env::LocalObservationDim(1), B = 3;
  for (const CommLayer comm : kCommLayers) {
    BrnnActor actor = TestActor(comm, 9);
    torch::Tensor msgs = RandomObs(B * n, n, L, 11).view({B, n, n, L});
    msgs.select(1, 2).select(1, 1).copy_(msgs.select(1, 1).select(1, 1));  // receiver 2 holds 1's current one
    const torch::Tensor a = actor->ForwardDecentralized(msgs, torch::ones({B, n, n}));
    for (int r = 0; r < n; ++r) {
      const torch::Tensor picture = msgs.select(1, r);  // [B, n senders, L]
      EXPECT_LT(MaxDiff(a.select(1, r), actor->forward(picture).select(1, r)), 1e-5f) << CommLayerName(comm) << r;
    }
  }
}

TEST(ModulesTest, DecentralizedMaskedSenderIsRemovedAndReceiversDiffer) {
  const int n = 4, L = env::LocalObservationDim(1);
  BrnnActor actor = TestActor(CommLayer::kBiGru, 6);
  const torch::Tensor obs = RandomObs(3, n, env::ObservationDim(n, 1), 3);
  const torch::Tensor msgs = Replicated(obs, L);
  const torch::Tensor full = actor->ForwardDecentralized(msgs, torch::ones({3, n, n}));
  // Receiver 0 has lost sender 2; the others hold everything.
  torch::Tensor mask = torch::ones({3, n, n});
  mask.select(1, 0).select(1, 2).fill_(0.0);
  const torch::Tensor a = actor->ForwardDecentralized(msgs, mask);
  // Receiver 0 acts as on the team without pursuer 2 (its own position 0 there).
  const torch::Tensor without = actor->forward(Without(obs, 2));
  EXPECT_LT(MaxDiff(a.select(1, 0), without.select(1, 0)), 1e-5f);
  EXPECT_GT(MaxDiff(a.select(1, 0), full.select(1, 0)), 1e-4f);
  for (int r = 1; r < n; ++r) EXPECT_LT(MaxDiff(a.select(1, r), full.select(1, r)), 1e-6f) << r;
  // Two receivers holding different pictures of the team from the same messages act differently from
  // the complete picture: receiver 3 lost sender 0 as well.
  mask.select(1, 3).select(1, 0).fill_(0.0);
  const torch::Tensor b = actor->ForwardDecentralized(msgs, mask);
  EXPECT_GT(MaxDiff(b.select(1, 3), full.select(1, 3)), 1e-4f);
  EXPECT_LT(MaxDiff(b.select(1, 3), actor->forward(Without(obs, 0)).select(1, 2)), 1e-5f);
}

// Every receiver holding the same picture of its teammates: the one-pass path equals one recurrence per
// receiver on that picture (own input at the own position, the common messages and presence elsewhere).
TEST(ModulesTest, BiGruCommonPictureEqualsOneSequencePerReceiver) {
  const int I = 6, H = 5, B = 4;
  BiGru gru = GruWithBiases(I, H, 12, -0.4, 0.6);
  for (const int N : {1, 2, 3, 5}) {
    const torch::Tensor common = RandomObs(B, N, I, 13), own = RandomObs(B, N, I, 14);
    const torch::Tensor cmask = (RandomObs(B, N, 1, 15).squeeze(2) > -0.3).to(torch::kFloat32);
    const torch::Tensor self = torch::eye(N).unsqueeze(0);                                   // [1, N, N]
    const torch::Tensor mask = torch::max(cmask.unsqueeze(1).expand({B, N, N}), self);         // own present
    for (const bool own_is_common : {true, false}) {
      const torch::Tensor o = own_is_common ? common : own;
      // x[b][r][s] = common[b][s] for s != r, o[b][r] at s = r.
      const torch::Tensor x = common.unsqueeze(1).expand({B, N, N, I}) * (1 - self.unsqueeze(3)) +
                              o.unsqueeze(2).expand({B, N, N, I}) * self.unsqueeze(3);
      const torch::Tensor fast = gru->ForwardCommonPicture(common, cmask, o);
      EXPECT_LT(MaxDiff(fast, gru->ForwardOwnPositions(x, mask)), 1e-6f) << "N=" << N << " " << own_is_common;
      if (own_is_common && N > 1) {  // the perfect channel: the single pass
        EXPECT_LT(MaxDiff(gru->ForwardCommonPicture(common, torch::ones({B, N}), common), gru->forward(common)), 1e-6f);
      }
    }
  }
}

// Receiver r's picture of the team in env b, msgs [B, N, N, L] and mask [B, N, N]: the messages it holds, the
// senders it does not hold removed ([1, kept, L]), and its own position in that team.
std::pair<torch::Tensor, int64_t> HeldPicture(const torch::Tensor& msgs, const torch::Tensor& mask, int b, int r) {
  std::vector<int64_t> kept;
  int64_t at = 0;
  for (int s = 0; s < msgs.size(1); ++s) {
    if (mask[b][r][s].item<float>() < 0.5f) continue;
    if (s == r) at = static_cast<int64_t>(kept.size());
    kept.push_back(s);
  }
  return {msgs[b][r].index_select(0, torch::tensor(kept)).unsqueeze(0), at};
}

// ForwardShared (acting: each distinct state once) against ForwardOwnPositions (one recurrence per receiver)
// on the same held inputs, in a batch and for an env alone: the same values to float rounding. Inputs: each
// receiver holds a sender's current input, one of two older ones (shared by the receivers that hold it), or
// nothing.
TEST(ModulesTest, BiGruSharedStatesEqualOneSequencePerReceiver) {
  const int I = 12, H = 16, B = 6;
  BiGru gru = GruWithBiases(I, H, 31, -0.3, 0.4);
  torch::NoGradGuard no_grad;
  for (const int N : {1, 2, 3, 5}) {
    const torch::Tensor table = RandomObs(3 * B * N, 1, I, 32).squeeze(1);  // own rows, then 2 older per sender
    Rng rng(33 + N);
    std::vector<int64_t> ids(static_cast<size_t>(B * N * N));
    torch::Tensor x = torch::zeros({B, N, N, I}), mask = torch::zeros({B, N, N});
    for (int b = 0; b < B; ++b) {
      for (int r = 0; r < N; ++r) {
        for (int s = 0; s < N; ++s) {
          const double u = rng.Uniform(0, 1);
          // env 0: the perfect channel; env 1: one common older picture; the others mixed.
          int64_t id = b * N + s;
          if (r != s && b == 1) id = B * N + 2 * (b * N + s);
          if (r != s && b > 1) id = u < 0.2 ? -1 : u < 0.5 ? id : B * N + 2 * (b * N + s) + (u < 0.75 ? 0 : 1);
          ids[static_cast<size_t>((b * N + r) * N + s)] = id;
          if (id >= 0) {
            x[b][r][s].copy_(table[id]);
            mask[b][r][s] = 1.0;
          }
        }
      }
    }
    const torch::Tensor shared = gru->ForwardShared(table, ids, B, N);
    EXPECT_LT(MaxDiff(shared, gru->ForwardOwnPositions(x, mask)), 1e-6f) << "N=" << N;
    // The last env alone, its rows renumbered: the same states (an env's do not depend on its batch).
    std::vector<int64_t> alone(ids.end() - N * N, ids.end());
    for (int64_t& id : alone) id = id < 0 ? id : id < B * N ? id - (B - 1) * N : N + id - B * N - 2 * (B - 1) * N;
    const torch::Tensor t_alone =
        torch::cat({table.narrow(0, (B - 1) * N, N), table.narrow(0, B * N + 2 * (B - 1) * N, 2 * N)}, 0);
    EXPECT_LT(MaxDiff(gru->ForwardShared(t_alone, alone, 1, N), shared.narrow(0, B - 1, 1)), 1e-6f) << "N=" << N;
  }
}

// Acting without grad takes ForwardShared; with grad (updates) the common-picture and per-receiver paths. On a
// batch mixing every kind of picture the two give the same actions to float rounding (gemm's roundings depend
// on the rows it multiplies), at the shipped sizes and at the test actors', each env's alone as in the batch;
// and the perfect channel is the single pass bit for bit.
TEST(ModulesTest, DecentralizedActingWithoutGradEqualsTheUpdatePath) {
  const int L = env::LocalObservationDim(1);
  for (const NetSizes sizes : {NetSizes{}, NetSizes{32, 16, CommLayer::kBiGru}}) {
    for (const int n : {2, 3, 5}) {
      BrnnActor actor(L, sizes);
      Rng rng(41 + n);
      InitParameters(*actor, rng, 0.3);
      const int B = 9;
      const torch::Tensor now = RandomObs(B, n, L, 42), before = RandomObs(B, n, L, 43);
      const torch::Tensor older = RandomObs(B * n, n, L, 44).view({B, n, n, L});
      torch::Tensor msgs = now.unsqueeze(1).expand({B, n, n, L}).clone();
      torch::Tensor mask = torch::ones({B, n, n});
      Rng pick(45);
      for (int b = 1; b < B; ++b) {
        for (int r = 0; r < n; ++r) {
          for (int s = 0; s < n; ++s) {
            if (r == s) continue;
            const double u = pick.Uniform(0, 1);
            if (b == 1 || (b == 2 && s != 0)) msgs[b][r][s].copy_(before[b][s]);  // a common older picture
            if (b == 2 && s == 0) mask[b][r][s] = 0.0;                          // sender 0 lost by everyone
            if (b == 3 && u < 0.3) mask[b][r][s] = 0.0;                         // i.i.d. loss
            if (b == 4) msgs[b][r][s].copy_(older[b][r][s]);                    // every copy its own
            if (b >= 5 && u < 0.25) mask[b][r][s] = 0.0;                        // a mix
            if (b >= 5 && u >= 0.25 && u < 0.5) msgs[b][r][s].copy_(before[b][s]);
            if (b >= 5 && u >= 0.5 && u < 0.7) msgs[b][r][s].copy_(older[b][r][s]);
          }
        }
      }
      const torch::Tensor update = actor->ForwardDecentralized(msgs, mask);  // grad on: the update path
      torch::NoGradGuard no_grad;
      EXPECT_LT(MaxDiff(actor->ForwardDecentralized(msgs, mask), update.detach()), 1e-6f) << "n=" << n;
      for (int b = 0; b < B; ++b) {
        EXPECT_LT(MaxDiff(actor->ForwardDecentralized(msgs.narrow(0, b, 1), mask.narrow(0, b, 1)),
                          update.detach().narrow(0, b, 1)),
                  1e-6f)
            << "n=" << n << " env " << b;
      }
      const torch::Tensor perfect = msgs.narrow(0, 0, 1), all = mask.narrow(0, 0, 1);
      EXPECT_TRUE(torch::equal(actor->ForwardDecentralized(perfect, all), actor->forward(now.narrow(0, 0, 1))));
      // Every env of the batch acts as the single pass does on the team as its receivers hold it, which
      // checks the states the receivers share against the single pass itself.
      for (int b = 0; b < B; ++b) {
        for (int r = 0; r < n; ++r) {
          const auto [picture, at] = HeldPicture(msgs, mask, b, r);
          EXPECT_LT(MaxDiff(update.detach()[b][r], actor->forward(picture)[0][at]), 1e-5f) << "env " << b << " " << r;
        }
      }
    }
  }
}

// Acting through a SentMessageCache over a sequence of decisions whose late copies are what the senders sent one
// to three decisions earlier (a jittered latency), some links lost, envs ending (rows leaving the batch):
// every call's actions equal the uncached forward to float rounding, the copies are found in the cache, two
// caches given the same calls give the same bits, and a change of the weights empties it.
TEST(ModulesTest, SentMessageCacheGivesTheUncachedActions) {
  const int L = env::LocalObservationDim(2);
  for (const int n : {2, 5}) {
    BrnnActor actor(L, NetSizes{});
    Rng rng(71 + n);
    InitParameters(*actor, rng, 0.3);
    const int B0 = 7, T = 12;
    std::vector<torch::Tensor> sent;  // [B0, n, L] per decision
    for (int t = 0; t < T; ++t) sent.push_back(RandomObs(B0, n, L, 500 + t));
    SentMessageCache cache(4), again(4);
    Rng pick(72);
    torch::NoGradGuard no_grad;
    int64_t expected_hits = 0;
    for (int t = 0; t < T; ++t) {
      const int B = t < 8 ? B0 : B0 - 2;  // from t = 8 env rows 1 and 4 have ended
      std::vector<int> rows;
      for (int b = 0; b < B0; ++b)
        if (t < 8 || (b != 1 && b != 4)) rows.push_back(b);
      torch::Tensor msgs = torch::zeros({B, n, n, L}), mask = torch::ones({B, n, n});
      std::vector<uint64_t> streams;
      for (int i = 0; i < B; ++i) {
        const int b = rows[static_cast<size_t>(i)];
        streams.push_back(1000 + static_cast<uint64_t>(b));
        for (int r = 0; r < n; ++r) {
          for (int s = 0; s < n; ++s) {
            // Ages up to the capacity: a copy of the oldest decision, the one this call's record pushes out.
            const int age = r == s ? 0 : std::min(t, static_cast<int>(pick.Uniform(0, 4.999)));
            msgs[i][r][s].copy_(sent[static_cast<size_t>(t - age)][b][s]);
            if (r != s && pick.Uniform(0, 1) < 0.15) mask[i][r][s] = 0.0;
            if (t == 0 && i == 0 && r == 0 && s == 1) mask[i][r][s] = 0.0;  // never the perfect single pass
            if (age >= 1 && age <= 4 && mask[i][r][s].item<float>() > 0.5f) ++expected_hits;
          }
        }
      }
      const torch::Tensor plain = actor->ForwardDecentralized(msgs, mask);
      const torch::Tensor cached = actor->ForwardDecentralized(msgs, mask, &cache, streams);
      EXPECT_LT(MaxDiff(cached, plain), 1e-6f) << "n=" << n << " t=" << t;
      EXPECT_TRUE(torch::equal(actor->ForwardDecentralized(msgs, mask, &again, streams), cached)) << "t=" << t;
    }
    // Each held older copy is one the same row sent at most 4 decisions (the capacity) before: every distinct
    // one is found (a copy held by several receivers counts once, so at most expected_hits).
    EXPECT_GT(cache.hits(), 0) << "n=" << n;
    EXPECT_EQ(cache.misses(), 0) << "n=" << n;
    EXPECT_LE(cache.hits(), expected_hits);
    // New weights: nothing computed with the old ones is used (a copy sent before would otherwise be found).
    {
      for (auto& p : actor->parameters()) p.mul_(0.9);
      torch::Tensor msgs = sent[T - 1].unsqueeze(1).expand({B0, n, n, L}).clone();
      for (int b = 0; b < B0; ++b) msgs[b][n - 1][0].copy_(sent[T - 2][b][0]);
      std::vector<uint64_t> streams;
      for (int b = 0; b < B0; ++b) streams.push_back(1000 + static_cast<uint64_t>(b));
      const int64_t misses = cache.misses();
      const torch::Tensor cached = actor->ForwardDecentralized(msgs, torch::ones({B0, n, n}), &cache, streams);
      EXPECT_LT(MaxDiff(cached, actor->ForwardDecentralized(msgs, torch::ones({B0, n, n}))), 1e-6f);
      EXPECT_GT(cache.misses(), misses);
    }
  }
}

// A batch mixing envs whose receivers share a picture (perfect channel, one decision of latency, a sender lost
// by everyone) with envs whose receivers differ: every receiver acts as the single pass does on its own
// picture of the team, and an env's actions do not depend on the other envs of the batch.
TEST(ModulesTest, DecentralizedCommonAndPerReceiverPicturesInOneBatch) {
  const int n = 4, L = env::LocalObservationDim(1), B = 6;
  BrnnActor actor = TestActor(CommLayer::kBiGru, 21);
  const torch::Tensor now = RandomObs(B, n, L, 22), before = RandomObs(B, n, L, 23);
  torch::Tensor msgs = now.unsqueeze(1).expand({B, n, n, L}).clone();
  torch::Tensor mask = torch::ones({B, n, n});
  const auto late = [&](int b) {  // every teammate holds the sender's message of one decision ago
    for (int r = 0; r < n; ++r)
      for (int s = 0; s < n; ++s)
        if (r != s) msgs[b][r][s].copy_(before[b][s]);
  };
  late(1);
  late(2);
  for (int r = 0; r < n; ++r) mask[2][r][2] = r == 2 ? 1.0 : 0.0;  // sender 2 lost by everyone
  late(3);
  msgs[3][0][1].copy_(now[3][1]);   // receiver 0 got sender 1's current message, the others an older one
  mask[4][3][0] = 0.0;              // receiver 3 lost sender 0
  const torch::Tensor a = actor->ForwardDecentralized(msgs, mask);
  for (int b = 0; b < B; ++b) {
    for (int r = 0; r < n; ++r) {
      const auto [picture, at] = HeldPicture(msgs, mask, b, r);
      EXPECT_LT(MaxDiff(a[b][r], actor->forward(picture)[0][at]), 1e-5f) << "env " << b << " receiver " << r;
    }
    const torch::Tensor alone = actor->ForwardDecentralized(msgs.narrow(0, b, 1), mask.narrow(0, b, 1));
    EXPECT_LT(MaxDiff(a.narrow(0, b, 1), alone), 1e-6f) << "env " << b;
  }
  // Gradients reach the encoder through both paths (MAPPO's update rescoring held messages).
  actor->zero_grad();
  actor->ForwardDecentralized(msgs, mask).sum().backward();
  for (const auto& p : actor->parameters()) EXPECT_TRUE(p.grad().defined() && p.grad().abs().sum().item<float>() > 0);
}

TEST(ModulesTest, MeanCommIsPermutationInvariantOverTeammates) {
  const int n = 5, L = env::LocalObservationDim(1);
  BrnnActor actor = TestActor(CommLayer::kMean, 7);
  const torch::Tensor obs = RandomObs(4, n, env::ObservationDim(n, 1), 4);
  const torch::Tensor perm_idx = torch::tensor({0, 3, 1, 4, 2});  // pursuer 0 keeps its place
  const torch::Tensor a = actor->forward(obs), p = actor->forward(obs.index_select(1, perm_idx));
  EXPECT_LT(MaxDiff(a.select(1, 0), p.select(1, 0)), 1e-6f);
  // And the team's actions are permuted with it.
  EXPECT_LT(MaxDiff(a.index_select(1, perm_idx), p), 1e-6f);
  // Decentralized: the mean over the teammates held, whatever their order; a lost teammate leaves the mean.
  torch::Tensor mask = torch::ones({4, n, n});
  mask.select(1, 0).select(1, 4).fill_(0.0);
  const torch::Tensor d = actor->ForwardDecentralized(Replicated(obs, L), mask);
  const torch::Tensor dp = actor->ForwardDecentralized(Replicated(obs.index_select(1, perm_idx), L),
                                                       mask.index_select(2, perm_idx));
  EXPECT_LT(MaxDiff(d.select(1, 0), dp.select(1, 0)), 1e-6f);
  EXPECT_LT(MaxDiff(d.select(1, 0), actor->forward(Without(obs, 4)).select(1, 0)), 1e-5f);
  // With nothing held, the mean is zero: pursuer 0 then acts as a team of one.
  torch::Tensor alone = torch::zeros({4, n, n});
  alone.select(1, 0).select(1, 0).fill_(1.0);
  EXPECT_LT(MaxDiff(actor->ForwardDecentralized(Replicated(obs, L), alone).select(1, 0),
                    actor->forward(obs.narrow(1, 0, 1)).select(1, 0)),
            1e-6f);
}

TEST(ModulesTest, NoCommIgnoresTeammates) {
  const int n = 4, L = env::LocalObservationDim(1);
  BrnnActor actor = TestActor(CommLayer::kNone, 8);
  torch::Tensor obs = RandomObs(2, n, env::ObservationDim(n, 1), 5);
  const torch::Tensor a0 = actor->forward(obs);
  const torch::Tensor d0 = actor->ForwardDecentralized(Replicated(obs, L), torch::ones({2, n, n}));
  obs.narrow(1, 1, n - 1).mul_(-1.0);  // every teammate of pursuer 0 changes
  EXPECT_TRUE(torch::equal(actor->forward(obs).select(1, 0), a0.select(1, 0)));
  EXPECT_TRUE(torch::equal(actor->ForwardDecentralized(Replicated(obs, L), torch::ones({2, n, n})).select(1, 0),
                           d0.select(1, 0)));
  EXPECT_GT(MaxDiff(actor->forward(obs).select(1, 1), a0.select(1, 1)), 1e-6f);
}

TEST(ModulesTest, CriticMaskedForwardOnAllOnesEqualsForward) {
  const int n = 3, D = env::ObservationDim(n, 1);
  BrnnCritic critic(D, NetSizes{32, 16});
  Rng rng(10);
  InitParameters(*critic, rng, 0.3);
  const torch::Tensor obs = RandomObs(6, n, D, 6), act = RandomObs(6, n, 3, 7);
  const torch::Tensor q = critic->forward(obs, act);
  EXPECT_LT(MaxDiff(critic->ForwardMasked(obs, act, torch::ones({6, n, n})), q), 1e-5f);
  torch::Tensor mask = torch::ones({6, n, n});
  mask.select(1, 1).select(1, 0).fill_(0.0);
  const torch::Tensor qm = critic->ForwardMasked(obs, act, mask);
  EXPECT_GT(MaxDiff(qm.select(1, 1), q.select(1, 1)), 1e-6f);
  EXPECT_LT(MaxDiff(qm.select(1, 1), critic->forward(Without(obs, 0), Without(act, 0)).select(1, 0)), 1e-5f);
}

}  // namespace
}  // namespace uavpursuit::nn
