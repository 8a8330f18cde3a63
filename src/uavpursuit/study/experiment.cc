#include "uavpursuit/study/experiment.h"

#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/data_path.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/common/integrity.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/common/parallel.h"
#include "uavpursuit/config/yaml_reader.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/eval/evaluator.h"
#include "uavpursuit/nn/modules.h"
#include "uavpursuit/eval/episodes_csv.h"
#include "uavpursuit/policy/registry.h"
#include "uavpursuit/study/layout.h"
#include "uavpursuit/study/study_report.h"
#include "uavpursuit/rl/policy_file.h"
#include "uavpursuit/rl/trainer.h"

namespace uavpursuit::study {
namespace fs = std::filesystem;

namespace {


// Recursively merges `over` into `base` (maps merge key by key; anything else replaces).
void Merge(YAML::Node base, const YAML::Node& over) {
  for (const auto& kv : over) {
    const std::string k = kv.first.as<std::string>();
    if (kv.second.IsMap() && base[k] && base[k].IsMap()) {
      Merge(base[k], kv.second);
    } else {
      base[k] = kv.second;
    }
  }
}


// ---- Loading stage: the extends: chain, command-line overrides, and where every key came from ----

// A deep copy that shares no node with its source (yaml-cpp nodes are references, and an alias shares its
// anchor's node), so merging into it never edits another file's tree.
YAML::Node DeepCopy(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: {
      YAML::Node out(n.Scalar());
      out.SetTag(n.Tag());  // "!" marks a quoted scalar
      return out;
    }
    case YAML::NodeType::Sequence: {
      YAML::Node out(YAML::NodeType::Sequence);
      for (const auto& e : n) out.push_back(DeepCopy(e));
      return out;
    }
    case YAML::NodeType::Map: {
      YAML::Node out(YAML::NodeType::Map);
      for (const auto& kv : n) out[kv.first.as<std::string>()] = DeepCopy(kv.second);
      return out;
    }
    default: return YAML::Node(n.Type());
  }
}

// The key of a named entry of a top-level list while merging ("methods[\x1f" + name + "]"); renamed to the
// entry's index ("methods[2]", as MapReader::KeyPath spells it) once the merged list is final.
std::string NamedEntryKey(const std::string& list, const std::string& name) { return list + "[\x1f" + name + "]"; }

// The sources (files, --set entries; base first) of each key path of the merged node. A path without an
// entry has its nearest recorded ancestor's sources.
class OriginTracker {
 public:
  // `path` was replaced by `label`'s value: it and everything below it come from `label` alone.
  void Set(const std::string& path, const std::string& label) {
    Erase(path);
    sources_[path] = {label};
  }
  // `label` merged into the map or list `node` at `path`: the node gains `label` as a source, while what is
  // in it already keeps its own (recorded for each child first, as children inherit their parent's).
  void Add(const std::string& path, const std::string& label, const YAML::Node& node) {
    auto keep = [&](const std::string& child) {
      if (!sources_.count(child)) sources_[child] = Sources(child);
    };
    if (node.IsMap()) {
      for (const auto& kv : node) keep(path + "." + kv.first.as<std::string>());
    } else if (node.IsSequence()) {
      for (const auto& e : node)
        if (e.IsMap() && e["name"] && e["name"].IsScalar()) keep(NamedEntryKey(path, e["name"].Scalar()));
    }
    std::vector<std::string> s = Sources(path);
    if (std::find(s.begin(), s.end(), label) == s.end()) s.push_back(label);
    sources_[path] = s;
  }
  // `path` and everything below it were removed.
  void Erase(const std::string& path) {
    for (auto it = sources_.lower_bound(path); it != sources_.end() && it->first.compare(0, path.size(), path) == 0;) {
      const char next = it->first.size() > path.size() ? it->first[path.size()] : '\0';
      it = (next == '\0' || next == '.' || next == '[') ? sources_.erase(it) : std::next(it);
    }
  }
  // The labels MapReader names, with named list entries renamed to their index in `merged`. One source is
  // named as is; several as "<last> (after extends: <earlier, nearest first>)" ("(over ...)" for --set).
  config::MapReader::Origins Labels(const YAML::Node& merged) const {
    std::map<std::string, std::string> rename;  // "methods[\x1fbrnn]" -> "methods[0]"
    for (const auto& kv : merged) {
      if (!kv.second.IsSequence()) continue;
      const std::string list = kv.first.as<std::string>();
      for (std::size_t i = 0; i < kv.second.size(); ++i) {
        const YAML::Node& e = kv.second[i];
        if (e.IsMap() && e["name"] && e["name"].IsScalar())
          rename[NamedEntryKey(list, e["name"].Scalar())] = list + "[" + std::to_string(i) + "]";
      }
    }
    config::MapReader::Origins out;
    for (const auto& [path, sources] : sources_) {
      if (sources.empty()) continue;
      std::string key = path;
      if (const size_t mark = path.find("[\x1f"); mark != std::string::npos) {
        const size_t close = path.find(']', mark);
        const auto it = rename.find(path.substr(0, close + 1));
        if (close == std::string::npos || it == rename.end()) continue;  // a dropped entry
        key = it->second + path.substr(close + 1);
      }
      std::string label = sources.back();
      if (sources.size() > 1) {
        label += label.rfind("--", 0) == 0 ? " (over " : " (after extends: ";
        for (size_t i = sources.size() - 1; i-- > 0;) label += sources[i] + (i ? ", " : ")");
      }
      out[key] = label;
    }
    return out;
  }

