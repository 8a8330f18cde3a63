// Learned-evader files (DIR/evader.json of `train-evader`; env/learned_evader.h LoadEvaderFile), read when a
// scenario names one (`evader: {model: learned, weights: FILE}`). A loaded net also flies one decision's forward,
// so weights that load but do not fit the layout are found too.
#include <vector>

#include "fuzz/fuzz_util.h"
#include "uavpursuit/env/learned_evader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      uavpursuit::fuzz::PutFile("evader.json", std::string(reinterpret_cast<const char*>(data), size));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] {
    const uavpursuit::env::EvaderNet net = uavpursuit::env::LoadEvaderFile(path);
    std::vector<double> f(uavpursuit::env::kLearnedEvaderInputs, 0.5), a(uavpursuit::env::kLearnedEvaderOutputs);
    net.Forward(f.data(), a.data());
  });
  return 0;
}
