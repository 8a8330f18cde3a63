// The published figures of the paper's Tables 2-4 (Sec. 4.2), shown beside ours in every report.
#pragma once

#include <string>

namespace uavpursuit::report {

struct PaperFigure {
  double success_pct;     ///< task success rate (%)
  double capture_time_s;  ///< mean capture time (s)
};

/// Paper value for (scenario name, method in {heuristic, maddpg, brnn}); returns false if none.
inline bool PaperReference(const std::string& scenario, const std::string& method, PaperFigure* out) {
  struct Row { const char* sc; const char* m; double s, t; };
  static const Row kRows[] = {
      {"3v1_fan", "heuristic", 68.3, 50.7},      {"3v1_fan", "maddpg", 80.2, 42.3},
      {"3v1_fan", "brnn", 94.8, 38.1},           {"3v1_triangle", "heuristic", 76.8, 45.6},
      {"3v1_triangle", "maddpg", 78.9, 43.3},    {"3v1_triangle", "brnn", 90.3, 34.6},
      {"5v2", "heuristic", 80.3, 75.8},          {"5v2", "maddpg", 79.5, 74.0},
      {"5v2", "brnn", 97.4, 61.2},
  };
  for (const Row& r : kRows) {
    if (scenario == r.sc && method == r.m) {
      *out = PaperFigure{r.s, r.t};
      return true;
    }
  }
  return false;
}

}  // namespace uavpursuit::report
