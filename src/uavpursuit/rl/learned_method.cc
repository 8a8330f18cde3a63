#include "uavpursuit/rl/learned_method.h"

#include "uavpursuit/common/error.h"

namespace uavpursuit::rl {

const LearnedMethod& GetLearnedMethod(const std::string& name, const std::string& context) {
  const policy::MethodRegistry& reg = policy::MethodRegistry::Global();
  const policy::MethodInfo* m = reg.Find(name);
  if (m == nullptr || m->learned == nullptr) {
    throw InputError(context + " = " + name + ": must be a learned method (" +
                     reg.Names(policy::MethodKind::kLearned) + ")");
  }
  return *m->learned;
}

}  // namespace uavpursuit::rl
