// uavpursuit._core: the pybind11 module under the Python package python/uavpursuit (docs/design.md "Python API").
// It wraps the C++ objects as they are -- env::VecEnv for the batched env, env::PursuitEnv for one env, the
// method registry's policies -- and owns the NumPy buffers they write into: every step of the batched env is
// one C++ call with the GIL released, then one memcpy per buffer into arrays allocated once.
// Bad input raises uavpursuit.InputError (a ValueError) with the CLI's one-line message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/common/rng.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/comms.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/reward.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/env/spaces.h"
#include "uavpursuit/env/vec_env.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/policy/pursuer_policy.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/report/plot.h"

namespace py = pybind11;

namespace uavpursuit::python {
namespace {

// Past this the batch's arrays (and past kMaxThreads, common/parallel.h, a thread pool) exhaust memory before
// anything fails (VecEnv(sc, 4, threads=10**9) was killed at 100 s): one line instead.
constexpr int kMaxEnvs = 1 << 20;


using FloatArray = py::array_t<float, py::array::c_style>;
using InFloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// Actions given from Python must be finite: a NaN from a diverged network would otherwise end its episode as
// numerical_failure, far from the line that made it. Names the first bad entry by its index.
void CheckFinite(const InFloatArray& a, const char* what) {
  const float* p = a.data();
  for (py::ssize_t k = 0; k < a.size(); ++k) {
    if (std::isfinite(p[k])) continue;
    std::string index;
    py::ssize_t rest = k;
    for (py::ssize_t d = a.ndim() - 1; d >= 0; --d) {
      index = std::to_string(rest % a.shape(d)) + (index.empty() ? "" : ", ") + index;
      rest /= a.shape(d);
    }
    throw py::value_error(std::string(what) + ": actions[" + index + "] = " + std::to_string(p[k]) +
                          ": every action must be finite (values outside [-1, 1] are clipped to it)");
  }
}

// ---- Scenario: a file (or a shipped scenario's name), dict overrides, a channel override ----

/// A Python value of an override dict as a YAML node (scalars as the text yaml-cpp would read back).
YAML::Node ToYaml(py::handle h, const std::string& label, const std::string& key) {
  if (h.is_none()) return YAML::Node(YAML::NodeType::Null);
  // A NumPy scalar or array (np.float32(80), np.arange(3)) as the Python value it holds.
  if (py::hasattr(h, "dtype") && py::hasattr(h, "tolist")) return ToYaml(h.attr("tolist")(), label, key);
  if (py::isinstance<py::bool_>(h)) return YAML::Node(h.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::int_>(h)) return YAML::Node(py::str(h).cast<std::string>());
  if (py::isinstance<py::float_>(h)) {
    const double v = h.cast<double>();
    if (std::isnan(v)) return YAML::Node(".nan");
    if (std::isinf(v)) return YAML::Node(v > 0 ? ".inf" : "-.inf");
    return YAML::Node(py::repr(h).cast<std::string>());  // shortest round-trip text
  }
  if (py::isinstance<py::str>(h)) return YAML::Node(h.cast<std::string>());
  if (py::isinstance<py::dict>(h)) {
    YAML::Node n(YAML::NodeType::Map);
    for (auto kv : h.cast<py::dict>()) {
      if (!py::isinstance<py::str>(kv.first))
        throw InputError(label + ": " + (key.empty() ? std::string("overrides") : key) + ": keys must be strings, got " +
                         py::repr(kv.first).cast<std::string>());
      const std::string k = kv.first.cast<std::string>();
      n[k] = ToYaml(kv.second, label, key.empty() ? k : key + "." + k);
    }
    return n;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    YAML::Node n(YAML::NodeType::Sequence);
    int i = 0;
    for (auto v : h) n.push_back(ToYaml(v, label, key + "[" + std::to_string(i++) + "]"));
    return n;
  }
  throw InputError(label + ": " + key + " = " + py::repr(h).cast<std::string>() +
                   ": must be a number, string, bool, list or dict");
}

/// Merges `over` into `base` key by key (maps recursively; anything else replaces).
void MergeYaml(YAML::Node base, const YAML::Node& over) {
  for (auto kv : over) {
    const std::string k = kv.first.as<std::string>();
    YAML::Node cur = base[k];
    if (cur.IsMap() && kv.second.IsMap()) MergeYaml(cur, kv.second);
    else base[k] = kv.second;
  }
}

/// A scenario argument: an existing path, else a shipped scenario's name ("3v1_fan" = scenarios/3v1_fan.yaml
/// of the checkout), else the path as given (so the error names it).
std::string ResolveScenarioPath(const std::string& spec) {
  namespace fs = std::filesystem;
  if (fs::exists(spec)) return spec;
  if (spec.find('.') == std::string::npos) {  // "3v1_fan", "hard/8v3", "teams/4v2"
    const std::string p = FindDataPath("scenarios/" + spec + ".yaml");
    if (fs::exists(p)) return p;
  }
  return FindDataPath(spec);
}

struct PyScenario {
  std::shared_ptr<const env::Scenario> sc;
  std::string file;  ///< what it was loaded from ("" for text)
  /// What an evaluation of it flew (env::FlownDigest: the file's content, and the channel when comms= replaced
  /// it); "" = sc->content_digest.
  std::string flown_digest;
  const std::string& FlownDigest() const { return flown_digest.empty() ? sc->content_digest : flown_digest; }
};

PyScenario LoadScenario(const std::string& spec, py::object overrides, const std::string& comms) {
  PyScenario out;
  out.file = ResolveScenarioPath(spec);
  env::Scenario sc;
  if (overrides.is_none() || py::len(overrides) == 0) {
    sc = env::LoadScenario(out.file);
  } else {
    if (!py::isinstance<py::dict>(overrides)) throw InputError("overrides: must be a dict of scenario keys");
    const std::string label = out.file + " (with overrides)";
    const YAML::Node over = ToYaml(overrides, label, "");
    YAML::Node base = config::LoadYamlFile(out.file).node();
    MergeYaml(base, over);
    YAML::Emitter em;
    em << base;
    sc = env::ParseScenario(em.c_str(), label);
  }
  const std::string file_channel = env::CommsToYaml(sc.comms), file_evader = env::EffectiveEvader(sc);
  if (!comms.empty()) sc.comms = env::ParseCommsOverride(comms, sc.comms, "comms");
  sc.source_path = out.file;
  out.flown_digest = env::FlownDigest(sc, file_channel, file_evader);
  out.sc = std::make_shared<const env::Scenario>(std::move(sc));
  return out;
}

std::shared_ptr<const env::RewardConfig> MakeReward(py::object reward) {
  if (reward.is_none()) return std::make_shared<const env::RewardConfig>();
  if (!py::isinstance<py::dict>(reward)) throw InputError("reward: must be a dict of reward keys");
  const config::MapReader m(ToYaml(reward, "reward", ""), "reward", "");
  env::RewardConfig rc = env::ReadRewardConfig(m);
  std::string err;
  if (!rc.IsValid(&err)) throw InputError("reward: " + err);
  return std::make_shared<const env::RewardConfig>(rc);
}

py::dict StatsDict(const env::EpisodeStats& s) {
  py::dict d;
  d["outcome"] = env::ToString(s.outcome);
  d["success"] = s.success();
  d["capture_time_s"] = s.success() ? s.capture_time_s : NAN;
  d["duration_s"] = s.duration_s;
  d["decisions"] = s.decisions;
  d["captures"] = s.captures;
  d["collisions"] = s.collisions;
  d["crashes"] = s.crashes;
  d["team_reward"] = s.team_reward;
  return d;
}

/// The arena state of one env: [N+M, 8] rows x, y, z, v, gamma, psi, status, t_s (radians; status as Status).
void WriteUavState(const env::PursuitEnv& e, double* out) {
  const env::EnvState& st = e.state();
  for (size_t k = 0; k < st.uav.size(); ++k) {
    const sim::UavState& u = st.uav[k];
    double* r = out + 8 * k;
    r[0] = u.x_m, r[1] = u.y_m, r[2] = u.z_m, r[3] = u.v_mps, r[4] = u.gamma_rad, r[5] = u.psi_rad;
    r[6] = static_cast<double>(st.status[k]);
    r[7] = st.t_s;
  }
}

// ---- Policies: every registered rule and policy files, acting on a batch of envs in C++ ----

/// One user of an object at a time: a VecEnv, Env or Policy stepped from two Python threads at once (its calls
/// release the GIL) would race on its buffers and pools; the second caller gets a RuntimeError instead.
class Busy {
 public:
  Busy(std::mutex& m, const char* what) : lock_(m, std::try_to_lock) {
    if (!lock_.owns_lock())
      throw std::runtime_error(std::string(what) + ": used from two threads at once (give each thread its own)");
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

class PyPolicy {
 public:
  // A file path as `eval --policy` takes it: the working directory, else the checkout (FindDataPath).
  PyPolicy(const PyScenario& sc, const std::string& spec) : sc_(sc.sc), spec_(spec), path_(FindDataPath(spec)) {
    if (PathExists(path_)) sha256_ = Sha256OfFile(path_);  // what is loaded next (a file replaced later is not it)
    proto_ = policy::MakePolicy(path_, *sc_, "policy");
  }
  std::string name() const { return proto_->name(); }
  const std::string& spec() const { return spec_; }
  /// The policy file it was loaded from ("" for a rule).
  std::string file() const { return sha256_.empty() ? std::string() : path_; }
  /// The SHA-256 of the file as it was loaded ("" for a rule).
  const std::string& file_sha256() const { return sha256_; }
  const env::Scenario& scenario() const { return *sc_; }
  /// A copy of the policy as loaded (what `evaluate` flies: not the file as it is now).
  std::unique_ptr<policy::PursuerPolicy> Clone() const { return proto_->Clone(); }
  bool needs_observations() const { return proto_->needs_observations(); }

  /// Actions [n, N, 3] for `n` live envs with observations `obs` [n, N, D] (may be null when not needed), in
  /// units of 64 envs (fixed, so the result does not depend on `threads`), one policy clone per thread.
  void Act(const env::PursuitEnv* const* envs, int n, const float* obs, float* actions, int threads) {
    const Busy busy(busy_, "Policy");
    const int np = sc_->num_pursuers, D = env::ObservationDim(np, sc_->num_evaders);
    constexpr int kUnit = 64;
    const int units = (n + kUnit - 1) / kUnit;
    threads = std::max(1, std::min(threads, units));
    while (static_cast<int>(clones_.size()) < threads) clones_.push_back(proto_->Clone());
    // A persistent pool: starting threads on every call cost more than a rule's actions for 256 envs.
    if (!pool_ || pool_->size() != threads) pool_ = std::make_unique<ThreadPool>(threads);  // 1: no workers
    auto act = [&](int u, int tid) {
      const int lo = u * kUnit, m = std::min(n, lo + kUnit) - lo;
      clones_[tid]->Act(envs + lo, m, obs ? obs + static_cast<size_t>(lo) * np * D : nullptr,
                        actions + static_cast<size_t>(lo) * np * env::kActionDim);
    };
    pool_->Run(units, act);
  }

  void CheckLayout(const env::Scenario& other, const std::string& what) const {
    if (other.num_pursuers != sc_->num_pursuers || other.num_evaders != sc_->num_evaders)
      throw InputError("policy '" + spec_ + "': made for " + std::to_string(sc_->num_pursuers) + "v" +
                       std::to_string(sc_->num_evaders) + ", used on " + what + " of " +
                       std::to_string(other.num_pursuers) + "v" + std::to_string(other.num_evaders) +
                       " (make it with that env's scenario)");
  }

 private:
  std::shared_ptr<const env::Scenario> sc_;
  std::string spec_;
  std::string path_;  ///< spec_ resolved as a path (FindDataPath)
  std::string sha256_;  ///< of the file at path_ when it was loaded ("" for a rule)
  std::unique_ptr<policy::PursuerPolicy> proto_;
  std::vector<std::unique_ptr<policy::PursuerPolicy>> clones_;
  std::unique_ptr<ThreadPool> pool_;  ///< Act's threads, kept between calls
  std::mutex busy_;
};

// ---- The batched env ----

class PyVecEnv {
 public:
  PyVecEnv(const PyScenario& sc, int num_envs, uint64_t seed, int threads, bool autoreset, py::object reward)
      : sc_(sc.sc), reward_(MakeReward(reward)), seed_(seed), threads_(threads), autoreset_(autoreset) {
    if (num_envs < 1) throw InputError("num_envs " + std::to_string(num_envs) + ": must be >= 1");
    if (threads < 1 || threads > kMaxThreads)
      throw InputError("threads " + std::to_string(threads) + ": must be in [1, " + std::to_string(kMaxThreads) + "]");
    if (num_envs > kMaxEnvs)
      throw InputError("num_envs " + std::to_string(num_envs) + ": must be at most " + std::to_string(kMaxEnvs) +
                       " (the batch's arrays are allocated up front)");
    B_ = num_envs;
    threads_ = std::min(threads_, B_);  // a thread per env at most: more would only wait
    N_ = sc_->num_pursuers;
    M_ = sc_->num_evaders;
    D_ = env::ObservationDim(N_, M_);
    venv_ = std::make_unique<env::VecEnv>(sc_.get(), reward_.get(), B_, seed_, threads_);
    obs_ = FloatArray({B_, N_, D_});
    final_obs_ = FloatArray({B_, N_, D_});
    rewards_ = FloatArray({B_, N_});
    actions_ = FloatArray({B_, N_, env::kActionDim});
    terminated_ = py::array_t<bool>(B_);
    truncated_ = py::array_t<bool>(B_);
    done_ = py::array_t<bool>(B_);
    alive_ = py::array_t<bool>({B_, N_});
    evader_alive_ = py::array_t<bool>({B_, M_});
    captures_ = py::array_t<int32_t>(B_);
    collisions_ = py::array_t<int32_t>(B_);
    crashes_ = py::array_t<int32_t>(B_);
    decisions_ = py::array_t<int32_t>(B_);
    time_s_ = py::array_t<double>(B_);
    episode_seed_ = py::array_t<uint64_t>(B_);
    std::fill_n(actions_.mutable_data(), actions_.size(), 0.0f);
    std::fill_n(final_obs_.mutable_data(), final_obs_.size(), 0.0f);
    info_["alive"] = alive_;
    info_["evader_alive"] = evader_alive_;
    info_["captures"] = captures_;
    info_["collisions"] = collisions_;
    info_["crashes"] = crashes_;
    info_["decisions"] = decisions_;
    info_["time_s"] = time_s_;
    info_["seed"] = episode_seed_;
    info_["done"] = done_;
    if (autoreset_) info_["final_obs"] = final_obs_;
  }

  py::tuple Reset(py::object seed, py::object seeds) {
    const Busy busy(busy_, "VecEnv");
    std::vector<uint64_t> explicit_seeds;
    if (!seeds.is_none()) {
      auto a = seeds.cast<py::array_t<uint64_t, py::array::c_style | py::array::forcecast>>();
      if (a.ndim() != 1 || a.shape(0) != B_)
        throw py::value_error("reset: seeds must have shape (" + std::to_string(B_) + ",)");
      explicit_seeds.assign(a.data(), a.data() + B_);
    }
    if (!seed.is_none()) {
      seed_ = seed.cast<uint64_t>();
      py::gil_scoped_release nogil;
      venv_ = std::make_unique<env::VecEnv>(sc_.get(), reward_.get(), B_, seed_, threads_);
    }
    {
      py::gil_scoped_release nogil;
      venv_->ResetAll();
      if (!explicit_seeds.empty()) {
        for (int b = 0; b < B_; ++b) {
          venv_->env(b).Reset(explicit_seeds[b]);
          venv_->env(b).Observe(venv_->mutable_obs() + static_cast<size_t>(b) * N_ * D_);
        }
      }
      std::fill_n(terminated_.mutable_data(), B_, false);
      std::fill_n(truncated_.mutable_data(), B_, false);
      completed_.clear();
      PostStep();
      std::fill_n(rewards_.mutable_data(), rewards_.size(), 0.0f);  // not the last episode's last rewards
    }
    started_ = true;
    info_["episodes"] = py::none();
    return py::make_tuple(obs_, info_);
  }

  py::tuple Step(const InFloatArray& actions) {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    if (actions.ndim() != 3 || actions.shape(0) != B_ || actions.shape(1) != N_ ||
        actions.shape(2) != env::kActionDim)
      throw py::value_error("step: actions must have shape (" + std::to_string(B_) + ", " + std::to_string(N_) +
                            ", " + std::to_string(env::kActionDim) + ") [num_envs, num_pursuers, 3], got " +
                            ShapeText(actions));
    CheckFinite(actions, "step");
    {
      py::gil_scoped_release nogil;
      venv_->Step(actions.data());
      Finish();
    }
    return Result();
  }

  /// One step with the actions of `pol` for the current state of every live env (computed in C++; they are
  /// left in last_actions).
  py::tuple StepPolicy(PyPolicy& pol) {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    pol.CheckLayout(*sc_, "a VecEnv");
    {
      py::gil_scoped_release nogil;
      ActInto(pol, actions_.mutable_data());
      venv_->Step(actions_.data());
      Finish();
    }
    return Result();
  }

  /// The policy's actions for every env's current state (zeros for frozen envs), without stepping.
  FloatArray Act(PyPolicy& pol) {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    pol.CheckLayout(*sc_, "a VecEnv");
    FloatArray out({B_, N_, env::kActionDim});
    {
      py::gil_scoped_release nogil;
      ActInto(pol, out.mutable_data());
    }
    return out;
  }

  /// [B, N+M, 8]: x, y, z (m), v (m/s), gamma, psi (rad), status (0 active, 1 captured, 2 crashed, 3 collided),
  /// t (s) of every UAV (pursuers first), the current state (after an auto-reset: the new episode's).
  py::array_t<double> UavStates() {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    py::array_t<double> out({B_, N_ + M_, 8});
    double* p = out.mutable_data();
    for (int b = 0; b < B_; ++b) WriteUavState(std::as_const(*venv_).env(b), p + static_cast<size_t>(b) * (N_ + M_) * 8);
    return out;
  }

  /// Env b's held messages (env::PursuitEnv::ReceivedMessages): msgs [N, N, L], mask [N, N].
  py::tuple ReceivedMessages(int b) {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    if (b < 0 || b >= B_) throw py::index_error("env index " + std::to_string(b));
    const int L = env::LocalObservationDim(M_);
    FloatArray msgs({N_, N_, L}), mask({N_, N_});
    std::as_const(*venv_).env(b).ReceivedMessages(msgs.mutable_data(), mask.mutable_data());
    return py::make_tuple(msgs, mask);
  }

  /// The C++ reference loop for benchmarks: `steps` decisions of VecEnv::Step + ResetDone (what a C++ learner
  /// runs, reading obs in place), with actions cycling through `bank` [K, B, N, 3] or from `pol`; no Python and
  /// no copies in between. Leaves the env in an unspecified state (reset() after). Returns the wall seconds.
  double NativeLoop(int steps, py::object bank, PyPolicy* pol) {
    const Busy busy(busy_, "VecEnv");
    CheckStarted();
    const float* acts = nullptr;
    size_t per = static_cast<size_t>(B_) * N_ * env::kActionDim;
    py::ssize_t K = 0;
    InFloatArray a;
    if (!bank.is_none()) {
      a = bank.cast<InFloatArray>();
      if (a.ndim() != 4 || a.shape(1) != B_ || a.shape(2) != N_ || a.shape(3) != env::kActionDim)
        throw py::value_error("actions bank must have shape (K, B, N, 3)");
      acts = a.data();
      K = a.shape(0);
    } else if (pol == nullptr) {
      throw py::value_error("native loop: give an actions bank or a policy");
    } else {
      pol->CheckLayout(*sc_, "a VecEnv");
    }
    py::gil_scoped_release nogil;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) {
      if (acts) {
        venv_->Step(acts + (k % K) * per);
      } else {
        ActInto(*pol, actions_.mutable_data());
        venv_->Step(actions_.data());
      }
      venv_->ResetDone();
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  int num_envs() const { return B_; }
  int num_pursuers() const { return N_; }
  int num_evaders() const { return M_; }
  int obs_dim() const { return D_; }
  int threads() const { return threads_; }
  bool autoreset() const { return autoreset_; }
  uint64_t seed() const { return seed_; }
  uint64_t uav_substeps() const { return venv_->uav_substeps(); }
  const FloatArray& last_actions() const { return actions_; }
  PyScenario scenario() const { return {sc_, sc_->source_path}; }

 private:
  static std::string ShapeText(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
  }
  void CheckStarted() const {
    if (!started_) throw std::runtime_error("VecEnv: call reset() before step()");
  }

  void ActInto(PyPolicy& pol, float* actions) {
    live_.clear();
    live_idx_.clear();
    for (int b = 0; b < B_; ++b)
      if (!std::as_const(*venv_).env(b).done()) {
        live_.push_back(&std::as_const(*venv_).env(b));
        live_idx_.push_back(b);
      }
    const int n = static_cast<int>(live_.size());
    const size_t ob = static_cast<size_t>(N_) * D_, ab = static_cast<size_t>(N_) * env::kActionDim;
    if (n == B_) {
      pol.Act(live_.data(), n, venv_->obs(), actions, threads_);
      return;
    }
    std::fill_n(actions, static_cast<size_t>(B_) * ab, 0.0f);
    if (n == 0) return;
    gather_obs_.resize(n * ob);
    gather_act_.assign(n * ab, 0.0f);
    if (pol.needs_observations())
      for (int i = 0; i < n; ++i)
        std::memcpy(gather_obs_.data() + i * ob, venv_->obs() + live_idx_[i] * ob, sizeof(float) * ob);
    pol.Act(live_.data(), n, gather_obs_.data(), gather_act_.data(), threads_);
    for (int i = 0; i < n; ++i)
      std::memcpy(actions + live_idx_[i] * ab, gather_act_.data() + i * ab, sizeof(float) * ab);
  }

  /// After venv_->Step (GIL released): flags, masks, counters, completed episodes; the auto-reset; obs.
  void Finish() {
    std::memcpy(terminated_.mutable_data(), venv_->terminated(), B_);
    std::memcpy(truncated_.mutable_data(), venv_->truncated(), B_);
    completed_ = venv_->completed();
    PostStep();  // also the rewards and the observations, each env's on the thread that stepped it
    const size_t ob = static_cast<size_t>(N_) * D_;
    if (autoreset_ && !completed_.empty()) {
      float* fo = final_obs_.mutable_data();
      for (const auto& c : completed_)
        std::memcpy(fo + c.env_index * ob, venv_->obs() + c.env_index * ob, sizeof(float) * ob);
      venv_->ResetDone();
      // The new episodes' seeds; the step's outcome (alive, counters) stays the ended episode's.
      uint64_t* seeds = episode_seed_.mutable_data();
      for (const auto& c : completed_) seeds[c.env_index] = std::as_const(*venv_).env(c.env_index).state().seed;
      bool* done = done_.mutable_data();
      for (const auto& c : completed_) done[c.env_index] = false;
      for (const auto& c : completed_)  // the new episodes' first observations
        std::memcpy(obs_.mutable_data() + c.env_index * ob, venv_->obs() + c.env_index * ob, sizeof(float) * ob);
    }
  }

  /// The step's per-env outputs into the NumPy buffers (rewards, observations, masks, counters), each env's on
  /// the thread that stepped it (VecEnv::ForEach): from this thread, reading every env of the other threads
  /// cost 20-90 us per step on two threads (docs/performance.md "Python API").
  void PostStep() {
    bool* alive = alive_.mutable_data();
    bool* ealive = evader_alive_.mutable_data();
    bool* done = done_.mutable_data();
    int32_t *cap = captures_.mutable_data(), *col = collisions_.mutable_data(), *cr = crashes_.mutable_data(),
            *dec = decisions_.mutable_data();
    double* t = time_s_.mutable_data();
    uint64_t* seeds = episode_seed_.mutable_data();
    float* rew = rewards_.mutable_data();
    float* obs = obs_.mutable_data();
    const size_t ob = static_cast<size_t>(N_) * D_;
    const env::VecEnv& venv = *venv_;
    venv.ForEach([&](int b, const env::PursuitEnv& e) {
      const env::EnvState& st = e.state();
      for (int i = 0; i < N_; ++i) alive[b * N_ + i] = st.status[i] == env::Status::kActive;
      for (int j = 0; j < M_; ++j) ealive[b * M_ + j] = st.status[N_ + j] == env::Status::kActive;
      cap[b] = st.stats.captures;
      col[b] = st.stats.collisions;
      cr[b] = st.stats.crashes;
      dec[b] = st.stats.decisions;
      t[b] = st.t_s;
      seeds[b] = st.seed;
      done[b] = e.done();
      std::memcpy(rew + b * N_, venv.rewards() + b * N_, sizeof(float) * N_);
      std::memcpy(obs + b * ob, venv.obs() + b * ob, sizeof(float) * ob);
    });
  }

  py::tuple Result() {
    if (completed_.empty()) {
      info_["episodes"] = py::none();
    } else {
      const py::ssize_t k = static_cast<py::ssize_t>(completed_.size());
      py::array_t<int64_t> env_idx(k);
      py::array_t<bool> success(k);
      py::array_t<double> cap_t(k), dur(k), team(k);
      py::array_t<int32_t> decisions(k), captures(k), collisions(k), crashes(k);
      py::list outcome;
      for (py::ssize_t i = 0; i < k; ++i) {
        const env::EpisodeStats& s = completed_[i].stats;
        env_idx.mutable_data()[i] = completed_[i].env_index;
        success.mutable_data()[i] = s.success();
        cap_t.mutable_data()[i] = s.success() ? s.capture_time_s : NAN;
        dur.mutable_data()[i] = s.duration_s;
        team.mutable_data()[i] = s.team_reward;
        decisions.mutable_data()[i] = s.decisions;
        captures.mutable_data()[i] = s.captures;
        collisions.mutable_data()[i] = s.collisions;
        crashes.mutable_data()[i] = s.crashes;
        outcome.append(env::ToString(s.outcome));
      }
      py::dict ep;
      ep["env"] = env_idx;
      ep["outcome"] = outcome;
      ep["success"] = success;
      ep["capture_time_s"] = cap_t;
      ep["duration_s"] = dur;
      ep["decisions"] = decisions;
      ep["captures"] = captures;
      ep["collisions"] = collisions;
      ep["crashes"] = crashes;
      ep["team_reward"] = team;
      info_["episodes"] = ep;
    }
    return py::make_tuple(obs_, rewards_, terminated_, truncated_, info_);
  }

  std::shared_ptr<const env::Scenario> sc_;
  std::shared_ptr<const env::RewardConfig> reward_;
  uint64_t seed_;
  int threads_;
  bool autoreset_;
  bool started_ = false;
  int B_, N_, M_, D_;
  std::unique_ptr<env::VecEnv> venv_;
  FloatArray obs_, final_obs_, rewards_, actions_;
  py::array_t<bool> terminated_, truncated_, done_, alive_, evader_alive_;
  py::array_t<int32_t> captures_, collisions_, crashes_, decisions_;
  py::array_t<double> time_s_;
  py::array_t<uint64_t> episode_seed_;
  py::dict info_;
  std::vector<env::CompletedEpisode> completed_;
  std::vector<const env::PursuitEnv*> live_;
  std::vector<int> live_idx_;
  std::vector<float> gather_obs_, gather_act_;
  std::mutex busy_;
};

// ---- One env (under the PettingZoo-style ParallelEnv), with the trajectory recorder of `eval --record` ----

class PyEnv {
 public:
  PyEnv(const PyScenario& sc, py::object reward, bool record)
      : sc_(sc.sc), reward_(MakeReward(reward)), env_(sc_.get(), reward_.get()), record_(record) {}

  /// Starts an episode from `seed` (an episode seed, as `eval` uses DeriveSeed(--seed, i) for episode i).
  /// The recording restarts (or, with `keep`, goes on after the previous episodes' rows), its rows numbered
  /// `episode`.
  void Reset(uint64_t seed, int episode, bool keep) {
    const Busy busy(busy_, "Env");
    env_.Reset(seed);
    started_ = true;
    episode_ = episode;
    if (!keep) rows_.clear();
    last_status_.assign(env_.state().status.size(), env::Status::kActive);
    Record();
  }

  py::tuple Step(const InFloatArray& actions) {
    const Busy busy(busy_, "Env");
    if (!started_) throw std::runtime_error("Env: call reset() before step()");
    if (env_.done()) throw std::runtime_error("Env: the episode is over; call reset()");
    const int N = env_.num_pursuers();
    if (actions.size() != static_cast<py::ssize_t>(N) * env::kActionDim)
      throw py::value_error("step: actions must hold " + std::to_string(N) + " x 3 values");
    CheckFinite(actions, "step");
    FloatArray rewards(N);
    env::StepOutcome out;
    {
      py::gil_scoped_release nogil;
      out = env_.Step(actions.data(), rewards.mutable_data());
      Record();
    }
    return py::make_tuple(rewards, out.terminated, out.truncated);
  }

  /// The policy's actions [N, 3] for the current state.
  FloatArray Act(PyPolicy& pol) {
    const Busy busy(busy_, "Env");
    if (!started_ || env_.done()) throw std::runtime_error("Env: act() needs a running episode");
    pol.CheckLayout(*sc_, "an Env");
    FloatArray out({env_.num_pursuers(), env::kActionDim});
    FloatArray obs = Observe();
    const env::PursuitEnv* e = &env_;
    py::gil_scoped_release nogil;
    pol.Act(&e, 1, obs.data(), out.mutable_data(), 1);
    return out;
  }

  FloatArray Observe() const {
    FloatArray obs({env_.num_pursuers(), env_.obs_dim()});
    env_.Observe(obs.mutable_data());
    return obs;
  }

  py::tuple ReceivedMessages() const {
    const int N = env_.num_pursuers(), L = env::LocalObservationDim(env_.num_evaders());
    FloatArray msgs({N, N, L}), mask({N, N});
    env_.ReceivedMessages(msgs.mutable_data(), mask.mutable_data());
    return py::make_tuple(msgs, mask);
  }

  py::array_t<double> UavStates() const {
    py::array_t<double> out({env_.num_pursuers() + env_.num_evaders(), 8});
    WriteUavState(env_, out.mutable_data());
    return out;
  }

  std::vector<int> Status() const {
    std::vector<int> s;
    for (env::Status v : env_.state().status) s.push_back(static_cast<int>(v));
    return s;
  }

  /// The recorded rows as columns (the CSV's: episode, t_s, uav, x_m, y_m, z_m, v_mps, status).
  py::dict Trajectory() const {
    const py::ssize_t n = static_cast<py::ssize_t>(rows_.size());
    py::array_t<int32_t> ep(n), uav(n), status(n);
    py::array_t<double> t(n), x(n), y(n), z(n), v(n);
    for (py::ssize_t i = 0; i < n; ++i) {
      const eval::TrajectoryRow& r = rows_[i];
      ep.mutable_data()[i] = r.episode;
      uav.mutable_data()[i] = r.uav;
      status.mutable_data()[i] = static_cast<int32_t>(r.status);
      t.mutable_data()[i] = r.t_s;
      x.mutable_data()[i] = r.x_m;
      y.mutable_data()[i] = r.y_m;
      z.mutable_data()[i] = r.z_m;
      v.mutable_data()[i] = r.v_mps;
    }
    py::dict d;
    d["episode"] = ep;
    d["t_s"] = t;
    d["uav"] = uav;
    d["x_m"] = x;
    d["y_m"] = y;
    d["z_m"] = z;
    d["v_mps"] = v;
    d["status"] = status;
    return d;
  }

  /// The CSV `uavpursuit eval --record` writes (eval::WriteTrajectoryCsv, atomic).
  void WriteTrajectory(const std::string& path) const {
    if (!record_) throw std::runtime_error("Env: made with record=False, nothing recorded");
    eval::WriteTrajectoryCsv(path, *sc_, rows_);
  }

  bool done() const { return started_ && env_.done(); }
  bool started() const { return started_; }
  py::dict Stats() const { return StatsDict(env_.stats()); }
  double time_s() const { return env_.state().t_s; }
  uint64_t seed() const { return env_.state().seed; }
  bool record() const { return record_; }
  PyScenario scenario() const { return {sc_, sc_->source_path}; }

 private:
  // eval::Evaluate's recorder: a row per UAV per decision while active, and the row of its final status.
  void Record() {
    if (!record_) return;
    eval::RecordTrajectoryStep(env_, episode_, &rows_, &last_status_);
  }

  std::shared_ptr<const env::Scenario> sc_;
  std::shared_ptr<const env::RewardConfig> reward_;
  env::PursuitEnv env_;
  bool record_;
  bool started_ = false;
  int episode_ = 0;
  std::vector<eval::TrajectoryRow> rows_;
  std::vector<env::Status> last_status_;
  std::mutex busy_;
};

}  // namespace
}  // namespace uavpursuit::python

PYBIND11_MODULE(_core, m) {
  using namespace uavpursuit;
  using namespace uavpursuit::python;
  m.doc() = "uavpursuit's C++ simulator (pybind11); use the package uavpursuit, not this module directly.";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  m.attr("build_revision") = BuildRevision();
#ifdef UAVP_HAVE_TORCH
  m.attr("have_torch") = true;
#else
  m.attr("have_torch") = false;
#endif
  m.attr("action_dim") = env::kActionDim;
  // Status codes 0..4 (env::Status): absent = a pursuer not drawn into this episode's team (teams: scenarios).
  {
    std::vector<std::string> names;
    for (int k = 0; k <= static_cast<int>(env::Status::kAbsent); ++k) names.push_back(env::ToString(static_cast<env::Status>(k)));
    m.attr("status_names") = names;
  }
  m.def("derive_seed", &DeriveSeed, py::arg("root_seed"), py::arg("stream_id"),
        "The project's seed derivation (common/rng.h): `eval` runs episode i from derive_seed(seed, i).");
  m.def(
      "eval_seeds",
      [](uint64_t root, int64_t count, int64_t first) {
        if (count < 0 || count > kMaxEnvs * int64_t{1024})
          throw InputError("eval_seeds: count " + std::to_string(count) + ": must be in [0, 2**30]");
        if (first < 0) throw InputError("eval_seeds: first " + std::to_string(first) + ": must be >= 0 (an episode index)");
        py::array_t<uint64_t> out(count);
        for (int i = 0; i < count; ++i) out.mutable_data()[i] = DeriveSeed(root, static_cast<uint64_t>(first + i));
        return out;
      },
      py::arg("seed"), py::arg("count"), py::arg("first") = 0,
      "Episode seeds of `uavpursuit eval --seed SEED`: derive_seed(seed, first + i) for i < count.");
  m.def(
      "methods",
      [] {
        py::list out;
        for (const policy::MethodInfo* mi : policy::MethodRegistry::Global().All()) {
          py::dict d;
          d["name"] = mi->name;
          d["kind"] = policy::ToString(mi->kind);
          d["summary"] = mi->summary;
          d["team_size_independent"] = mi->team_size_independent;
          out.append(d);
        }
        return out;
      },
      "Every registered method (policy/registry.h): rules and learned methods, in listing order.");

  m.def(
      "plot_trajectory",
      [](const std::string& csv, const std::string& png, int episode, const std::string& title) {
        report::TrajectoryPlotOptions opt;
        opt.episode = episode;
        opt.title = title;
        py::gil_scoped_release nogil;
        report::PlotTrajectory(csv, png, opt);
      },
      py::arg("csv"), py::arg("png"), py::arg("episode") = -1, py::arg("title") = std::string(),
      "`uavpursuit plot trajectory`: the 2x2 figure (3D, XY, XZ, YZ) of one episode of a trajectory CSV (gnuplot).");

  m.def(
      "evaluate",
      [](const PyScenario& sc, PyPolicy& pol, int episodes, uint64_t seed, int threads, int record_episodes,
         const std::string& record, const std::string& episodes_csv) {
        if (episodes < 1) throw InputError("episodes " + std::to_string(episodes) + ": must be >= 1");
        if (threads < 0 || threads > kMaxThreads)
          throw InputError("threads " + std::to_string(threads) + ": must be in [0, " + std::to_string(kMaxThreads) + "]");
        if (record_episodes < 0)
          throw InputError("record_episodes " + std::to_string(record_episodes) + ": must be >= 0");
        pol.CheckLayout(*sc.sc, "an evaluation");
        eval::EvalOptions opt;
        opt.episodes = episodes;
        opt.seed = seed;
        opt.threads = threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));  // 0: eval's
        opt.record_episodes = record.empty() ? 0 : std::clamp(record_episodes, 0, episodes);
        eval::EvalRun run;
        {
          py::gil_scoped_release nogil;
          const env::RewardConfig reward;
          const auto proto = pol.Clone();  // the policy as loaded, not the file as it is now
          run = eval::Evaluate(*sc.sc, reward, *proto, opt);
          if (!record.empty()) eval::WriteTrajectoryCsv(record, *sc.sc, run.trajectory);
          if (!episodes_csv.empty()) {  // `eval --episodes-csv`: the same file and checksum, for `compare`
            eval::EpisodesProvenance made_on{sc.sc->name, sc.file, sc.FlownDigest(), pol.file()};
            made_on.policy_sha256 = pol.file_sha256();  // the policy flown, not the file as it is now
            eval::WriteEpisodesCsvWithChecksum(episodes_csv, run.episodes, made_on);
          }
        }
        py::list eps;
        for (const eval::EpisodeResult& r : run.episodes) {
          py::dict d = StatsDict(r.stats);
          d["episode"] = r.episode;
          d["seed"] = r.seed;
          d["start"] = r.start;  // the fingerprint of its initial condition (env::StartFingerprint)
          eps.append(d);
        }
        const eval::EvalSummary& s = run.summary;
        py::dict sum;
        sum["episodes"] = s.episodes;
        sum["successes"] = s.successes;
        sum["success_rate"] = s.success_rate;
        sum["success_rate_ci95"] = py::make_tuple(s.success_ci95[0], s.success_ci95[1]);
        sum["mean_capture_time_s"] = s.mean_capture_time_s;
        sum["capture_time_ci95"] = py::make_tuple(s.capture_time_ci95[0], s.capture_time_ci95[1]);
        sum["median_capture_time_s"] = s.median_capture_time_s;
        sum["collisions_per_episode"] = s.collisions_per_episode;
        sum["ground_impacts_per_episode"] = s.crashes_per_episode;
        sum["timeouts"] = s.timeouts;
        sum["pursuers_lost"] = s.pursuers_lost;
        sum["numerical_failures"] = s.numerical_failures;
        sum["evaders_lost"] = s.evaders_lost;
        sum["failures_with_collision"] = s.failures_with_collision;
        sum["mean_team_reward"] = s.mean_team_reward;
        sum["wall_time_s"] = run.wall_s;
        return py::make_tuple(sum, eps);
      },
      py::arg("scenario"), py::arg("policy"), py::arg("episodes"), py::arg("seed") = 1, py::arg("threads") = 1,
      py::arg("record_episodes") = 0, py::arg("record") = std::string(), py::arg("episodes_csv") = std::string(),
      "`uavpursuit eval` itself (eval::Evaluate): (summary dict, per-episode list); optionally the trajectory CSV "
      "of the first record_episodes episodes (eval --record) and every episode's result with its checksum "
      "(eval --episodes-csv).");

