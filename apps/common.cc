#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "apps/commands.h"
#include "uavpursuit/common/error.h"
#include "uavpursuit/policy/heuristic.h"
#ifdef UAVP_HAVE_TORCH
#include "uavpursuit/rl/policy_file.h"
#endif

namespace uavpursuit::apps {

void Progress(const std::string& line, bool final) {
  static const bool enabled = ::isatty(2) || (std::getenv("UAVP_PROGRESS") != nullptr);
  if (!enabled) return;
  std::fprintf(stderr, "\r%-100s%s", line.c_str(), final ? "\n" : "");
  std::fflush(stderr);
}

std::unique_ptr<policy::PursuerPolicy> MakePolicy(const std::string& spec, const env::Scenario& sc) {
  if (spec == "heuristic") return std::make_unique<policy::HeuristicPolicy>();
#ifdef UAVP_HAVE_TORCH
  return rl::LoadPolicyFile(spec, sc);
#else
  (void)sc;
  throw InputError("--policy " + spec + ": this build has no LibTorch; only 'heuristic' is available");
#endif
}

}  // namespace uavpursuit::apps
