#include "uavpursuit/report/trajectory_csv.h"

#include <cmath>
#include <filesystem>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/csv.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit::report {

using csv::ParseFinite;
using csv::ParseInt;
using csv::Where;

std::vector<TrajectoryCsvRow> ReadTrajectoryCsv(const std::string& path, TrajectoryCsvVersions accept) {
  CheckRegularFile(path);  // a directory or a device: says which
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such file (a trajectory CSV of `uavpursuit eval --record`)");
  const std::vector<std::string> lines = csv::SplitLines(ReadFile(path));
  if (lines.empty())
    throw InputError(Where(path, 1) + "empty file, expected the header '" + kTrajectoryCsvHeader + "'");
  const bool v1 = lines[0] == kTrajectoryCsvHeaderV1;
  if (v1 && accept == TrajectoryCsvVersions::kCurrent) {
    throw InputError(Where(path, 1) +
                     "a trajectory CSV of an older uavpursuit (no attitude, threat, links or scenario columns): "
                     "record it again with `uavpursuit eval --record`");
  }
  if (!v1 && lines[0] != kTrajectoryCsvHeader) {
    throw InputError(Where(path, 1) + "header must be exactly '" + kTrajectoryCsvHeader + "'" +
                     (accept == TrajectoryCsvVersions::kCurrentOrV1
                          ? std::string(" or the first version's '") + kTrajectoryCsvHeaderV1 + "'"
                          : std::string()) +
                     " (a trajectory CSV of `uavpursuit eval --record`)");
  }
  const size_t columns = v1 ? 9 : 16;
  std::vector<TrajectoryCsvRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t ln = i + 1;
    if (lines[i].empty()) continue;
    const std::vector<std::string> f = csv::SplitCommas(lines[i]);
    if (f.size() != columns) {
      throw InputError(Where(path, ln) + "expected " + std::to_string(columns) + " comma-separated columns, got " +
                       std::to_string(f.size()));
    }
    TrajectoryCsvRow r;
    r.line = ln;
    r.episode = ParseInt(f[0], path, ln, "episode", 0);
    r.t_s = ParseFinite(f[1], path, ln, "t_s");
    r.uav = f[2];
    r.role = f[3];
    r.x_m = ParseFinite(f[4], path, ln, "x_m");
    r.y_m = ParseFinite(f[5], path, ln, "y_m");
    r.z_m = ParseFinite(f[6], path, ln, "z_m");
    r.v_mps = ParseFinite(f[7], path, ln, "v_mps");
    r.status = f[8];
    if (v1) {
      r.target_dist_m = NAN;
    } else {
      r.gamma_deg = ParseFinite(f[9], path, ln, "gamma_deg");
      r.psi_deg = ParseFinite(f[10], path, ln, "psi_deg");
      r.bank_deg = ParseFinite(f[11], path, ln, "bank_deg");
      r.target_dist_m = f[12].empty() ? NAN : ParseFinite(f[12], path, ln, "target_dist_m");
      r.threat = f[13];
      r.links = static_cast<unsigned long long>(ParseInt(f[14], path, ln, "links", 0));
      r.scenario = f[15];
      if (r.scenario.empty()) throw InputError(Where(path, ln) + "column scenario must not be empty");
    }
    if (r.uav.empty()) throw InputError(Where(path, ln) + "column uav must not be empty");
    if (r.t_s < 0) throw InputError(Where(path, ln) + "column t_s must be >= 0");
    if (r.v_mps < 0) throw InputError(Where(path, ln) + "column v_mps must be >= 0");
    if (std::isfinite(r.target_dist_m) && r.target_dist_m < 0)
      throw InputError(Where(path, ln) + "column target_dist_m must be >= 0 or empty");
    if (r.role != "pursuer" && r.role != "evader")
      throw InputError(Where(path, ln) + "column role must be 'pursuer' or 'evader', got '" + r.role + "'");
    if (r.status != "active" && r.status != "captured" && r.status != "crashed" && r.status != "collided") {
      throw InputError(Where(path, ln) + "column status must be one of active, captured, crashed, collided, got '" +
                       r.status + "'");
    }
    if (r.status == "captured" && r.role != "evader")
      throw InputError(Where(path, ln) + "only an evader can have status 'captured' (" + r.uav + " is a pursuer)");
    if (!rows.empty() && r.scenario != rows.front().scenario) {
      throw InputError(Where(path, ln) + "scenario '" + r.scenario + "' differs from '" + rows.front().scenario +
                       "' of line " + std::to_string(rows.front().line) + " (one file holds one scenario)");
    }
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw InputError(path + ": no data rows after the header");
  return rows;
}

}  // namespace uavpursuit::report
