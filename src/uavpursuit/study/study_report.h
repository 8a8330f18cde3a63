// The study report (the paper's Tables 2-4 with intervals and significance tests, Figs. 7-12), built only
// from files in an experiment directory (study/layout.h), so `uavpursuit report DIR` regenerates it without
// rerunning anything.
#pragma once

#include <string>

namespace uavpursuit::study {

/// Builds DIR/report.md and DIR/figures/*.png. Returns the report path. Missing evaluations are reported as
/// such in the tables (a partial study still gets a report); figures need gnuplot.
std::string WriteStudyReport(const std::string& dir, bool figures = true);

}  // namespace uavpursuit::study
