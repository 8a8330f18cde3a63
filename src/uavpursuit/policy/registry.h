// The method registry: one table of every pursuer method (rule baselines and learners), by name, in the
// spirit of OpenSpiel's REGISTER_SPIEL_BOT. Every command (eval, train, experiment, demo, bench, report)
// resolves method names here, so a new baseline is one file with one UAVP_REGISTER_METHOD line beside its
// code. Rules register in the core (policy/); learners register from rl/ with their learner side
// (rl/learned_method.h), which the core only forward-declares.
//
// Registration runs during static initialisation; the libraries are linked whole-archive (CMakeLists.txt) so
// a registering file is never dropped by the linker for having no other referenced symbol.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::rl {
class LearnedMethod;  // rl/learned_method.h: learner factory, default training config, policy-file actor
}

namespace uavpursuit::policy {

enum class MethodKind { kRule, kLearned };
const char* ToString(MethodKind k);

/// The parameters of a rule, from a spec "name:key=value,key=value" (e.g. `--policy pn:nav_constant=4`, an
/// experiment's `algo: "pn:nav_constant=4,variant=true"`). A rule's factory reads what it takes with typed
/// getters that check ranges; any key left unread is an InputError naming the spec and the keys the rule takes.
class RuleParams {
 public:
  /// `context`: how errors name the spec (e.g. "--policy pn:nav_constant=x"); `text`: the part after ':'.
  /// InputError on an entry that is not key=value or a key given twice.
  RuleParams(std::string context, const std::string& text);
  RuleParams() = default;
  /// A number in [lo, hi] (lo_open: (lo, hi]); `def` if absent.
  double Double(const std::string& key, double def, double lo, double hi, bool lo_open = false);
  /// One of `allowed`; `def` if absent.
  std::string Enum(const std::string& key, const std::vector<std::string>& allowed, const std::string& def);
  /// InputError if a key was given that no getter read ("<context>: unknown parameter k (<rule> takes: a, b)").
  void CheckAllRead(const std::string& rule) const;
  bool empty() const { return kv_.empty(); }

 private:
  std::string context_;
  std::vector<std::pair<std::string, std::string>> kv_;
  std::vector<std::string> read_;  // keys the factory asked for (read or not given)
};

struct MethodInfo {
  std::string name;     ///< what users type: --policy, --algo, an experiment's `algo:`
  MethodKind kind = MethodKind::kRule;
  std::string summary;  ///< one line for --help and listings
  /// Position in listings and tables (the paper's baseline first, then references, then learners).
  int rank = 0;
  /// Whether one policy of this method can fly any number of pursuers (its parameters do not depend on N_p).
  bool team_size_independent = false;
  /// Rules: builds the policy for a scenario with the spec's parameters (read them with `params`' getters; a
  /// rule without parameters ignores it and MakePolicy refuses any). Learned methods: empty (their policies
  /// are policy files).
  std::function<std::unique_ptr<PursuerPolicy>(const env::Scenario&, RuleParams& params)> make_rule;
  /// Learned methods: the learner side, owned by rl/ (never null for kLearned, null for rules).
  const rl::LearnedMethod* learned = nullptr;
};

class MethodRegistry {
 public:
  /// The process-wide registry every UAVP_REGISTER_METHOD adds to.
  static MethodRegistry& Global();

  /// Adds a method; a second method of the same name is an internal error (aborts with both names).
  bool Register(MethodInfo info);
  /// nullptr if no method has that name.
  const MethodInfo* Find(const std::string& name) const;
  /// The method of that name; InputError "<context>: unknown method 'x' (registered: a, b, ...)" otherwise.
  const MethodInfo& Get(const std::string& name, const std::string& context) const;
  /// Every method in rank order (then by name).
  std::vector<const MethodInfo*> All() const;
  /// The methods of one kind in rank order.
  std::vector<const MethodInfo*> OfKind(MethodKind kind) const;
  /// Names joined with ", " (all methods, or those of one kind).
  std::string Names() const;
  std::string Names(MethodKind kind) const;

 private:
  std::vector<MethodInfo> methods_;
};

/// Loads a trained-policy file for a scenario; installed by the LibTorch build (rl/policy_file.cc).
using PolicyFileLoader = std::function<std::unique_ptr<PursuerPolicy>(const std::string& path, const env::Scenario&)>;
/// Installs the loader (at static initialisation, like a registration). Returns true.
bool SetPolicyFileLoader(PolicyFileLoader loader);

/// The registered rule a --policy value names, with or without parameters ("pn", "pn:nav_constant=4"), or
/// nullptr (a policy file, a learned method's name, a typo). Parameters are not checked here: MakePolicy does.
const MethodInfo* FindRuleSpec(const std::string& spec);

/// Resolves a --policy value: a registered rule by name (with parameters: "name:key=value,..."), else a policy
/// file written by `uavpursuit train`.
/// The name of a learned method, or something that is neither a rule nor an existing file, is an
/// InputError naming `flag`, the value and the registered rules.
std::unique_ptr<PursuerPolicy> MakePolicy(const std::string& spec, const env::Scenario& sc,
                                          const std::string& flag = "--policy");

}  // namespace uavpursuit::policy

// Registers a method once, at static initialisation, next to its code: UAVP_REGISTER_METHOD(heuristic, {...}).
#define UAVP_REGISTER_METHOD(id, ...)                                                   \
  namespace {                                                                           \
  [[maybe_unused]] const bool uavp_method_registered_##id =                             \
      ::uavpursuit::policy::MethodRegistry::Global().Register(__VA_ARGS__);             \
  }
