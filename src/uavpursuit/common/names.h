// Names that become paths, CSV fields and JSON strings: scenarios, threat levels, a study's folders.
#pragma once

#include <string>

namespace uavpursuit {

/// Why `name` cannot name a scenario, a threat level or a folder of a study, or "" if it can. Names become
/// file and directory names (scenarios/<name>.yaml, an experiment's eval/<name>/) and fill CSV columns and
/// JSON strings, so a name is non-empty UTF-8 without control characters, '/', '\\', ',' or '"', and not "."
/// or ".."; `spaces`: whether it may hold ' ' (a study's folder names take none).
std::string NameProblem(const std::string& name, bool spaces = true);

}  // namespace uavpursuit
