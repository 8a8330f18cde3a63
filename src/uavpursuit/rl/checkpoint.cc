#include "uavpursuit/rl/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/rl/train_config.h"

namespace uavpursuit::rl {
namespace {

constexpr int kCheckpointVersion = 1;

// ---- byte blobs for the env states (plain structs: raw bytes are the exact state) ----

template <class T>
void PutPod(std::string& out, const T& v) {
  static_assert(std::is_trivially_copyable<T>::value, "raw-byte serialisation needs a trivially copyable type");
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void PutVec(std::string& out, const std::vector<T>& v) {
  PutPod(out, static_cast<uint64_t>(v.size()));
  if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
}

class BlobReader {
 public:
  BlobReader(const std::string& s, std::string what) : s_(s), what_(std::move(what)) {}
  template <class T>
  T Pod() {
    T v;
    Need(sizeof(T));
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <class T>
  void Vec(std::vector<T>& v, size_t expect) {
    const uint64_t n = Pod<uint64_t>();
    if (n != expect) throw InputError(what_ + ": env state has " + std::to_string(n) + " entries, expected " + std::to_string(expect));
    v.resize(n);
    Need(sizeof(T) * n);
    if (n) std::memcpy(v.data(), s_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
  }
  bool AtEnd() const { return pos_ == s_.size(); }

 private:
  void Need(size_t n) {
    if (pos_ + n > s_.size()) throw InputError(what_ + ": truncated env state");
  }
  const std::string& s_;
  std::string what_;
  size_t pos_ = 0;
};

std::string SaveEnvStates(const env::VecEnv& v) {
  std::string out;
  for (int b = 0; b < v.num_envs(); ++b) {
    const env::EnvState& s = v.env(b).state();
    PutVec(out, s.uav);
    PutVec(out, s.control);
    PutVec(out, s.status);
    PutVec(out, s.level);
    PutVec(out, s.target_dist_m);
    PutVec(out, s.contact);
    PutPod(out, s.t_s);
    PutPod(out, s.fan_placement);
    PutPod(out, s.seed);
    PutPod(out, s.stats);
    if (v.env(b).scenario().comms.enabled) {  // the channel's state (absent for the perfect channel: format v1)
      const env::CommState& c = s.comm;
      PutVec(out, c.hist_uav);
      PutVec(out, c.hist_local);
      PutVec(out, c.hist_sent);
      PutVec(out, c.arrival);
      PutVec(out, c.bad);
      PutVec(out, c.held);
      PutVec(out, c.held_local);
      PutVec(out, c.arrived_at);
      for (int k = 0; k < 4; ++k) PutPod(out, c.rng.state()[k]);
      PutPod(out, c.now);
    }
  }
  return out;
}

void LoadEnvStates(env::VecEnv& v, const std::string& blob, const std::string& what) {
  BlobReader r(blob, what);
  for (int b = 0; b < v.num_envs(); ++b) {
    env::EnvState& s = v.env(b).mutable_state();
    r.Vec(s.uav, s.uav.size());
    r.Vec(s.control, s.control.size());
    r.Vec(s.status, s.status.size());
    r.Vec(s.level, s.level.size());
    r.Vec(s.target_dist_m, s.target_dist_m.size());
    r.Vec(s.contact, s.contact.size());
    s.t_s = r.Pod<double>();
    s.fan_placement = r.Pod<int>();
    s.seed = r.Pod<uint64_t>();
    s.stats = r.Pod<env::EpisodeStats>();
    if (v.env(b).scenario().comms.enabled) {
      env::CommState& c = s.comm;
      r.Vec(c.hist_uav, c.hist_uav.size());
      r.Vec(c.hist_local, c.hist_local.size());
      r.Vec(c.hist_sent, c.hist_sent.size());
      r.Vec(c.arrival, c.arrival.size());
      r.Vec(c.bad, c.bad.size());
      r.Vec(c.held, c.held.size());
      r.Vec(c.held_local, c.held_local.size());
      r.Vec(c.arrived_at, c.arrived_at.size());
      uint64_t st[4];
      for (uint64_t& x : st) x = r.Pod<uint64_t>();
      c.rng.set_state(st);
      c.now = r.Pod<int>();
    }
  }
  if (!r.AtEnd()) throw InputError(what + ": env state blob has trailing bytes (other num_envs?)");
}

torch::Tensor BytesTensor(const std::string& s) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}
std::string TensorBytes(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), static_cast<size_t>(c.numel()));
}

torch::Tensor U64Tensor(const std::vector<uint64_t>& v) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(v.size())}, torch::kInt64);
  if (!v.empty()) std::memcpy(t.data_ptr<int64_t>(), v.data(), v.size() * sizeof(uint64_t));
  return t;
}

