#include "uavpursuit/policy/registry.h"
#include "uavpursuit/common/atomic_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "uavpursuit/common/error.h"

namespace uavpursuit::policy {
namespace {

PolicyFileLoader& Loader() {
  static PolicyFileLoader loader;
  return loader;
}

std::string Join(const std::vector<const MethodInfo*>& ms) {
  std::string s;
  for (const MethodInfo* m : ms) s += (s.empty() ? "" : ", ") + m->name;
  return s.empty() ? "none" : s;
}

}  // namespace

const char* ToString(MethodKind k) { return k == MethodKind::kRule ? "rule" : "learned"; }

MethodRegistry& MethodRegistry::Global() {
  static MethodRegistry registry;
  return registry;
}

bool MethodRegistry::Register(MethodInfo info) {
  // Registration happens before main: a clash is a programming error, reported and fatal.
  if (Find(info.name) != nullptr) {
    std::fprintf(stderr, "internal error: method '%s' registered twice\n", info.name.c_str());
    std::abort();
  }
  if ((info.kind == MethodKind::kRule) != static_cast<bool>(info.make_rule) ||
      (info.kind == MethodKind::kLearned) != (info.learned != nullptr)) {
    std::fprintf(stderr, "internal error: method '%s': a rule needs make_rule, a learned method needs learned\n",
                 info.name.c_str());
    std::abort();
  }
  methods_.push_back(std::move(info));
  return true;
}

const MethodInfo* MethodRegistry::Find(const std::string& name) const {
  for (const MethodInfo& m : methods_)
    if (m.name == name) return &m;
  return nullptr;
}

const MethodInfo& MethodRegistry::Get(const std::string& name, const std::string& context) const {
  if (const MethodInfo* m = Find(name)) return *m;
  throw InputError(context + ": unknown method '" + name + "' (registered: " + Names() + ")");
}

std::vector<const MethodInfo*> MethodRegistry::All() const {
  std::vector<const MethodInfo*> out;
  for (const MethodInfo& m : methods_) out.push_back(&m);
  std::sort(out.begin(), out.end(), [](const MethodInfo* a, const MethodInfo* b) {
    return a->rank != b->rank ? a->rank < b->rank : a->name < b->name;
  });
  return out;
}

std::vector<const MethodInfo*> MethodRegistry::OfKind(MethodKind kind) const {
  std::vector<const MethodInfo*> out = All();
  out.erase(std::remove_if(out.begin(), out.end(), [kind](const MethodInfo* m) { return m->kind != kind; }),
            out.end());
  return out;
}

std::string MethodRegistry::Names() const { return Join(All()); }
std::string MethodRegistry::Names(MethodKind kind) const { return Join(OfKind(kind)); }

bool SetPolicyFileLoader(PolicyFileLoader loader) {
  Loader() = std::move(loader);
  return true;
}

RuleParams::RuleParams(std::string context, const std::string& text) : context_(std::move(context)) {
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(',', start), text.size());
    const std::string entry = text.substr(start, end - start);
    const size_t eq = entry.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == entry.size())
      throw InputError(context_ + ": parameter '" + entry + "' must be key=value (several separated by commas)");
    const std::string key = entry.substr(0, eq);
    for (const auto& [k, v] : kv_)
      if (k == key) throw InputError(context_ + ": parameter " + key + " given twice");
    kv_.emplace_back(key, entry.substr(eq + 1));
    start = end + 1;
  }
}

double RuleParams::Double(const std::string& key, double def, double lo, double hi, bool lo_open) {
  read_.push_back(key);
  for (const auto& [k, v] : kv_) {
    if (k != key) continue;
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    const bool bad_range = lo_open ? x <= lo : x < lo;
    if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || bad_range || x > hi) {
      char range[96];
      std::snprintf(range, sizeof range, "%s%g, %g]", lo_open ? "(" : "[", lo, hi);
      throw InputError(context_ + ": " + key + " = " + v + ": must be a number in " + range);
    }
    return x;
  }
  return def;
}

std::string RuleParams::Enum(const std::string& key, const std::vector<std::string>& allowed, const std::string& def) {
  read_.push_back(key);
  for (const auto& [k, v] : kv_) {
    if (k != key) continue;
    if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw InputError(context_ + ": " + key + " = " + v + ": must be one of " + list);
  }
  return def;
}

void RuleParams::CheckAllRead(const std::string& rule) const {
  for (const auto& [k, v] : kv_) {
    if (std::find(read_.begin(), read_.end(), k) != read_.end()) continue;
    std::string takes;
    for (const std::string& r : read_) takes += (takes.empty() ? "" : ", ") + r;
    throw InputError(context_ + ": unknown parameter " + k + " (" + rule + " takes " +
                     (takes.empty() ? std::string("no parameters") : takes) + ")");
  }
}

const MethodInfo* FindRuleSpec(const std::string& spec) {
  const MethodRegistry& reg = MethodRegistry::Global();
  const size_t colon = spec.find(':');
  const MethodInfo* m = reg.Find(colon != std::string::npos && colon > 0 ? spec.substr(0, colon) : spec);
  return m != nullptr && m->kind == MethodKind::kRule ? m : nullptr;
}

std::unique_ptr<PursuerPolicy> MakePolicy(const std::string& spec, const env::Scenario& sc, const std::string& flag) {
  const MethodRegistry& reg = MethodRegistry::Global();
  // "name:key=value,...": a rule with parameters.
  if (const size_t colon = spec.find(':'); colon != std::string::npos && colon > 0) {
    const MethodInfo* m = FindRuleSpec(spec);
    if (m != nullptr) {
      RuleParams params(flag + " " + spec, spec.substr(colon + 1));
      std::unique_ptr<PursuerPolicy> p = m->make_rule(sc, params);
      params.CheckAllRead(m->name);
      return p;
    }
  }
  if (const MethodInfo* m = reg.Find(spec)) {
    if (m->kind == MethodKind::kRule) {
      RuleParams none;
      return m->make_rule(sc, none);
    }
    throw InputError(flag + " " + spec + ": '" + spec + "' is a learned method; pass a policy file written by " +
                     "`uavpursuit train` (DIR/policy.pt) or a rule (" + reg.Names(MethodKind::kRule) + ")");
  }
  if (!PathExists(spec)) {
    throw InputError(flag + " " + spec + ": neither a registered rule (" + reg.Names(MethodKind::kRule) +
                     ") nor an existing policy file");
  }
  if (!Loader()) {
    throw InputError(flag + " " + spec + ": this build has no LibTorch, so it cannot load policy files; rules: " +
                     reg.Names(MethodKind::kRule));
  }
  return Loader()(spec, sc);
}

}  // namespace uavpursuit::policy