 private:
  std::vector<std::string> Sources(std::string path) const {
    while (true) {
      if (auto it = sources_.find(path); it != sources_.end()) return it->second;
      const size_t cut = path.find_last_of(".[");
      if (cut == std::string::npos || cut == 0) return {};
      path.resize(cut);
    }
  }
  std::map<std::string, std::vector<std::string>> sources_;
};

// Merges map `over` (from `label`) into map `base` at key path `path`: maps key by key, anything else replaces.
void MergeTracked(YAML::Node base, const YAML::Node& over, const std::string& path, const std::string& label,
                  OriginTracker* origins) {
  for (const auto& kv : over) {
    const std::string k = kv.first.as<std::string>();
    const std::string p = path.empty() ? k : path + "." + k;
    if (kv.second.IsMap() && base[k] && base[k].IsMap()) {
      origins->Add(p, label, base[k]);
      MergeTracked(base[k], kv.second, p, label, origins);
    } else {
      base[k] = kv.second;
      origins->Set(p, label);
    }
  }
}

// The `drop:` flag of a child method entry (removed from it); false when absent.
bool TakeDropFlag(YAML::Node entry, const std::string& label, const std::string& key) {
  if (!entry["drop"]) return false;
  const YAML::Node d = entry["drop"];
  const std::string s = d.IsScalar() ? d.Scalar() : "<non-scalar>";
  if (s != "true" && s != "false") throw InputError(label + ": " + key + ".drop = " + s + ": must be true or false");
  entry.remove("drop");
  if (s == "true" && entry.size() != 1)
    throw InputError(label + ": " + key + ".drop: a dropped method takes no other keys than its name");
  return s == "true";
}

// Merges the `methods:` list `over` (from `label`) into the merged node's, by method name.
void MergeMethods(YAML::Node merged, const YAML::Node& over, const std::string& label, OriginTracker* origins) {
  if (!over.IsSequence()) {  // not a list: replaces, and the parser says what is wrong with it
    merged["methods"] = over;
    origins->Set("methods", label);
    return;
  }
  origins->Add("methods", label, merged["methods"]);
  std::vector<YAML::Node> entries(merged["methods"].begin(), merged["methods"].end());
  auto name_of = [](const YAML::Node& e) {
    return e.IsMap() && e["name"] && e["name"].IsScalar() ? e["name"].Scalar() : std::string();
  };
  for (std::size_t i = 0; i < over.size(); ++i) {
    const std::string key = "methods[" + std::to_string(i) + "]";
    YAML::Node e = over[i];
    const std::string name = name_of(e);
    if (name.empty())
      throw InputError(label + ": " + key +
                       ": must be a map with a name (methods merge by name over the base's, see extends:)");
    const bool drop = TakeDropFlag(e, label, key);
    auto it = std::find_if(entries.begin(), entries.end(), [&](const YAML::Node& b) { return name_of(b) == name; });
    const std::string origin_key = NamedEntryKey("methods", name);
    if (drop) {
      if (it == entries.end()) {
        std::string names;
        for (const auto& b : entries) names += (names.empty() ? "" : ", ") + name_of(b);
        throw InputError(label + ": " + key + ".name = " + name + ": no such method to drop (base methods: " + names +
                         ")");
      }
      // Not entries.erase(it): shifting the later entries down assigns YAML::Nodes, and a Node's assignment
      // rebinds the data it shares with the others (they came out duplicated). Copies only, then a swap.
      std::vector<YAML::Node> kept;
      kept.reserve(entries.size() - 1);
      for (auto b = entries.begin(); b != entries.end(); ++b)
        if (b != it) kept.push_back(*b);
      entries.swap(kept);
      origins->Erase(origin_key);
    } else if (it != entries.end()) {
      origins->Add(origin_key, label, *it);
      MergeTracked(*it, e, origin_key, label, origins);
    } else {
      entries.push_back(e);
      origins->Set(origin_key, label);
    }
  }
  YAML::Node list(YAML::NodeType::Sequence);
  for (const auto& e : entries) list.push_back(e);
  merged["methods"] = list;
}

// In a base file, a relative scenario file or method config found beside the base (and not as given) is
// rewritten to that path, so it resolves as in the base itself when read from the extending file.
void AnchorRelativePaths(YAML::Node node, const std::string& file) {
  const fs::path dir = fs::path(file).parent_path();
  for (const auto& [list, key] : {std::pair<const char*, const char*>{"scenarios", "file"}, {"methods", "config"}}) {
    if (!node[list] || !node[list].IsSequence()) continue;
    for (std::size_t i = 0; i < node[list].size(); ++i) {
      YAML::Node e = node[list][i];
      if (!e.IsMap() || !e[key] || !e[key].IsScalar()) continue;
      const std::string p = e[key].Scalar();
      if (p.empty() || fs::path(p).is_absolute() || PathExists(p) || !PathExists((dir / p).string())) continue;
      e[key] = (dir / p).string();
    }
  }
}

// Loads `path` and merges it over its extends: chain into `merged` (base first). `chain`: the files being
// loaded, outermost first (for cycle errors).
void LoadMerged(const std::string& path, std::vector<std::string>* chain, YAML::Node merged, OriginTracker* origins) {
  YAML::Node node = DeepCopy(config::LoadYamlFile(path).node());
  if (!chain->empty()) AnchorRelativePaths(node, path);
  chain->push_back(path);
  if (node["extends"]) {
    const YAML::Node ext = node["extends"];
    if (!ext.IsScalar() || ext.Scalar().empty())
      throw InputError(path + ": extends: must be the path of a base experiment file");
    const std::string base = ResolveConfigPath(ext.Scalar(), path);
    if (!PathExists(base)) throw InputError(path + ": extends = " + ext.Scalar() + ": no such file");
    for (const std::string& f : *chain) {
      if (fs::weakly_canonical(f) != fs::weakly_canonical(base)) continue;
      std::string cycle;
      for (const std::string& g : *chain) cycle += g + " -> ";
      throw InputError(path + ": extends = " + ext.Scalar() + ": extends cycle: " + cycle + base);
    }
    LoadMerged(base, chain, merged, origins);
    node.remove("extends");
  }
  for (const auto& kv : node) {
    const std::string k = kv.first.as<std::string>();
    if (k == "methods" && merged["methods"] && merged["methods"].IsSequence()) {
      MergeMethods(merged, kv.second, path, origins);
    } else if (kv.second.IsMap() && merged[k] && merged[k].IsMap()) {
      origins->Add(k, path, merged[k]);
      MergeTracked(merged[k], kv.second, k, path, origins);
    } else {
      if (k == "methods" && kv.second.IsSequence())  // nothing to drop from
        for (std::size_t i = 0; i < kv.second.size(); ++i)
          if (kv.second[i].IsMap() && kv.second[i]["drop"])
            throw InputError(path + ": methods[" + std::to_string(i) +
                             "].drop: only in a file with extends: (drops one of the base's methods)");
      merged[k] = kv.second;
      origins->Set(k, path);
    }
  }
}

// Applies one `--set KEY=VALUE` (see ExperimentOverrides) to the merged node.
void ApplySet(YAML::Node merged, const std::string& kv, OriginTracker* origins) {
  const std::string label = "--set " + kv;
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(label + ": expected KEY=VALUE (e.g. eval.episodes=200, methods.brnn.overrides.lr_actor=1e-4)");
  const std::string key = kv.substr(0, eq);
  std::vector<std::string> parts;
  std::stringstream ks(key);
  for (std::string part; std::getline(ks, part, '.');) {
    if (part.empty()) throw InputError(label + ": empty key component");
    parts.push_back(part);
  }
  if (key.back() == '.') throw InputError(label + ": empty key component");
  if (parts[0] == "extends") throw InputError(label + ": extends: cannot be set on the command line");
  YAML::Node value;
  try {
    value = YAML::Load(kv.substr(eq + 1));
  } catch (const YAML::Exception&) {
    throw InputError(label + ": the value is not valid YAML");
  }
  // Walk (and create) the nested maps; an entry of a list of named maps is addressed by its name. Each level
  // is reached from its parent with a fresh handle (assigning to a yaml-cpp handle would rebind it).
  std::vector<YAML::Node> nodes{merged};
  std::string origin_key, shown;  // the tracker's key path; the key as written so far
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    const YAML::Node parent = nodes.back();
    const std::string parent_key = shown;
    shown += (i ? "." : "") + parts[i];
    if (parent.IsSequence()) {
      std::string names;
      bool found = false;
      for (std::size_t j = 0; j < parent.size() && !found; ++j) {
        const YAML::Node e = parent[j];
        const std::string n = e.IsMap() && e["name"] && e["name"].IsScalar() ? e["name"].Scalar() : "";
        if ((found = n == parts[i])) {
        origin_key = NamedEntryKey(origin_key, parts[i]);
        origins->Add(origin_key, label, e);
        nodes.push_back(e);
      }
        names += (names.empty() ? "" : ", ") + n;
      }
      if (!found)
        throw InputError(label + ": " + parent_key + " has no entry named '" + parts[i] + "' (names: " + names + ")");
      continue;
    }
    YAML::Node next = nodes.back()[parts[i]];
    const bool exists = next.IsDefined() && !next.IsNull();
    if (exists && !next.IsMap() && !next.IsSequence()) throw InputError(label + ": " + shown + " is not a map");
    origin_key += (origin_key.empty() ? "" : ".") + parts[i];
    if (exists) {
      origins->Add(origin_key, label, next);
    } else {
      origins->Set(origin_key, label);  // a map this --set creates
    }
    nodes.push_back(next);
  }
  if (nodes.back().IsSequence())
    throw InputError(label + ": " + shown + " is a list: address a field of one entry (" + shown + ".<name>.<key>)");
  nodes.back()[parts.back()] = value;
  origins->Set(origin_key.empty() ? parts.back() : origin_key + "." + parts.back(), label);
}

