#include "uavpursuit/rl/checkpoint.h"

#include "uavpursuit/env/scenario.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include <caffe2/serialize/inline_container.h>
#include <caffe2/serialize/read_adapter_interface.h>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/nn/modules.h"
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
    // The episode's draw (`randomize:`; absent without it: the format before it). Until the revision after
    // 7ad0c03 it was not saved: an env resumed mid-episode flew the rest of it with the default draw.
    if (v.env(b).scenario().randomize.enabled) {
      PutPod(out, s.draw.evader_speed_scale);
      PutPod(out, s.draw.evader_agility_scale);
      PutPod(out, s.draw.pursuer_distance_scale);
      PutPod(out, s.draw.pursuers);
    }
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
    if (v.env(b).scenario().randomize.enabled) {
      env::EpisodeDraw& d = s.draw;
      d.evader_speed_scale = r.Pod<double>();
      d.evader_agility_scale = r.Pod<double>();
      d.pursuer_distance_scale = r.Pod<double>();
      d.pursuers = r.Pod<int>();
      const int n_p = v.env(b).num_pursuers();
      const bool ok = std::isfinite(d.evader_speed_scale) && d.evader_speed_scale > 0 &&
                      std::isfinite(d.evader_agility_scale) && d.evader_agility_scale > 0 &&
                      std::isfinite(d.pursuer_distance_scale) && d.pursuer_distance_scale > 0 && d.pursuers >= 0 &&
                      d.pursuers <= n_p;
      if (!ok) throw InputError(what + ": env state holds an invalid episode draw (randomize:)");
    }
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
  if (!m.scenario_digest.empty()) j["scenario_digest"] = m.scenario_digest;
  if (!m.validation_digest.empty()) j["validation_digest"] = m.validation_digest;
  j["channel"] = m.channel;
  return DumpJson(j);
}

// The keys whose values differ between two resolved training configs (TrainConfigToYaml's text: "key: value"
// lines, a section's keys indented two spaces under it), as "key: then -> now", at most three.
std::string ConfigDifference(const std::string& then, const std::string& now) {
  const auto flat = [](const std::string& text) {
    std::map<std::string, std::string> out;
    std::vector<std::pair<size_t, std::string>> parents;  // (indent, key)
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      const size_t indent = line.find_first_not_of(' ');
      if (indent == std::string::npos || line[indent] == '#') continue;
      const size_t colon = line.find(':', indent);
      if (colon == std::string::npos) continue;
      while (!parents.empty() && parents.back().first >= indent) parents.pop_back();
      std::string key;
      for (const auto& p : parents) key += p.second + ".";
      key += line.substr(indent, colon - indent);
      std::string value = colon + 1 < line.size() ? line.substr(colon + 1) : std::string();
      value.erase(0, value.find_first_not_of(' '));
      if (value.empty()) parents.emplace_back(indent, line.substr(indent, colon - indent));
      else out[key] = value;
    }
    return out;
  };
  const auto a = flat(then), b = flat(now);
  std::vector<std::string> diffs;
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end()) diffs.push_back(k + ": " + v + " -> (absent)");
    else if (it->second != v) diffs.push_back(k + ": " + v + " -> " + it->second);
  }
  for (const auto& [k, v] : b)
    if (!a.count(k)) diffs.push_back(k + ": (absent) -> " + v);
  std::string s;
  for (size_t i = 0; i < diffs.size() && i < 3; ++i) s += (i ? "; " : "") + diffs[i];
  if (diffs.size() > 3) s += "; and " + std::to_string(diffs.size() - 3) + " more";
  return s;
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
  const std::string then =
      CanonicalTrainConfigYaml(meta.at("config").get<std::string>(), path + " (its training config)", expect.algo);
  if (then != expect.config_yaml) {
    const std::string what = ConfigDifference(then, expect.config_yaml);
    throw InputError(path + ": the training config differs from the checkpoint's" +
                     (what.empty() ? std::string() : " (checkpoint -> now: " + what + ")") +
                     "; resume with the run's config.yaml and no --set that changes it");
  }
  // What it trains on (recorded since the twenty-first session; older checkpoints resume unchecked).
  const auto recorded = [&](const char* key) {
    return meta.contains(key) && meta[key].is_string() ? meta[key].get<std::string>() : std::string();
  };
  if (!env::SameContent(recorded("scenario_digest"), expect.scenario_digest))
    throw InputError(path + ": the run was trained on scenario " + expect.scenario + " as it was then; " +
                     expect.scenario_file + " has been edited since (its content differs; comments and spacing do "
                     "not count); resume with the file as it was, or start a new run in another --out");
  if (!env::SameContent(recorded("validation_digest"), expect.validation_digest))
    throw InputError(path + ": the run was validated on another version of " + expect.validation_file +
                     " (validation.scenario, edited since); resume with the file as it was, or start a new run");
  if (meta.contains("channel") && recorded("channel") != expect.channel)
    throw InputError(path + ": the run was trained over the channel " + recorded("channel") + ", not " +
                     expect.channel + " (its channel.yaml or the scenario's comms: edited since?); resume over the "
                     "same channel, or start a new run");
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

