#include <unistd.h>

#include <chrono>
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
  // On a terminal (or with UAVP_PROGRESS set): one line redrawn in place. Otherwise (a log file, CI): the
  // line with a newline at most every 30 s, so long runs under nohup still show where they are.
  static const bool live = ::isatty(2) || (std::getenv("UAVP_PROGRESS") != nullptr);
  if (live) {
    std::fprintf(stderr, "\r%-100s%s", line.c_str(), final ? "\n" : "");
    std::fflush(stderr);
    return;
  }
  using Clock = std::chrono::steady_clock;
  static Clock::time_point last = Clock::now();
  static bool printed = false;  // short commands stay quiet: the final line only follows earlier ones
  if (line.empty()) return;
  const Clock::time_point now = Clock::now();
  if (final ? !printed : now - last < std::chrono::seconds(30)) return;
  last = now;
  printed = true;
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

std::unique_ptr<policy::PursuerPolicy> MakePolicy(const std::string& spec, const env::Scenario& sc) {
  if (spec == "heuristic") return std::make_unique<policy::HeuristicPolicy>();
  if (spec == "intercept") return std::make_unique<policy::InterceptPolicy>();
#ifdef UAVP_HAVE_TORCH
  return rl::LoadPolicyFile(spec, sc);
#else
  (void)sc;
  throw InputError("--policy " + spec + ": this build has no LibTorch; only 'heuristic' and 'intercept' are available");
#endif
}

}  // namespace uavpursuit::apps
