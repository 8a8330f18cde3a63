#include "uavpursuit/rl/replay_buffer.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "uavpursuit/common/error.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/rl/checkpoint.h"

namespace uavpursuit::rl {

namespace {

// InputError naming replay_capacity when `floats_per_row` floats for each of `capacity` rows would not fit in
// this machine's memory (torch would fail to allocate with a many-line trace, or the kernel would kill us).
void CheckFitsInMemory(int capacity, double floats_per_row) {
  const double bytes = capacity * floats_per_row * sizeof(float);
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return;
  const double ram = static_cast<double>(pages) * static_cast<double>(page);
  if (bytes <= 0.9 * ram) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "replay_capacity = %d: the replay needs %.1f GiB, more than 90 %% of this machine's %.1f GiB",
                capacity, bytes / (1 << 30), ram / (1 << 30));
  throw InputError(buf);
}

}  // namespace

ReplayBuffer::ReplayBuffer(int capacity, int num_pursuers, int obs_dim, uint64_t seed)
    : capacity_(capacity), n_p_(num_pursuers), obs_dim_(obs_dim), rng_(seed) {
  UAVP_CHECK(capacity >= 1);
  CheckFitsInMemory(capacity, FloatsPerRow());
  obs_ = torch::zeros({capacity, n_p_, obs_dim_});
  next_obs_ = torch::zeros({capacity, n_p_, obs_dim_});
  act_ = torch::zeros({capacity, n_p_, env::kActionDim});
  rew_ = torch::zeros({capacity, n_p_});
  term_ = torch::zeros({capacity});
}

void ReplayBuffer::KeepMessages(int local_dim) {
  UAVP_CHECK(local_dim >= 1 && size_ == 0);
  CheckFitsInMemory(capacity_, FloatsPerRow() + static_cast<double>(n_p_) * n_p_ * (local_dim + 1));
  msg_dim_ = local_dim;
  msgs_ = torch::zeros({capacity_, n_p_, n_p_, msg_dim_});
  mask_ = torch::zeros({capacity_, n_p_, n_p_});
}

void ReplayBuffer::Add(int n, const float* obs, const float* act, const float* rew, const float* next_obs,
                       const float* terminated, const float* msgs, const float* mask) {
  const size_t od = static_cast<size_t>(n_p_) * obs_dim_, ad = static_cast<size_t>(n_p_) * env::kActionDim;
  const size_t kd = static_cast<size_t>(n_p_) * n_p_, md = kd * static_cast<size_t>(msg_dim_);
  UAVP_CHECK(msg_dim_ == 0 || (msgs != nullptr && mask != nullptr));
  float* pm = msg_dim_ > 0 ? msgs_.data_ptr<float>() : nullptr;
  float* pk = msg_dim_ > 0 ? mask_.data_ptr<float>() : nullptr;
  float* po = obs_.data_ptr<float>();
  float* pn = next_obs_.data_ptr<float>();
  float* pa = act_.data_ptr<float>();
  float* pr = rew_.data_ptr<float>();
  float* pt = term_.data_ptr<float>();
  for (int k = 0; k < n; ++k) {
    const size_t h = static_cast<size_t>(head_);
    std::memcpy(po + h * od, obs + k * od, od * sizeof(float));
    std::memcpy(pn + h * od, next_obs + k * od, od * sizeof(float));
    std::memcpy(pa + h * ad, act + k * ad, ad * sizeof(float));
    std::memcpy(pr + h * n_p_, rew + static_cast<size_t>(k) * n_p_, n_p_ * sizeof(float));
    pt[h] = terminated[k];
    if (pm != nullptr) {
      std::memcpy(pm + h * md, msgs + k * md, md * sizeof(float));
      std::memcpy(pk + h * kd, mask + k * kd, kd * sizeof(float));
    }
    head_ = (head_ + 1) % capacity_;
    if (size_ < capacity_) ++size_;
  }
}

