// The trajectory CSV of `uavpursuit eval --record` (eval::WriteTrajectoryCsv): one row per UAV and decision,
// a UAV's last row carrying how it left the game. Its one reader, below the writer (eval/) and its readers:
// `plot trajectory` (report/plot.cc, also files of the first version) and `replay` (replay/).
#pragma once

#include <string>
#include <vector>

namespace uavpursuit::report {

/// The header WriteTrajectoryCsv writes: the nine columns of the first version (what `plot trajectory` and
/// scripts/intercept_bound.py read), then flight-path angle, heading and bank (deg), the distance to the
/// nearest opponent still in the game (m; empty when none), the evader's Table 1 threat level at that distance
/// (name; empty for pursuers), the communication links (a pursuer's bit mask over pursuer indices: bit s = a
/// message of pursuer s reached it in this decision; 0 for evaders) and the scenario's name.
inline constexpr const char* kTrajectoryCsvHeader =
    "episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status,gamma_deg,psi_deg,bank_deg,target_dist_m,threat,links,scenario";
/// The first version's header (nine columns), still read by `plot trajectory`.
inline constexpr const char* kTrajectoryCsvHeaderV1 = "episode,t_s,uav,role,x_m,y_m,z_m,v_mps,status";

/// Which headers ReadTrajectoryCsv accepts.
enum class TrajectoryCsvVersions {
  kCurrent,      ///< kTrajectoryCsvHeader only (what replay needs: attitude, threat, links, scenario)
  kCurrentOrV1,  ///< also kTrajectoryCsvHeaderV1: the added fields keep their defaults (scenario empty)
};

/// One row as read back.
struct TrajectoryCsvRow {
  long long episode = 0;
  double t_s = 0, x_m = 0, y_m = 0, z_m = 0, v_mps = 0;
  std::string uav, role, status;  ///< role: pursuer | evader; status: active | captured | crashed | collided
  double gamma_deg = 0, psi_deg = 0, bank_deg = 0;
  double target_dist_m = 0;  ///< NaN when the file's cell is empty (no opponent left)
  std::string threat;        ///< evaders: the level's name
  unsigned long long links = 0;
  std::string scenario;
  size_t line = 0;  ///< line number in the file (1 = header)
};

/// Reads a file written by WriteTrajectoryCsv. InputError "<path>:<line>: <rule>" on anything else: a missing
/// file, another header (a file of the first version, unless accepted, names what it lacks), a wrong number of
/// cells, a non-finite number, an unknown role or status, a captured pursuer, an empty uav or scenario, a file
/// holding more than one scenario, no data rows.
std::vector<TrajectoryCsvRow> ReadTrajectoryCsv(const std::string& path,
                                                TrajectoryCsvVersions accept = TrajectoryCsvVersions::kCurrent);

}  // namespace uavpursuit::report
