// Training config YAML (configs/brnn.yaml; rl/train_config.h ParseTrainConfig): `train --config FILE`.
#include "fuzz/fuzz_util.h"
#include "uavpursuit/rl/train_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  // The first byte picks the --algo default (the registered learned methods); the rest is the file.
  const std::string algo = (data[0] & 1) ? "maddpg" : "brnn";
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] {
    const uavpursuit::rl::TrainConfig c = uavpursuit::rl::ParseTrainConfig(text, "fuzz.yaml", algo);
    // What is accepted must survive the resume round trip (rl/checkpoint.cc compares canonical texts).
    uavpursuit::rl::CanonicalTrainConfigYaml(uavpursuit::rl::TrainConfigToYaml(c), "fuzz.yaml (canonical)", c.algo);
  });
  return 0;
}