  py::class_<PyScenario>(m, "Scenario",
                         "A loaded, validated scenario (uavpursuit.load_scenario): the team layout, timing, capture "
                         "rules and channel that envs and policies are made for. Read-only.")
      .def_property_readonly("name", [](const PyScenario& s) { return s.sc->name; },
                             "the scenario's name: key (what reports, models/ and replay match on)")
      .def_property_readonly("description", [](const PyScenario& s) { return s.sc->description; },
                             "its description: text")
      .def_property_readonly("file", [](const PyScenario& s) { return s.file; },
                             "the file it was loaded from ('' for parse_scenario text)")
      .def_property_readonly("num_pursuers", [](const PyScenario& s) { return s.sc->num_pursuers; },
                             "N, pursuers in the team (the largest team of a team-size range)")
      .def_property_readonly("num_evaders", [](const PyScenario& s) { return s.sc->num_evaders; },
                             "M, evaders")
      .def_property_readonly("obs_dim",
                             [](const PyScenario& s) { return env::ObservationDim(s.sc->num_pursuers, s.sc->num_evaders); },
                             "D, one pursuer's observation length (uavpursuit.VecEnv obs [B, N, D])")
      .def_property_readonly("local_obs_dim", [](const PyScenario& s) { return env::LocalObservationDim(s.sc->num_evaders); },
                             "L, one pursuer's own part of the observation (a message's length)")
      .def_property_readonly("dt_s", [](const PyScenario& s) { return s.sc->dt_s; },
                             "integration step (s)")
      .def_property_readonly("decision_interval_s", [](const PyScenario& s) { return s.sc->decision_interval_s; },
                             "time between two decisions (s)")
      .def_property_readonly("time_limit_s", [](const PyScenario& s) { return s.sc->time_limit_s; },
                             "episode time limit (s)")
      .def_property_readonly("max_decisions", [](const PyScenario& s) { return s.sc->max_decisions(); },
                             "decisions in an episode that reaches the time limit")
      .def_property_readonly("capture_radius_m", [](const PyScenario& s) { return s.sc->capture_radius_m; },
                             "capture distance (m)")
      .def_property_readonly("collision_radius_m", [](const PyScenario& s) { return s.sc->collision_radius_m; },
                             "pursuer-pursuer collision distance (m)")
      .def_property_readonly("comms", [](const PyScenario& s) { return s.sc->comms.Describe(); },
                             "the channel, described in words ('perfect' for the paper's implicit one)")
      .def_property_readonly("comms_yaml", [](const PyScenario& s) { return env::CommsToYaml(s.sc->comms); },
                             "the channel as the YAML that --comms and a scenario's comms: take")
      .def_property_readonly("perfect_channel", [](const PyScenario& s) { return !s.sc->comms.enabled; },
                             "True for the implicit perfect channel (no comms model)")
      .def("uav_names",
           [](const PyScenario& s) {
             std::vector<std::string> v;
             for (int k = 0; k < s.sc->num_pursuers + s.sc->num_evaders; ++k) v.push_back(eval::UavName(*s.sc, k));
             return v;
           },
           "Every UAV's name, pursuers first (PUAV1.., then the evaders'): the ParallelEnv's agents and the CSVs' uav.")
      .def("__repr__", [](const PyScenario& s) {
        return "<uavpursuit.Scenario " + s.sc->name + " " + std::to_string(s.sc->num_pursuers) + "v" +
               std::to_string(s.sc->num_evaders) + ", channel " + s.sc->comms.Describe() + ">";
      });
  m.def("load_scenario", &LoadScenario, py::arg("path"), py::arg("overrides") = py::none(),
        py::arg("comms") = std::string(),
        "Loads and validates a scenario YAML (or a shipped one by name, e.g. '3v1_fan'). `overrides` is a dict "
        "merged key by key over the file ({'rules': {'capture_radius_m': 80}}); `comms` a channel override as "
        "`eval --comms` takes it ('loss: 0.2', 'perfect'). Errors raise InputError with the CLI's message.");
  m.def(
      "parse_scenario",
      [](const std::string& text, const std::string& label) {
        return PyScenario{std::make_shared<const env::Scenario>(env::ParseScenario(text, label)), ""};
      },
      py::arg("text"), py::arg("label") = "<text>", "A scenario from YAML text (errors name `label`).");

