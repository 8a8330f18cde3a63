#include "uavpursuit/policy/registry.h"

#include <algorithm>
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

std::unique_ptr<PursuerPolicy> MakePolicy(const std::string& spec, const env::Scenario& sc, const std::string& flag) {
  const MethodRegistry& reg = MethodRegistry::Global();
  if (const MethodInfo* m = reg.Find(spec)) {
    if (m->kind == MethodKind::kRule) return m->make_rule(sc);
    throw InputError(flag + " " + spec + ": '" + spec + "' is a learned method; pass a policy file written by " +
                     "`uavpursuit train` (DIR/policy.pt) or a rule (" + reg.Names(MethodKind::kRule) + ")");
  }
  if (!std::filesystem::exists(spec)) {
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
