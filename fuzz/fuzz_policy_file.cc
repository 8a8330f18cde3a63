// Policy files (DIR/policy.pt; rl/policy_file.h LoadPolicyFile): `eval/demo --policy FILE`. A loaded policy
// also acts once, so weights that load but do not fit the header are found too.
#include <vector>

#include <c10/util/Logging.h>

#include "fuzz/fuzz_util.h"
#include "uavpursuit/env/pursuit_env.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/rl/policy_file.h"

// LibTorch formats a symbolized backtrace into every c10::Error it throws (dladdr per frame: 12 % of
// fuzz_checkpoint's time); a target only asks whether the error becomes a one-line InputError.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  c10::SetStackTraceFetcher([] { return std::string(); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const uavpursuit::env::Scenario sc =
      uavpursuit::env::LoadScenario(std::string(UAVP_SOURCE_DIR) + "/scenarios/3v1_fan.yaml");
  const std::string path = uavpursuit::fuzz::PutFile("policy.pt", uavpursuit::fuzz::AsBinaryFile(data, size));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] {
    auto pol = uavpursuit::rl::LoadPolicyFile(path, sc);
    const int D = uavpursuit::env::ObservationDim(sc.num_pursuers, sc.num_evaders);
    std::vector<float> obs(static_cast<size_t>(sc.num_pursuers) * D, 0.25f), act(sc.num_pursuers * 3);
    pol->Act(nullptr, 1, obs.data(), act.data());
  });
  return 0;
}