std::string MetaJson(const CheckpointMeta& m, double wall_s_total) {
  nlohmann::json j;
  j["version"] = kCheckpointVersion;
  j["algo"] = m.algo;
  j["scenario"] = m.scenario;
  j["num_pursuers"] = m.num_pursuers;
  j["num_evaders"] = m.num_evaders;
  j["obs_dim"] = m.obs_dim;
  j["seed"] = m.seed;
  j["config"] = m.config_yaml;
  j["wall_s_total"] = wall_s_total;  // not compared on resume
  return j.dump();
}

// Throws InputError unless the checkpoint's meta is for the run `expect`; returns its recorded wall time.
double CheckMeta(const std::string& json, const CheckpointMeta& expect, const std::string& path) {
  const nlohmann::json meta = nlohmann::json::parse(json);
  if (meta.at("version").get<int>() != kCheckpointVersion) throw InputError(path + ": unsupported checkpoint version");
  if (meta.at("algo").get<std::string>() != expect.algo)
    throw InputError(path + ": checkpoint is for algo " + meta.at("algo").get<std::string>() + ", not " + expect.algo);
  if (meta.at("scenario").get<std::string>() != expect.scenario || meta.at("obs_dim").get<int>() != expect.obs_dim)
    throw InputError(path + ": checkpoint is for scenario " + meta.at("scenario").get<std::string>() + ", not " +
                     expect.scenario);
  if (meta.at("seed").get<uint64_t>() != expect.seed)
    throw InputError(path + ": checkpoint was made with --seed " + std::to_string(meta.at("seed").get<uint64_t>()) +
                     ", not " + std::to_string(expect.seed));
  if (CanonicalTrainConfigYaml(meta.at("config").get<std::string>(), path + " (its training config)", expect.algo) !=
      expect.config_yaml)
    throw InputError(path + ": the training config differs from the checkpoint's (resume with the run's config.yaml)");
  return meta.value("wall_s_total", -1.0);
}

// The metrics rows of a checkpoint (metrics.csv without its header).
std::vector<report::TrainingLogRow> ParseMetrics(const std::string& rows, const std::string& path) {
  try {
    // Checkpoints from before the env_steps column hold rows of six columns.
    const std::string first = rows.substr(0, rows.find('\n'));
    const bool v1 = !first.empty() && std::count(first.begin(), first.end(), ',') == 5;
    return report::ParseTrainingLog(
        std::string(v1 ? report::kTrainingLogHeaderV1 : report::kTrainingLogHeader) + "\n" + rows, path + " (metrics)");
  } catch (const InputError& e) {
    throw InputError(path + ": corrupt metrics in checkpoint (" + e.what() + ")");
  }
}

}  // namespace

void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, double wall_s_total, const Learner& learner,
                    env::VecEnv& venv, const LoopState& st, bool with_validation) {
  torch::serialize::OutputArchive a;
  a.write("meta", c10::IValue(MetaJson(meta, wall_s_total)));
  learner.Save(a);
  a.write("env_states", BytesTensor(SaveEnvStates(venv)));
  a.write("episode_counters", U64Tensor(venv.episode_counters()));
  a.write("vec_obs", torch::from_blob(const_cast<float*>(venv.obs()),
                                      {venv.num_envs(), venv.num_pursuers(), venv.obs_dim()}, torch::kFloat32)
                         .clone());
  a.write("counters", torch::tensor({static_cast<int64_t>(st.episodes_done), st.env_steps, st.updates.critic,
                                     st.updates.actor}));
  std::string metrics;
  for (const report::TrainingLogRow& r : st.metrics) metrics += report::FormatTrainingLogRow(r);
  a.write("metrics", c10::IValue(metrics));
  if (with_validation) {
    std::string rows;
    for (const std::string& r : st.validation_rows) rows += r + "\n";
    a.write("validation", c10::IValue(rows));
    a.write("validation_best", torch::tensor({static_cast<double>(st.best_episode),
                                              static_cast<double>(st.best_successes), st.best_capture_s},
                                             torch::kFloat64));
  }
  // Streamed through the checksum (common/integrity.h): the whole file, learner keys included, is covered.
  WriteChecksummedFileAtomicWith(path, [&](const ByteSink& sink) { a.save_to(sink); });
}