// ---- the TorchScript type records of an archive (CheckArchiveTypes) ----

bool IsIdent(std::string_view s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}
// An archive key as torch quotes it: `"params/0"`, `"0x5648909a9e20"`.
bool IsQuotedKey(std::string_view s) {
  if (s.size() < 3 || s.front() != '"' || s.back() != '"') return false;
  return std::all_of(s.begin() + 1, s.end() - 1, [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/' || c == '.' || c == '-';
  });
}
// The types an OutputArchive declares: Tensor, str, int, float, bool, a module of the archive
// (__torch__.Module, __torch__.___torch_mangle_<k>.Module, recorded in `refs`) and List/Optional/Tuple/Dict of them.
bool IsType(std::string_view s, std::vector<std::string>* refs, int depth = 0) {
  for (const char* b : {"Tensor", "str", "int", "float", "bool"})
    if (s == b) return true;
  constexpr std::string_view kTorch = "__torch__.", kModule = "Module", kMangle = "___torch_mangle_";
  if (s.substr(0, kTorch.size()) == kTorch) {
    std::string_view q = s.substr(kTorch.size());
    if (q == kModule) return refs->push_back(""), true;
    if (q.substr(0, kMangle.size()) != kMangle) return false;
    q.remove_prefix(kMangle.size());
    const size_t dot = q.find('.');
    if (dot == 0 || dot == std::string_view::npos || q.substr(dot + 1) != kModule) return false;
    const std::string_view k = q.substr(0, dot);
    if (!std::all_of(k.begin(), k.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) return false;
    refs->push_back(std::string(kMangle) + std::string(k));
    return true;
  }
  const size_t open = s.find('[');
  if (depth >= 8 || open == std::string_view::npos || s.back() != ']') return false;
  const std::string_view head = s.substr(0, open), inner = s.substr(open + 1, s.size() - open - 2);
  std::vector<std::string_view> args;  // split at the top-level ", "
  int level = 0;
  size_t from = 0;
  for (size_t i = 0; i < inner.size(); ++i) {
    if (inner[i] == '[') ++level;
    if (inner[i] == ']' && --level < 0) return false;
    if (level == 0 && inner.compare(i, 2, ", ") == 0) args.push_back(inner.substr(from, i - from)), from = i + 2;
  }
  if (level != 0) return false;
  args.push_back(inner.substr(from));
  const size_t n = args.size();
  if (!((head == "List" || head == "Optional") ? n == 1 : head == "Tuple" ? n >= 1 : head == "Dict" && n == 2)) return false;
  return std::all_of(args.begin(), args.end(), [&](std::string_view a) { return IsType(a, refs, depth + 1); });
}
// One line of a type record after its `class Module(Module):` line. `seen`: what the class declared so far --
// a name declared twice, or an attribute with a reserved (dunder) name, is not what torch writes (the type
// parser crashed on `__buffers__ : str` after `__buffers__ = []`: fuzz_policy_file).
bool IsDeclaration(std::string_view l, std::vector<std::string>* refs, std::set<std::string>* seen) {
  if (l.substr(0, 2) != "  ") return false;
  l.remove_prefix(2);
  for (std::string_view list : {"__parameters__ = [", "__buffers__ = ["}) {
    if (l.substr(0, list.size()) != list) continue;
    if (!seen->insert(std::string(list.substr(0, list.size() - 4))).second) return false;
    std::string_view items = l.substr(list.size());
    if (items.empty() || items.back() != ']') return false;
    items.remove_suffix(1);
    while (!items.empty()) {  // `"a", "b", `
      const size_t end = items.find(", ");
      if (end == std::string_view::npos || !IsQuotedKey(items.substr(0, end))) return false;
      items.remove_prefix(end + 2);
    }
    return true;
  }
  if (l == "__annotations__ = []") return seen->insert("__annotations__").second;
  constexpr std::string_view kAnn = "__annotations__[";
  if (l.substr(0, kAnn.size()) == kAnn) {
    const size_t close = l.find("] = ");
    return close != std::string_view::npos && IsQuotedKey(l.substr(kAnn.size(), close - kAnn.size())) &&
           seen->insert("annotation " + std::string(l.substr(kAnn.size(), close - kAnn.size()))).second &&
           IsType(l.substr(close + 4), refs);
  }
  const size_t colon = l.find(" : ");
  if (colon == std::string_view::npos) return false;
  const std::string_view name = l.substr(0, colon);
  return IsIdent(name) && name.substr(0, 2) != "__" && seen->insert("attribute " + std::string(name)).second &&
         IsType(l.substr(colon + 3), refs);
}

// Adapts a read function to torch's zip reader.
class FunctionReadAdapter : public caffe2::serialize::ReadAdapterInterface {
 public:
  FunctionReadAdapter(const std::function<size_t(uint64_t, void*, size_t)>& read, uint64_t size)
      : read_(read), size_(size) {}
  size_t size() const override { return static_cast<size_t>(size_); }
  size_t read(uint64_t pos, void* buf, size_t n, const char*) const override { return read_(pos, buf, n); }

 private:
  const std::function<size_t(uint64_t, void*, size_t)>& read_;
  uint64_t size_;
};

}  // namespace