// `--seeds 1,2` as a YAML list (the parser checks the values further).
YAML::Node ParseSeedList(const std::string& seeds) {
  YAML::Node list(YAML::NodeType::Sequence);
  std::stringstream ss(seeds);
  for (std::string s; std::getline(ss, s, ',');) {
    s.erase(0, s.find_first_not_of(' '));
    s.erase(s.find_last_not_of(' ') + 1);
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 10)
      throw InputError("--seeds " + seeds + ": must be a comma-separated list of non-negative integers (e.g. 1,2)");
    list.push_back(s);
  }
  if (list.size() == 0 || seeds.back() == ',')
    throw InputError("--seeds " + seeds + ": must be a comma-separated list of non-negative integers (e.g. 1,2)");
  return list;
}

}  // namespace

ExperimentConfig LoadExperimentConfig(const std::string& path, const ExperimentOverrides& overrides) {
  // The file merged over its extends: chain, then the command line's --set entries and --seeds; the parsing
  // below reads the merged node, naming in its errors the source of each key.
  YAML::Node merged(YAML::NodeType::Map);
  OriginTracker origins;
  std::vector<std::string> chain;
  LoadMerged(path, &chain, merged, &origins);
  for (const std::string& kv : overrides.sets) ApplySet(merged, kv, &origins);
  if (!overrides.seeds.empty()) {
    merged["seeds"] = ParseSeedList(overrides.seeds);
    origins.Set("seeds", "--seeds " + overrides.seeds);
  }
  const config::MapReader root(merged, path, "",
                               std::make_shared<const config::MapReader::Origins>(origins.Labels(merged)));
  ExperimentConfig c;
  c.source_path = path;
  c.title = root.String("title", c.title);
  const auto scenarios = root.MapList("scenarios");
  std::set<std::string> names;
  for (const auto& s : scenarios) {
    ScenarioEntry e;
    e.name = s.String("name");
    if (!IsFolderName(e.name)) s.Fail("name", e.name, kFolderNameRule);
    e.file = ResolveConfigPath(s.String("file", "scenarios/" + e.name + ".yaml"), path);
    if (!PathExists(e.file)) s.Fail("file", e.file, "unknown scenario: no such file");
    const env::Scenario sc = env::LoadScenario(e.file);  // validates the scenario itself
    (void)sc;
    e.episodes = s.Int("episodes");
    if (e.episodes < 1) s.Fail("episodes", e.episodes, "training budget must be >= 1");
    e.comms = s.String("comms", "");
    if (!e.comms.empty()) {
      try {
        (void)env::ParseCommsOverride(e.comms, sc.comms, "comms");
      } catch (const InputError& err) {
        s.Fail("comms", e.comms, std::string("not a channel: ") + err.what());
      }
    }
    if (s.Has("transfer")) {
      std::set<std::string> targets;
      for (const auto& t : s.MapList("transfer")) {
        TransferTarget tt;
        tt.file = ResolveConfigPath(t.String("file"), path);
        if (!PathExists(tt.file)) t.Fail("file", tt.file, "unknown scenario: no such file");
        (void)env::LoadScenario(tt.file);  // validates it
        tt.name = t.String("name", fs::path(tt.file).stem().string());
        if (!IsFolderName(tt.name)) t.Fail("name", tt.name, kFolderNameRule);
        if (!targets.insert(tt.name).second) t.Fail("name", tt.name, "duplicate transfer target name");
        t.CheckNoUnknownKeys();
        e.transfer.push_back(tt);
      }
    }
    if (!names.insert(e.name).second) s.Fail("name", e.name, "duplicate scenario name");
    s.CheckNoUnknownKeys();
    c.scenarios.push_back(e);
  }
  const auto methods = root.MapList("methods");
  names.clear();
  for (size_t i = 0; i < methods.size(); ++i) {
    const auto& m = methods[i];
    MethodEntry e;
    e.name = m.String("name");
    if (!IsFolderName(e.name)) m.Fail("name", e.name, kFolderNameRule);
    if (m.Has("policy")) {  // a trained policy file, evaluated like a rule
      if (m.Has("algo")) m.Fail("algo", m.String("algo"), "a method has either algo: or policy:, not both");
      e.policy_as_given = m.String("policy");
      e.policy_file = ResolveConfigPath(e.policy_as_given, path);
      if (!PathExists(e.policy_file)) m.Fail("policy", e.policy_file, "no such policy file");
      if (m.Has("config") || m.Has("overrides")) m.Fail("policy", e.policy_file, "a policy file takes no config or overrides");
      e.algo = "policy_file";
      if (!names.insert(e.name).second) m.Fail("name", e.name, "duplicate method name");
      m.CheckNoUnknownKeys();
      c.methods.push_back(e);
      continue;
    }
    e.algo = m.String("algo");
    // A rule may carry parameters, "pn:nav_constant=4" (policy::RuleParams; checked when it is built).
    const std::string algo_name = e.algo.substr(0, e.algo.find(':'));
    const policy::MethodInfo* method = policy::MethodRegistry::Global().Find(algo_name);
    if (method == nullptr)
      m.Fail("algo", e.algo, "unknown method (registered: " + policy::MethodRegistry::Global().Names() + ")");
    if (algo_name != e.algo && method->kind != policy::MethodKind::kRule)
      m.Fail("algo", e.algo, "only a rule takes name:key=value parameters (a learner's settings go in overrides:)");
    if (algo_name != e.algo) {
      try {  // the parameters do not depend on the scenario: check them now, not at evaluation time
        policy::MakePolicy(e.algo, env::Scenario{}, "rule");
      } catch (const InputError& err) {
        const std::string what = err.what(), prefix = "rule " + e.algo + ": ";
        m.Fail("algo", e.algo, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
      }
    }
    e.learned = method->kind == policy::MethodKind::kLearned;
    if (!names.insert(e.name).second) m.Fail("name", e.name, "duplicate method name");
    if (e.learned) {
      YAML::Node base;
      std::string config_file;  // named in the errors of the merged config: a key of it may be what is wrong
      if (m.Has("config")) {
        const std::string cp = ResolveConfigPath(m.String("config"), path);
        if (!PathExists(cp)) m.Fail("config", cp, "no such file");
        base = YAML::Load(ReadFile(cp));
        config_file = cp + " ";
      } else {
        base = YAML::Load(rl::TrainConfigToYaml(rl::DefaultTrainConfig(e.algo)));
      }
      if (m.Has("overrides")) {
        const config::MapReader ov = m.Map("overrides");
        Merge(base, ov.node());
      }
      YAML::Emitter em;
      em << base;
      e.config = rl::ParseTrainConfig(
          em.c_str(), m.FileFor("overrides") + ": " + m.KeyPath("overrides") + " (config " + config_file + "+ overrides)", e.algo);
    } else if (m.Has("config") || m.Has("overrides")) {
      m.Fail("algo", e.algo, "a rule takes no config or overrides");
    }
    m.CheckNoUnknownKeys();
    c.methods.push_back(e);
  }
  c.reference = root.String("reference", "");
  if (c.reference.empty()) {
    for (const auto& m : c.methods)
      if (m.learned) {
        c.reference = m.name;
        break;
      }
  } else if (!names.count(c.reference)) {
    root.Fail("reference", c.reference, "must name one of the methods");
  }
  if (root.Has("seeds")) {
    c.seeds.clear();
    for (double s : root.Doubles("seeds", -1)) {
      if (s != std::floor(s) || s < 0 || s > 2e9) root.Fail("seeds", s, "seeds must be non-negative integers");
      c.seeds.push_back(static_cast<int>(s));
    }
    if (std::set<int>(c.seeds.begin(), c.seeds.end()).size() != c.seeds.size())
      root.Fail("seeds", "", "seeds must be distinct");
  }
  if (root.Has("eval")) {
    const config::MapReader ev = root.Map("eval");
    c.eval_episodes = ev.Int("episodes", c.eval_episodes);
    if (c.eval_episodes < 1) ev.Fail("episodes", c.eval_episodes, "must be >= 1");
    c.eval_seed = static_cast<uint64_t>(ev.InRange("seed", 0, 9e15, static_cast<double>(c.eval_seed)));
    ev.CheckNoUnknownKeys();
  }
  c.parallel_runs = root.Int("parallel_runs", c.parallel_runs);
  if (c.parallel_runs < 1 || c.parallel_runs > 64) root.Fail("parallel_runs", c.parallel_runs, "must be in [1, 64]");
  root.CheckNoUnknownKeys();
  return c;
}

env::Scenario ExperimentConfig::LoadScenarioOf(const ScenarioEntry& s) const {
  env::Scenario sc = env::LoadScenario(s.file);
  if (!s.comms.empty()) sc.comms = env::ParseCommsOverride(s.comms, sc.comms, s.name + ".comms");
  if (!comms.empty()) sc.comms = env::ParseCommsOverride(comms, sc.comms, "--comms");
  return sc;
}

env::Scenario ExperimentConfig::LoadTransferOf(const ScenarioEntry& s, const TransferTarget& t) const {
  env::Scenario sc = env::LoadScenario(t.file);
  if (!s.comms.empty()) sc.comms = env::ParseCommsOverride(s.comms, sc.comms, s.name + ".comms");
  if (!comms.empty()) sc.comms = env::ParseCommsOverride(comms, sc.comms, "--comms");
  return sc;
}

std::string ExperimentConfig::Resolved(bool six_digit_channels) const {
  std::ostringstream os;
  os << "# resolved experiment configuration (a rerun into this directory must match it)\n";
  os << "eval: {episodes: " << eval_episodes << ", seed: " << eval_seed << "}\nseeds: [";
  for (size_t i = 0; i < seeds.size(); ++i) os << (i ? ", " : "") << seeds[i];
  os << "]\nbudget_scale: " << budget_scale << "\nscenarios:\n";
  for (const auto& s : scenarios) {
    os << "  - {name: " << s.name << ", episodes: " << s.episodes;
    // Only when --comms or the entry's comms: changes the file's channel, so directories written before them (and
    // `--comms perfect` on a scenario without comms:) still match.
    if (!comms.empty() || !s.comms.empty()) {
      const std::string eff = env::CommsToYaml(LoadScenarioOf(s).comms, !six_digit_channels);
      if (eff != env::CommsToYaml(env::LoadScenario(s.file).comms, !six_digit_channels)) os << ", comms: " << eff;
    }
    if (!s.transfer.empty()) {  // only when there are any, so directories written before transfer: match
      os << ", transfer: [";
      for (size_t t = 0; t < s.transfer.size(); ++t) os << (t ? ", " : "") << s.transfer[t].name;
      os << "]";
    }
    os << "}\n";
  }
  os << "methods:\n";
  for (const auto& m : methods) {
    os << "  - name: " << m.name << "\n    algo: " << m.algo << "\n";
    if (!m.policy_file.empty()) os << "    policy: " << m.policy_as_given << "\n";
    if (m.learned) {
      std::istringstream cfg(rl::TrainConfigToYaml(m.config));
      std::string line;
      os << "    config:\n";
      while (std::getline(cfg, line)) os << "      " << line << "\n";
    }
  }
  return os.str();
}

namespace {

// The resolved text as YAML with each method's training config replaced by its canonical form.
std::string CanonicalResolved(const std::string& text, const std::string& label) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap() || !root["methods"] || !root["methods"].IsSequence())
      throw InputError(label + ": not a resolved experiment configuration (no methods list)");
    YAML::Node methods = root["methods"];
    for (std::size_t i = 0; i < methods.size(); ++i) {
      if (!methods[i].IsMap() || !methods[i]["config"]) continue;
      YAML::Emitter em;
      em << methods[i]["config"];
      const std::string algo = methods[i]["algo"] ? methods[i]["algo"].as<std::string>() : "";
      methods[i]["config"] = YAML::Load(rl::CanonicalTrainConfigYaml(
          em.c_str(), label + ": methods[" + std::to_string(i) + "].config", algo));
    }
    YAML::Emitter out;
    out << root;
    return out.c_str();
  } catch (const YAML::Exception& e) {
    throw InputError(label + ": not a valid resolved experiment configuration (" + std::string(e.what()) + ")");
  }
}

}  // namespace

