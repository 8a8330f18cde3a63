#include "uavpursuit/nn/modules.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/spaces.h"

namespace uavpursuit::nn {

// ---- MLP ----

MlpImpl::MlpImpl(const std::vector<int>& widths, bool output_layer) {
  UAVP_CHECK(widths.size() >= 2);
  for (size_t k = 0; k + 1 < widths.size(); ++k) {
    // The last layer is named "out" so InitParameters can give it the small DDPG-style initial range.
    const std::string name = (output_layer && k + 2 == widths.size()) ? "out" : "l" + std::to_string(k);
    layers_.push_back(register_module(name, torch::nn::Linear(widths[k], widths[k + 1])));
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x) {
  for (size_t k = 0; k < layers_.size(); ++k) {
    x = layers_[k]->forward(x);
    if (k + 1 < layers_.size()) x = torch::relu(x);
  }
  return x;
}

// ---- BiGRU ----

BiGruImpl::BiGruImpl(int input, int hidden) : hidden_(hidden) {
  w_ih_fw_ = register_parameter("w_ih_fw", torch::zeros({3 * hidden, input}));
  w_hh_fw_ = register_parameter("w_hh_fw", torch::zeros({3 * hidden, hidden}));
  b_ih_fw_ = register_parameter("b_ih_fw", torch::zeros({3 * hidden}));
  b_hh_fw_ = register_parameter("b_hh_fw", torch::zeros({3 * hidden}));
  w_ih_bw_ = register_parameter("w_ih_bw", torch::zeros({3 * hidden, input}));
  w_hh_bw_ = register_parameter("w_hh_bw", torch::zeros({3 * hidden, hidden}));
  b_ih_bw_ = register_parameter("b_ih_bw", torch::zeros({3 * hidden}));
  b_hh_bw_ = register_parameter("b_hh_bw", torch::zeros({3 * hidden}));
}

torch::Tensor BiGruImpl::Cell(const torch::Tensor& gx, const torch::Tensor& h, const torch::Tensor& w_hh_t,
                              const torch::Tensor& b_hh) const {
  const torch::Tensor gh = torch::addmm(b_hh, h, w_hh_t);  // [M, 3H]
  const auto x3 = gx.chunk(3, 1);
  const auto h3 = gh.chunk(3, 1);
  const torch::Tensor r = torch::sigmoid(x3[0] + h3[0]);
  const torch::Tensor z = torch::sigmoid(x3[1] + h3[1]);
  const torch::Tensor n = torch::tanh(x3[2] + r * h3[2]);
  return n + z * (h - n);  // (1 - z) * n + z * h
}

// gi [B, N, 3H] holds the input projections of every step (computed in one matmul); the recurrence only
// multiplies the hidden state: one addmm per step.
torch::Tensor BiGruImpl::Direction(const torch::Tensor& gi, const torch::Tensor& w_hh, const torch::Tensor& b_hh,
                                   bool reverse, const torch::Tensor& keep) {
  const int64_t B = gi.size(0), N = gi.size(1), H = hidden_;
  torch::Tensor h = torch::zeros({B, H}, gi.options());
  std::vector<torch::Tensor> out(static_cast<size_t>(N));
  const torch::Tensor w_hh_t = w_hh.t();
  for (int64_t s = 0; s < N; ++s) {
    const int64_t t = reverse ? N - 1 - s : s;
    const torch::Tensor next = Cell(gi.select(1, t), h, w_hh_t, b_hh);
    h = keep.defined() ? torch::where(keep.select(1, t), next, h) : next;  // an absent step keeps h exactly
    out[static_cast<size_t>(t)] = h;
  }
  return torch::stack(out, 1);  // [B, N, H]
}

torch::Tensor BiGruImpl::ForwardCommonPicture(const torch::Tensor& common, const torch::Tensor& mask,
                                              const torch::Tensor& own) {
  const int64_t B = common.size(0), N = common.size(1), H = hidden_;
  const bool same = own.is_same(common);
  const torch::Tensor keep = (mask > 0.5).unsqueeze(2);  // [B, N, 1]
  if (same && keep.all().item<bool>()) return Both(common, torch::Tensor());  // the perfect channel: one pass
  // The own inputs' projections in the same matmul as the common picture's.
  const torch::Tensor both = same ? common : torch::cat({common, own}, 0);  // [B or 2B, N, input]
  const auto direction = [&](const torch::Tensor& w_ih, const torch::Tensor& b_ih, const torch::Tensor& w_hh,
                             const torch::Tensor& b_hh, bool reverse) {
    const torch::Tensor g = torch::addmm(b_ih, both.reshape({-1, both.size(2)}), w_ih.t()).view({-1, N, 3 * H});
    const torch::Tensor gi = same ? g : g.narrow(0, 0, B);
    const torch::Tensor states = Direction(gi, w_hh, b_hh, reverse, keep);  // [B, N, H], after each step
    // The state each receiver's own step starts from: after r - 1 (forward), after r + 1 (backward).
    const torch::Tensor zero = torch::zeros({B, 1, H}, states.options());
    const torch::Tensor before = reverse ? torch::cat({states.narrow(1, 1, N - 1), zero}, 1)
                                         : torch::cat({zero, states.narrow(1, 0, N - 1)}, 1);
    const torch::Tensor gi_own = same ? gi : g.narrow(0, B, B);
    return Cell(gi_own.reshape({B * N, 3 * H}), before.reshape({B * N, H}), w_hh.t(), b_hh).view({B, N, H});
  };
  return torch::cat({direction(w_ih_fw_, b_ih_fw_, w_hh_fw_, b_hh_fw_, false),
                     direction(w_ih_bw_, b_ih_bw_, w_hh_bw_, b_hh_bw_, true)}, 2);  // [B, N, 2H]
}

torch::Tensor BiGruImpl::Both(const torch::Tensor& x, const torch::Tensor& keep) {
  if (!keep.defined() && !torch::GradMode::is_enabled() && x.scalar_type() == torch::kFloat32 &&
      w_hh_fw_.scalar_type() == torch::kFloat32)
    return BothNoGrad(x);
  const int64_t B = x.size(0), N = x.size(1);
  const torch::Tensor flat = x.reshape({B * N, x.size(2)});
  const torch::Tensor gi_fw = torch::addmm(b_ih_fw_, flat, w_ih_fw_.t()).view({B, N, 3 * hidden_});
  const torch::Tensor gi_bw = torch::addmm(b_ih_bw_, flat, w_ih_bw_.t()).view({B, N, 3 * hidden_});
  return torch::cat({Direction(gi_fw, w_hh_fw_, b_hh_fw_, false, keep),
                     Direction(gi_bw, w_hh_bw_, b_hh_bw_, true, keep)}, 2);
}

// Both() for acting (no grad, every step present): Direction's steps with GruStepInPlace, writing each state
// straight into its half of the result; the same operations in the same order as Direction, so the same values
// wherever torch's sigmoid and tanh take the vector kernel for every element (every element at the shipped
// width with one or two intra-op threads; a thread split of a large tensor can leave a chunk's tail to the
// scalar kernel in one path only: then equal to float rounding).
torch::Tensor BiGruImpl::BothNoGrad(const torch::Tensor& x) {
  const int64_t B = x.size(0), N = x.size(1), H = hidden_;
  const auto options = w_hh_fw_.options().requires_grad(false);
  const torch::Tensor flat = x.reshape({B * N, x.size(2)});
  const torch::Tensor c = torch::empty({B, N, 2 * H}, options);  // [.., fw state | bw state]
  const torch::Tensor h_buf = torch::empty({B, H}, options), gh_buf = torch::empty({B, 3 * H}, options);
  const auto direction = [&](const torch::Tensor& w_ih, const torch::Tensor& b_ih, const torch::Tensor& w_hh,
                             const torch::Tensor& b_hh, bool reverse) {
    const torch::Tensor gi = torch::addmm(b_ih, flat, w_ih.t()).contiguous();  // row b * N + t
    const torch::Tensor w_hh_t = w_hh.t();
    const float* gp = gi.data_ptr<float>();
    float* const cp = c.data_ptr<float>() + (reverse ? H : 0);
    std::vector<const float*> gx(static_cast<size_t>(B)), h(static_cast<size_t>(B));
    std::vector<float*> out(static_cast<size_t>(B));
    for (int64_t k = 0; k < N; ++k) {
      const int64_t t = reverse ? N - 1 - k : k, before = reverse ? t + 1 : t - 1;
      for (int64_t b = 0; b < B; ++b) {
        gx[static_cast<size_t>(b)] = gp + (b * N + t) * 3 * H;
        h[static_cast<size_t>(b)] = k == 0 ? nullptr : cp + (b * N + before) * 2 * H;
        out[static_cast<size_t>(b)] = cp + (b * N + t) * 2 * H;
      }
      GruStepInPlace(gx, k == 0 ? nullptr : &h, out, w_hh_t, b_hh, h_buf, gh_buf, H);
    }
  };
  direction(w_ih_fw_, b_ih_fw_, w_hh_fw_, b_hh_fw_, false);
  direction(w_ih_bw_, b_ih_bw_, w_hh_bw_, b_hh_bw_, true);
  return c;
}

torch::Tensor BiGruImpl::forward(torch::Tensor x) { return Both(x, torch::Tensor()); }

torch::Tensor BiGruImpl::forward(torch::Tensor x, torch::Tensor mask) {
  return Both(x, (mask > 0.5).unsqueeze(2));  // [B, N, 1] bool
}

torch::Tensor BiGruImpl::ForwardOwnPositions(torch::Tensor x, torch::Tensor mask) {
  const torch::Tensor own = OwnPositions(x);
  const torch::Tensor differs = (x != own.unsqueeze(1)).any(3);
  return ForwardOwnPositions(own, differs, x.index({differs}), mask);
}

torch::Tensor BiGruImpl::ForwardOwnPositions(const torch::Tensor& own, const torch::Tensor& differs,
                                             const torch::Tensor& x_diff, const torch::Tensor& mask) {
  const int64_t B = own.size(0), N = own.size(1), H = hidden_;
  const torch::Tensor own_flat = own.reshape({B * N, own.size(2)});
  // The recurrence runs on receiver-major state [receivers, B, H]: the receivers still running at a step are
  // one contiguous block. Input projections: the senders' own ones [B, N, 3H], broadcast over receivers;
  // only when some receiver holds another message is the full [N receivers, B, N senders, 3H] built.
  torch::Tensor row;  // x_diff's rows' positions in the flattened [N receivers, B, N senders] layout
  if (x_diff.size(0) > 0) {
    const torch::Tensor at = differs.nonzero();  // [K, 3] (b, r, s), the order of x_diff's rows
    row = at.select(1, 1) * (B * N) + at.select(1, 0) * N + at.select(1, 2);
  }
  const auto project = [&](const torch::Tensor& w_ih, const torch::Tensor& b_ih, torch::Tensor* full) {
    const torch::Tensor g = torch::addmm(b_ih, own_flat, w_ih.t()).view({B, N, 3 * H});
    if (row.defined()) {
      *full = g.unsqueeze(0).expand({N, B, N, 3 * H}).clone();
      full->view({N * B * N, 3 * H}).index_copy_(0, row, torch::addmm(b_ih, x_diff, w_ih.t()));
    }
    return g;
  };
  torch::Tensor full_fw, full_bw;
  const torch::Tensor own_fw = project(w_ih_fw_, b_ih_fw_, &full_fw), own_bw = project(w_ih_bw_, b_ih_bw_, &full_bw);
  const torch::Tensor kept = mask > 0.5;
  // [N receivers, B, N senders, 1]; undefined when every message is held (no step to skip).
  const torch::Tensor keep = kept.all().item<bool>() ? torch::Tensor() : kept.permute({1, 0, 2}).unsqueeze(3);
  // Step t for receivers [first, first + count): h [count, B, H]. Cell's arithmetic in fewer kernels (the
  // reset and update gates' sigmoid in one, products through addcmul: the same roundings).
  const auto step = [&](const torch::Tensor& h, const torch::Tensor& own_g, const torch::Tensor& full,
                        const torch::Tensor& w_hh_t, const torch::Tensor& b_hh, int64_t first, int64_t count,
                        int64_t t) {
    const torch::Tensor gx = full.defined() ? full.narrow(0, first, count).select(2, t)  // [count, B, 3H]
                                            : own_g.select(1, t).unsqueeze(0);           // [1, B, 3H]
    const torch::Tensor gh = torch::addmm(b_hh, h.reshape({count * B, H}), w_hh_t).view({count, B, 3 * H});
    const torch::Tensor rz = (gx.narrow(2, 0, 2 * H) + gh.narrow(2, 0, 2 * H)).sigmoid_();
    const torch::Tensor n = (gx.narrow(2, 2 * H, H) + rz.narrow(2, 0, H) * gh.narrow(2, 2 * H, H)).tanh_();
    const torch::Tensor next = n + rz.narrow(2, H, H) * (h - n);
    return keep.defined() ? torch::where(keep.narrow(0, first, count).select(2, t), next, h) : next;
  };
  std::vector<torch::Tensor> out_fw(static_cast<size_t>(N)), out_bw(static_cast<size_t>(N));
  // Forward direction: at step t the receivers r >= t; receiver t is done after it.
  torch::Tensor h = torch::zeros({N, B, H}, own_fw.options());
  for (int64_t t = 0; t < N; ++t) {
    h = step(h, own_fw, full_fw, w_hh_fw_.t(), b_hh_fw_, t, N - t, t);
    out_fw[static_cast<size_t>(t)] = h.select(0, 0);
    h = h.narrow(0, 1, N - t - 1);
  }
  // Backward direction: at step t the receivers r <= t; receiver t is done after it.
  h = torch::zeros({N, B, H}, own_bw.options());
  for (int64_t t = N - 1; t >= 0; --t) {
    h = step(h, own_bw, full_bw, w_hh_bw_.t(), b_hh_bw_, 0, t + 1, t);
    out_bw[static_cast<size_t>(t)] = h.select(0, t);
    h = h.narrow(0, 0, t);
  }
  return torch::cat({torch::stack(out_fw, 1), torch::stack(out_bw, 1)}, 2);  // [B, N, 2H]
}

namespace {
// The state rows one direction of ForwardShared computes. Steps in the order they run; step k's new rows are
// [first[k], first[k] + parent[k].size()), row 0 the zero state, and new row first[k] + j is the cell on input
// row input[k][j] from state row parent[k][j]. out[b * N + r]: receiver r's state row after its own step.
struct SharedSchedule {
  std::vector<std::vector<int64_t>> parent, input;
  std::vector<int64_t> first, out;
  int64_t rows = 1;
};

SharedSchedule ScheduleShared(const std::vector<int64_t>& ids, int64_t B, int64_t N, bool reverse) {
  SharedSchedule s;
  s.out.assign(static_cast<size_t>(B * N), 0);
  std::vector<int64_t> state(static_cast<size_t>(B * N), 0);  // each receiver's current state row
  std::vector<std::pair<int64_t, int64_t>> seen;               // this env's (state, input) pairs of this step
  std::vector<int64_t> seen_row;
  for (int64_t k = 0; k < N; ++k) {
    const int64_t t = reverse ? N - 1 - k : k;
    // Receivers still running at step t: forward r >= t, backward r <= t.
    const int64_t lo = reverse ? 0 : t, hi = reverse ? t : N - 1;
    std::vector<int64_t> parent, input;
    s.first.push_back(s.rows);
    for (int64_t b = 0; b < B; ++b) {
      seen.clear();
      seen_row.clear();
      for (int64_t r = lo; r <= hi; ++r) {
        const int64_t id = ids[static_cast<size_t>((b * N + r) * N + t)];
        if (id < 0) continue;  // not held: the state carries past the step
        int64_t& at = state[static_cast<size_t>(b * N + r)];
        const std::pair<int64_t, int64_t> key{at, id};
        size_t j = 0;
        while (j < seen.size() && seen[j] != key) ++j;
        if (j == seen.size()) {
          seen.push_back(key);
          seen_row.push_back(s.rows++);
          parent.push_back(at);
          input.push_back(id);
        }
        at = seen_row[j];
      }
      s.out[static_cast<size_t>(b * N + t)] = state[static_cast<size_t>(b * N + t)];
    }
    s.parent.push_back(std::move(parent));
    s.input.push_back(std::move(input));
  }
  return s;
}

// Two messages of L floats equal as torch's == has it (-0 == 0, NaN != NaN): the decentralized forward's test
// of whether a receiver holds a sender's current message or another receiver's copy.
bool SameMessage(const float* x, const float* y, int64_t L) {
  for (int64_t i = 0; i < L; ++i)
    if (!(x[i] == y[i])) return false;
  return true;
}

torch::Tensor Rows(const std::vector<int64_t>& v) {
  return torch::from_blob(const_cast<int64_t*>(v.data()), {static_cast<int64_t>(v.size())}, torch::kLong);
}
}  // namespace

// One GRU step on G rows given by pointer (float32, H wide; gx rows 3H): out[i] = Cell(gx[i], h[i]), h == nullptr
// for the zero state (W_hh 0 + b_hh is then the bias itself and h - n is -n). Cell's expressions with the same
// operands in the same order: one gemm, torch's sigmoid and tanh, the gate sums and products in plain loops
// (each rounds as torch's kernels do: IEEE, and the build contracts nothing to FMA). The h rows are copied
// before anything is written, so out may be any rows but the gx ones.
void BiGruImpl::GruStepInPlace(const std::vector<const float*>& gx, const std::vector<const float*>* h,
                               const std::vector<float*>& out, const torch::Tensor& w_hh_t, const torch::Tensor& b_hh,
                               const torch::Tensor& h_buf, const torch::Tensor& gh_buf, int64_t H) {
  const int64_t G = static_cast<int64_t>(gx.size());
  UAVP_CHECK(b_hh.is_contiguous() && h_buf.size(0) >= G && gh_buf.size(0) >= G);
  const float* bp = b_hh.data_ptr<float>();
  float* const ghp = gh_buf.data_ptr<float>();
  float* const hp = h_buf.data_ptr<float>();
  if (h != nullptr) {
    for (int64_t i = 0; i < G; ++i)
      std::memcpy(hp + i * H, (*h)[static_cast<size_t>(i)], static_cast<size_t>(H) * sizeof(float));
    torch::Tensor gh = gh_buf.narrow(0, 0, G);
    torch::addmm_out(gh, b_hh, h_buf.narrow(0, 0, G), w_hh_t);
  }
  for (int64_t i = 0; i < G; ++i) {  // gx + gh (r, z)
    const float* x = gx[static_cast<size_t>(i)];
    float* g = ghp + i * 3 * H;
    const float* gh = h == nullptr ? bp : g;
    for (int64_t j = 0; j < 2 * H; ++j) g[j] = x[j] + gh[j];
  }
  gh_buf.narrow(0, 0, G).narrow(1, 0, 2 * H).sigmoid_();
  for (int64_t i = 0; i < G; ++i) {  // gx + r * gh (n)
    const float* x = gx[static_cast<size_t>(i)] + 2 * H;
    float* g = ghp + i * 3 * H;
    const float* gh = h == nullptr ? bp + 2 * H : g + 2 * H;
    for (int64_t j = 0; j < H; ++j) g[2 * H + j] = x[j] + g[j] * gh[j];
  }
  gh_buf.narrow(0, 0, G).narrow(1, 2 * H, H).tanh_();
  for (int64_t i = 0; i < G; ++i) {  // n + z * (h - n)
    const float* g = ghp + i * 3 * H;
    const float *z = g + H, *n = g + 2 * H;
    float* o = out[static_cast<size_t>(i)];
    if (h == nullptr) {
      for (int64_t j = 0; j < H; ++j) o[j] = n[j] - z[j] * n[j];
    } else {
      const float* hi = hp + i * H;
      for (int64_t j = 0; j < H; ++j) o[j] = n[j] + z[j] * (hi[j] - n[j]);
    }
  }
}

torch::Tensor BiGruImpl::ForwardShared(const torch::Tensor& table, const std::vector<int64_t>& ids, int64_t B,
                                       int64_t N) {
  UAVP_CHECK(table.scalar_type() == torch::kFloat32);
  auto [gx_fw, gx_bw] = InputProjections(table);
  gx_fw = gx_fw.contiguous();
  gx_bw = gx_bw.contiguous();
  ProjectedRows rows;
  const int64_t T = gx_fw.size(0), G3 = 3 * hidden_;
  for (int64_t i = 0; i < T; ++i) {
    rows.fw.push_back(gx_fw.data_ptr<float>() + i * G3);
    rows.bw.push_back(gx_bw.data_ptr<float>() + i * G3);
  }
  return ForwardSharedRows(rows, ids, B, N);
}

std::pair<torch::Tensor, torch::Tensor> BiGruImpl::InputProjections(const torch::Tensor& x) const {
  return {torch::addmm(b_ih_fw_, x, w_ih_fw_.t()), torch::addmm(b_ih_bw_, x, w_ih_bw_.t())};
}

void BiGruImpl::InputProjectionsInto(const torch::Tensor& x, torch::Tensor out_fw, torch::Tensor out_bw) const {
  torch::addmm_out(out_fw, b_ih_fw_, x, w_ih_fw_.t());
  torch::addmm_out(out_bw, b_ih_bw_, x, w_ih_bw_.t());
}

torch::Tensor BiGruImpl::ForwardSharedRows(const ProjectedRows& rows, const std::vector<int64_t>& ids, int64_t B,
                                           int64_t N) {
  UAVP_CHECK(static_cast<int64_t>(ids.size()) == B * N * N);
  UAVP_CHECK(rows.fw.size() == rows.bw.size());
  UAVP_CHECK(w_hh_fw_.scalar_type() == torch::kFloat32);
  UAVP_CHECK(!torch::GradMode::is_enabled());  // states are written in place: no graph
  for (const int64_t id : ids) UAVP_CHECK(id < static_cast<int64_t>(rows.fw.size()));
  const int64_t H = hidden_;
  const auto options = w_hh_fw_.options().requires_grad(false);
  const torch::Tensor c = torch::empty({B * N, 2 * H}, options);  // [B * N, fw state | bw state]
  const auto direction = [&](const std::vector<const float*>& gx_rows, const torch::Tensor& w_hh,
                             const torch::Tensor& b_hh, bool reverse) {
    const SharedSchedule s = ScheduleShared(ids, B, N, reverse);
    const torch::Tensor states = torch::zeros({s.rows, H}, options);
    const torch::Tensor w_hh_t = w_hh.t();
    UAVP_CHECK(b_hh.is_contiguous());
    // The step's temporaries live in buffers sized for the largest step.
    int64_t G_max = 0;
    for (const std::vector<int64_t>& p : s.parent) G_max = std::max<int64_t>(G_max, static_cast<int64_t>(p.size()));
    const torch::Tensor h_buf = torch::empty({G_max, H}, options);
    const torch::Tensor gh_buf = torch::empty({G_max, 3 * H}, options);
    float* const st = states.data_ptr<float>();
    std::vector<const float*> gx, h;
    std::vector<float*> out;
    for (size_t k = 0; k < s.parent.size(); ++k) {
      const int64_t G = static_cast<int64_t>(s.parent[k].size());
      if (G == 0) continue;
      // ForwardOwnPositions' step on the rows of the new states; every state of step 0 starts from zero.
      const bool from_zero = k == 0;
      gx.resize(static_cast<size_t>(G));
      h.resize(static_cast<size_t>(G));
      out.resize(static_cast<size_t>(G));
      for (int64_t i = 0; i < G; ++i) {
        gx[static_cast<size_t>(i)] = gx_rows[static_cast<size_t>(s.input[k][static_cast<size_t>(i)])];  // read in place
        h[static_cast<size_t>(i)] = st + s.parent[k][static_cast<size_t>(i)] * H;
        out[static_cast<size_t>(i)] = st + (s.first[k] + i) * H;
      }
      GruStepInPlace(gx, from_zero ? nullptr : &h, out, w_hh_t, b_hh, h_buf, gh_buf, H);
    }
    // Each receiver's state at its own position into its half of c.
    const float* sp = states.data_ptr<float>();
    float* cp = c.data_ptr<float>() + (reverse ? H : 0);
    for (int64_t i = 0; i < B * N; ++i)
      std::memcpy(cp + i * 2 * H, sp + s.out[static_cast<size_t>(i)] * H, static_cast<size_t>(H) * sizeof(float));
  };
  direction(rows.fw, w_hh_fw_, b_hh_fw_, false);
  direction(rows.bw, w_hh_bw_, b_hh_bw_, true);
  return c.view({B, N, 2 * H});
}

torch::Tensor OwnPositions(const torch::Tensor& x) {
  return torch::diagonal(x, 0, 1, 2).permute({0, 2, 1});  // [B, C, N] -> [B, N, C]
}

// ---- BRNN-RL ----

BrnnActorImpl::BrnnActorImpl(int local_dim, NetSizes sizes) : local_dim_(local_dim), comm_(sizes.comm) {
  // Registration order fixes InitParameters' draws: encoder, communication layer, head (the bigru order of
  // every shipped policy file).
  encoder_ = register_module("encoder", Mlp(std::vector<int>{local_dim, sizes.hidden, sizes.hidden}, false));
  if (comm_ == CommLayer::kMean) {
    mean_ = register_module("mean", torch::nn::Linear(sizes.hidden, 2 * sizes.gru_hidden));
  } else {
    gru_ = register_module("gru", BiGru(sizes.hidden, sizes.gru_hidden));
  }
  head_ = register_module("head", Mlp(std::vector<int>{sizes.hidden + 2 * sizes.gru_hidden, sizes.hidden,
                                                       env::kActionDim}));
}

torch::Tensor BrnnActorImpl::forward(torch::Tensor obs) { return torch::tanh(ForwardRaw(obs)); }

torch::Tensor BrnnActorImpl::ForwardRaw(torch::Tensor obs) {
  const torch::Tensor local = obs.narrow(2, 0, local_dim_);  // [B, N, L]
  const torch::Tensor e = torch::relu(encoder_->forward(local));  // [B, N, H]
  torch::Tensor c;                                                // [B, N, 2G]
  if (comm_ == CommLayer::kBiGru) {
    c = gru_->forward(e);
  } else if (comm_ == CommLayer::kNone) {
    const int64_t B = e.size(0), N = e.size(1);
    c = gru_->forward(e.reshape({B * N, 1, e.size(2)})).view({B, N, -1});  // each pursuer alone
  } else {
    const int64_t N = e.size(1);
    const torch::Tensor others = (e.sum(1, /*keepdim=*/true) - e) / static_cast<double>(std::max<int64_t>(N - 1, 1));
    c = torch::tanh(mean_->forward(others));
  }
  return head_->forward(torch::cat({e, c}, 2));  // [B, N, 3]
}

torch::Tensor BrnnActorImpl::Decentralized(const torch::Tensor& e_own, const torch::Tensor& differs,
                                           const torch::Tensor& e_diff, const torch::Tensor& mask) {
  const int64_t B = e_own.size(0), N = e_own.size(1), H = e_own.size(2);
  torch::Tensor c;  // [B, N, 2G]
  if (comm_ == CommLayer::kBiGru) {
    c = gru_->ForwardOwnPositions(e_own, differs, e_diff, mask);  // one masked sequence per receiver
  } else if (comm_ == CommLayer::kNone) {
    c = gru_->forward(e_own.reshape({B * N, 1, H})).view({B, N, -1});
  } else {
    torch::Tensor e_held = e_own.unsqueeze(1).expand({B, N, N, H});  // [B, N receivers, N senders, H]
    if (e_diff.size(0) > 0) {
      e_held = e_held.clone();
      e_held.index_put_({differs}, e_diff);
    }
    const torch::Tensor off = mask * (1.0 - torch::eye(N, mask.options())).unsqueeze(0);  // teammates held
    const torch::Tensor pooled = (off.unsqueeze(3) * e_held).sum(2) / off.sum(2, /*keepdim=*/true).clamp_min(1.0);
    c = torch::tanh(mean_->forward(pooled));  // no teammate held: the mean is zero
  }
  return head_->forward(torch::cat({e_own, c}, 2));
}

torch::Tensor BrnnActorImpl::ForwardDecentralized(torch::Tensor msgs, torch::Tensor mask) {
  return torch::tanh(ForwardDecentralizedRaw(msgs, mask));
}

torch::Tensor BrnnActorImpl::ForwardDecentralized(torch::Tensor msgs, torch::Tensor mask, SentMessageCache* cache,
                                                  const std::vector<uint64_t>& streams) {
  UAVP_CHECK(cache == nullptr || static_cast<int64_t>(streams.size()) == msgs.size(0));
  return torch::tanh(ForwardDecentralizedRaw(msgs, mask, cache, &streams));
}

torch::Tensor BrnnActorImpl::ForwardDecentralizedRaw(torch::Tensor msgs, torch::Tensor mask) {
  return ForwardDecentralizedRaw(msgs, mask, nullptr, nullptr);
}

torch::Tensor BrnnActorImpl::ForwardDecentralizedRaw(torch::Tensor msgs, torch::Tensor mask, SentMessageCache* cache,
                                                     const std::vector<uint64_t>* streams) {
  // Each sender's current message is its own local observation (the diagonal); receivers mostly hold that
  // one, so only the messages that differ from it (older ones) are encoded separately.
  const torch::Tensor own = OwnPositions(msgs);                    // [B, N, L]: msgs[b][s][s]
  const torch::Tensor e_own = torch::relu(encoder_->forward(own));  // [B, N, H]
  if (comm_ == CommLayer::kNone) return Decentralized(e_own, torch::Tensor(), torch::Tensor(), mask);
  if (comm_ == CommLayer::kBiGru && msgs.size(1) > 1) {
    if (!torch::GradMode::is_enabled()) {
      const torch::Tensor a = SharedPictures(msgs, mask, e_own, cache, streams);
      if (a.defined()) return a;
    }
    return CommonOrPerReceiver(msgs, mask, own, e_own);
  }
  return PerReceiver(msgs, mask, own, e_own);
}

// With grad (the updates; acting takes SharedPictures): envs whose receivers all hold the same picture of their
// teammates (the perfect channel, a fixed latency,
// a sender lost by everyone) take the BiGRU's common-picture pass; the others
// run one recurrence per receiver. The split is per env and depends on the messages only (read off the
// buffers in one loop: a few torch ops per env would cost as much as the pass at batch 1).
torch::Tensor BrnnActorImpl::CommonOrPerReceiver(const torch::Tensor& msgs, const torch::Tensor& mask,
                                                 const torch::Tensor& own, const torch::Tensor& e_own) {
  const int64_t B = msgs.size(0), N = msgs.size(1), L = msgs.size(3);
  const torch::Tensor m = msgs.detach().to(torch::kFloat32).contiguous();
  const torch::Tensor k = mask.detach().to(torch::kFloat32).contiguous();
  const float* mp = m.data_ptr<float>();
  const float* kp = k.data_ptr<float>();
  const auto msg = [&](int64_t b, int64_t r, int64_t s) { return mp + ((b * N + r) * N + s) * L; };
  const auto held = [&](int64_t b, int64_t r, int64_t s) { return kp[(b * N + r) * N + s] > 0.5f; };
  const auto equal = [&](const float* x, const float* y) { return SameMessage(x, y, L); };
  // The envs with a common picture and those whose receivers' pictures differ; whether every env holds
  // every sender's current message (the perfect channel: exactly the single pass).
  std::vector<int64_t> common, per;
  bool all_perfect = true;
  for (int64_t b = 0; b < B; ++b) {
    bool ok = true, perfect = true;
    for (int64_t s = 0; s < N && ok; ++s) {
      const int64_t ref = s == 0 ? 1 : 0;  // sender s's message as a reference receiver holds it
      ok = held(b, s, s);
      const bool ref_held = held(b, ref, s);
      perfect = perfect && ref_held && equal(msg(b, ref, s), msg(b, s, s));
      for (int64_t r = 0; r < N && ok; ++r) {
        if (r == s || r == ref) continue;
        ok = held(b, r, s) == ref_held && (!ref_held || equal(msg(b, r, s), msg(b, ref, s)));
      }
    }
    (ok ? common : per).push_back(b);
    all_perfect = all_perfect && ok && perfect;
  }
  if (all_perfect) return head_->forward(torch::cat({e_own, gru_->forward(e_own)}, 2));  // the single pass
  if (common.empty()) return PerReceiver(msgs, mask, own, e_own);
  const torch::Tensor ic = torch::tensor(common, torch::kLong);
  // The common picture: sender s's message as its reference receiver holds it, encoded only where it is not
  // the sender's current one.
  const auto ref_positions = [&](const torch::Tensor& x) {  // [Bc, N, N, ...] -> [Bc, N, ...]: x[b][ref(s)][s]
    std::vector<int64_t> ref_of(static_cast<size_t>(N), 0);
    ref_of[0] = 1;
    return OwnPositions(x.index_select(1, torch::tensor(ref_of, torch::kLong)));
  };
  const bool whole = per.empty();
  const torch::Tensor m_c = whole ? msgs : msgs.index_select(0, ic), k_c = whole ? mask : mask.index_select(0, ic);
  const torch::Tensor own_c = whole ? own : own.index_select(0, ic), e_c = whole ? e_own : e_own.index_select(0, ic);
  const torch::Tensor pic = ref_positions(m_c);                                           // [Bc, N, L]
  const torch::Tensor pic_held = ref_positions(k_c.unsqueeze(3)).squeeze(2);                // [Bc, N]
  const torch::Tensor older = (pic != own_c).any(2).logical_and_(pic_held > 0.5);          // [Bc, N]
  torch::Tensor e_pic = e_c;
  const int64_t n_older = older.sum().item<int64_t>();
  if (n_older == older.numel()) {  // every teammate's message an older one (a fixed latency)
    e_pic = torch::relu(encoder_->forward(pic));
  } else if (n_older > 0) {
    e_pic = e_c.clone();
    e_pic.index_put_({older}, torch::relu(encoder_->forward(pic.index({older}))));
  }
  const torch::Tensor c = gru_->ForwardCommonPicture(e_pic, pic_held, e_pic.is_same(e_c) ? e_pic : e_c);
  const torch::Tensor a_common = head_->forward(torch::cat({e_c, c}, 2));
  if (whole) return a_common;
  const torch::Tensor ip = torch::tensor(per, torch::kLong);
  const torch::Tensor a_per = PerReceiver(msgs.index_select(0, ip), mask.index_select(0, ip),
                                          own.index_select(0, ip), e_own.index_select(0, ip));
  return torch::zeros({B, N, a_common.size(2)}, a_common.options()).index_copy(0, ic, a_common).index_copy(0, ip, a_per);
}

// Read off the buffers in one loop (a few torch ops per env would cost as much as the pass at batch 1).
torch::Tensor BrnnActorImpl::SharedPictures(const torch::Tensor& msgs, const torch::Tensor& mask,
                                            const torch::Tensor& e_own, SentMessageCache* cache,
                                            const std::vector<uint64_t>* streams) {
  const int64_t B = msgs.size(0), N = msgs.size(1), L = msgs.size(3), H = e_own.size(2);
  const torch::Tensor m = msgs.detach().to(torch::kFloat32).contiguous();
  const torch::Tensor k = mask.detach().to(torch::kFloat32).contiguous();
  const float* mp = m.data_ptr<float>();
  const float* kp = k.data_ptr<float>();
  const auto equal = [&](const float* x, const float* y) { return SameMessage(x, y, L); };
  // ids[(b, r, s)]: b * N + s where receiver r holds sender s's current message (e_own's row), B * N + j where
  // it holds the j-th distinct older message (reps[j]: where it was first found), -1 where it holds none.
  std::vector<int64_t> ids(static_cast<size_t>(B * N * N)), reps, found;  // found: this sender's older ones
  bool perfect = true;
  for (int64_t b = 0; b < B; ++b) {
    for (int64_t s = 0; s < N; ++s) {
      const float* own = mp + ((b * N + s) * N + s) * L;
      if (!(kp[(b * N + s) * N + s] > 0.5f)) return torch::Tensor();
      found.clear();
      for (int64_t r = 0; r < N; ++r) {
        const int64_t at = (b * N + r) * N + s;
        int64_t& id = ids[static_cast<size_t>(at)];
        if (!(kp[at] > 0.5f)) {
          id = -1;
          perfect = false;
          continue;
        }
        const float* x = mp + at * L;
        if (r == s || equal(x, own)) {
          id = b * N + s;
          continue;
        }
        perfect = false;
        id = -1;
        for (size_t j = 0; j < found.size() && id < 0; ++j)
          if (equal(x, mp + reps[static_cast<size_t>(found[j] - B * N)] * L)) id = found[j];
        if (id < 0) {
          id = B * N + static_cast<int64_t>(reps.size());
          reps.push_back(at);
          found.push_back(id);
        }
      }
    }
  }
  if (perfect) return head_->forward(torch::cat({e_own, gru_->forward(e_own)}, 2));  // the single pass
  if (cache != nullptr) {
    std::vector<torch::Tensor> keep;
    const BiGruImpl::ProjectedRows rows = CachedProjections(m, e_own, reps, *cache, *streams, &keep);
    return head_->forward(torch::cat({e_own, gru_->ForwardSharedRows(rows, ids, B, N)}, 2));
  }
  torch::Tensor table = e_own.reshape({B * N, H});
  if (!reps.empty()) {
    const torch::Tensor older = msgs.reshape({B * N * N, L}).index_select(0, Rows(reps));
    table = torch::cat({table, torch::relu(encoder_->forward(older))}, 0);
  }
  return head_->forward(torch::cat({e_own, gru_->ForwardShared(table, ids, B, N)}, 2));
}

BiGruImpl::ProjectedRows BrnnActorImpl::CachedProjections(const torch::Tensor& m, const torch::Tensor& e_own,
                                                          const std::vector<int64_t>& reps, SentMessageCache& cache,
                                                          const std::vector<uint64_t>& streams,
                                                          std::vector<torch::Tensor>* keep) {
  const int64_t B = m.size(0), N = m.size(1), L = m.size(3), H = e_own.size(2);
  // Values computed with other weights (an update, a load) or for another team layout are dropped.
  std::vector<std::pair<const void*, uint32_t>> weights;
  for (const torch::Tensor& p : parameters()) weights.emplace_back(p.data_ptr(), p.is_inference() ? 0u : p._version());
  if (weights != cache.weights_ || N != cache.n_ || L != cache.l_) {
    cache.ring_.clear();
    cache.weights_ = std::move(weights);
    cache.n_ = N;
    cache.l_ = L;
  }
  const float* mp = m.data_ptr<float>();
  // Each older copy (reps[j], at (b, r, s)): the (decision, row) of the cache that sent it, or a miss.
  const size_t D = cache.ring_.size();
  std::vector<int64_t> row_in(static_cast<size_t>(B) * D, -2);  // env row b's row in decision d (-1: absent)
  const auto row_of = [&](int64_t b, size_t d) {
    int64_t& r = row_in[static_cast<size_t>(b) * D + d];
    if (r == -2) {
      const std::vector<uint64_t>& st = cache.ring_[d].streams;
      // Rows keep their order as episodes end: look from the same row down first.
      r = -1;
      const int64_t n = static_cast<int64_t>(st.size());
      for (int64_t k = std::min(b, n - 1); k >= 0 && r < 0; --k)
        if (st[static_cast<size_t>(k)] == streams[static_cast<size_t>(b)]) r = k;
      for (int64_t k = std::min(b, n - 1) + 1; k < n && r < 0; ++k)
        if (st[static_cast<size_t>(k)] == streams[static_cast<size_t>(b)]) r = k;
    }
    return r;
  };
  std::vector<std::vector<int64_t>> hit_rows(D), hit_reps(D);
  std::vector<int64_t> miss_reps, miss_at;
  for (size_t j = 0; j < reps.size(); ++j) {
    const int64_t at = reps[j], b = at / (N * N), s = at % N;
    const float* x = mp + at * L;
    bool hit = false;
    for (size_t d = 0; d < D && !hit; ++d) {
      const int64_t r = row_of(b, d);
      if (r < 0) continue;
      const int64_t row = r * N + s;
      if (SameMessage(x, cache.ring_[d].own.data_ptr<float>() + row * L, L)) {
        hit_rows[d].push_back(row);
        hit_reps[d].push_back(static_cast<int64_t>(j));
        hit = true;
      }
    }
    if (!hit) {
      miss_reps.push_back(static_cast<int64_t>(j));
      miss_at.push_back(at);
    }
  }
  cache.misses_ += static_cast<int64_t>(miss_reps.size());
  cache.hits_ += static_cast<int64_t>(reps.size() - miss_reps.size());
  // This call's current messages' projections (rows b * N + s; recorded in the cache below), the misses
  // encoded afresh, the hits where the cache holds them.
  const int64_t BN = B * N, G3 = 3 * gru_->hidden();
  const torch::Tensor gx_fw = torch::empty({BN, G3}, e_own.options()), gx_bw = torch::empty({BN, G3}, e_own.options());
  gru_->InputProjectionsInto(e_own.reshape({BN, H}), gx_fw, gx_bw);
  keep->push_back(gx_fw);  // also recorded in the cache below; kept here whatever the cache does
  keep->push_back(gx_bw);
  BiGruImpl::ProjectedRows rows;
  rows.fw.resize(static_cast<size_t>(BN) + reps.size());
  rows.bw.resize(rows.fw.size());
  const auto point = [&](const torch::Tensor& fw, const torch::Tensor& bw, int64_t row, size_t id) {
    rows.fw[id] = fw.data_ptr<float>() + row * G3;
    rows.bw[id] = bw.data_ptr<float>() + row * G3;
  };
  for (int64_t i = 0; i < BN; ++i) point(gx_fw, gx_bw, i, static_cast<size_t>(i));
  if (!miss_reps.empty()) {
    const torch::Tensor older = m.reshape({B * N * N, L}).index_select(0, Rows(miss_at));
    auto [fw, bw] = gru_->InputProjections(torch::relu(encoder_->forward(older)));
    fw = fw.contiguous();
    bw = bw.contiguous();
    for (size_t i = 0; i < miss_reps.size(); ++i)
      point(fw, bw, static_cast<int64_t>(i), static_cast<size_t>(BN + miss_reps[i]));
    keep->push_back(fw);
    keep->push_back(bw);
  }
  for (size_t d = 0; d < D; ++d)
    for (size_t i = 0; i < hit_rows[d].size(); ++i)
      point(cache.ring_[d].gx_fw, cache.ring_[d].gx_bw, hit_rows[d][i], static_cast<size_t>(BN + hit_reps[d][i]));
  // Record this call's sent messages (a copy: msgs may be a caller's buffer) with their projections.
  SentMessageCache::Decision rec;
  rec.streams = streams;
  rec.own = OwnPositions(m).reshape({BN, L}).clone();
  rec.gx_fw = gx_fw;
  rec.gx_bw = gx_bw;
  if (cache.ring_.size() == cache.capacity_) {  // rows may point into the oldest decision: keep it for the call
    keep->push_back(cache.ring_.back().gx_fw);
    keep->push_back(cache.ring_.back().gx_bw);
    cache.ring_.pop_back();
  }
  cache.ring_.insert(cache.ring_.begin(), std::move(rec));
  return rows;
}

torch::Tensor BrnnActorImpl::PerReceiver(const torch::Tensor& msgs, const torch::Tensor& mask, const torch::Tensor& own,
                                         const torch::Tensor& e_own) {
  const torch::Tensor differs = (msgs != own.unsqueeze(1)).any(3).logical_and_(mask > 0.5);  // [B, N, N]
  const torch::Tensor diff_msgs = msgs.index({differs});                                    // [K, L]
  const torch::Tensor e_diff = diff_msgs.size(0) > 0 ? torch::relu(encoder_->forward(diff_msgs))
                                                     : torch::zeros({0, e_own.size(2)}, e_own.options());
  return Decentralized(e_own, differs, e_diff, mask);
}

torch::Tensor BrnnActorImpl::ForwardMasked(torch::Tensor obs, torch::Tensor mask) {
  const int64_t B = obs.size(0), N = obs.size(1);
  const torch::Tensor e = torch::relu(encoder_->forward(obs.narrow(2, 0, local_dim_)));  // [B, N, H]
  const torch::Tensor none = torch::zeros({B, N, N}, torch::kBool);
  return torch::tanh(Decentralized(e, none, torch::zeros({0, e.size(2)}, e.options()), mask));
}

// The critic keeps its BiGRU whatever sizes.comm says: the comm_layer variants act in the actor only, because
// communication is an execution-time property (decentralized acting on held messages) and the critic exists
// only in centralized training, where it reads every pursuer's full observation anyway.
BrnnCriticImpl::BrnnCriticImpl(int obs_dim, NetSizes sizes) {
  encoder_ = register_module("encoder", Mlp(std::vector<int>{obs_dim + env::kActionDim, sizes.hidden, sizes.hidden}, false));
  gru_ = register_module("gru", BiGru(sizes.hidden, sizes.gru_hidden));
  head_ = register_module("head", Mlp(std::vector<int>{sizes.hidden + 2 * sizes.gru_hidden, sizes.hidden, 1}));
}

torch::Tensor BrnnCriticImpl::forward(torch::Tensor obs, torch::Tensor act) {
  const torch::Tensor e = torch::relu(encoder_->forward(torch::cat({obs, act}, 2)));  // [B, N, H]
  const torch::Tensor c = gru_->forward(e);                                            // [B, N, 2G]
  return head_->forward(torch::cat({e, c}, 2)).squeeze(2);                             // [B, N]
}

torch::Tensor BrnnCriticImpl::ForwardMasked(torch::Tensor obs, torch::Tensor act, torch::Tensor mask) {
  const torch::Tensor e = torch::relu(encoder_->forward(torch::cat({obs, act}, 2)));  // [B, N, H]
  const int64_t B = e.size(0), N = e.size(1), H = e.size(2);
  const torch::Tensor c = gru_->ForwardOwnPositions(e, torch::zeros({B, N, N}, torch::kBool),
                                                    torch::zeros({0, H}, e.options()), mask);  // per receiver
  return head_->forward(torch::cat({e, c}, 2)).squeeze(2);
}

// ---- MADDPG ----

MaddpgActorImpl::MaddpgActorImpl(int num_pursuers, int obs_dim, NetSizes sizes) {
  for (int i = 0; i < num_pursuers; ++i) {
    nets_.push_back(register_module("actor" + std::to_string(i),
                                    Mlp(std::vector<int>{obs_dim, sizes.hidden, sizes.hidden, env::kActionDim})));
  }
}

torch::Tensor MaddpgActorImpl::forward(torch::Tensor obs) {
  std::vector<torch::Tensor> a;
  for (size_t i = 0; i < nets_.size(); ++i) a.push_back(nets_[i]->forward(obs.select(1, static_cast<int64_t>(i))));
  return torch::tanh(torch::stack(a, 1));
}

MaddpgCriticImpl::MaddpgCriticImpl(int num_pursuers, int obs_dim, NetSizes sizes) {
  const int in = num_pursuers * (obs_dim + env::kActionDim);
  for (int i = 0; i < num_pursuers; ++i) {
    nets_.push_back(register_module("critic" + std::to_string(i),
                                    Mlp(std::vector<int>{in, 2 * sizes.hidden, sizes.hidden, 1})));
  }
}

torch::Tensor MaddpgCriticImpl::forward(torch::Tensor obs, torch::Tensor act) {
  const int64_t B = obs.size(0);
  const torch::Tensor joint = torch::cat({obs.reshape({B, -1}), act.reshape({B, -1})}, 1);
  std::vector<torch::Tensor> q;
  for (auto& n : nets_) q.push_back(n->forward(joint));
  return torch::cat(q, 1);  // [B, N]
}

torch::Tensor MaddpgCriticImpl::ForwardOwnActionReplaced(torch::Tensor obs, torch::Tensor act,
                                                         torch::Tensor policy_act) {
  const int64_t B = obs.size(0), N = static_cast<int64_t>(nets_.size());
  const torch::Tensor obs_flat = obs.reshape({B, -1});
  std::vector<torch::Tensor> q;
  for (int64_t i = 0; i < N; ++i) {
    // act * (1 - e_i) + policy_act * e_i: the replay actions with pursuer i's from the policy.
    const torch::Tensor onehot = torch::zeros({1, N, 1}).index_fill_(1, torch::tensor({i}), 1.0);
    const torch::Tensor act_i = act * (1.0 - onehot) + policy_act * onehot;
    q.push_back(nets_[static_cast<size_t>(i)]->forward(torch::cat({obs_flat, act_i.reshape({B, -1})}, 1)));
  }
  return torch::cat(q, 1);  // [B, N]
}

// ---- MAPPO ----

SharedMlpActorImpl::SharedMlpActorImpl(int obs_dim, NetSizes sizes) {
  net_ = register_module("net", Mlp(std::vector<int>{obs_dim, sizes.hidden, sizes.hidden, env::kActionDim}));
}

torch::Tensor SharedMlpActorImpl::forward(torch::Tensor obs) { return torch::tanh(ForwardRaw(obs)); }

torch::Tensor SharedMlpActorImpl::ForwardRaw(torch::Tensor obs) { return net_->forward(obs); }

TeamValueImpl::TeamValueImpl(int num_pursuers, int obs_dim, NetSizes sizes) : num_pursuers_(num_pursuers) {
  net_ = register_module("net", Mlp(std::vector<int>{num_pursuers * obs_dim, 2 * sizes.hidden, sizes.hidden, 1}));
}

torch::Tensor TeamValueImpl::forward(torch::Tensor obs) {
  const int64_t B = obs.size(0), N = obs.size(1), D = obs.size(2);
  UAVP_CHECK_EQ(N, num_pursuers_);
  // Row i of the rotated team: obs of pursuers i, i+1, ..., i-1 (indices mod N), read off the doubled team.
  const torch::Tensor twice = torch::cat({obs, obs}, 1);  // [B, 2N, D]
  std::vector<torch::Tensor> rows;
  for (int64_t i = 0; i < N; ++i) rows.push_back(twice.narrow(1, i, N).reshape({B, N * D}));
  return net_->forward(torch::stack(rows, 1)).squeeze(2);  // [B, N]
}

// ---- parameter utilities ----

void InitParameters(torch::nn::Module& m, Rng& rng, double final_scale) {
  torch::NoGradGuard no_grad;
  for (auto& kv : m.named_parameters(/*recurse=*/true)) {
    torch::Tensor p = kv.value();
    const std::string& name = kv.key();
    const bool is_final = name.find("out.") != std::string::npos;
    const bool is_bias = p.dim() == 1;
    double bound = 0;
    if (is_final) {
      bound = final_scale;
    } else if (!is_bias) {
      bound = 1.0 / std::sqrt(static_cast<double>(p.size(1)));
    } else if (name.find("gru") != std::string::npos) {
      bound = 0;  // GRU biases start at zero
    }
    std::vector<float> v(static_cast<size_t>(p.numel()));
    for (float& x : v) x = bound == 0 ? 0.0f : static_cast<float>(rng.Uniform(-bound, bound));
    p.copy_(torch::from_blob(v.data(), p.sizes(), torch::kFloat32));
  }
}

void HardUpdate(torch::nn::Module& dst, const torch::nn::Module& src) {
  torch::NoGradGuard no_grad;
  const auto d = dst.parameters(), s = src.parameters();
  UAVP_CHECK_EQ(d.size(), s.size());
  for (size_t i = 0; i < d.size(); ++i) d[i].copy_(s[i]);
}

void SoftUpdate(torch::nn::Module& dst, const torch::nn::Module& src, double tau) {
  torch::NoGradGuard no_grad;
  const auto d = dst.parameters(), s = src.parameters();
  UAVP_CHECK_EQ(d.size(), s.size());
  for (size_t i = 0; i < d.size(); ++i) d[i].mul_(1.0 - tau).add_(s[i], tau);
}

void SetComputeThreadsHere(int threads) { torch::set_num_threads(threads < 1 ? 1 : threads); }

int64_t CountParameters(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

std::string ShapeText(const torch::Tensor& t) {
  std::string s = "[";
  for (int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
  return s + "] " + std::string(c10::toString(t.scalar_type()));
}

namespace {

// Throws unless `got` has `want`'s sizes and dtype and is dense; `what` names the tensor.
void ExpectLike(const torch::Tensor& got, const std::vector<int64_t>& sizes, c10::ScalarType dtype,
                const std::string& what) {
  CheckDense(got, what);
  if (got.sizes() != c10::IntArrayRef(sizes) || got.scalar_type() != dtype) {
    torch::Tensor want = torch::empty(sizes, torch::TensorOptions().dtype(dtype));
    throw std::runtime_error(what + " is " + ShapeText(got) + ", the network needs " + ShapeText(want));
  }
}

}  // namespace

void CheckDense(const torch::Tensor& t, const std::string& what) {
  if (!t.defined()) throw std::runtime_error(what + " is missing");
  if (t.layout() != torch::kStrided || !t.device().is_cpu() || !t.is_contiguous() || t.storage_offset() < 0 ||
      !t.has_storage()) {
    throw std::runtime_error(what + " is not a dense CPU tensor");
  }
  const uint64_t need = (static_cast<uint64_t>(t.storage_offset()) + static_cast<uint64_t>(t.numel())) *
                        static_cast<uint64_t>(t.element_size());
  if (t.numel() > 0 && need > t.storage().nbytes()) {
    throw std::runtime_error(what + " (" + ShapeText(t) + " at offset " + std::to_string(t.storage_offset()) +
                             ") lies beyond its storage of " + std::to_string(t.storage().nbytes()) + " bytes");
  }
}

void LoadChecked(torch::nn::Module& m, torch::serialize::InputArchive& archive) {
  struct Want {
    std::string name;
    std::vector<int64_t> sizes;
    c10::ScalarType dtype;
  };
  std::vector<Want> want;
  for (const auto& kv : m.named_parameters()) want.push_back({"parameter " + kv.key(), kv.value().sizes().vec(),
                                                               kv.value().scalar_type()});
  for (const auto& kv : m.named_buffers()) want.push_back({"buffer " + kv.key(), kv.value().sizes().vec(),
                                                            kv.value().scalar_type()});
  m.load(archive);
  size_t i = 0;
  for (const auto& kv : m.named_parameters()) ExpectLike(kv.value(), want[i].sizes, want[i].dtype, want[i].name), ++i;
  for (const auto& kv : m.named_buffers()) ExpectLike(kv.value(), want[i].sizes, want[i].dtype, want[i].name), ++i;
}

void LoadChecked(torch::optim::Adam& opt, torch::serialize::InputArchive& archive) {
  opt.load(archive);
  size_t index = 0;
  for (const auto& group : opt.param_groups()) {
    for (const torch::Tensor& p : group.params()) {
      const std::string what = "Adam state of parameter " + std::to_string(index++);
      const auto it = opt.state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
      if (it == opt.state().end()) continue;  // not stepped yet
      const auto* s = dynamic_cast<const torch::optim::AdamParamState*>(it->second.get());
      if (s == nullptr) throw std::runtime_error(what + " is not an Adam state");
      const std::vector<int64_t> sizes = p.sizes().vec();
      ExpectLike(s->exp_avg(), sizes, p.scalar_type(), what + ": exp_avg");
      ExpectLike(s->exp_avg_sq(), sizes, p.scalar_type(), what + ": exp_avg_sq");
      if (s->max_exp_avg_sq().defined()) ExpectLike(s->max_exp_avg_sq(), sizes, p.scalar_type(), what + ": max_exp_avg_sq");
    }
  }
}

}  // namespace uavpursuit::nn