// A pickle record (data.pkl, constants.pkl) is walked before LibTorch 1.13's Unpickler reads it, which trusts
// what it is given in four ways a crafted archive with a valid checksum exploited (docs/integrity.md):
// - a length-prefixed opcode's length: the Unpickler reserves it before reading (1.6 GB asked by a 14 kB
//   policy file; fuzz_policy_file, finding 3): the length must fit in what is left of the record;
// - a memo index: the Unpickler grows its memo table to a PUT's index (26 GB asked by one LONG_BINPUT;
//   fuzz_checkpoint, finding 8): a PUT's index must be below the record's size, a GET's below the table's;
// - the stack: an opcode that pops more than lies above the last MARK, or a MARK where an object must be
//   (a NEWOBJ over a MARK), corrupted the Unpickler's heap (bad free; fuzz_policy_file, finding 10): every
//   opcode's stack effect is checked as Python's pickletools does, and STOP must leave exactly one object;
// - a storage's persistent id ('storage', torch.<T>Storage, key, location, numel): the Unpickler takes any
//   integer for the storage type (a module class's global index became a dtype of size 0: division by zero;
//   fuzz_checkpoint, finding 12) and builds a storage of numel elements over the record whatever the record's
//   size (larger than the record: reads beyond it). The walk keeps what the stack holds, as far as a persistent
//   id needs: BINPERSID takes only such a tuple, its type a storage global of a dense dtype, its key a record
//   of the archive (`dir`/key) holding at least numel elements.
// The walk knows every opcode of pickle protocols 0-5; at one it does not know it stops (torch refuses it).
// `records`: the archive's record sizes by name (ZipRecordSizes). Returns "" or what is wrong.
static std::string CheckPickle(std::string_view p, const std::string& dir,
                               const std::unordered_map<std::string, uint64_t>& records) {
  size_t i = 0;
  auto need = [&](uint64_t n) { return n <= p.size() - i; };
  auto le = [&](int bytes) {
    uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v |= static_cast<uint64_t>(static_cast<uint8_t>(p[i + k])) << (8 * k);
    return v;
  };
  std::string_view arg_lines[2];  // the newline-terminated arguments of the opcode read last
  auto line = [&](int k) {
    const size_t nl = p.find('\n', i);
    if (nl == std::string_view::npos) return false;
    arg_lines[k] = p.substr(i, nl - i);
    i = nl + 1;
    return true;
  };
  // What the walk knows of an object: an integer, a string, a storage type (its element size), a storage's
  // persistent id (checked when built), or anything else.
  enum class Kind : uint8_t { kOther, kInt, kStr, kStorageType, kStorageId };
  struct Obj {
    Kind kind = Kind::kOther;
    int64_t value = 0;       // kInt: the integer; kStorageType: the element size
    std::string_view text;   // kStr
  };
  // The stack, the depths at which its MARKs lie, and the memo table (its size as torch keeps it).
  std::vector<Obj> stack;
  std::vector<size_t> marks;
  std::unordered_map<uint64_t, Obj> memo;
  uint64_t memo_size = 0;
  auto above_mark = [&]() { return stack.size() - (marks.empty() ? 0 : marks.back()); };
  auto put = [&](uint64_t index) -> std::string {
    if (above_mark() < 1) return "a memo put with no object on the stack";
    if (index >= p.size())
      return "memo index " + std::to_string(index) + " in a record of " + std::to_string(p.size()) + " bytes";
    memo[index] = stack.back();
    memo_size = std::max(memo_size, index + 1);
    return "";
  };
  auto get = [&](uint64_t index) -> std::string {
    if (index >= memo_size) return "memo index " + std::to_string(index) + " read before it was put";
    const auto it = memo.find(index);
    stack.push_back(it == memo.end() ? Obj{} : it->second);
    return "";
  };
  auto decimal = [&](std::string_view v, uint64_t* out) {
    if (v.empty() || v.size() > 19) return false;
    *out = 0;
    for (char c : v) {
      if (c < '0' || c > '9') return false;
      *out = *out * 10 + static_cast<uint64_t>(c - '0');
    }
    return true;
  };
  // The element size of torch.<name>, a storage of a dense dtype (0: not one).
  auto storage_type = [](std::string_view name) -> int64_t {
    static const std::pair<std::string_view, int64_t> kTypes[] = {
        {"ByteStorage", 1},  {"CharStorage", 1},     {"ShortStorage", 2},        {"IntStorage", 4},
        {"LongStorage", 8},  {"HalfStorage", 2},     {"FloatStorage", 4},        {"DoubleStorage", 8},
        {"BoolStorage", 1},  {"BFloat16Storage", 2}, {"ComplexFloatStorage", 8}, {"ComplexDoubleStorage", 16}};
    for (const auto& [n, size] : kTypes)
      if (n == name) return size;
    return 0;
  };
  // A tuple of these elements: a storage's persistent id, checked against its record, or anything else.
  auto tuple = [&](const Obj* e, size_t n, std::string* why) {
    if (n != 5 || e[0].kind != Kind::kStr || e[0].text != "storage") return Obj{};
    if (e[1].kind != Kind::kStorageType || e[2].kind != Kind::kStr || e[3].kind != Kind::kStr ||
        e[4].kind != Kind::kInt) {
      *why = "a storage id that is not ('storage', a storage type, key, location, size)";
      return Obj{};
    }
    const std::string key = dir + "/" + std::string(e[2].text);
    const auto it = records.find(key);
    if (it == records.end()) {
      *why = "a storage whose record " + key + " is not in the archive";
      return Obj{};
    }
    const int64_t numel = e[4].value, size = e[1].value;
    if (numel < 0 || static_cast<uint64_t>(numel) > it->second / static_cast<uint64_t>(size)) {
      *why = "storage " + key + " of " + std::to_string(numel) + " elements of " + std::to_string(size) +
             " bytes over a record of " + std::to_string(it->second) + " bytes";
      return Obj{};
    }
    return Obj{Kind::kStorageId, 0, {}};
  };
  while (i < p.size()) {
    const size_t at = i;
    const uint8_t op = static_cast<uint8_t>(p[i++]);
    // Arguments: a fixed size, a length prefix (then that many bytes) or newline-terminated lines.
    int fixed = 0, len_bytes = 0, lines = 0;
    // Stack effect: pop `pops` objects above the last MARK (-1: pop to the MARK, then `below` objects must lie
    // under it and stay), then push `pushes` (a MARK for '(').
    int pops = 0, pushes = 0, below = 0;
    switch (op) {
      case '.': {  // STOP
        if (stack.size() != 1 || !marks.empty()) return "the stack does not hold exactly one object at STOP";
        return "";
      }
      case '(': marks.push_back(stack.size()); continue;  // MARK
      case 0x80: fixed = 1; break;                  // PROTO
      case 0x95: fixed = 8; break;                  // FRAME
      case 'K': fixed = 1; pushes = 1; break;       // BININT1
      case 'M': fixed = 2; pushes = 1; break;       // BININT2
      case 'J': fixed = 4; pushes = 1; break;       // BININT
      case 'G': fixed = 8; pushes = 1; break;       // BINFLOAT
      case 0x82: fixed = 1; pushes = 1; break;      // EXT1
      case 0x83: fixed = 2; pushes = 1; break;      // EXT2
      case 0x84: fixed = 4; pushes = 1; break;      // EXT4
      case 'q': case 'r': case 'h': case 'j': fixed = op == 'q' || op == 'h' ? 1 : 4; break;  // (LONG_)BINPUT / GET
      case 'U': case 'C': case 0x8c: case 0x8a: len_bytes = 1; pushes = 1; break;  // SHORT_BINSTRING/BYTES/UNICODE LONG1
      case 'X': case 'B': case 'T': case 0x8b: len_bytes = 4; pushes = 1; break;  // BINUNICODE BINBYTES BINSTRING LONG4
      case 0x8d: case 0x8e: case 0x96: len_bytes = 8; pushes = 1; break;  // BINUNICODE8 BINBYTES8 BYTEARRAY8
      case 'I': case 'L': case 'F': case 'S': case 'V': case 'P': lines = 1; pushes = 1; break;  // INT LONG FLOAT STRING UNICODE PERSID
      case 'p': case 'g': lines = 1; break;                                       // PUT GET
      case 'c': lines = 2; pushes = 1; break;                                     // GLOBAL
      case 'i': lines = 2; pops = -1; pushes = 1; break;                          // INST
      case 'N': case 0x88: case 0x89: case ')': case ']': case '}': case 0x8f: pushes = 1; break;  // NONE TRUE FALSE EMPTY_*
      case '0': pops = 1; break;                                                  // POP
      case '1': pops = -1; break;                                                 // POP_MARK
      case '2': pops = 1; pushes = 2; break;                                      // DUP
      case 't': case 'l': case 'd': case 0x91: case 'o': pops = -1; pushes = 1; break;  // TUPLE LIST DICT FROZENSET OBJ
      case 'e': case 'u': case 0x90: pops = -1; below = 1; break;                // APPENDS SETITEMS ADDITEMS
      case 0x85: case 'Q': pops = 1; pushes = 1; break;                           // TUPLE1 BINPERSID
      case 0x86: case 'a': case 'R': case 'b': case 0x81: case 0x93: pops = 2; pushes = 1; break;  // TUPLE2 APPEND REDUCE BUILD NEWOBJ STACK_GLOBAL
      case 0x87: case 's': case 0x92: pops = 3; pushes = 1; break;                // TUPLE3 SETITEM NEWOBJ_EX
      case 0x94: {                                                                // MEMOIZE
        if (above_mark() < 1) return "a memo put with no object on the stack (at byte " + std::to_string(at) + ")";
        memo[memo_size++] = stack.back();
        continue;
      }
      default: return "";  // not an opcode of pickle protocols 0-5: torch refuses it
    }
    std::string why;
    Obj pushed;  // what the opcode pushes (its last object when it pushes several)
    if (fixed > 0) {
      if (!need(static_cast<uint64_t>(fixed))) return "truncated opcode";
      if (op == 'q' || op == 'r') why = put(le(fixed));
      if (op == 'h' || op == 'j') why = get(le(fixed));
      if (op == 'K' || op == 'M') pushed = Obj{Kind::kInt, static_cast<int64_t>(le(fixed)), {}};
      if (op == 'J') pushed = Obj{Kind::kInt, static_cast<int32_t>(static_cast<uint32_t>(le(fixed))), {}};
      i += static_cast<size_t>(fixed);
    } else if (len_bytes > 0) {
      if (!need(static_cast<uint64_t>(len_bytes))) return "truncated opcode";
      const uint64_t n = le(len_bytes);
      i += static_cast<size_t>(len_bytes);
      if (!need(n))
        return "a " + std::to_string(n) + "-byte value declared with " + std::to_string(p.size() - i) +
               " bytes left in the record";
      if (op == 'X' || op == 0x8c) pushed = Obj{Kind::kStr, 0, p.substr(i, static_cast<size_t>(n))};
      if (op == 0x8a && n == 8) pushed = Obj{Kind::kInt, static_cast<int64_t>(le(8)), {}};  // torch reads LONG1 of 8
      i += static_cast<size_t>(n);
    } else {
      for (int k = 0; k < lines; ++k)
        if (!line(k)) return "unterminated argument";
      if (op == 'p' || op == 'g') {
        uint64_t index = 0;
        if (!decimal(arg_lines[0], &index)) return "a memo index that is not a number";
        why = op == 'p' ? put(index) : get(index);
      }
      if (op == 'c' && arg_lines[0] == "torch") {
        if (const int64_t size = storage_type(arg_lines[1]); size > 0) pushed = Obj{Kind::kStorageType, size, {}};
      }
    }
    if (!why.empty()) return why + " (at byte " + std::to_string(at) + ")";
    size_t from = stack.size();  // the popped objects are stack[from, old size)
    if (pops < 0) {
      if (marks.empty()) return "an opcode that needs a MARK with none on the stack (at byte " + std::to_string(at) + ")";
      from = marks.back();
      marks.pop_back();
      if (from - (marks.empty() ? 0 : marks.back()) < static_cast<size_t>(below))
        return "an opcode with nothing to add to under its MARK (at byte " + std::to_string(at) + ")";
    } else {
      if (above_mark() < static_cast<uint64_t>(pops))
        return "an opcode popping more than the stack holds above its last MARK (at byte " + std::to_string(at) + ")";
      from = stack.size() - static_cast<size_t>(pops);
    }
    if (op == 't' || op == 0x85 || op == 0x86 || op == 0x87)  // TUPLE, TUPLE1-3
      pushed = tuple(stack.data() + from, stack.size() - from, &why);
    if (op == '2') pushed = stack.back();  // DUP
    if (op == 'Q' && stack.back().kind != Kind::kStorageId)
      why = "a persistent id that is not a storage's";
    if (!why.empty()) return why + " (at byte " + std::to_string(at) + ")";
    stack.resize(from);
    for (int k = 0; k < pushes; ++k) stack.push_back(pushed);
  }
  return "no STOP";
}