// "; ... first `then` -> `now`" for two texts that differ (their first differing line, trimmed).
static std::string FirstDifference(const std::string& then, const std::string& now) {
  std::istringstream a(then), b(now);
  std::string la, lb;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "";
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (la != lb) {
      const auto trim = [](std::string t) {
        t.erase(0, t.find_first_not_of(' '));
        return t.size() > 100 ? t.substr(0, 97) + "..." : t;
      };
      return "; in the resolved configuration, first `" + trim(la) + "` -> `" + trim(lb) + "`";
    }
  }
}

bool SameResolvedExperiment(const std::string& a, const std::string& label_a, const std::string& b) {
  if (a == b) return true;
  return CanonicalResolved(a, label_a) == CanonicalResolved(b, "the resolved configuration");
}

double EstimateEtaSeconds(const std::vector<RunProgress>& runs, int lanes) {
  // Rates (episodes/s per run) measured per (scenario, method), per scenario and overall.
  std::map<std::pair<std::string, std::string>, std::pair<double, double>> by_method;
  std::map<std::string, std::pair<double, double>> by_scenario;
  std::pair<double, double> all{0, 0};
  for (const RunProgress& r : runs) {
    if (r.measured_s <= 0 || r.measured_episodes <= 0) continue;
    for (auto* acc : {&by_method[{r.scenario, r.method}], &by_scenario[r.scenario], &all}) {
      acc->first += static_cast<double>(r.measured_episodes);
      acc->second += r.measured_s;
    }
  }
  if (all.second <= 0) return 0;
  double run_seconds = 0, longest = 0;
  for (const RunProgress& r : runs) {
    const int64_t left = r.episodes_total - r.episodes_done;
    if (left <= 0) continue;
    std::pair<double, double> rate = all;
    if (auto it = by_method.find({r.scenario, r.method}); it != by_method.end()) {
      rate = it->second;
    } else if (auto is = by_scenario.find(r.scenario); is != by_scenario.end()) {
      rate = is->second;
    }
    const double t = static_cast<double>(left) * rate.second / rate.first;
    run_seconds += t;
    longest = std::max(longest, t);
  }
  return std::max(run_seconds / std::max(1, lanes), longest);  // one run cannot use two lanes
}

