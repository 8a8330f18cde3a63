// Helpers of the strict CSV readers (metrics.csv, trajectory CSVs): lines, cells and cell parsers whose
// InputErrors read "<label>:<line>: column <name> must be ..., got '<cell>'".
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace uavpursuit::csv {

/// Lines of `text` without their "\n" or "\r\n"; a trailing newline gives no final empty line.
std::vector<std::string> SplitLines(const std::string& text);
/// The comma-separated cells of one line (no quoting; "a,,b" has an empty middle cell).
std::vector<std::string> SplitCommas(const std::string& line);
/// "<label>:<line_no>: ", the prefix of every cell error.
std::string Where(const std::string& label, size_t line_no);
/// A finite double filling the whole cell, else InputError.
double ParseFinite(const std::string& s, const std::string& label, size_t line_no, const char* column);
/// An integer >= min_value filling the whole cell, else InputError.
long long ParseInt(const std::string& s, const std::string& label, size_t line_no, const char* column,
                   long long min_value);

}  // namespace uavpursuit::csv