// The sizes a zip archive's central directory declares for its records must fit the archive: LibTorch's reader
// allocates a record's declared uncompressed size before reading it (3 GB asked by a 124 kB checkpoint;
// fuzz_checkpoint, finding 11). A stored record holds at most the archive's bytes, a deflated one at most
// 1032 times its compressed bytes (deflate's limit). The directory is found as miniz finds it (the last
// end-of-central-directory record, its zip64 form when the locator precedes it); an archive this cannot read is
// left to torch's reader, which refuses it. `records` receives each record's size by its name in the archive's
// directory (the first path component dropped, as torch's reader names records); a name twice is refused.
// Returns "" or what is wrong.
static std::string CheckZipRecordSizes(const std::function<size_t(uint64_t pos, void* buf, size_t n)>& read,
                                       uint64_t size, std::unordered_map<std::string, uint64_t>* records) {
  auto bytes = [&](uint64_t pos, size_t n) {
    std::string b(n, '\0');
    if (pos > size || n > size - pos || read(pos, b.data(), n) != n) b.clear();
    return b;
  };
  auto le = [](const std::string& b, size_t at, int n) {
    uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= static_cast<uint64_t>(static_cast<uint8_t>(b[at + k])) << (8 * k);
    return v;
  };
  const size_t tail_n = static_cast<size_t>(std::min<uint64_t>(size, 65535 + 22));
  const std::string tail = bytes(size - tail_n, tail_n);
  if (tail.size() < 22) return "";
  size_t eocd = std::string::npos;
  for (size_t k = tail.size() - 22 + 1; k-- > 0;) {
    if (tail.compare(k, 4, "PK\x05\x06") == 0) {
      eocd = k;
      break;
    }
  }
  if (eocd == std::string::npos) return "";
  uint64_t entries = le(tail, eocd + 10, 2), cd_size = le(tail, eocd + 12, 4), cd_offset = le(tail, eocd + 16, 4);
  if (eocd >= 20 && tail.compare(eocd - 20, 4, "PK\x06\x07") == 0) {  // zip64: the locator names the record
    const std::string z = bytes(le(tail, eocd - 20 + 8, 8), 56);
    if (z.size() < 56 || z.compare(0, 4, "PK\x06\x06") != 0) return "";
    entries = le(z, 32, 8);
    cd_size = le(z, 40, 8);
    cd_offset = le(z, 48, 8);
  }
  if (cd_offset > size || cd_size > size - cd_offset) return "its central directory lies beyond the archive";
  const std::string cd = bytes(cd_offset, static_cast<size_t>(cd_size));
  std::string twice;  // a name met twice (reported after every size is checked)
  size_t at = 0;
  for (uint64_t e = 0; e < entries && at + 46 <= cd.size(); ++e) {
    if (cd.compare(at, 4, "PK\x01\x02") != 0) return "";  // torch's reader decides
    const uint64_t method = le(cd, at + 10, 2), name_n = le(cd, at + 28, 2), extra_n = le(cd, at + 30, 2),
                   comment_n = le(cd, at + 32, 2);
    uint64_t comp = le(cd, at + 20, 4), uncomp = le(cd, at + 24, 4);
    if (at + 46 + name_n + extra_n > cd.size()) return "";
    // Zip64 sizes: the extra field 0x0001 holds the 8-byte values of the 32-bit fields set to 0xFFFFFFFF,
    // uncompressed first.
    for (size_t x = at + 46 + name_n; x + 4 <= at + 46 + name_n + extra_n;) {
      const uint64_t id = le(cd, x, 2), n = le(cd, x + 2, 2);
      if (x + 4 + n > at + 46 + name_n + extra_n) break;
      if (id == 1) {
        size_t v = x + 4;
        if (uncomp == 0xFFFFFFFFu && v + 8 <= x + 4 + n) uncomp = le(cd, v, 8), v += 8;
        if (comp == 0xFFFFFFFFu && v + 8 <= x + 4 + n) comp = le(cd, v, 8);
      }
      x += 4 + n;
    }
    const std::string name = cd.substr(at + 46, static_cast<size_t>(name_n));
    const uint64_t limit = method == 0 ? size : std::min<uint64_t>(comp, size) * 1032 + 64;
    if (comp > size || uncomp > limit)
      return "record " + name + " declares " + std::to_string(uncomp) + " bytes in an archive of " +
             std::to_string(size);
    if (!records->emplace(name.substr(std::min(name.find('/'), name.size() - 1) + 1), uncomp).second && twice.empty())
      twice = "record " + name + " appears twice in its directory";
    at += 46 + static_cast<size_t>(name_n + extra_n + comment_n);
  }
  return twice;
}

