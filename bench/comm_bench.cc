// Decentralized vs single-pass BRNN-RL actor inference (one compute thread): pursuer decisions per second,
// latency per forward and the slowdown against the single pass, 3v1 and 5v2, batch 1/64/256. Decentralized
// rows: every held message the sender's current one (a lossless channel), or every one older (worst case).
// Usage: comm_bench [seconds per row, default 1].
#include <cstdio>
#include <cstdlib>
#include <string>

#include "uavpursuit/common/data_path.h"
#include "uavpursuit/env/scenario.h"
#include "uavpursuit/nn/threads.h"
#include "uavpursuit/rl/bench.h"

int main(int argc, char** argv) {
  using namespace uavpursuit;
  using Mode = rl::BrnnInferenceMode;
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  nn::SetComputeThreadsHere(1);
  std::printf("%-48s %14s %12s %9s\n", "brnn actor inference (1 thread)", "decisions/s", "latency us", "slowdown");
  for (const char* name : {"3v1_fan", "5v2"}) {
    const env::Scenario sc = env::LoadScenario(FindDataPath(std::string("scenarios/") + name + ".yaml"));
    for (int batch : {1, 64, 256}) {
      const rl::InferenceBench one = rl::MeasureBrnnInference(sc, batch, Mode::kSinglePass, seconds);
      char row[128];
      std::snprintf(row, sizeof row, "single pass, %s, batch %d", name, batch);
      std::printf("%-48s %14.3e %12.1f\n", row, one.pursuer_decisions_per_s, one.latency_us);
      for (const Mode m : {Mode::kDecentralizedCurrent, Mode::kDecentralizedStale}) {
        const rl::InferenceBench dec = rl::MeasureBrnnInference(sc, batch, m, seconds);
        std::snprintf(row, sizeof row, "decentralized (%s), %s, batch %d",
                      m == Mode::kDecentralizedCurrent ? "current" : "stale", name, batch);
        std::printf("%-48s %14.3e %12.1f %9.2f\n", row, dec.pursuer_decisions_per_s, dec.latency_us,
                    one.pursuer_decisions_per_s / dec.pursuer_decisions_per_s);
      }
    }
  }
  return 0;
}