  py::class_<PyPolicy>(m, "Policy")
      .def(py::init<const PyScenario&, const std::string&>(), py::arg("scenario"), py::arg("spec"))
      .def_property_readonly("name", &PyPolicy::name)
      .def_property_readonly("spec", &PyPolicy::spec)
      .def_property_readonly("needs_observations", &PyPolicy::needs_observations);

  py::class_<PyVecEnv>(m, "VecEnv")
      .def(py::init<const PyScenario&, int, uint64_t, int, bool, py::object>(), py::arg("scenario"),
           py::arg("num_envs"), py::arg("seed") = 1, py::arg("threads") = 1, py::arg("autoreset") = true,
           py::arg("reward") = py::none())
      .def("reset", &PyVecEnv::Reset, py::arg("seed") = py::none(), py::arg("seeds") = py::none())
      .def("step", &PyVecEnv::Step, py::arg("actions"))
      .def("step_policy", &PyVecEnv::StepPolicy, py::arg("policy"))
      .def("act", &PyVecEnv::Act, py::arg("policy"))
      .def("uav_states", &PyVecEnv::UavStates)
      .def("received_messages", &PyVecEnv::ReceivedMessages, py::arg("env"))
      .def("_native_loop", &PyVecEnv::NativeLoop, py::arg("steps"), py::arg("actions") = py::none(),
           py::arg("policy") = nullptr)
      .def_property_readonly("num_envs", &PyVecEnv::num_envs)
      .def_property_readonly("num_pursuers", &PyVecEnv::num_pursuers)
      .def_property_readonly("num_evaders", &PyVecEnv::num_evaders)
      .def_property_readonly("obs_dim", &PyVecEnv::obs_dim)
      .def_property_readonly("threads", &PyVecEnv::threads)
      .def_property_readonly("autoreset", &PyVecEnv::autoreset)
      .def_property_readonly("seed", &PyVecEnv::seed)
      .def_property_readonly("uav_substeps", &PyVecEnv::uav_substeps)
      .def_property_readonly("last_actions", &PyVecEnv::last_actions)
      .def_property_readonly("scenario", &PyVecEnv::scenario);

  py::class_<PyEnv>(m, "Env")
      .def(py::init<const PyScenario&, py::object, bool>(), py::arg("scenario"), py::arg("reward") = py::none(),
           py::arg("record") = true)
      .def("reset", &PyEnv::Reset, py::arg("seed"), py::arg("episode") = 0, py::arg("keep") = false)
      .def("step", &PyEnv::Step, py::arg("actions"))
      .def("act", &PyEnv::Act, py::arg("policy"))
      .def("observe", &PyEnv::Observe)
      .def("received_messages", &PyEnv::ReceivedMessages)
      .def("uav_states", &PyEnv::UavStates)
      .def("status", &PyEnv::Status)
      .def("trajectory", &PyEnv::Trajectory)
      .def("write_trajectory", &PyEnv::WriteTrajectory, py::arg("path"))
      .def_property_readonly("done", &PyEnv::done)
      .def_property_readonly("started", &PyEnv::started)
      .def_property_readonly("stats", &PyEnv::Stats)
      .def_property_readonly("time_s", &PyEnv::time_s)
      .def_property_readonly("seed", &PyEnv::seed)
      .def_property_readonly("record", &PyEnv::record)
      .def_property_readonly("scenario", &PyEnv::scenario);
}