namespace {

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool RunFinished(const std::string& run_dir) {
  return PathExists(run_dir + "/done.json") && PathExists(run_dir + "/policy.pt");
}

std::string TrainRunDir(const ExperimentConfig& cfg, const std::string& dir, const WorkItem& item) {
  return RunDir(dir, cfg.scenarios[item.scenario].name, cfg.methods[item.method].name, item.seed);
}

}  // namespace

std::vector<WorkItem> PlanStudy(const ExperimentConfig& cfg) {
  std::vector<WorkItem> train, eval;
  std::vector<int> team(cfg.scenarios.size());
  for (size_t s = 0; s < cfg.scenarios.size(); ++s) {
    const env::Scenario sc = cfg.LoadScenarioOf(cfg.scenarios[s]);
    team[s] = sc.num_pursuers + sc.num_evaders;
  }
  for (size_t s = 0; s < cfg.scenarios.size(); ++s)
    for (size_t m = 0; m < cfg.methods.size(); ++m) {
      if (!cfg.methods[m].learned) continue;
      const int budget = std::max(1, static_cast<int>(std::lround(cfg.scenarios[s].episodes * cfg.budget_scale)));
      for (int seed : cfg.seeds) {
        WorkItem w;
        w.kind = WorkItem::Kind::kTrain;
        w.scenario = static_cast<int>(s);
        w.method = static_cast<int>(m);
        w.seed = seed;
        w.episodes = budget;
        w.cost = static_cast<double>(budget) * team[s];
        w.label = "train " + cfg.scenarios[s].name + "/" + cfg.methods[m].name + "/seed" + std::to_string(seed);
        train.push_back(w);
      }
    }
  std::stable_sort(train.begin(), train.end(), [](const WorkItem& a, const WorkItem& b) { return a.cost > b.cost; });
  // One evaluation per (method, seed) of scenario entry s, on the entry itself (transfer -1) or on its
  // transfer target `transfer` (team: that scenario's pursuers + evaders).
  const auto add_evals = [&](size_t s, int transfer, int team_size) {
    const std::string where =
        cfg.scenarios[s].name + (transfer < 0 ? "" : "->" + cfg.scenarios[s].transfer[transfer].name);
    for (size_t m = 0; m < cfg.methods.size(); ++m) {
      const bool learned = cfg.methods[m].learned;
      for (int seed : learned ? cfg.seeds : std::vector<int>{0}) {
        WorkItem w;
        w.kind = WorkItem::Kind::kEval;
        w.scenario = static_cast<int>(s);
        w.transfer = transfer;
        w.method = static_cast<int>(m);
        w.seed = seed;
        w.episodes = cfg.eval_episodes;
        w.cost = static_cast<double>(cfg.eval_episodes) * team_size;
        w.label = "eval " + where + "/" + cfg.methods[m].name + "/seed" + std::to_string(seed);
        if (learned)
          for (size_t t = 0; t < train.size(); ++t)
            if (train[t].scenario == w.scenario && train[t].method == w.method && train[t].seed == seed)
              w.depends_on = static_cast<int>(t);
        eval.push_back(w);
      }
    }
  };
  for (size_t s = 0; s < cfg.scenarios.size(); ++s) add_evals(s, -1, team[s]);
  // Transfer evaluations: every (target, method, seed) of an entry with transfer:, after the entries' own.
  for (size_t s = 0; s < cfg.scenarios.size(); ++s)
    for (size_t t = 0; t < cfg.scenarios[s].transfer.size(); ++t) {
      const env::Scenario tsc = cfg.LoadTransferOf(cfg.scenarios[s], cfg.scenarios[s].transfer[t]);
      add_evals(s, static_cast<int>(t), tsc.num_pursuers + tsc.num_evaders);
    }
  std::stable_sort(eval.begin(), eval.end(), [](const WorkItem& a, const WorkItem& b) { return a.cost > b.cost; });
  train.insert(train.end(), eval.begin(), eval.end());
  return train;
}

StudyLock::StudyLock(const std::string& dir) : lock_(dir, "experiment") {}

void RecordInFlight(const std::string& dir, const std::vector<std::string>& lines) {
  const std::string path = dir + "/.inflight";
  if (lines.empty()) {
    std::error_code ec;
    fs::remove(path, ec);
    return;
  }
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  // Atomic (temp file + rename) but not synced to disk: a hint for the next launch, rewritten for every item
  // started or finished, where WriteFileAtomic's fsync would cost the scheduler milliseconds per item.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw InputError(tmp + ": cannot write (" + std::strerror(errno) + ")");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError(path + ": cannot write (" + ec.message() + ")");
}

