#include "uavpursuit/rl/policy_file.h"

#include <torch/torch.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/policy/residual.h"
#include "uavpursuit/rl/checkpoint.h"
#include "uavpursuit/rl/learned_method.h"

namespace uavpursuit::rl {
namespace {

constexpr const char* kFormat = "uavpursuit-policy";
constexpr int kVersion = 1;

std::string HeaderJson(const PolicyHeader& h) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["algo"] = h.algo;
  j["scenario"] = h.scenario;
  j["num_pursuers"] = h.num_pursuers;
  j["num_evaders"] = h.num_evaders;
  j["obs_dim"] = h.obs_dim;
  j["hidden"] = h.net.hidden;
  j["gru_hidden"] = h.net.gru_hidden;
  if (h.net.comm != nn::CommLayer::kBiGru) j["comm_layer"] = nn::CommLayerName(h.net.comm);  // absent: bigru
  if (h.residual_on_heuristic) j["residual_on_heuristic"] = true;  // absent in older files: false
  if (h.residual_on_intercept) j["residual_on_intercept"] = true;  // likewise
  if (!h.residual_on.empty()) j["residual_on"] = h.residual_on;  // likewise: none
  if (h.residual_scale != 1.0) j["residual_scale"] = h.residual_scale;  // likewise: 1
  return DumpJson(j);
}

// A policy shipped with a manifest (models/<scenario>/<algo>/manifest.json) is checked against the SHA-256 the
// manifest records for it ("files": {"policy.pt": {"sha256": ...}}): the identity of the shipped model.
void CheckManifest(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path manifest = fs::path(path).parent_path() / "manifest.json";
  std::error_code ec;
  if (!fs::is_regular_file(manifest, ec)) return;
  const nlohmann::json j = ReadJsonFile(manifest.string());
  const std::string name = fs::path(path).filename().string();
  // A manifest that lists no files would turn the check off: refused (a file it does not list is not checked).
  if (!j.is_object() || !j.contains("files") || !j["files"].is_object())
    throw InputError(manifest.string() + ": files: must be a map of the model's files to their SHA-256 "
                     "(a shipped model's manifest; restore it from the repository)");
  if (!j["files"].contains(name)) return;
  const nlohmann::json& entry = j["files"][name];
  if (!entry.is_object() || !entry.contains("sha256") || !entry["sha256"].is_string())
    throw InputError(manifest.string() + ": files." + name + ".sha256: must be the file's SHA-256 (64 hex digits)");
  if (entry["sha256"].get<std::string>() != Sha256Hex(content)) {
    throw InputError(path + ": corrupted policy file (its SHA-256 differs from the one " + manifest.string() +
                     " records); restore it from the repository");
  }
}

// Reads header and the serialized actor archive bytes; every failure names the file.
PolicyHeader ReadFileParts(const std::string& path, std::string* actor_bytes) {
  std::string content = ReadFile(path);  // InputError if missing
  CheckManifest(path, content);
  content.resize(VerifyChecksummedBytes(content, path, "policy file", EndsLikeZipArchive).payload_bytes);
  PolicyHeader h;
  try {
    CheckArchiveTypes(content, path, "or not a policy file");
    std::istringstream is(content);
    torch::serialize::InputArchive a;
    a.load_from(is);
    c10::IValue header;
    if (!a.try_read("header", header) || !header.isString()) throw InputError(path + ": not a uavpursuit policy file (no header)");
    const nlohmann::json j = nlohmann::json::parse(header.toStringRef());
    if (j.value("format", "") != kFormat) throw InputError(path + ": not a uavpursuit policy file (format)");
    if (j.value("version", 0) != kVersion) {
      throw InputError(path + ": policy file version " + std::to_string(j.value("version", 0)) + ", expected " +
                       std::to_string(kVersion));
    }
    h.algo = j.at("algo").get<std::string>();
    h.scenario = j.at("scenario").get<std::string>();
    h.num_pursuers = j.at("num_pursuers").get<int>();
    h.num_evaders = j.at("num_evaders").get<int>();
    h.obs_dim = j.at("obs_dim").get<int>();
    h.net.hidden = j.at("hidden").get<int>();
    h.net.gru_hidden = j.at("gru_hidden").get<int>();
    const std::string comm = j.value("comm_layer", std::string("bigru"));  // files before the key: bigru
    if (!nn::ParseCommLayer(comm, &h.net.comm))
      throw InputError(path + ": comm_layer: unknown communication layer '" + comm + "' (bigru, mean, none)");
    h.residual_on_heuristic = j.value("residual_on_heuristic", false);
    h.residual_on_intercept = j.value("residual_on_intercept", false);
    h.residual_on = j.value("residual_on", std::string());
    h.residual_scale = j.value("residual_scale", 1.0);
    if ((!h.residual_on.empty()) + h.residual_on_heuristic + h.residual_on_intercept > 1)
      throw InputError(path + ": residual_on: at most one of residual_on, residual_on_heuristic and residual_on_intercept");
    // The header sizes networks and buffers: out-of-range values are a damaged or foreign file, refused before
    // anything is allocated (the ranges of the training config and the env).
    auto in_range = [&](const char* key, int v, int lo, int hi) {
      if (v < lo || v > hi)
        throw InputError(path + ": " + key + " = " + std::to_string(v) + ": must be in [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
    };
    in_range("hidden", h.net.hidden, 1, 4096);
    in_range("gru_hidden", h.net.gru_hidden, 1, 4096);
    in_range("num_pursuers", h.num_pursuers, 1, env::PursuitEnv::kMaxUavs - 1);
    in_range("num_evaders", h.num_evaders, 1, env::PursuitEnv::kMaxUavs - 1);
    in_range("obs_dim", h.obs_dim, 1, 1 << 20);
    if (actor_bytes) {
      c10::IValue actor;
      if (!a.try_read("actor_bytes", actor) || !actor.isString()) throw InputError(path + ": policy file has no actor weights");
      *actor_bytes = actor.toStringRef();
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw InputError(path + ": corrupt or not a policy file (" + what + ")");
  }
  const policy::MethodInfo* method = policy::MethodRegistry::Global().Find(h.algo);
  if (method == nullptr || method->learned == nullptr) {
    throw InputError(path + ": unknown algo '" + h.algo + "' (learned methods: " +
                     policy::MethodRegistry::Global().Names(policy::MethodKind::kLearned) + ")");
  }
  return h;
}

// A trained actor as a PursuerPolicy: one batched forward per Act, no noise, no grad.
class TorchPolicy : public policy::PursuerPolicy {
 public:
  TorchPolicy(PolicyHeader h, std::string actor_bytes, const std::string& path,
              std::shared_ptr<const policy::ResidualRule> residual)
      : h_(std::move(h)), bytes_(std::move(actor_bytes)), residual_(std::move(residual)) {
    actor_ = GetLearnedMethod(h_.algo, path + ": algo").MakeActor(h_.num_pursuers, h_.num_evaders, h_.net);
    try {
      CheckArchiveTypes(bytes_, path, "policy file (actor weights)");
      std::istringstream is(bytes_);
      torch::serialize::InputArchive a;
      a.load_from(is);
      nn::LoadChecked(module(), a);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      std::string what = e.what();
      throw InputError(path + ": actor weights do not match the header (" + what.substr(0, what.find('\n')) + ")");
    }
    module().eval();
    path_ = path;
  }

  void Act(const env::PursuitEnv* const* envs, int n, const float* obs, float* actions) override {
    if (n == 0) return;
    // Evaluation runs one policy clone per worker thread: one compute thread each.
    static thread_local const bool one_thread = (nn::SetComputeThreadsHere(1), true);
    (void)one_thread;
    // Inference mode, not only no-grad: no autograd bookkeeping per op (views, version counters), 7-14 % of
    // the actor's time at batch 64 (bench/comm_bench). The actions are copied out; no tensor of it escapes.
    c10::InferenceMode inference;
    torch::Tensor a;
    if (envs != nullptr && envs[0]->acts_on_messages() && actor_->decentralized()) {
      a = ActDecentralized(envs, n);
    } else {
      const torch::Tensor o =
          torch::from_blob(const_cast<float*>(obs), {n, h_.num_pursuers, h_.obs_dim}, torch::kFloat32);
      a = actor_->Forward(o).contiguous();
    }
    std::memcpy(actions, a.data_ptr<float>(), sizeof(float) * static_cast<size_t>(a.numel()));
    if (residual_) {
      UAVP_CHECK(envs != nullptr);  // a residual policy reads the envs' states
      const size_t per = static_cast<size_t>(h_.num_pursuers) * env::kActionDim;
      for (int b = 0; b < n; ++b) residual_->Apply(*envs[b], actions + b * per);
    }
  }

  // The clones share the residual rule (const and stateless).
  std::unique_ptr<PursuerPolicy> Clone() const override {
    return std::make_unique<TorchPolicy>(h_, bytes_, path_, residual_);
  }
  std::string name() const override { return residual_ ? h_.algo + "+" + residual_->spec() : h_.algo; }

 private:
  // A channel that is not perfect or a team of varying size: each pursuer acts on the messages it holds
  // (env/comms.h; absent pursuers are held by nobody).
  torch::Tensor ActDecentralized(const env::PursuitEnv* const* envs, int n) {
    const int N = h_.num_pursuers, L = env::LocalObservationDim(h_.num_evaders);
    const size_t per_msgs = static_cast<size_t>(N) * N * L, per_mask = static_cast<size_t>(N) * N;
    msgs_.resize(n * per_msgs);
    mask_.resize(n * per_mask);
    for (int b = 0; b < n; ++b) envs[b]->ReceivedMessages(msgs_.data() + b * per_msgs, mask_.data() + b * per_mask);
    const torch::Tensor m = torch::from_blob(msgs_.data(), {n, N, N, L}, torch::kFloat32);
    const torch::Tensor k = torch::from_blob(mask_.data(), {n, N, N}, torch::kFloat32);
    streams_.resize(static_cast<size_t>(n));
    for (int b = 0; b < n; ++b) streams_[static_cast<size_t>(b)] = envs[b]->state().seed;
    return actor_->ForwardDecentralized(m, k, &sent_, streams_).contiguous();
  }
  torch::nn::Module& module() { return actor_->module(); }
  PolicyHeader h_;
  std::string bytes_, path_;
  std::shared_ptr<const policy::ResidualRule> residual_;  // null: the actor's actions as they are
  std::unique_ptr<ActorNetwork> actor_;
  std::vector<float> msgs_, mask_;  // ActDecentralized's buffers
  // What this clone computed for the messages its envs sent, for the late copies (a stream per episode: its
  // seed). Each clone acts on its own envs (an evaluation worker's units): its calls repeat whatever the
  // thread count.
  nn::SentMessageCache sent_;
  std::vector<uint64_t> streams_;
};

}  // namespace

void SavePolicyFile(const std::string& path, const PolicyHeader& header, torch::nn::Module& actor) {
  // The actor goes in as its own archive's bytes so Clone/Load can rebuild it without re-reading the file.
  torch::serialize::OutputArchive actor_archive;
  actor.save(actor_archive);
  std::ostringstream actor_os;
  actor_archive.save_to(actor_os);
  torch::serialize::OutputArchive a;
  a.write("header", c10::IValue(HeaderJson(header)));
  a.write("actor_bytes", c10::IValue(actor_os.str()));
  std::ostringstream os;
  a.save_to(os);
  WriteChecksummedFileAtomic(path, os.str());  // with its checksum footer (common/integrity.h)
}

PolicyHeader ReadPolicyHeader(const std::string& path) { return ReadFileParts(path, nullptr); }

std::unique_ptr<policy::PursuerPolicy> LoadPolicyFile(const std::string& path, const env::Scenario& sc) {
  std::string bytes;
  const PolicyHeader h = ReadFileParts(path, &bytes);
  // The per-agent layout decides, not the scenario's name: a team-size independent method (one network shared
  // by every pursuer, teammates through its communication layer) runs on any team of the same per-agent
  // observation (own + M evader blocks); one sized for N pursuers needs exactly N.
  const policy::MethodInfo* m = policy::MethodRegistry::Global().Find(h.algo);
  const bool any_team = m != nullptr && m->team_size_independent;
  auto team = [](int n, int e) { return std::to_string(n) + "v" + std::to_string(e); };
  if (h.num_evaders != sc.num_evaders) {
    throw InputError(path + ": num_evaders: the policy's per-agent observation is for " + std::to_string(h.num_evaders) +
                     " evader(s) (local dim " + std::to_string(env::LocalObservationDim(h.num_evaders)) + "), scenario " +
                     sc.name + " has " + std::to_string(sc.num_evaders) + " (local dim " +
                     std::to_string(env::LocalObservationDim(sc.num_evaders)) + ")");
  }
  if (!any_team && h.num_pursuers != sc.num_pursuers) {
    std::string independent;
    for (const policy::MethodInfo* x : policy::MethodRegistry::Global().OfKind(policy::MethodKind::kLearned))
      if (x->team_size_independent) independent += (independent.empty() ? "" : ", ") + x->name;
    throw InputError(path + ": num_pursuers: a " + h.algo + " policy is sized for " + team(h.num_pursuers, h.num_evaders) +
                     " (its networks take exactly " + std::to_string(h.num_pursuers) + " pursuers), scenario " + sc.name +
                     " is " + team(sc.num_pursuers, sc.num_evaders) + "; a team-size independent method (" + independent +
                     ") runs on any team");
  }
  if (!any_team && h.obs_dim != env::ObservationDim(sc.num_pursuers, sc.num_evaders)) {
    throw InputError(path + ": obs_dim " + std::to_string(h.obs_dim) + " does not match scenario " + sc.name + " (" +
                     std::to_string(env::ObservationDim(sc.num_pursuers, sc.num_evaders)) + ")");
  }
  PolicyHeader run = h;  // the actor runs on the scenario's team
  run.num_pursuers = sc.num_pursuers;
  run.obs_dim = env::ObservationDim(sc.num_pursuers, sc.num_evaders);
  std::shared_ptr<const policy::ResidualRule> residual;
  const std::string rule = ResidualRuleSpec(h);
  if (!rule.empty()) residual = std::make_shared<policy::ResidualRule>(rule, h.residual_scale, sc, path + ": residual_on");
  return std::make_unique<TorchPolicy>(run, std::move(bytes), path, std::move(residual));
}

std::string ResidualRuleSpec(const PolicyHeader& h) {
  if (h.residual_on_heuristic) return "heuristic";
  if (h.residual_on_intercept) return "intercept";
  return h.residual_on;
}

}  // namespace uavpursuit::rl

// `--policy DIR/policy.pt` anywhere (policy::MakePolicy) loads through this.
namespace {
[[maybe_unused]] const bool uavp_policy_file_loader_installed = uavpursuit::policy::SetPolicyFileLoader(
    [](const std::string& path, const uavpursuit::env::Scenario& sc) { return uavpursuit::rl::LoadPolicyFile(path, sc); });
}