std::vector<int64_t> ReplayBuffer::SampleIndices(int batch) {
  UAVP_CHECK(size_ >= 1);
  std::vector<int64_t> idx(static_cast<size_t>(batch));
  for (auto& i : idx) i = static_cast<int64_t>(rng_.Below(static_cast<uint64_t>(size_)));
  return idx;
}

Batch ReplayBuffer::Sample(int batch) {
  std::vector<int64_t> idx = SampleIndices(batch);
  const torch::Tensor index = torch::from_blob(idx.data(), {batch}, torch::kInt64).clone();
  Batch b;
  b.obs = obs_.index_select(0, index);
  b.act = act_.index_select(0, index);
  b.rew = rew_.index_select(0, index);
  b.next_obs = next_obs_.index_select(0, index);
  b.terminated = term_.index_select(0, index);
  if (msg_dim_ > 0) {
    b.msgs = msgs_.index_select(0, index);
    b.mask = mask_.index_select(0, index);
  }
  return b;
}

void ReplayBuffer::Save(torch::serialize::OutputArchive& a) const {
  a.write("head", torch::tensor(static_cast<int64_t>(head_)));
  a.write("size", torch::tensor(static_cast<int64_t>(size_)));
  a.write("capacity", torch::tensor(static_cast<int64_t>(capacity_)));
  // A partly filled buffer saves a copy of its filled rows (a view would save the whole storage); a full one
  // saves its tensors as they are, without a second copy in memory.
  auto rows = [&](const torch::Tensor& t) { return size_ == capacity_ ? t : t.narrow(0, 0, size_).clone(); };
  a.write("obs", rows(obs_));
  a.write("next_obs", rows(next_obs_));
  a.write("act", rows(act_));
  a.write("rew", rows(rew_));
  a.write("term", rows(term_));
  if (msg_dim_ > 0) {
    a.write("msgs", rows(msgs_));
    a.write("mask", rows(mask_));
  }
}

void ReplayBuffer::Load(torch::serialize::InputArchive& a, const std::string& what) {
  // Every tensor dense (ReadTensor) and of the shape this buffer's rows have: copy_ would broadcast another.
  const torch::Tensor head = ReadTensor(a, "head"), size = ReadTensor(a, "size"), cap = ReadTensor(a, "capacity");
  if (head.numel() != 1 || size.numel() != 1 || cap.numel() != 1)
    throw InputError(what + ": replay buffer head/size/capacity are not scalars");
  const int64_t n = size.item<int64_t>(), h = head.item<int64_t>();
  if (cap.item<int64_t>() != capacity_ || n < 0 || n > capacity_ || h < 0 || h >= std::max(capacity_, 1)) {
    throw InputError(what + ": replay buffer shape disagrees with the config/scenario (capacity " +
                     std::to_string(cap.item<int64_t>()) + " vs " + std::to_string(capacity_) + ", size " +
                     std::to_string(n) + ", head " + std::to_string(h) + ")");
  }
  auto rows = [&](const char* key, const torch::Tensor& like) {
    const torch::Tensor t = ReadTensor(a, key);
    std::vector<int64_t> want = like.sizes().vec();
    want[0] = n;
    if (t.sizes() != c10::IntArrayRef(want) || t.scalar_type() != like.scalar_type())
      throw InputError(what + ": replay buffer " + key + " is " + nn::ShapeText(t) + ", the config/scenario needs " + nn::ShapeText(like.narrow(0, 0, n)));
    like.narrow(0, 0, n).copy_(t);
  };
  rows("obs", obs_);
  rows("next_obs", next_obs_);
  rows("act", act_);
  rows("rew", rew_);
  rows("term", term_);
  if (msg_dim_ > 0) {
    torch::Tensor m, k;  // two: a read into a defined tensor set_s it, and it is the archive's own
    if (!a.try_read("msgs", m) || !a.try_read("mask", k))
      throw InputError(what + ": the checkpoint's replay buffer holds no messages, the config has "
                       "held_message_updates: true (it was written with false; resume with the config it was started with)");
    rows("msgs", msgs_);
    rows("mask", mask_);
  }
  size_ = static_cast<int>(n);
  head_ = static_cast<int>(h);
}

}  // namespace uavpursuit::rl