namespace {
// Where an evaluation item writes: the scenario's name, or its transfer target's key.
std::string EvalKey(const ExperimentConfig& cfg, const WorkItem& item) {
  const ScenarioEntry& s = cfg.scenarios[item.scenario];
  return item.transfer < 0 ? s.name : TransferKey(s.name, s.transfer[item.transfer].name);
}

// A .refused.txt's second line: "made_on <scenario content digest> <policy file SHA-256, or ->".
constexpr char kRefusedOn[] = "made_on ";

// What a training run is made on: its scenario's content digest and, with a validation.scenario, that file's.
nlohmann::json RunMadeOn(const ExperimentConfig& cfg, const WorkItem& item, const env::Scenario& sc) {
  nlohmann::json j{{"scenario_digest", sc.content_digest}};
  const std::string& val = cfg.methods[item.method].config.validation.scenario;
  if (!val.empty()) j["validation_digest"] = env::LoadScenario(val).content_digest;
  return j;
}

// The runs (finished, or started by this version: made_on.json) and evaluations of `dir` were made on the files
// as they are now: the resolved configuration names the scenario, validation and policy files, not their
// content, so an edit would otherwise keep the earlier results beside new ones made on the edited file.
// Records from before a key was recorded are not checked for it.
void CheckFinishedWorkScenarios(const ExperimentConfig& cfg, const std::string& dir) {
  std::map<std::string, std::string> sha;  // policy file -> SHA-256
  const auto refuse = [](const std::string& record, const std::string& file) {
    throw InputError(record + ": made on " + file + " as it was then; the file has been edited since (its content "
                     "differs), and this study would mix results of the two; restore the file, or run the study "
                     "into another --out");
  };
  const auto recorded = [](const nlohmann::json& j, const char* key) {
    return j.is_object() && j.contains(key) ? (j[key].is_string() ? j[key].get<std::string>() : std::string("?"))
                                            : std::string();
  };
  std::vector<std::string> stale;  // refusals to drop once nothing is refused
  for (const WorkItem& w : PlanStudy(cfg)) {
    const ScenarioEntry& s = cfg.scenarios[w.scenario];
    const MethodEntry& m = cfg.methods[w.method];
    if (w.kind == WorkItem::Kind::kTrain) {
      const std::string run = TrainRunDir(cfg, dir, w);
      const bool finished = RunFinished(run);
      // An unfinished run without a checkpoint has nothing to continue: it starts again (and records anew).
      if (!finished && !PathExists(run + "/checkpoint.pt")) continue;
      const std::string record = finished ? run + "/done.json" : run + "/made_on.json";
      if (!PathExists(record)) continue;
      bool verified = false;
      const nlohmann::json j = ReadJsonFile(record, false, &verified),
                           now = RunMadeOn(cfg, w, cfg.LoadScenarioOf(s));
      if (!finished && (!verified || !j.is_object()))  // written with its checksum since it exists
        throw InputError(record + ": corrupted (no checksum, or not a record of what the run is made on); delete "
                         "the run's directory to train it again");
      const std::string d = recorded(j, "scenario_digest"), v = recorded(j, "validation_digest");
      if (!env::SameContent(d, now["scenario_digest"].get<std::string>()))
        refuse(record, env::ContentFiles(cfg.LoadScenarioOf(s)));
      if (!env::SameContent(v, now.value("validation_digest", std::string())))
        refuse(record, m.config.validation.scenario + " (validation.scenario)");
      continue;
    }
    const std::string csv = EvalPath(dir, EvalKey(cfg, w), m.name, w.seed, ".episodes.csv");
    const std::string record = eval::EpisodesChecksumPath(csv);
    const std::string refused = EvalPath(dir, EvalKey(cfg, w), m.name, w.seed, ".refused.txt");
    if (!PathExists(csv) && PathExists(refused)) {
      // A refusal is no result: made on another target or policy file than now, it is dropped (tried again).
      std::istringstream lines(ReadFile(refused));
      std::string reason, on, digest, policy_sha;
      std::getline(lines, reason);
      if (!(lines >> on >> digest >> policy_sha) || on + " " != kRefusedOn) continue;  // from before the record
      const env::Scenario sc = w.transfer < 0 ? cfg.LoadScenarioOf(s) : cfg.LoadTransferOf(s, s.transfer[w.transfer]);
      const std::string policy = m.learned ? TrainRunDir(cfg, dir, w) + "/policy.pt" : m.policy_file;
      const std::string now_sha = PathExists(policy) ? Sha256OfFile(policy) : std::string("-");
      if (!env::SameContent(digest, sc.content_digest) || policy_sha != now_sha) stale.push_back(refused);
      continue;
    }
    if (!PathExists(csv) || !PathExists(record)) continue;
    const eval::EpisodesProvenance p = eval::ReadEpisodesProvenance(record);
    if (!p.scenario_digest.empty()) {
      const env::Scenario sc = w.transfer < 0 ? cfg.LoadScenarioOf(s) : cfg.LoadTransferOf(s, s.transfer[w.transfer]);
      if (!env::SameContent(p.scenario_digest, sc.content_digest)) refuse(record, env::ContentFiles(sc));
    }
    // The policy evaluated: a policy-file method's file, a learned method's run's policy.pt.
    const std::string policy = m.learned ? TrainRunDir(cfg, dir, w) + "/policy.pt" : m.policy_file;
    if (!p.policy_sha256.empty() && !policy.empty()) {
      auto it = sha.find(policy);
      if (it == sha.end()) it = sha.emplace(policy, PathExists(policy) ? Sha256OfFile(policy) : "").first;
      if (it->second.empty())
        throw InputError(record + ": made on " + policy + ", which is missing; " +
                         (m.learned ? "restore it, or delete the run's evaluations to evaluate the run's policy again"
                                    : "restore it (method " + m.name + "'s policy file)"));
      if (p.policy_sha256 != it->second) {
        // Damaged is not edited: say which (the footer tells), and what brings it back.
        try {
          VerifyChecksummedFile(policy, "policy file", EndsLikeZipArchive);
        } catch (const InputError& e) {
          throw InputError(std::string(e.what()) + " (the study's evaluations in " + record + " were made on it " +
                           "intact)");
        }
        refuse(record, policy + " (method " + m.name + "'s policy)");
      }
    }
  }
  for (const std::string& r : stale) {  // a refusal made on other files: tried again
    std::error_code ec;
    if (!fs::remove(r, ec) && ec) throw InputError(r + ": cannot remove (" + ec.message() + ")");
  }
}

// Every file the study names, read before anything is written: a corrupted policy file or a broken validation
// scenario is an error now, not after the runs before it have trained.
void CheckNamedFiles(const ExperimentConfig& cfg) {
  for (const MethodEntry& m : cfg.methods) {
    if (!m.policy_file.empty()) (void)rl::ReadPolicyHeader(m.policy_file);
    if (m.learned && !m.config.validation.scenario.empty()) (void)env::LoadScenario(m.config.validation.scenario);
  }
}
}  // namespace

void PrepareStudyDir(const ExperimentConfig& cfg, const ExperimentOptions& opt) {
  const std::string& dir = opt.out_dir;
  CheckNamedFiles(cfg);
  // Refuse a directory that holds runs of another configuration; never overwrite what is there.
  const std::string resolved_path = dir + "/experiment.resolved.yaml";
  const std::string resolved = cfg.Resolved();
  const bool fresh = !PathExists(resolved_path);
  if (!fresh) {
    // (A directory written before channels were recorded exactly holds them at 6 significant digits.)
    const std::string stored = ReadFile(resolved_path);
    if (!SameResolvedExperiment(stored, resolved_path, resolved) &&
        !SameResolvedExperiment(stored, resolved_path, cfg.Resolved(/*six_digit_channels=*/true)))
      throw InputError(dir + ": holds runs of a different experiment configuration (" + resolved_path +
                       " differs from " + cfg.source_path + FirstDifference(CanonicalResolved(stored, resolved_path),
                                                                           CanonicalResolved(resolved, "now")) +
                       "); use another --out");
  }
  CheckFinishedWorkScenarios(cfg, dir);  // before anything is written
  if (fresh) WriteFileAtomic(resolved_path, resolved);
  StudyIndex index;
  index.title = cfg.title;
  index.reference = cfg.reference;
  index.eval_episodes = cfg.eval_episodes;
  index.eval_seed = cfg.eval_seed;
  index.command = opt.command;
  for (const auto& s : cfg.scenarios) {
    index.scenarios.push_back(s.name);
    for (const auto& t : s.transfer) index.transfer[s.name].push_back(t.name);
  }
  for (const auto& m : cfg.methods)
    index.methods.push_back({m.name, m.algo, m.learned ? cfg.seeds : std::vector<int>{0}, m.learned});
  WriteStudyIndex(dir, index);
  // What a launch that died (a killed rank takes its whole MPI job down; Ctrl-C; a node failure) was running.
  const std::string inflight = dir + "/.inflight";
  if (PathExists(inflight) && opt.notice) {
    std::istringstream lines(ReadFile(inflight));
    std::string list;
    int n = 0;
    for (std::string l; std::getline(lines, l);) {
      if (l.empty()) continue;
      const size_t tab = l.find('\t');
      list += (n++ ? ", " : "") + (tab == std::string::npos ? l : l.substr(0, tab) + " (" + l.substr(tab + 1) + ")");
    }
    if (n > 0)
      opt.notice("the previous launch on " + dir + " stopped with " + std::to_string(n) +
                 " work item(s) unfinished: " + list + "; finished runs are kept, unfinished ones resume from their "
                 "last checkpoint");
  }
}