void CheckArchiveTypes(const std::function<size_t(uint64_t pos, void* buf, size_t n)>& read, uint64_t size,
                       const std::string& path, const std::string& what) {
  std::unordered_map<std::string, uint64_t> records;
  if (const std::string why = CheckZipRecordSizes(read, size, &records); !why.empty())
    throw InputError(path + ": corrupt " + what + " (" + why + ")");
  caffe2::serialize::PyTorchStreamReader zip(std::make_shared<FunctionReadAdapter>(read, size));
  std::unordered_map<std::string, std::vector<std::string>> refs;  // class (mangle or "") -> the classes it names
  for (const std::string& name : zip.getAllRecords()) {
    if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".pkl") == 0) {
      const auto [data, n] = zip.getRecord(name);
      const std::string why =
          CheckPickle(std::string_view(static_cast<const char*>(data.get()), n), name.substr(0, name.size() - 4), records);
      if (!why.empty()) throw InputError(path + ": corrupt " + what + " (pickle record " + name + ": " + why + ")");
      continue;
    }
    if (name.size() < 3 || name.compare(name.size() - 3, 3, ".py") != 0) continue;
    auto bad = [&](size_t line, const std::string& why) {
      throw InputError(path + ": corrupt " + what + " (type record " + name +
                       (line ? " line " + std::to_string(line) : std::string()) + ": " + why + ")");
    };
    std::string cls;
    if (name == "code/__torch__.py") {
      cls = "";
    } else if (name.compare(0, 15, "code/__torch__/") == 0) {
      cls = name.substr(15, name.size() - 18);
      if (cls.compare(0, 16, "___torch_mangle_") != 0 || !IsIdent(cls)) bad(0, "not a module of the archive");
    } else {
      bad(0, "not a module of the archive");
    }
    if (refs.count(cls)) bad(0, "declared twice");
    std::vector<std::string>& to = refs[cls];
    std::set<std::string> seen;
    const auto [data, n] = zip.getRecord(name);
    const std::string_view text(static_cast<const char*>(data.get()), n);
    size_t line = 0, from = 0;
    while (from < text.size()) {
      size_t end = text.find('\n', from);
      if (end == std::string_view::npos) end = text.size();
      const std::string_view l = text.substr(from, end - from);
      from = end + 1;
      ++line;
      if (line == 1 ? l != "class Module(Module):" : !(l.empty() || IsDeclaration(l, &to, &seen)))
        bad(line, "not a module declaration torch writes");
    }
    if (line == 0) bad(0, "empty");
  }
  // Every named class is declared, and none contains itself (torch would recurse).
  std::unordered_map<std::string, int> state;  // 1: on the path, 2: done
  std::function<void(const std::string&)> visit = [&](const std::string& c) {
    int& s = state[c];
    if (s == 2) return;
    if (s == 1) throw InputError(path + ": corrupt " + what + " (type records: module " + c + " contains itself)");
    s = 1;
    const auto it = refs.find(c);
    if (it == refs.end()) throw InputError(path + ": corrupt " + what + " (type records: module " + c + " not declared)");
    for (const std::string& r : it->second) visit(r);
    state[c] = 2;
  };
  for (const auto& [c, _] : refs) visit(c);
}

