// Decentralized vs single-pass BRNN-RL actor inference (one compute thread): pursuer decisions per second,
// latency per forward and the slowdown against the single pass, 3v1 and 5v2, batch 1/64/256. Decentralized
// rows: every held message the sender's current one (a lossless channel), or every one older (worst case).
// On a shared machine each row is the best of three interleaved measurements (seconds/3 each).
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
      const Mode modes[] = {Mode::kSinglePass, Mode::kDecentralizedCurrent, Mode::kDecentralizedStale};
      rl::InferenceBench best[3];
      for (int rep = 0; rep < 3; ++rep) {
        for (int m = 0; m < 3; ++m) {
          const rl::InferenceBench r = rl::MeasureBrnnInference(sc, batch, modes[m], seconds / 3);
          if (r.pursuer_decisions_per_s > best[m].pursuer_decisions_per_s) best[m] = r;
        }
      }
      const char* what[] = {"single pass", "decentralized (current)", "decentralized (stale)"};
      for (int m = 0; m < 3; ++m) {
        char row[128];
        std::snprintf(row, sizeof row, "%s, %s, batch %d", what[m], name, batch);
        std::printf("%-48s %14.3e %12.1f", row, best[m].pursuer_decisions_per_s, best[m].latency_us);
        if (m > 0) std::printf(" %9.2f", best[0].pursuer_decisions_per_s / best[m].pursuer_decisions_per_s);
        std::printf("\n");
      }
    }
  }
  return 0;
}
