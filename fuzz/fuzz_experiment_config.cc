// Experiment config YAML (configs/paper.yaml; study/experiment.h LoadExperimentConfig): `experiment --config`.
// The file is placed in the work directory; its relative paths (scenario files, method configs, extends)
// resolve beside it or in the source tree, as for a user's file.
#include "fuzz/fuzz_util.h"
#include "uavpursuit/study/experiment.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      uavpursuit::fuzz::PutFile("experiment.yaml", std::string(reinterpret_cast<const char*>(data), size));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] {
    const uavpursuit::study::ExperimentConfig c = uavpursuit::study::LoadExperimentConfig(path);
    (void)c.Resolved();
  });
  return 0;
}
