// Scenario YAML (scenarios/*.yaml; env/scenario.h ParseScenario): `--scenario FILE` of every command.
#include "fuzz/fuzz_util.h"
#include "uavpursuit/env/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] { uavpursuit::env::ParseScenario(text, "fuzz.yaml"); });
  return 0;
}