LoadedCheckpoint LoadCheckpoint(const std::string& path, const CheckpointMeta& expect, bool with_validation,
                                Learner& learner) {
  if (!std::filesystem::exists(path)) {
    throw InputError(path + ": --resume given but there is no checkpoint (run without --resume to start)");
  }
  LoadedCheckpoint out;
  try {
    // Verified first (one streamed pass), then read from the file, not a copy in memory (the replay buffer can be
    // 1 GB), seeing only the payload before the checksum footer.
    const uint64_t payload = VerifyChecksummedFile(path, "checkpoint", EndsLikeZipArchive).payload_bytes;
    struct Fd {
      int fd;
      ~Fd() {
        if (fd >= 0) ::close(fd);
      }
    } fd{::open(path.c_str(), O_RDONLY)};
    if (fd.fd < 0) throw InputError(path + ": cannot open (missing or unreadable)");
    torch::serialize::InputArchive a;
    a.load_from(
        [&](uint64_t pos, void* buf, size_t n) -> size_t {
          if (pos >= payload) return 0;
          n = static_cast<size_t>(std::min<uint64_t>(n, payload - pos));
          size_t done = 0;
          while (done < n) {
            const ssize_t r = ::pread(fd.fd, static_cast<char*>(buf) + done, n - done, static_cast<off_t>(pos + done));
            if (r <= 0) break;
            done += static_cast<size_t>(r);
          }
          return done;
        },
        [&]() -> size_t { return static_cast<size_t>(payload); });
    c10::IValue meta_v;
    if (!a.try_read("meta", meta_v) || !meta_v.isString()) throw InputError(path + ": not a training checkpoint");
    out.wall_s_total = CheckMeta(meta_v.toStringRef(), expect, path);
    learner.Load(a, path);
    torch::Tensor t = ReadTensor(a, "counters");
    LoopState& st = out.state;
    st.episodes_done = static_cast<int>(t[0].item<int64_t>());
    st.env_steps = t[1].item<int64_t>();
    st.updates.critic = t[2].item<int64_t>();
    st.updates.actor = t[3].item<int64_t>();
    out.envs.states = TensorBytes(ReadTensor(a, "env_states"));
    t = ReadTensor(a, "episode_counters").contiguous();
    out.envs.episode_counters.resize(static_cast<size_t>(t.numel()));
    std::memcpy(out.envs.episode_counters.data(), t.data_ptr<int64_t>(), sizeof(uint64_t) * t.numel());
    t = ReadTensor(a, "vec_obs").contiguous();
    out.envs.obs.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    c10::IValue metrics;
    a.read("metrics", metrics);
    st.metrics = ParseMetrics(metrics.toStringRef(), path);
    if (with_validation) {
      c10::IValue rows;
      if (!a.try_read("validation", rows) || !rows.isString()) throw InputError(path + ": no validation state");
      std::istringstream vs(rows.toStringRef());
      for (std::string l; std::getline(vs, l);) st.validation_rows.push_back(l);
      t = ReadTensor(a, "validation_best");
      if (t.numel() != 3) throw InputError(path + ": corrupt validation state");
      const torch::Tensor vb = t.to(torch::kFloat64).contiguous();
      st.best_episode = static_cast<int>(vb[0].item<double>());
      st.best_successes = static_cast<int>(vb[1].item<double>());
      st.best_capture_s = vb[2].item<double>();
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw InputError(path + ": corrupt checkpoint (" + what.substr(0, what.find('\n')) + ")");
  }
  return out;
}

void RestoreEnvs(const EnvSnapshot& s, env::VecEnv& venv, const std::string& what) {
  LoadEnvStates(venv, s.states, what);
  if (s.episode_counters.size() != static_cast<size_t>(venv.num_envs()))
    throw InputError(what + ": episode counters disagree with num_envs");
  venv.episode_counters() = s.episode_counters;
  if (s.obs.size() != static_cast<size_t>(venv.num_envs()) * venv.num_pursuers() * venv.obs_dim())
    throw InputError(what + ": observation buffer size");
  std::memcpy(venv.mutable_obs(), s.obs.data(), sizeof(float) * s.obs.size());
}

torch::Tensor RngToTensor(const Rng& r) {
  torch::Tensor t = torch::empty({4}, torch::kInt64);
  std::memcpy(t.data_ptr<int64_t>(), r.state(), 4 * sizeof(uint64_t));
  return t;
}

void RngFromTensor(const torch::Tensor& t, Rng* r) {
  uint64_t s[4];
  std::memcpy(s, t.contiguous().data_ptr<int64_t>(), sizeof s);
  r->set_state(s);
}

torch::Tensor ReadTensor(torch::serialize::InputArchive& archive, const char* key) {
  torch::Tensor x;
  archive.read(key, x);
  return x;
}

}  // namespace uavpursuit::rl