bool WorkItemDone(const ExperimentConfig& cfg, const std::string& dir, const WorkItem& item) {
  if (item.kind == WorkItem::Kind::kTrain) return RunFinished(TrainRunDir(cfg, dir, item));
  const std::string key = EvalKey(cfg, item), method = cfg.methods[item.method].name;
  const bool may_refuse = item.transfer >= 0 || !cfg.methods[item.method].policy_file.empty();
  const std::string csv = EvalPath(dir, key, method, item.seed, ".episodes.csv");
  if (PathExists(csv)) {
    // Its recording lost: evaluated again (the same episodes, and the recording the report draws).
    const std::string sum = eval::EpisodesChecksumPath(csv);
    if (PathExists(sum) && !PathExists(EvalPath(dir, key, method, item.seed, ".trajectory.csv")) &&
        !eval::ReadEpisodesProvenance(sum).trajectory_csv_sha256.empty())
      return false;
    return true;
  }
  return may_refuse && PathExists(EvalPath(dir, key, method, item.seed, ".refused.txt"));
}

TrainItemResult RunTrainItem(const ExperimentConfig& cfg, const ExperimentOptions& opt, const WorkItem& item,
                             const std::function<void(int64_t)>& progress) {
  const std::string run_dir = TrainRunDir(cfg, opt.out_dir, item);
  if (RunFinished(run_dir)) return {item.episodes, true};
  nn::SetComputeThreadsHere(1);  // one core per run (this may be a worker thread)
  MakeDirs(run_dir);
  const env::Scenario sc = cfg.LoadScenarioOf(cfg.scenarios[item.scenario]);
  const MethodEntry& method = cfg.methods[item.method];
  rl::TrainOptions to;
  to.episodes = item.episodes;
  to.seed = static_cast<uint64_t>(item.seed);
  to.out_dir = run_dir;
  to.resume = PathExists(run_dir + "/checkpoint.pt");
  // What a fresh run is made on, for a re-run to check before it continues or reports it (done.json repeats it).
  const nlohmann::json made_on = RunMadeOn(cfg, item, sc);
  if (!to.resume) WriteChecksummedJsonFile(run_dir + "/made_on.json", made_on);
  // Which binaries trained this run (a run resumed by another revision lists both; done.json keeps them).
  const std::string rev_path = run_dir + "/revisions.txt";
  WriteFileAtomic(rev_path, (PathExists(rev_path) ? ReadFile(rev_path) : std::string()) + BuildRevision() +
                                (to.resume ? " resumed\n" : " started\n"));
  to.env_threads = 1;
  to.lock_command = "experiment";  // a `train` into this run while the study trains it names the study
  to.stop_after_episodes = opt.stop_after_episodes;
  to.stop_requested = opt.stop_requested;
  const rl::TrainResult res = rl::Train(sc, method.config, to, [&](const rl::TrainProgress& p) {
    if (progress) progress(p.episodes_done);
  });
  TrainItemResult out;
  out.episodes_done = res.reached_target ? item.episodes : res.episodes_done;  // stopped when good: nothing left
  if (res.non_finite) throw std::runtime_error(run_dir + ": training stopped: " + res.message);
  if (res.episodes_done >= item.episodes || res.reached_target) {
    std::vector<std::string> revisions;  // distinct, in order
    std::istringstream lines(ReadFile(rev_path));
    for (std::string rev, what; lines >> rev >> what;)
      if (std::find(revisions.begin(), revisions.end(), rev) == revisions.end()) revisions.push_back(rev);
    nlohmann::json j{{"episodes", res.episodes_done}, {"updates", res.updates}, {"wall_s", res.wall_s},
                     {"episodes_per_s", res.episodes_per_s}, {"revisions", revisions}};
    j.update(made_on);  // scenario_digest (and validation_digest): a re-run checks them (CheckFinishedWorkScenarios)
    if (res.wall_total_s >= 0) j["wall_s_total"] = res.wall_total_s;  // across resumes
    // The logs the report reads, by content: an edit or a damage is refused there, not drawn (the run's
    // checkpoint holds them: `train --resume` of the run writes them again).
    nlohmann::json logs = nlohmann::json::object();
    for (const char* log : {"metrics.csv", "validation.csv", "learner.csv"})
      if (PathExists(run_dir + "/" + log)) logs[log] = Sha256OfFile(run_dir + "/" + log);
    j["log_sha256"] = logs;
    if (res.reached_target)  // validation.until_success: where the run got there (and stopped)
      j["target"] = {{"episode", res.target_episode}, {"env_steps", res.target_env_steps},
                     {"wall_s", res.target_wall_s}};
    WriteChecksummedJsonFile(run_dir + "/done.json", j);  // verified where it is read (study_report)
    out.finished = true;
  }
  return out;
}

void RunEvalItem(const ExperimentConfig& cfg, const ExperimentOptions& opt, const WorkItem& item) {
  const std::string& dir = opt.out_dir;
  const ScenarioEntry& s = cfg.scenarios[item.scenario];
  const MethodEntry& m = cfg.methods[item.method];
  const std::string key = EvalKey(cfg, item);
  const std::string episodes_csv = EvalPath(dir, key, m.name, item.seed, ".episodes.csv");
  if (WorkItemDone(cfg, dir, item)) return;
  const std::string run_dir = RunDir(dir, s.name, m.name, item.seed);
  if (m.learned && !PathExists(run_dir + "/done.json")) return;  // unfinished (partial)
  const env::Scenario sc = item.transfer < 0 ? cfg.LoadScenarioOf(s) : cfg.LoadTransferOf(s, s.transfer[item.transfer]);
  const env::RewardConfig reward;
  MakeDirs(fs::path(episodes_csv).parent_path().string());
  // A given policy file that is missing or corrupted is an error, not a refusal (the header read checks it).
  if (!m.policy_file.empty()) (void)rl::ReadPolicyHeader(m.policy_file);
  std::unique_ptr<policy::PursuerPolicy> pol;
  try {
    if (m.learned) pol = rl::LoadPolicyFile(run_dir + "/policy.pt", sc);
    else pol = policy::MakePolicy(m.policy_file.empty() ? m.algo : m.policy_file, sc, "method " + m.name);
  } catch (const InputError& e) {
    // On a transfer target (or for a given policy file) a policy that cannot run there (its networks are
    // sized for another team) is a result, not a failure: recorded with its reason for the report. A policy
    // trained here that does not fit its own scenario is an error.
    if (item.transfer < 0 && m.policy_file.empty()) throw;
    // The reason, then what it was refused on (CheckFinishedWorkScenarios drops a refusal whose target or
    // policy file has changed since, so that it is tried again).
    const std::string policy = m.learned ? run_dir + "/policy.pt" : m.policy_file;
    WriteFileAtomic(EvalPath(dir, key, m.name, item.seed, ".refused.txt"),
                    std::string(e.what()) + "\n" + kRefusedOn + sc.content_digest + " " +
                        (PathExists(policy) ? Sha256OfFile(policy) : std::string("-")) + "\n");
    return;
  }
  eval::EvalOptions eo;
  eo.episodes = cfg.eval_episodes;
  eo.seed = cfg.eval_seed;
  eo.threads = opt.eval_threads;
  eo.record_episodes = 1;
  const eval::EvalRun run = eval::Evaluate(sc, reward, *pol, eo);
  const std::string trajectory_csv = EvalPath(dir, key, m.name, item.seed, ".trajectory.csv");
  eval::WriteTrajectoryCsv(trajectory_csv, sc, run.trajectory);
  // Its checksum first (a crash between the two leaves no episodes file: evaluated again), then the file,
  // last: its presence marks the evaluation done. The report verifies one against the other, and the
  // recording against the SHA-256 the checksum file keeps of it.
  eval::EpisodesProvenance made_on{sc.name, sc.source_path, sc.content_digest,
                                   m.learned ? run_dir + "/policy.pt" : m.policy_file};
  made_on.trajectory_csv = trajectory_csv;
  eval::WriteEpisodesCsvWithChecksum(episodes_csv, run.episodes, made_on);
}

