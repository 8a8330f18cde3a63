// Recorded trajectory CSVs (`eval --record`, the demo's and experiments' eval/<sc>/<method>/seed<s>.trajectory.csv;
// report/trajectory_csv.h ReadTrajectoryCsv), read back by `plot trajectory` (also first-version files) and
// `replay`. The first input byte picks which headers are accepted.
#include "fuzz/fuzz_util.h"
#include "uavpursuit/report/trajectory_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  using uavpursuit::report::TrajectoryCsvVersions;
  const TrajectoryCsvVersions accept =
      (data[0] & 1) ? TrajectoryCsvVersions::kCurrentOrV1 : TrajectoryCsvVersions::kCurrent;
  const std::string path = uavpursuit::fuzz::PutFile(
      "seed1.trajectory.csv", std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  uavpursuit::fuzz::ExpectInputErrorOrSuccess([&] { uavpursuit::report::ReadTrajectoryCsv(path, accept); });
  return 0;
}
