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
#include <vector>

#include "uavpursuit/env/scenario.h"
#include "uavpursuit/policy/pursuer_policy.h"

namespace uavpursuit::rl {
class LearnedMethod;  // rl/learned_method.h: learner factory, default training config, policy-file actor
}

namespace uavpursuit::policy {

enum class MethodKind { kRule, kLearned };
const char* ToString(MethodKind k);

struct MethodInfo {
  std::string name;     ///< what users type: --policy, --algo, an experiment's `algo:`
  MethodKind kind = MethodKind::kRule;
  std::string summary;  ///< one line for --help and listings
  /// Position in listings and tables (the paper's baseline first, then references, then learners).
  int rank = 0;
  /// Whether one policy of this method can fly any number of pursuers (its parameters do not depend on N_p).
  bool team_size_independent = false;
  /// Rules: builds the policy for a scenario. Learned methods: empty (their policies are policy files).
  std::function<std::unique_ptr<PursuerPolicy>(const env::Scenario&)> make_rule;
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

/// Resolves a --policy value: a registered rule by name, else a policy file written by `uavpursuit train`.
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
