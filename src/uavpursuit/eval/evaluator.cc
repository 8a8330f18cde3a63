#include "uavpursuit/eval/evaluator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/env/evader.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/report/trajectory_csv.h"
#include "uavpursuit/report/stats.h"

namespace uavpursuit::eval {

std::string UavName(const env::Scenario& sc, int k) {
  return k < sc.num_pursuers ? "PUAV" + std::to_string(k + 1) : "EUAV" + std::to_string(k - sc.num_pursuers + 1);
}

namespace {

// Distance from UAV k to the nearest opponent still in the game before this record (an opponent removed in
// this decision counts: the capturing pursuer of an evader); NaN when there is none.
double NearestOpponent(const env::EnvState& st, int n_p, int k, const std::vector<env::Status>& last_status) {
  const bool pursuer = k < n_p;
  const size_t lo = pursuer ? n_p : 0, hi = pursuer ? st.uav.size() : n_p;
  double best = NAN;
  for (size_t j = lo; j < hi; ++j) {
    if (last_status[j] != env::Status::kActive) continue;
    const sim::UavState &a = st.uav[k], &b = st.uav[j];
    const double d = std::sqrt((a.x_m - b.x_m) * (a.x_m - b.x_m) + (a.y_m - b.y_m) * (a.y_m - b.y_m) +
                               (a.z_m - b.z_m) * (a.z_m - b.z_m));
    if (!(d >= best)) best = d;
  }
  return best;
}

}  // namespace

void RecordTrajectoryStep(const env::PursuitEnv& e, int episode, std::vector<TrajectoryRow>* rows,
                          std::vector<env::Status>* last_status) {
  const env::EnvState& st = e.state();
  const env::Scenario& sc = e.scenario();
  const int n_p = sc.num_pursuers;
  const std::vector<env::Status> before = *last_status;
  for (size_t k = 0; k < st.uav.size(); ++k) {
    // A UAV removed earlier has already written its final row.
    if ((*last_status)[k] != env::Status::kActive) continue;
    const sim::UavState& s = st.uav[k];
    TrajectoryRow r{episode, st.t_s, static_cast<int>(k), s.x_m, s.y_m, s.z_m, s.v_mps, st.status[k]};
    r.gamma_rad = s.gamma_rad;
    r.psi_rad = s.psi_rad;
    r.bank_rad = s.mu_rad;
    r.target_dist_m = NearestOpponent(st, n_p, static_cast<int>(k), before);
    if (static_cast<int>(k) >= n_p && std::isfinite(r.target_dist_m)) r.threat = env::ThreatLevelIndex(sc, r.target_dist_m);
    // Links: the teammates whose message reached this pursuer in this decision's exchange (env/comms.h); the
    // perfect channel delivers every live teammate's state every decision.
    if (static_cast<int>(k) < n_p && st.status[k] == env::Status::kActive) {
      for (int m = 0; m < n_p; ++m) {
        if (m == static_cast<int>(k)) continue;
        const bool got = e.perfect_channel()
                             ? st.status[m] == env::Status::kActive
                             : st.comm.arrived_at[static_cast<size_t>(k) * n_p + m] == st.comm.now && st.comm.now >= 0;
        if (got) r.links |= 1u << m;
      }
    }
    rows->push_back(r);
    (*last_status)[k] = st.status[k];
  }
}

EvalRun Evaluate(const env::Scenario& sc, const env::RewardConfig& reward, const policy::PursuerPolicy& policy,
                 const EvalOptions& opt) {
  // Every episode's result is held (and, past the first, its start): a billion of them exhausted memory.
  if (opt.episodes < 1 || opt.episodes > kMaxEvalEpisodes)
    throw InputError("episodes " + std::to_string(opt.episodes) + ": an evaluation takes 1 to " +
                     std::to_string(kMaxEvalEpisodes) + " episodes (more: several seeds)");
  const auto t0 = std::chrono::steady_clock::now();
  EvalRun run;
  run.episodes.resize(opt.episodes);
  const int unit = std::max(1, opt.unit_size);
  const int n_units = (opt.episodes + unit - 1) / unit;
  const int threads = opt.threads > 0 ? opt.threads : HardwareThreads();
  std::vector<std::unique_ptr<policy::PursuerPolicy>> policies;
  for (int t = 0; t < std::max(1, threads); ++t) policies.push_back(policy.Clone());
  std::vector<std::vector<TrajectoryRow>> unit_rows(n_units);
  std::mutex progress_mu;
  int done = 0;

  ParallelFor(n_units, threads, [&](int u, int tid) {
    policy::PursuerPolicy& pol = *policies[tid];
    const int first = u * unit, last = std::min(opt.episodes, first + unit);
    std::vector<env::PursuitEnv> envs;
    envs.reserve(last - first);
    std::vector<std::vector<env::Status>> last_status;
    for (int e = first; e < last; ++e) {
      envs.emplace_back(&sc, &reward);
      envs.back().Reset(DeriveSeed(opt.seed, static_cast<uint64_t>(e)));
      run.episodes[e].start = env::StartFingerprint(envs.back().state());
      last_status.push_back(envs.back().state().status);  // absent pursuers (team-size draws): never recorded
      if (e < opt.record_episodes) RecordTrajectoryStep(envs.back(), e, &unit_rows[u], &last_status.back());
    }
    const int n_p = sc.num_pursuers;
    const int D = envs.front().obs_dim();
    std::vector<const env::PursuitEnv*> live;
    std::vector<int> live_idx;
    std::vector<float> obs, actions, rewards;
    std::vector<env::PursuitEnv*> step_envs;
    std::vector<const float*> step_actions;
    std::vector<float*> step_rewards;
    std::vector<env::StepOutcome> outcomes;
    for (;;) {
      live.clear();
      live_idx.clear();
      for (size_t b = 0; b < envs.size(); ++b) {
        if (!envs[b].done()) {
          live.push_back(&envs[b]);
          live_idx.push_back(static_cast<int>(b));
        }
      }
      if (live.empty()) break;
      const int n = static_cast<int>(live.size());
      obs.resize(static_cast<size_t>(n) * n_p * D);
      actions.assign(static_cast<size_t>(n) * n_p * env::kActionDim, 0.0f);
      if (pol.needs_observations())
        for (int b = 0; b < n; ++b) live[b]->Observe(obs.data() + static_cast<size_t>(b) * n_p * D);
      pol.Act(live.data(), n, obs.data(), actions.data());
      // One decision of every live env, the sim calls batched across them (env::StepBatched).
      step_envs.resize(n);
      step_actions.resize(n);
      step_rewards.resize(n);
      outcomes.resize(n);
      rewards.resize(static_cast<size_t>(n) * n_p);
      for (int b = 0; b < n; ++b) {
        step_envs[b] = &envs[live_idx[b]];
        step_actions[b] = actions.data() + static_cast<size_t>(b) * n_p * env::kActionDim;
        step_rewards[b] = rewards.data() + static_cast<size_t>(b) * n_p;
      }
      env::StepBatched(n, step_envs.data(), step_actions.data(), step_rewards.data(), outcomes.data());
      for (int b = 0; b < n; ++b) {
        const int ep = first + live_idx[b];
        if (ep < opt.record_episodes)
          RecordTrajectoryStep(envs[live_idx[b]], ep, &unit_rows[u], &last_status[live_idx[b]]);
      }
    }
    for (size_t b = 0; b < envs.size(); ++b) {
      EpisodeResult& r = run.episodes[first + b];
      r.episode = first + static_cast<int>(b);
      r.seed = envs[b].state().seed;
      r.stats = envs[b].stats();
    }
    if (opt.progress) {
      std::lock_guard<std::mutex> lock(progress_mu);
      done += last - first;
      opt.progress(done, opt.episodes);
    }
  });
  for (auto& rows : unit_rows) run.trajectory.insert(run.trajectory.end(), rows.begin(), rows.end());
  run.summary = Summarize(run.episodes);
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

EvalSummary Summarize(const std::vector<EpisodeResult>& episodes) {
  EvalSummary s;
  s.episodes = static_cast<int>(episodes.size());
  std::vector<double> times;
  double collisions = 0, crashes = 0, reward = 0;
  for (const auto& e : episodes) {
    const auto& st = e.stats;
    if (st.success()) {
      ++s.successes;
      times.push_back(st.capture_time_s);
    }
    s.timeouts += st.outcome == env::Outcome::kTimeout;
    s.pursuers_lost += st.outcome == env::Outcome::kPursuersLost;
    s.numerical_failures += st.outcome == env::Outcome::kNumericalFailure;
    s.evaders_lost += st.outcome == env::Outcome::kEvadersLost;
    collisions += st.collisions;
    s.failures_with_collision += (!st.success() && st.collisions > 0);
    crashes += st.crashes;
    reward += st.team_reward;
  }
  const double n = std::max(1, s.episodes);
  s.success_rate = s.successes / n;
  const report::Interval w = report::WilsonInterval(s.successes, s.episodes);
  s.success_ci95[0] = w.lo;
  s.success_ci95[1] = w.hi;
  const report::MeanCi m = report::MeanWithTInterval(times);
  s.mean_capture_time_s = m.mean;
  s.capture_time_ci95[0] = m.lo;
  s.capture_time_ci95[1] = m.hi;
  if (!times.empty()) {
    std::vector<double> t = times;
    std::sort(t.begin(), t.end());
    const size_t h = t.size() / 2;
    s.median_capture_time_s = t.size() % 2 ? t[h] : 0.5 * (t[h - 1] + t[h]);
  } else {
    s.median_capture_time_s = NAN;
  }
  s.collisions_per_episode = collisions / n;
  s.crashes_per_episode = crashes / n;
  s.mean_team_reward = reward / n;
  return s;
}

void WriteTrajectoryCsv(const std::string& path, const env::Scenario& sc, const std::vector<TrajectoryRow>& rows) {
  WriteFileAtomic(path, TrajectoryCsvText(sc, rows));
}

std::string TrajectoryCsvText(const env::Scenario& sc, const std::vector<TrajectoryRow>& rows) {
  constexpr double kDeg = 180.0 / M_PI;
  std::ostringstream os;
  os.precision(10);
  os << report::kTrajectoryCsvHeader << '\n';
  for (const auto& r : rows) {
    const bool pursuer = r.uav < sc.num_pursuers;
    os << r.episode << ',' << r.t_s << ',' << UavName(sc, r.uav) << ',' << (pursuer ? "pursuer" : "evader") << ','
       << r.x_m << ',' << r.y_m << ',' << r.z_m << ',' << r.v_mps << ',' << env::ToString(r.status) << ','
       << r.gamma_rad * kDeg << ',' << r.psi_rad * kDeg << ',' << r.bank_rad * kDeg << ',';
    if (std::isfinite(r.target_dist_m)) os << r.target_dist_m;
    os << ',';
    if (!pursuer && r.threat >= 0 && r.threat < static_cast<int>(sc.threat_levels.size()))
      os << sc.threat_levels[r.threat].name;
    os << ',' << r.links << ',' << sc.name << '\n';
  }
  return os.str();
}

std::string EvalSummaryJson(const EvalRun& run, const env::Scenario& sc, const std::string& scenario_file,
                            const std::string& policy_name, const std::string& policy_spec, uint64_t seed) {
  const EvalSummary& s = run.summary;
  nlohmann::json j;
  j["scenario"] = sc.name;
  j["scenario_file"] = scenario_file;
  j["policy"] = policy_name;
  j["policy_spec"] = policy_spec;
  j["comms"] = sc.comms.Describe();
  j["comms_yaml"] = env::CommsToYaml(sc.comms);
  // The evader model that flew (a learned one by its file).
  j["evader"] = sc.evader_model == env::EvaderModelKind::kLearned ? "learned:" + sc.evader_weights_path
                                                                  : std::string(env::ToString(sc.evader_model));
  j["episodes"] = s.episodes;
  j["seed"] = seed;
  j["successes"] = s.successes;
  j["success_rate"] = s.success_rate;
  j["success_rate_ci95"] = {s.success_ci95[0], s.success_ci95[1]};
  j["mean_capture_time_s"] = FiniteOrNull(s.mean_capture_time_s);
  j["capture_time_ci95"] = {FiniteOrNull(s.capture_time_ci95[0]), FiniteOrNull(s.capture_time_ci95[1])};
  j["median_capture_time_s"] = FiniteOrNull(s.median_capture_time_s);
  j["collisions_per_episode"] = s.collisions_per_episode;
  j["ground_impacts_per_episode"] = s.crashes_per_episode;
  j["timeouts"] = s.timeouts;
  j["pursuers_lost"] = s.pursuers_lost;
  j["numerical_failures"] = s.numerical_failures;
  j["evaders_lost"] = s.evaders_lost;
  j["failures_with_collision"] = s.failures_with_collision;
  j["mean_team_reward"] = s.mean_team_reward;
  j["timing"] = {{"wall_time_s", run.wall_s}, {"episodes_per_s", s.episodes / std::max(run.wall_s, 1e-9)}};
  return DumpJson(j, 2) + "\n";
}

}  // namespace uavpursuit::eval
