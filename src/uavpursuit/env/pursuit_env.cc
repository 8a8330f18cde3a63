#include "uavpursuit/env/pursuit_env.h"

#include <algorithm>
#include <cmath>

#include "uavpursuit/common/error.h"
#include "uavpursuit/common/hash.h"
#include "uavpursuit/env/evader.h"

namespace uavpursuit::env {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kMaxUavs = PursuitEnv::kMaxUavs;
constexpr uint64_t kCommsStream = 0xC0335C4A11E1ULL;  ///< DeriveSeed stream of the channel (env/comms.h)
constexpr uint64_t kRandomizeStream = 0xD0A1A5CA1E5ULL;  ///< DeriveSeed stream of the `randomize:` draws

inline double Dist(const sim::UavState& a, const sim::UavState& b) {
  const double dx = a.x_m - b.x_m, dy = a.y_m - b.y_m, dz = a.z_m - b.z_m;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Squared minimum distance over a substep of the relative position moving linearly from r0 to r1; the
// parameter of the closest point goes to *tau (in [0, 1]).
inline double SegmentMinDist2(const double r0[3], const double r1[3], double* tau) {
  const double d[3] = {r1[0] - r0[0], r1[1] - r0[1], r1[2] - r0[2]};
  const double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  double t = 0;
  if (dd > 1e-12) t = std::clamp(-(r0[0] * d[0] + r0[1] * d[1] + r0[2] * d[2]) / dd, 0.0, 1.0);
  const double m[3] = {r0[0] + t * d[0], r0[1] + t * d[1], r0[2] + t * d[2]};
  *tau = t;
  return m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
}

inline double Dist2(const sim::UavState& a, const sim::UavState& b) {
  const double dx = a.x_m - b.x_m, dy = a.y_m - b.y_m, dz = a.z_m - b.z_m;
  return dx * dx + dy * dy + dz * dz;
}
}  // namespace

const char* ToString(Status s) {
  switch (s) {
    case Status::kActive: return "active";
    case Status::kCaptured: return "captured";
    case Status::kCrashed: return "crashed";
    case Status::kCollided: return "collided";
    case Status::kAbsent: return "absent";
  }
  return "?";
}

const char* ToString(Outcome o) {
  switch (o) {
    case Outcome::kRunning: return "running";
    case Outcome::kSuccess: return "success";
    case Outcome::kPursuersLost: return "pursuers_lost";
    case Outcome::kTimeout: return "timeout";
    case Outcome::kNumericalFailure: return "numerical_failure";
    case Outcome::kEvadersLost: return "evaders_lost";
  }
  return "?";
}

uint64_t StartFingerprint(const EnvState& s) {
  Fnv1a64 h;
  h.AddValue(static_cast<uint64_t>(s.uav.size()));
  for (const sim::UavState& u : s.uav) {
    for (const double v : {u.x_m, u.y_m, u.z_m, u.v_mps, u.gamma_rad, u.psi_rad, u.mu_rad}) h.AddValue(v);
  }
  for (const Status st : s.status) h.AddValue(static_cast<int32_t>(st));
  h.AddValue(static_cast<int32_t>(s.fan_placement));
  for (const double v : {s.draw.evader_speed_scale, s.draw.evader_agility_scale, s.draw.pursuer_distance_scale})
    h.AddValue(v);
  h.AddValue(static_cast<int32_t>(s.draw.pursuers));
  const uint64_t d = h.digest();
  return d != 0 ? d : 1;
}

PursuitEnv::PursuitEnv(const Scenario* scenario, const RewardConfig* reward, const EvaderModel* evader)
    : scenario_(scenario),
      reward_(reward),
      evader_(evader != nullptr ? evader : &ScenarioEvaderModel(*scenario)),
      n_p_(scenario->num_pursuers),
      n_e_(scenario->num_evaders),
      evader_type_(scenario->evader_type) {
  UAVP_CHECK(n_p_ + n_e_ <= kMaxUavs);
  gains_.turn_gain_ps = scenario->autopilot_turn_gain_ps;
  gains_.speed_gain_ps = scenario->autopilot_speed_gain_ps;
  const int n = n_p_ + n_e_;
  state_.uav.resize(n);
  state_.control.resize(n);
  state_.status.resize(n);
  state_.level.assign(n, -1);
  state_.target_dist_m.assign(n_p_, 0.0);
  state_.contact.assign(n_p_ * n_p_, 0);
  prev_dist_.resize(n_p_);
  prev_target_.assign(n_p_, -1);
  captured_by_.resize(n_e_);
  lost_flag_.resize(n_p_);
  prepared_.resize(n);
  cart_.resize(n);
  moving_.resize(n);
  if (scenario->comms.enabled) {
    CommState& c = state_.comm;
    c.num_pursuers = n_p_;
    c.local_dim = LocalObservationDim(n_e_);
    c.depth = scenario->comms.MaxLatency(scenario->decision_interval_s) + 1;
    const size_t N = static_cast<size_t>(n_p_), D = static_cast<size_t>(c.depth), L = static_cast<size_t>(c.local_dim);
    c.hist_uav.resize(D * N);
    c.hist_local.assign(D * N * L, 0.0f);
    c.hist_sent.assign(D, -1);
    c.arrival.assign(N * N * D, -1);
    c.bad.assign(N * N, 0);
    c.held.assign(N * N, HeldMessage{});
    c.held_local.assign(N * N * L, 0.0f);
    c.arrived_at.assign(N * N, -1);
  }
}

void PursuitEnv::Reset(uint64_t seed) {
  state_.t_s = 0;
  state_.seed = seed;
  state_.stats = EpisodeStats{};
  std::fill(state_.status.begin(), state_.status.end(), Status::kActive);
  std::fill(state_.level.begin(), state_.level.end(), -1);
  std::fill(state_.contact.begin(), state_.contact.end(), 0);
  const Randomization& dr = scenario_->randomize;
  if (dr.enabled) {
    // The scale factors' own stream: the initial condition's draws are those of the file without
    // `randomize:` (same seed), and each factor is drawn whether or not its key is set (a range [1, 1] draws 1
    // exactly), so adding one key changes no other factor. Without the section nothing is drawn here.
    Rng drng(DeriveSeed(seed, kRandomizeStream));
    state_.draw.evader_speed_scale = drng.Uniform(dr.evader_speed_scale.first, dr.evader_speed_scale.second);
    state_.draw.evader_agility_scale = drng.Uniform(dr.evader_agility_scale.first, dr.evader_agility_scale.second);
    state_.draw.pursuer_distance_scale =
        drng.Uniform(dr.pursuer_distance_scale.first, dr.pursuer_distance_scale.second);
    // The team size last (drawn only when set): the scale factors are those of the file without the key.
    state_.draw.pursuers = dr.pursuers.empty() ? 0 : dr.pursuers[drng.Below(dr.pursuers.size())];
    evader_type_ = ScaledEvaderType(*scenario_, state_.draw);
  } else {
    state_.draw = EpisodeDraw{};
  }
  for (int i = present(); i < n_p_; ++i) state_.status[i] = Status::kAbsent;
  Rng rng(seed);
  PlaceInitial(rng);
  for (int i = 0; i < n_p_; ++i) NearestEvader(i, &state_.target_dist_m[i]);
  if (scenario_->comms.enabled) {
    // The channel's own stream: the initial condition's draws are the same with and without a channel.
    CommState& c = state_.comm;
    c.rng.Seed(DeriveSeed(seed, kCommsStream));
    std::fill(c.hist_sent.begin(), c.hist_sent.end(), -1);
    std::fill(c.arrival.begin(), c.arrival.end(), -1);
    std::fill(c.bad.begin(), c.bad.end(), 0);
    std::fill(c.held.begin(), c.held.end(), HeldMessage{});
    std::fill(c.arrived_at.begin(), c.arrived_at.end(), -1);
    c.now = -1;
    ExchangeMessages();
  }
}

void PursuitEnv::PlaceInitial(Rng& rng) {
  const InitialGeometry& g = scenario_->init;
  // Evaders: a common heading, laterally spaced around a jittered centre.
  const double psi_e = rng.Uniform(g.evader_heading_deg.first, g.evader_heading_deg.second) * kDeg;
  double cx = 0, cy = 0, cz = 0;
  for (int j = 0; j < n_e_; ++j) {
    sim::UavState& e = state_.uav[n_p_ + j];
    const double lateral = (j - 0.5 * (n_e_ - 1)) * g.evader_spacing_m;
    e.x_m = g.evader_center_m[0] - std::sin(psi_e) * lateral + rng.Uniform(-1, 1) * g.evader_jitter_m[0];
    e.y_m = g.evader_center_m[1] + std::cos(psi_e) * lateral + rng.Uniform(-1, 1) * g.evader_jitter_m[1];
    e.z_m = g.evader_center_m[2] + rng.Uniform(-1, 1) * g.evader_jitter_m[2];
    // Times the speed scale (exactly 1 without `randomize:`; x * 1.0 == x, so the same bits).
    e.v_mps = rng.Uniform(g.evader_speed_mps.first, g.evader_speed_mps.second) * state_.draw.evader_speed_scale;
    e.gamma_rad = 0;
    e.psi_rad = sim::WrapPi(psi_e);
    e.mu_rad = 0;
    state_.control[n_p_ + j] = sim::Control{};
    cx += e.x_m / n_e_;
    cy += e.y_m / n_e_;
    cz += e.z_m / n_e_;
  }
  // Pursuers: a fan ahead of/behind the evaders, or a regular polygon around them -- of the present ones,
  // with the draws of a scenario whose team is just them (absent ones stay where they are, unused).
  const int n = present();
  double base = 0, step = 0;
  if (g.formation == Formation::kFan) {
    state_.fan_placement = static_cast<int>(rng.Below(g.fan_placements.size()));
    base = psi_e + (g.fan_placements[state_.fan_placement] == "behind" ? kPi : 0.0);
    const double spread = g.fan_spread_deg * kDeg;
    base -= (n > 1) ? 0.5 * spread : 0.0;
    step = (n > 1) ? spread / (n - 1) : 0.0;
  } else {
    state_.fan_placement = 0;
    base = rng.Uniform(0, 2 * kPi);
    step = 2 * kPi / n;
  }
  for (int i = n; i < n_p_; ++i) {
    state_.uav[i] = sim::UavState{};
    state_.control[i] = sim::Control{};
  }
  for (int i = 0; i < n; ++i) {
    sim::UavState& p = state_.uav[i];
    const double bearing = base + step * i;
    const double d = rng.Uniform(g.distance_m.first, g.distance_m.second) * state_.draw.pursuer_distance_scale;
    p.x_m = cx + d * std::cos(bearing) + rng.Uniform(-1, 1) * g.position_jitter_m;
    p.y_m = cy + d * std::sin(bearing) + rng.Uniform(-1, 1) * g.position_jitter_m;
    p.z_m = cz + rng.Uniform(g.altitude_offset_m.first, g.altitude_offset_m.second);
    p.z_m = std::clamp(p.z_m, scenario_->altitude_floor_m + 50, scenario_->arena_ceiling_m - 50);
    p.v_mps = rng.Uniform(g.pursuer_speed_mps.first, g.pursuer_speed_mps.second);
    p.gamma_rad = 0;
    p.psi_rad = sim::WrapPi(std::atan2(cy - p.y_m, cx - p.x_m) +
                            rng.Uniform(g.heading_jitter_deg.first, g.heading_jitter_deg.second) * kDeg);
    p.mu_rad = 0;
    state_.control[i] = sim::Control{};
  }
}

int PursuitEnv::NearestEvader(int i, double* dist_m) const {
  int best = -1;
  double best_d = 1e300;
  for (int j = 0; j < n_e_; ++j) {
    if (state_.status[n_p_ + j] != Status::kActive) continue;
    const double d = Dist(state_.uav[i], state_.uav[n_p_ + j]);
    if (d < best_d) {
      best_d = d;
      best = j;
    }
  }
  *dist_m = best >= 0 ? best_d : 0.0;
  return best;
}

StepOutcome PursuitEnv::Step(const float* actions, float* rewards) {
  BeginStep(actions);
  const int n_sub = scenario_->substeps();
  const sim::UavType* types[kMaxUavs];
  const sim::CartesianState* starts[kMaxUavs];
  const sim::PreparedControl* controls[kMaxUavs];
  sim::SubstepTrajectories traj;
  for (int s0 = 0; s0 < n_sub && !done(); s0 += substep_chunk_) {
    const int c = std::min(substep_chunk_, n_sub - s0);
    const int m = CollectSubsteps(types, starts, controls);
    sim::StepCartesianSubstepsMany(m, types, starts, controls, scenario_->dt_s, c, &traj);
    FinishSubsteps(c, traj, 0);
  }
  return EndStep(rewards);
}

void PursuitEnv::BeginStep(const float* actions) {
  const sim::UavType* types[kMaxUavs];
  const sim::UavState* states[kMaxUavs];
  sim::AutopilotCommand cmds[kMaxUavs];
  sim::Control controls[kMaxUavs];
  const int m = CollectCommands(actions, types, states, cmds);
  sim::AutopilotMany(m, types, gains_, states, cmds, scenario_->decision_interval_s, controls);
  sim::Control clamped[kMaxUavs];
  double sin_max[kMaxUavs];
  sim::CartesianState* carts[kMaxUavs];
  sim::PreparedControl* prepared[kMaxUavs];
  const int n = ApplyControls(controls, types, states, clamped, sin_max, carts, prepared);
  sim::PrepareAndConvertMany(n, types, states, clamped, sin_max, carts, prepared);
}

int PursuitEnv::CollectCommands(const float* actions, const sim::UavType** types, const sim::UavState** states,
                                sim::AutopilotCommand* cmds) {
  UAVP_CHECK(!done());
  const Scenario& sc = *scenario_;
  // EnvState::draw is the one source of the episode's evader type (a state copied in keeps its scales).
  if (sc.randomize.enabled) evader_type_ = ScaledEvaderType(sc, state_.draw);
  if (reward_->encircle_shaping == EncircleShaping::kPotential) {
    double spread[kMaxUavs];
    EncircleSpread(spread);
    for (int i = 0; i < n_p_; ++i) prev_potential_[i] = EncirclePotential(i, spread);
  }
  // Pursuer actions and the evader model -> autopilot commands (the caller runs the batched autopilot).
  int* who = command_uav_;
  double dpsi[kMaxUavs], gamma[kMaxUavs];
  int m = 0;
  for (int i = 0; i < n_p_; ++i) {
    prev_dist_[i] = state_.target_dist_m[i];
    if (reward_->closing == ClosingTarget::kSameTarget) {
      // From the state itself (not kept from the last step): a state restored from a checkpoint carries the
      // distances, not which evader they were to.
      double d;
      prev_target_[i] = state_.status[i] == Status::kActive ? NearestEvader(i, &d) : -1;
    }
    lost_flag_[i] = 0;
    if (state_.status[i] != Status::kActive) continue;
    const sim::UavState& s = state_.uav[i];
    const float* a = actions + i * kActionDim;
    const double a0 = std::clamp(static_cast<double>(a[kActionHeadingOffset]), -1.0, 1.0);
    const double a1 = std::clamp(static_cast<double>(a[kActionFlightPathAngle]), -1.0, 1.0);
    const double a2 = std::clamp(static_cast<double>(a[kActionSpeed]), -1.0, 1.0);
    const sim::UavType& t = sc.pursuer_type;
    sim::AutopilotCommand& c = cmds[m];
    dpsi[m] = a0 * kMaxHeadingOffset_rad;  // the commanded direction: below, for all pursuers at once
    gamma[m] = a1 * t.max_gamma_rad;
    c.speed_mps = t.min_speed_mps + 0.5 * (a2 + 1.0) * (t.max_speed_mps - t.min_speed_mps);
    c.max_nz = t.max_nz;
    types[m] = &t;
    states[m] = &s;
    who[m++] = i;
  }
  sim::DirectionFromHeadingOffsetMany(m, states, dpsi, gamma, cmds);
  for (int j = 0; j < n_e_; ++j) {
    const int k = n_p_ + j;
    if (state_.status[k] != Status::kActive) continue;
    cmds[m] = evader_->Command(sc, state_, k, &state_.level[k]);
    types[m] = &evader_type_;
    states[m] = &state_.uav[k];
    who[m++] = k;
  }
  commands_ = m;
  return m;
}

int PursuitEnv::ApplyControls(const sim::Control* commanded, const sim::UavType** types,
                              const sim::UavState** states, sim::Control* controls, double* sin_max,
                              sim::CartesianState** carts, sim::PreparedControl** prepared) {
  const Scenario& sc = *scenario_;
  for (int q = 0; q < commands_; ++q) state_.control[command_uav_[q]] = commanded[q];
  std::fill(captured_by_.begin(), captured_by_.end(), -1);
  // The inputs of sim::Prepare and sim::ToCartesian of every moving UAV (the caller's batched call).
  const double sin_max_gamma[2] = {std::sin(sc.pursuer_type.max_gamma_rad), std::sin(evader_type_.max_gamma_rad)};
  int m = 0;
  for (int k = 0; k < n_p_ + n_e_; ++k) {
    moving_[k] = state_.status[k] == Status::kActive;
    if (!moving_[k]) continue;
    types[m] = k < n_p_ ? &sc.pursuer_type : &evader_type_;
    states[m] = &state_.uav[k];
    controls[m] = state_.control[k];
    sin_max[m] = sin_max_gamma[k < n_p_ ? 0 : 1];
    carts[m] = &cart_[k];
    prepared[m] = &prepared_[k];
    ++m;
  }
  // The substeps (CollectSubsteps -> sim::StepCartesianSubstepsMany -> FinishSubsteps) then integrate these
  // Cartesian states; positions are written back every substep for the rule checks, speed and angles in EndStep.
  return m;
}

StepOutcome PursuitEnv::EndStep(float* rewards) {
  const sim::UavType* types[kMaxUavs];
  const sim::CartesianState* carts[kMaxUavs];
  double mus[kMaxUavs];
  sim::UavState* outs[kMaxUavs];
  const int n = CollectEnd(types, carts, mus, outs);
  sim::FromCartesianClampedMany(n, types, carts, mus, outs);
  return FinishEnd(rewards);
}

int PursuitEnv::CollectEnd(const sim::UavType** types, const sim::CartesianState** carts, double* mus,
                           sim::UavState** outs) {
  // After a numerical failure the states keep their last finite values (nothing non-finite leaks out).
  if (state_.stats.outcome == Outcome::kNumericalFailure) return 0;
  int n = 0;
  for (int k = 0; k < n_p_ + n_e_; ++k) {
    if (!moving_[k]) continue;
    types[n] = k < n_p_ ? &scenario_->pursuer_type : &evader_type_;
    carts[n] = &cart_[k];
    mus[n] = prepared_[k].mu_rad;
    outs[n] = &state_.uav[k];
    ++n;
  }
  return n;
}

StepOutcome PursuitEnv::FinishEnd(float* rewards) {
  const Scenario& sc = *scenario_;
  EpisodeStats& st = state_.stats;
  st.decisions += 1;
  if (st.outcome == Outcome::kRunning && state_.t_s >= sc.time_limit_s - 1e-9) st.outcome = Outcome::kTimeout;
  st.duration_s = state_.t_s;

  for (int i = 0; i < n_p_; ++i) {
    if (state_.status[i] == Status::kActive) NearestEvader(i, &state_.target_dist_m[i]);
  }
  ComputeRewards(prev_dist_, captured_by_, lost_flag_, rewards);
  double mean = 0;
  for (int i = 0; i < n_p_; ++i) mean += rewards[i];
  st.team_reward += mean / present();

  StepOutcome out;
  out.terminated = st.outcome == Outcome::kSuccess || st.outcome == Outcome::kPursuersLost ||
                   st.outcome == Outcome::kEvadersLost;
  out.truncated = st.outcome == Outcome::kTimeout || st.outcome == Outcome::kNumericalFailure;
  ExchangeMessages();
  return out;
}

int PursuitEnv::CollectSubsteps(const sim::UavType** types, const sim::CartesianState** starts,
                                const sim::PreparedControl** controls) {
  if (done()) return 0;
  const Scenario& sc = *scenario_;
  // Every live UAV, from its integrator state, with its held control.
  int m = 0;
  for (int k = 0; k < n_p_ + n_e_; ++k) {
    if (state_.status[k] != Status::kActive) continue;
    types[m] = k < n_p_ ? &sc.pursuer_type : &evader_type_;
    starts[m] = &cart_[k];
    controls[m] = &prepared_[k];
    chunk_index_[k] = m++;
  }
  return m;
}

void PursuitEnv::SetSubstepChunking(int chunk, bool skip_quiet) {
  UAVP_CHECK(chunk >= 1 && chunk <= sim::kMaxSubsteps);
  substep_chunk_ = chunk;
  skip_quiet_ = skip_quiet;
}

bool PursuitEnv::QuietChunk(int count, const sim::SubstepTrajectories& traj, int first) const {
  const Scenario& sc = *scenario_;
  const int n = n_p_ + n_e_;
  const double dt = sc.dt_s;
  int q[kMaxUavs];         // the active UAVs' indices in traj (inactive: -1)
  double reach_k[kMaxUavs];  // how far each can move over the chunk, at most
  double probe = 0;
  for (int k = 0; k < n; ++k) {
    q[k] = state_.status[k] == Status::kActive ? first + chunk_index_[k] : -1;
    if (q[k] < 0) continue;
    // Finite at the chunk's end is finite throughout: a non-finite position or velocity stays non-finite
    // (the next position adds the velocity; the speed clamp turns an infinite velocity into NaN).
    const sim::CartesianState end = traj.At(count - 1, q[k]);
    probe += 0.0 * end.p_W[0] + 0.0 * end.p_W[1] + 0.0 * end.p_W[2] + 0.0 * end.v_W[0] + 0.0 * end.v_W[1] +
             0.0 * end.v_W[2];
    // One substep moves a UAV by dt/6 (V1 + 2 V2 + 2 V3 + V4), each stage velocity within dt |A| of the
    // substep's start velocity, |A| <= g (|nx| + |nz cos mu| + |nz sin mu| + 1) (unit vectors), and the start
    // speed at most the type's maximum after a substep's clamp (or the chunk's start speed); a margin covers
    // the rounding.
    const sim::CartesianState& c = cart_[k];
    const sim::PreparedControl& u = prepared_[k];
    const double v0 = std::sqrt(c.v_W[0] * c.v_W[0] + c.v_W[1] * c.v_W[1] + c.v_W[2] * c.v_W[2]);
    const double vmax = std::max(v0, (k < n_p_ ? sc.pursuer_type : evader_type_).max_speed_mps);
    const double amax =
        sim::kGravity_mps2 * (std::fabs(u.nx) + std::fabs(u.nz_cos_mu) + std::fabs(u.nz_sin_mu) + 1.0);
    reach_k[k] = count * dt * (vmax + dt * amax) * 1.001 + 0.01;
  }
  if (!std::isfinite(probe)) return false;
  // Ground impacts: only a UAV that could reach the floor is checked substep by substep.
  for (int k = 0; k < n; ++k) {
    if (q[k] < 0 || cart_[k].p_W[2] - reach_k[k] > sc.altitude_floor_m) continue;
    for (int s = 0; s < count; ++s)
      if (!(traj.p[s][2][q[k]] >= sc.altitude_floor_m)) return false;
  }
  auto start_dist = [&](int a, int b) {
    const double dx = cart_[a].p_W[0] - cart_[b].p_W[0], dy = cart_[a].p_W[1] - cart_[b].p_W[1];
    const double dz = cart_[a].p_W[2] - cart_[b].p_W[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  auto dist2 = [&](int s, int a, int b) {
    const double dx = traj.p[s][0][q[a]] - traj.p[s][0][q[b]], dy = traj.p[s][1][q[a]] - traj.p[s][1][q[b]];
    const double dz = traj.p[s][2][q[a]] - traj.p[s][2][q[b]];
    return dx * dx + dy * dy + dz * dz;
  };
  // Captures: FinishSubstep skips every pair farther than the reach at a substep's end; a pair that cannot come
  // that near within the chunk is skipped here, the others checked substep by substep.
  const double reach = sc.capture_radius_m + (sc.pursuer_type.max_speed_mps + evader_type_.max_speed_mps) * dt;
  const double reach2 = reach * reach;
  for (int e = n_p_; e < n; ++e) {
    if (q[e] < 0) continue;
    for (int i = 0; i < n_p_; ++i) {
      if (q[i] < 0 || start_dist(e, i) - reach_k[e] - reach_k[i] > reach) continue;
      for (int s = 0; s < count; ++s)
        if (!(dist2(s, e, i) > reach2)) return false;
    }
  }
  // Collisions: no pair in contact before or touching at any substep.
  const double rcol = sc.collision_radius_m;
  if (rcol > 0) {
    for (int a = 0; a < n_p_; ++a) {
      if (q[a] < 0) continue;
      for (int b = a + 1; b < n_p_; ++b) {
        if (q[b] < 0) continue;
        if (state_.contact[a * n_p_ + b]) return false;
        if (start_dist(a, b) - reach_k[a] - reach_k[b] > rcol) continue;
        for (int s = 0; s < count; ++s)
          if (dist2(s, a, b) < rcol * rcol) return false;
      }
    }
  }
  return true;
}

void PursuitEnv::FinishSubsteps(int count, const sim::SubstepTrajectories& traj, int first) {
  const int n = n_p_ + n_e_;
  if (skip_quiet_ && count > 0 && QuietChunk(count, traj, first)) {
    // Nothing happens at any substep of the chunk (no impact, capture, collision or numerical failure): what
    // FinishSubstep would leave after the chunk, without its per-substep work (the clock advanced substep by
    // substep, as there).
    for (int s = 0; s < count; ++s) state_.t_s += scenario_->dt_s;
    for (int k = 0; k < n; ++k) {
      if (state_.status[k] != Status::kActive) continue;
      const int q = first + chunk_index_[k];
      sim::UavState& u = state_.uav[k];
      u.x_m = traj.p[count - 1][0][q];
      u.y_m = traj.p[count - 1][1][q];
      u.z_m = traj.p[count - 1][2][q];
      cart_[k] = traj.At(count - 1, q);
    }
    return;
  }
  // The substep at which each integrated UAV stops: the last one it was active at (its state from then on is
  // what it would have been had it stopped being integrated there).
  int last[kMaxUavs];
  for (int k = 0; k < n; ++k) last[k] = -1;
  for (int s = 0; s < count && !done(); ++s) {
    for (int k = 0; k < n; ++k)
      if (state_.status[k] == Status::kActive) last[k] = s;
    FinishSubstep(s, traj, first);
  }
  for (int k = 0; k < n; ++k)
    if (last[k] >= 0) cart_[k] = traj.At(last[k], first + chunk_index_[k]);
}

void PursuitEnv::FinishSubstep(int sub, const sim::SubstepTrajectories& traj, int first) {
  const Scenario& sc = *scenario_;
  const int n = n_p_ + n_e_;
  const double dt = sc.dt_s;
  const double(*now)[sim::kMaxBatch] = traj.p[sub];
  for (int k = 0; k < n; ++k) {
    if (state_.status[k] != Status::kActive) continue;
    const sim::CartesianState c = traj.At(sub, first + chunk_index_[k]);
    if (!sim::IsFinite(c)) {
      state_.stats.outcome = Outcome::kNumericalFailure;
      state_.t_s += dt;
      return;
    }
  }
  // Positions before the substep (for the capture segments).
  double old_p[kMaxUavs][3];
  for (int k = 0; k < n; ++k) {
    if (state_.status[k] != Status::kActive) continue;
    const int q = first + chunk_index_[k];
    sim::UavState& s = state_.uav[k];
    for (int i = 0; i < 3; ++i) old_p[k][i] = sub == 0 ? cart_[k].p_W[i] : traj.p[sub - 1][i][q];
    s.x_m = now[0][q];
    s.y_m = now[1][q];
    s.z_m = now[2][q];
  }
  EpisodeStats& st = state_.stats;
  // Ground impacts.
  for (int k = 0; k < n; ++k) {
    if (state_.status[k] == Status::kActive && state_.uav[k].z_m < sc.altitude_floor_m) {
      state_.status[k] = Status::kCrashed;
      st.crashes += 1;
      if (k < n_p_) lost_flag_[k] = 2;
    }
  }
  // Captures: closest approach along the substep (no tunnelling through the capture sphere).
  const double rc = sc.capture_radius_m;
  // A pair farther apart at the end of the substep than rc plus the most both can move in it cannot have
  // come within rc during it: skip the segment test.
  const double reach = rc + (sc.pursuer_type.max_speed_mps + evader_type_.max_speed_mps) * dt;
  const double reach2 = reach * reach;
  for (int j = 0; j < n_e_; ++j) {
    const int e = n_p_ + j;
    if (state_.status[e] != Status::kActive) continue;
    int by = -1;
    double best = rc * rc, best_tau = 1;
    for (int i = 0; i < n_p_; ++i) {
      if (state_.status[i] != Status::kActive) continue;
      const sim::UavState& p = state_.uav[i];
      const sim::UavState& q = state_.uav[e];
      const double r0[3] = {old_p[e][0] - old_p[i][0], old_p[e][1] - old_p[i][1], old_p[e][2] - old_p[i][2]};
      const double r1[3] = {q.x_m - p.x_m, q.y_m - p.y_m, q.z_m - p.z_m};
      if (r1[0] * r1[0] + r1[1] * r1[1] + r1[2] * r1[2] > reach2) continue;
      double tau;
      const double dmin = SegmentMinDist2(r0, r1, &tau);
      if (dmin < best) {
        best = dmin;
        best_tau = tau;
        by = i;
      }
    }
    if (by >= 0) {
      state_.status[e] = Status::kCaptured;
      captured_by_[j] = by;
      st.captures += 1;
      st.capture_time_s = state_.t_s + best_tau * dt;
    }
  }
  // Pursuer-pursuer collisions.
  const double rcol = sc.collision_radius_m;
  if (rcol > 0) {
    for (int a = 0; a < n_p_; ++a) {
      if (state_.status[a] != Status::kActive) continue;
      for (int b = a + 1; b < n_p_; ++b) {
        if (state_.status[b] != Status::kActive) continue;
        uint8_t& in_contact = state_.contact[a * n_p_ + b];
        const bool touching = Dist2(state_.uav[a], state_.uav[b]) < rcol * rcol;
        if (touching && !in_contact) {
          st.collisions += 1;
          lost_flag_[a] = lost_flag_[b] = 1;
        }
        in_contact = touching;
        if (touching && sc.remove_collided) {
          state_.status[a] = state_.status[b] = Status::kCollided;
          break;
        }
      }
    }
  }
  state_.t_s += dt;
  // Termination: every evader captured, or no pursuer left.
  bool any_evader = false, any_pursuer = false;
  for (int j = 0; j < n_e_; ++j) any_evader |= state_.status[n_p_ + j] == Status::kActive;
  for (int i = 0; i < n_p_; ++i) any_pursuer |= state_.status[i] == Status::kActive;
  if (!any_evader) {
    st.outcome = st.captures == n_e_ ? Outcome::kSuccess : Outcome::kEvadersLost;
  } else if (!any_pursuer) {
    st.outcome = Outcome::kPursuersLost;
  }
}

void PursuitEnv::EncircleSpread(double* spread, const bool* needed) const {
  const double range_m = reward_->encircle_range_m;
  for (int j = 0; j < n_e_; ++j) {
    spread[j] = 0;
    if (needed != nullptr && !needed[j]) continue;
    const int e = n_p_ + j;
    if (state_.status[e] != Status::kActive) continue;
    double sx = 0, sy = 0, sz = 0;
    int cnt = 0;
    for (int i = 0; i < n_p_; ++i) {
      if (state_.status[i] != Status::kActive) continue;
      const double d = Dist(state_.uav[i], state_.uav[e]);
      if (d > range_m || d < 1e-6) continue;
      sx += (state_.uav[i].x_m - state_.uav[e].x_m) / d;
      sy += (state_.uav[i].y_m - state_.uav[e].y_m) / d;
      sz += (state_.uav[i].z_m - state_.uav[e].z_m) / d;
      ++cnt;
    }
    if (cnt >= 2) spread[j] = 1.0 - std::sqrt(sx * sx + sy * sy + sz * sz) / cnt;
  }
}

double PursuitEnv::EncirclePotential(int pursuer, const double* spread) const {
  if (state_.status[pursuer] != Status::kActive) return 0.0;
  double d;
  const int j = NearestEvader(pursuer, &d);
  return EncirclePotential(j, d, spread);
}

double PursuitEnv::EncirclePotential(int nearest, double dist_m, const double* spread) const {
  return (nearest >= 0 && dist_m <= reward_->encircle_range_m) ? spread[nearest] : 0.0;
}

void PursuitEnv::ComputeRewards(const std::vector<double>& prev_dist, const std::vector<int>& captured_by,
                                const std::vector<int>& lost, float* rewards) const {
  const Scenario& sc = *scenario_;
  const RewardConfig& R = *reward_;
  const double norm = sc.pursuer_type.max_speed_mps * sc.decision_interval_s;
  int captures_now = 0;
  for (int j = 0; j < n_e_; ++j) captures_now += captured_by[j] >= 0;
  const bool success = state_.stats.outcome == Outcome::kSuccess;
  const double remaining = std::max(0.0, 1.0 - state_.t_s / sc.time_limit_s);

  const bool potential = R.encircle_shaping == EncircleShaping::kPotential;
  // Each flying pursuer's nearest live evader; the spread only around the evaders some of them are within
  // encircle_range_m of (the only ones the reward reads).
  int nearest[kMaxUavs];
  double nearest_d[kMaxUavs];
  bool needed[kMaxUavs] = {false};
  for (int i = 0; i < n_p_; ++i) {
    nearest[i] = -1;
    if (state_.status[i] != Status::kActive || success) continue;
    nearest[i] = NearestEvader(i, &nearest_d[i]);
    if (nearest[i] >= 0 && nearest_d[i] <= R.encircle_range_m) needed[nearest[i]] = true;
  }
  double spread[kMaxUavs] = {0};
  EncircleSpread(spread, needed);

  if (state_.stats.outcome == Outcome::kNumericalFailure) {
    for (int i = 0; i < n_p_; ++i) rewards[i] = static_cast<float>(-R.time);
    return;
  }
  for (int i = 0; i < n_p_; ++i) {
    double r = 0;
    const bool was_active = state_.status[i] == Status::kActive || lost[i] != 0;
    if (!was_active) {
      rewards[i] = 0;
      continue;
    }
    r -= R.time;
    // Potential shaping: + encircle * (Phi(s') - Phi(s)); the Phi(s') part is added below for a pursuer still
    // flying an unfinished episode (Phi = 0 after success or its loss).
    if (potential) r -= R.encircle * prev_potential_[i];
    if (lost[i] == 1) r -= R.collision;
    if (lost[i] == 2) r -= R.crash;
    if (state_.status[i] == Status::kActive && !success) {
      const double d = nearest_d[i];
      const int j = nearest[i];
      if (j >= 0 && prev_dist[i] > 0) {
        double closing = (prev_dist[i] - d) / norm;
        if (R.closing == ClosingTarget::kSameTarget) {
          // Toward the evader that was the nearest: none on the step it is captured (nothing taken back).
          const int jp = prev_target_[i];
          closing = jp >= 0 && captured_by[jp] < 0 && state_.status[n_p_ + jp] == Status::kActive
                        ? (prev_dist[i] - Dist(state_.uav[i], state_.uav[n_p_ + jp])) / norm
                        : 0.0;
        }
        if (d > R.encircle_range_m) {
          r += R.approach * closing;
        } else {
          r += R.approach_close * closing + (potential ? 0.0 : R.encircle * spread[j]);
        }
      }
      if (potential) r += R.encircle * EncirclePotential(j, d, spread);
      if (R.vertical > 0) {
        const double sg = std::sin(state_.uav[i].gamma_rad);
        r -= R.vertical * sg * sg;
      }
      if (R.proximity > 0) {
        for (int k = 0; k < n_p_; ++k) {
          if (k != i && state_.status[k] == Status::kActive &&
              Dist(state_.uav[i], state_.uav[k]) < R.proximity_range_m) {
            r -= R.proximity;
            break;
          }
        }
      }
    }
    r += R.capture_team * captures_now;
    for (int j = 0; j < n_e_; ++j) r += (captured_by[j] == i) ? R.capture_own : 0.0;
    if (success) r += R.success * (1.0 + remaining);
    rewards[i] = static_cast<float>(r);
  }
}

}  // namespace uavpursuit::env
