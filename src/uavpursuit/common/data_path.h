// Where the project's data files (scenarios/, configs/, models/) are found when a command's default names
// them by a path relative to the repository root, so defaults never bake in the build machine's checkout.
#pragma once

#include <string>

namespace uavpursuit {

/// `rel` itself if it exists relative to the working directory; else the same path beside the binary's
/// checkout (the parent of the directory holding the running executable, e.g. build/..); else under the
/// source tree the binary was built from; else `rel` unchanged (so the error names what was asked for).
std::string FindDataPath(const std::string& rel);

/// A path written in a config file `cfg_path`: as given (absolute, or relative to the working directory) if it
/// exists; else beside the config file; else FindDataPath (the checkout).
std::string ResolveConfigPath(const std::string& p, const std::string& cfg_path);

}  // namespace uavpursuit
