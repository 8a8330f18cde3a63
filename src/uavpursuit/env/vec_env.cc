#include "uavpursuit/env/vec_env.h"

#include <algorithm>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/observation.h"
#include "uavpursuit/sim/autopilot.h"
#include "uavpursuit/sim/dynamics.h"

namespace uavpursuit::env {

VecEnv::VecEnv(const Scenario* scenario, const RewardConfig* reward, int num_envs, uint64_t root_seed, int threads)
    : n_p_(scenario->num_pursuers),
      obs_dim_(ObservationDim(scenario->num_pursuers, scenario->num_evaders)),
      threads_(std::max(1, threads)) {
  UAVP_CHECK(num_envs >= 1);
  envs_.resize(num_envs);
  for (int b = 0; b < num_envs; ++b) stream_seed_.push_back(DeriveSeed(root_seed, static_cast<uint64_t>(b)));
  episode_counter_.assign(num_envs, 0);
  next_seed_.assign(num_envs, 0);
  has_next_seed_.assign(num_envs, 0);
  substeps_per_env_.assign(num_envs, 0);
  obs_.assign(static_cast<size_t>(num_envs) * n_p_ * obs_dim_, 0.0f);
  rewards_.assign(static_cast<size_t>(num_envs) * n_p_, 0.0f);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
  skipped_.assign(num_envs, 0);
  chunk_completed_.resize(threads_);
  chunk_resets_.assign(threads_, 0);
  chunk_done_.assign(threads_, 0);
  // Each chunk's envs are made on the thread that steps them (no stealing), so every env's object and vectors
  // come from that thread's heap: with all 256 envs made by the calling thread, the two halves of a 3v1 step
  // took 10-20 % longer than one thread's 128 envs alone, while two threads each stepping envs they made do
  // not slow each other (docs/performance.md, "Two threads: each its own envs").
  if (threads_ > 1) pool_ = std::make_unique<ThreadPool>(threads_);
  RunChunks([&](int, int lo, int hi) {
    for (int b = lo; b < hi; ++b) envs_[b] = std::make_unique<PursuitEnv>(scenario, reward);
  }, -1);
}

std::pair<int, int> VecEnv::ChunkRange(int c) const {
  const int B = num_envs(), per = (B + num_chunks() - 1) / num_chunks();
  return {std::min(B, c * per), std::min(B, (c + 1) * per)};
}

void VecEnv::RunChunks(const std::function<void(int c, int lo, int hi)>& fn, int steal_after_us) const {
  auto run = [&](int c, int) {
    const auto [lo, hi] = ChunkRange(c);
    fn(c, lo, hi);
  };
  if (pool_) pool_->RunOwned(num_chunks(), run, steal_after_us);
  else run(0, 0);  // one chunk
}

void VecEnv::ResetOne(int b) {
  uint64_t seed = next_seed_[b];
  if (has_next_seed_[b]) has_next_seed_[b] = 0;
  else seed = DeriveSeed(stream_seed_[b], episode_counter_[b]++);
  envs_[b]->Reset(seed);
  if (observe_) envs_[b]->Observe(obs_.data() + static_cast<size_t>(b) * n_p_ * obs_dim_);
}

void VecEnv::ResetAll() {
  RunChunks([&](int, int lo, int hi) {
    for (int b = lo; b < hi; ++b) ResetOne(b);
  });
  std::fill(chunk_done_.begin(), chunk_done_.end(), 0);
  done_known_ = true;
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
}

void VecEnv::Step(const float* actions) { StepImpl(actions, nullptr, nullptr); }

void VecEnv::StepWith(float* actions, const ActionFn& policy) { StepImpl(actions, actions, &policy); }

void StepBatched(int n, PursuitEnv* const* envs, const float* const* actions, float* const* rewards,
                 StepOutcome* outcomes, float* const* obs) {
  if (n == 0) return;
  const Scenario& sc = envs[0]->scenario();
  const int n_sub = sc.substeps();
  const double dt = sc.dt_s, dt_dec = sc.decision_interval_s;
  const int n_uav = sc.num_pursuers + envs[0]->num_evaders();  // <= PursuitEnv::kMaxUavs <= kBatch
  const sim::AutopilotGains gains = envs[0]->autopilot_gains();
  // The decision's start, the substeps and its end run over the envs in lockstep: the batched sim calls
  // (autopilot, RK4, conversion back, the observations' kinematics) each take the UAVs of several envs (up to
  // kBatch), so many independent UAVs share the SIMD kernels and their dependency chains overlap. Each env
  // sees exactly the operations of PursuitEnv::Step (its phases, documented there).
  constexpr int kBatch = sim::kMaxBatch;
  static_assert(PursuitEnv::kMaxUavs <= kBatch, "one env must fit one batched call");
  int group[kBatch], group_count[kBatch];
  int m = 0, g = 0;
  {
    const sim::UavType* types[kBatch];
    const sim::UavState* states[kBatch];
    sim::AutopilotCommand cmds[kBatch];
    sim::Control controls[kBatch];
    const sim::UavType* p_types[kBatch];
    const sim::UavState* p_states[kBatch];
    sim::Control clamped[kBatch];
    double sin_max[kBatch];
    sim::CartesianState* carts[kBatch];
    sim::PreparedControl* prepared[kBatch];
    auto flush = [&] {
      sim::AutopilotMany(m, types, gains, states, cmds, dt_dec, controls);
      int q = 0;
      for (int j = 0, at = 0; j < g; ++j) {
        q += envs[group[j]]->ApplyControls(controls + at, p_types + q, p_states + q, clamped + q, sin_max + q,
                                          carts + q, prepared + q);
        at += group_count[j];
      }
      sim::PrepareAndConvertMany(q, p_types, p_states, clamped, sin_max, carts, prepared);
      m = g = 0;
    };
    for (int k = 0; k < n; ++k) {
      if (m + n_uav > kBatch) flush();
      const int c = envs[k]->CollectCommands(actions[k], types + m, states + m, cmds + m);
      group_count[g] = c;
      group[g++] = k;
      m += c;
    }
    if (g > 0) flush();
  }
  const sim::UavType* types[kBatch];
  {
    // The substeps in chunks: each batched call integrates its UAVs through the chunk in registers, then every
    // env of the group applies its rules substep by substep on the trajectory.
    const sim::CartesianState* starts[kBatch];
    const sim::PreparedControl* controls[kBatch];
    sim::SubstepTrajectories traj;
    int first[kBatch];
    const int chunk = envs[0]->substep_chunk();
    for (int s0 = 0; s0 < n_sub; s0 += chunk) {
      const int c = std::min(chunk, n_sub - s0);
      auto flush = [&] {
        sim::StepCartesianSubstepsMany(m, types, starts, controls, dt, c, &traj);
        for (int j = 0; j < g; ++j) envs[group[j]]->FinishSubsteps(c, traj, first[j]);
        m = g = 0;
      };
      for (int k = 0; k < n; ++k) {
        if (envs[k]->done()) continue;
        if (m + n_uav > kBatch) flush();
        first[g] = m;
        m += envs[k]->CollectSubsteps(types + m, starts + m, controls + m);
        group[g++] = k;
      }
      if (g > 0) flush();
    }
  }
  {
    const sim::CartesianState* carts[kBatch];
    double mus[kBatch];
    sim::UavState* outs[kBatch];
    const sim::UavState* uavs[kBatch];
    UavKinematics kin[kBatch];
    auto flush = [&] {
      sim::FromCartesianClampedMany(m, types, carts, mus, outs);
      for (int j = 0; j < g; ++j) outcomes[group[j]] = envs[group[j]]->FinishEnd(rewards[group[j]]);
      if (obs != nullptr) {
        // The observations' kinematics of every UAV of the group in one batched call.
        int q = 0;
        for (int j = 0; j < g; ++j)
          for (const sim::UavState& u : envs[group[j]]->state().uav) uavs[q++] = &u;
        KinematicsMany(q, uavs, kin);
        for (int j = 0, at = 0; j < g; ++j) {
          envs[group[j]]->Observe(obs[group[j]], kin + at);
          at += static_cast<int>(envs[group[j]]->state().uav.size());
        }
      }
      m = g = 0;
    };
    for (int k = 0; k < n; ++k) {
      if ((g + 1) * n_uav > kBatch) flush();  // every UAV of the group's envs, for the kinematics
      m += envs[k]->CollectEnd(types + m, carts + m, mus + m, outs + m);
      group[g++] = k;
    }
    if (g > 0) flush();
  }
}

void VecEnv::StepImpl(const float* actions, float* write_actions, const ActionFn* policy) {
  const int n_sub = envs_.front()->scenario().substeps();
  // Each chunk keeps its own bookkeeping (the episodes that ended): the calling thread reading every env's
  // state after the step would pull the other thread's cache lines across and back each step.
  RunChunks([&](int c, int lo, int hi) {
    std::vector<CompletedEpisode>& ended = chunk_completed_[c];
    ended.clear();
    int done = 0;
    PursuitEnv* live[kChunkMax];
    const float* act[kChunkMax];
    float* rew[kChunkMax];
    float* obs[kChunkMax];
    StepOutcome out[kChunkMax];
    int idx[kChunkMax];
    for (int base = lo; base < hi; base += kChunkMax) {
      int n = 0;
      for (int b = base; b < std::min(hi, base + kChunkMax); ++b) {
        PursuitEnv& e = *envs_[b];
        skipped_[b] = e.done();
        if (skipped_[b]) {
          ++done;
          std::fill_n(rewards_.data() + static_cast<size_t>(b) * n_p_, n_p_, 0.0f);
          continue;
        }
        int alive = 0;
        for (Status s : e.state().status) alive += s == Status::kActive;
        substeps_per_env_[b] += static_cast<uint64_t>(alive) * n_sub;
        if (policy) (*policy)(b, e, write_actions + static_cast<size_t>(b) * n_p_ * kActionDim);
        live[n] = &e;
        act[n] = actions + static_cast<size_t>(b) * n_p_ * kActionDim;
        rew[n] = rewards_.data() + static_cast<size_t>(b) * n_p_;
        obs[n] = obs_.data() + static_cast<size_t>(b) * n_p_ * obs_dim_;
        idx[n++] = b;
      }
      StepBatched(n, live, act, rew, out, observe_ ? obs : nullptr);
      for (int k = 0; k < n; ++k) {
        terminated_[idx[k]] = out[k].terminated;
        truncated_[idx[k]] = out[k].truncated;
        if (live[k]->done()) {
          ended.push_back({idx[k], live[k]->stats()});
          ++done;
        }
      }
    }
    chunk_done_[c] = done;
  });
  done_known_ = true;
  completed_.clear();
  for (int c = 0; c < num_chunks(); ++c)  // chunks in order: env indices increasing
    completed_.insert(completed_.end(), chunk_completed_[c].begin(), chunk_completed_[c].end());
}

int VecEnv::ResetDone() {
  // Each env's reset reads only its own seed stream and writes only its own slots: the chunks of StepImpl,
  // each scanning its own envs on its own thread (as in the step, the calling thread does not read the other
  // chunk's envs). The last step counted each chunk's done envs, so chunks without any are not visited.
  const int chunks = num_chunks();
  auto reset_chunk = [&](int c, int lo, int hi) {
    int count = 0;
    if (!done_known_ || chunk_done_[c] > 0)
      for (int b = lo; b < hi; ++b)
        if (envs_[b]->done()) {
          ResetOne(b);
          ++count;
        }
    chunk_resets_[c] = count;
  };
  bool others = !done_known_;  // whether a chunk other than the caller's has envs to reset
  for (int c = 1; c < chunks && !others; ++c) others = chunk_done_[c] > 0;
  if (others) {
    RunChunks(reset_chunk);
  } else {
    std::fill(chunk_resets_.begin(), chunk_resets_.end(), 0);
    const auto [lo, hi] = ChunkRange(0);
    reset_chunk(0, lo, hi);
  }
  int n = 0;
  for (int c = 0; c < chunks; ++c) n += chunk_resets_[c];
  std::fill(chunk_done_.begin(), chunk_done_.end(), 0);
  done_known_ = true;
  return n;
}

void VecEnv::ForEach(const EnvFn& fn) const {
  RunChunks([&](int, int lo, int hi) {
    for (int b = lo; b < hi; ++b) fn(b, *envs_[b]);
  });
}

uint64_t VecEnv::uav_substeps() const {
  uint64_t s = 0;
  for (uint64_t v : substeps_per_env_) s += v;
  return s;
}

}  // namespace uavpursuit::env
