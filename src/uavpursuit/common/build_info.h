// Which source revision this binary was built from (recorded with results so each can be reproduced).
#pragma once

namespace uavpursuit {

/// `git describe --always --dirty --abbrev=12` of the source tree at build time ("…-dirty" with
/// uncommitted changes, "unknown" outside a git checkout).
const char* BuildRevision();

}  // namespace uavpursuit