StudyProgressTracker::StudyProgressTracker(const ExperimentConfig& cfg, const std::vector<WorkItem>& items,
                                           int lanes)
    : items_(items), lanes_(lanes), runs_(items.size()), base_episodes_(items.size(), -1),
      base_time_s_(items.size(), 0) {
  for (size_t i = 0; i < items.size(); ++i) {
    const WorkItem& w = items[i];
    if (w.kind != WorkItem::Kind::kTrain) {
      ++evals_left_;
      continue;
    }
    ++runs_total_;
    runs_[i].scenario = cfg.scenarios[w.scenario].name;
    runs_[i].method = cfg.methods[w.method].name;
    runs_[i].episodes_total = w.episodes;
  }
}

void StudyProgressTracker::Train(int i, int64_t episodes) {
  if (base_episodes_[i] < 0) {
    base_episodes_[i] = episodes;
    base_time_s_[i] = NowSeconds();
  }
  runs_[i].episodes_done = episodes;
  runs_[i].measured_episodes = episodes - base_episodes_[i];
  runs_[i].measured_s = NowSeconds() - base_time_s_[i];
}

void StudyProgressTracker::TrainOver(int i, int64_t episodes, bool finished) {
  if (base_episodes_[i] >= 0) Train(i, episodes);
  runs_[i].episodes_done = finished ? runs_[i].episodes_total : episodes;
  if (finished) ++runs_done_;
}

void StudyProgressTracker::EvalOver(int, double seconds) {
  --evals_left_;
  if (seconds > 0) {
    eval_seconds_ += seconds;
    ++evals_measured_;
  }
}

ExperimentProgress StudyProgressTracker::Snapshot(const std::string& stage) const {
  ExperimentProgress p;
  p.stage = stage;
  p.runs_done = runs_done_;
  p.runs_total = runs_total_;
  std::vector<RunProgress> train;
  for (size_t i = 0; i < items_.size(); ++i) {
    if (items_[i].kind != WorkItem::Kind::kTrain) continue;
    p.episodes_done += runs_[i].episodes_done;
    p.episodes_total += runs_[i].episodes_total;
    train.push_back(runs_[i]);
  }
  p.eta_s = EstimateEtaSeconds(train, lanes_);
  if (evals_measured_ > 0) p.eta_s += evals_left_ * (eval_seconds_ / evals_measured_) / std::max(1, lanes_);
  return p;
}

std::string RunExperiment(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                          const std::function<void(const ExperimentProgress&)>& progress) {
  const std::string& dir = opt.out_dir;
  MakeDirs(dir);
  const StudyLock lock(dir);
  PrepareStudyDir(cfg, opt);
  const std::vector<WorkItem> items = PlanStudy(cfg);
  std::vector<int> train;  // indices of the training items still to run, in schedule order
  std::mutex mu;           // guards tracker, the progress callback and in-flight bookkeeping
  StudyProgressTracker tracker(cfg, items, cfg.parallel_runs);
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].kind != WorkItem::Kind::kTrain) continue;
    if (WorkItemDone(cfg, dir, items[i])) tracker.TrainOver(static_cast<int>(i), items[i].episodes, true);
    else if (!opt.partial) train.push_back(static_cast<int>(i));
  }
  std::map<int, std::string> in_flight;  // item -> where (thread)
  auto flight = [&](int i, bool on, int tid) {
    if (on) in_flight[i] = "thread " + std::to_string(tid);
    else in_flight.erase(i);
    std::vector<std::string> lines;
    for (const auto& [k, where] : in_flight) lines.push_back(items[k].label + "\t" + where);
    RecordInFlight(dir, lines);
  };
  auto report = [&](const std::string& stage) {
    if (progress) progress(tracker.Snapshot(stage));
  };
  report("train");
  // The app sets torch's intra-op threads to 1: one core per run, runs in parallel.
  auto stopping = [&] { return opt.stop_requested != nullptr && opt.stop_requested->load(); };
  ParallelFor(static_cast<int>(train.size()), cfg.parallel_runs, [&](int k, int tid) {
    if (stopping()) return;  // interrupted: no further run starts
    const int i = train[k];
    {
      std::lock_guard<std::mutex> l(mu);
      flight(i, true, tid);
    }
    const TrainItemResult res = RunTrainItem(cfg, opt, items[i], [&](int64_t episodes) {
      std::lock_guard<std::mutex> l(mu);
      tracker.Train(i, episodes);
      report("train");
    });
    std::lock_guard<std::mutex> l(mu);
    tracker.TrainOver(i, res.episodes_done, res.finished);
    flight(i, false, tid);
    report("train");
  });
  if (opt.stop_after_episodes > 0) {
    bool all = true;
    for (const WorkItem& w : items)
      if (w.kind == WorkItem::Kind::kTrain) all &= WorkItemDone(cfg, dir, w);
    if (!all) return "";  // interrupted on purpose (tests)
  }
  if (stopping()) return "";  // interrupted (Ctrl-C): the runs checkpointed; a re-run continues them

  // Evaluation: every method, every seed, the same initial conditions.
  report("eval");
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].kind != WorkItem::Kind::kEval) continue;
    if (stopping()) return "";  // the evaluations written so far are kept; a re-run does the rest
    const double t0 = NowSeconds();
    const bool done = WorkItemDone(cfg, dir, items[i]);
    if (!done) flight(static_cast<int>(i), true, 0);
    RunEvalItem(cfg, opt, items[i]);
    if (!done) flight(static_cast<int>(i), false, 0);
    tracker.EvalOver(static_cast<int>(i), done ? 0 : NowSeconds() - t0);
    report("eval");
  }
  report("report");
  return WriteStudyReport(dir, opt.figures);
}

}  // namespace uavpursuit::study