void CheckArchiveTypes(const std::string& bytes, const std::string& path, const std::string& what) {
  CheckArchiveTypes(
      [&](uint64_t pos, void* buf, size_t n) -> size_t {
        if (pos >= bytes.size()) return 0;
        n = static_cast<size_t>(std::min<uint64_t>(n, bytes.size() - pos));
        std::memcpy(buf, bytes.data() + pos, n);
        return n;
      },
      bytes.size(), path, what);
}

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
    if (!st.best_sha256.empty()) a.write("validation_best_sha256", c10::IValue(st.best_sha256));
  }
  a.write("start_replay", U64Tensor(st.start_replay));
  a.write("start_replays", torch::tensor({st.start_replays}));
  if (!st.learner_log_header.empty()) {
    std::string rows = st.learner_log_header + "\n";
    for (const std::string& r : st.learner_log_rows) rows += r + "\n";
    a.write("learner_log", c10::IValue(rows));
  }
  // Streamed through the checksum (common/integrity.h): the whole file, learner keys included, is covered.
  WriteChecksummedFileAtomicWith(path, [&](const ByteSink& sink) { a.save_to(sink); });
}

LoadedCheckpoint LoadCheckpoint(const std::string& path, const CheckpointMeta& expect, bool with_validation,
                                Learner& learner) {
  if (!PathExists(path)) {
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
    const std::function<size_t(uint64_t, void*, size_t)> read = [&](uint64_t pos, void* buf, size_t n) -> size_t {
      if (pos >= payload) return 0;
      n = static_cast<size_t>(std::min<uint64_t>(n, payload - pos));
      size_t done = 0;
      while (done < n) {
        const ssize_t r = ::pread(fd.fd, static_cast<char*>(buf) + done, n - done, static_cast<off_t>(pos + done));
        if (r <= 0) break;
        done += static_cast<size_t>(r);
      }
      return done;
    };
    CheckArchiveTypes(read, payload, path, "checkpoint");
    torch::serialize::InputArchive a;
    a.load_from(read, [&]() -> size_t { return static_cast<size_t>(payload); });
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
    // The failed starts kept for replay and the replay count (absent: a checkpoint from before them, whose run
    // cannot have replayed any). The current episodes' seeds are in the env states.
    auto read_u64 = [&](const char* key, std::vector<uint64_t>* v) {
      torch::Tensor x;
      if (!a.try_read(key, x)) return;
      if (x.scalar_type() != torch::kInt64 || x.dim() != 1) throw InputError(path + ": corrupt " + key);
      x = x.contiguous();
      v->resize(static_cast<size_t>(x.numel()));
      if (x.numel() > 0) std::memcpy(v->data(), x.data_ptr<int64_t>(), sizeof(uint64_t) * x.numel());
    };
    read_u64("start_replay", &st.start_replay);
    std::vector<uint64_t> replays;
    read_u64("start_replays", &replays);
    if (!replays.empty()) st.start_replays = static_cast<int64_t>(replays[0]);
    t = ReadTensor(a, "vec_obs").contiguous();
    out.envs.obs.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    c10::IValue metrics;
    a.read("metrics", metrics);
    st.metrics = ParseMetrics(metrics.toStringRef(), path);
    // learner.csv's rows (absent: the learner logs none, or a checkpoint from before the log).
    if (c10::IValue log; a.try_read("learner_log", log)) {
      if (!log.isString()) throw InputError(path + ": corrupt learner log");
      std::istringstream ls(log.toStringRef());
      std::getline(ls, st.learner_log_header);
      for (std::string l; std::getline(ls, l);) st.learner_log_rows.push_back(l);
    }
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
      c10::IValue sha;  // optional: checkpoints before the record have none
      if (a.try_read("validation_best_sha256", sha)) {
        if (!sha.isString() || sha.toStringRef().size() != 64) throw InputError(path + ": corrupt validation state");
        st.best_sha256 = sha.toStringRef();
      }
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
  if (t.numel() != 4 || t.scalar_type() != torch::kInt64)
    throw std::runtime_error("an RNG state is not int64 [4]");  // LoadCheckpoint: InputError naming the file
  uint64_t s[4];
  std::memcpy(s, t.contiguous().data_ptr<int64_t>(), sizeof s);
  r->set_state(s);
}

torch::Tensor ReadTensor(torch::serialize::InputArchive& archive, const char* key) {
  torch::Tensor x;
  archive.read(key, x);
  nn::CheckDense(x, std::string("tensor ") + key);
  return x;
}

}  // namespace uavpursuit::rl
