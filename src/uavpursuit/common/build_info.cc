#include "uavpursuit/common/build_info.h"

#include "uavpursuit/build_revision.h"  // generated in the build tree (cmake/build_revision.cmake)

namespace uavpursuit {

const char* BuildRevision() { return UAVP_BUILD_REVISION; }

}  // namespace uavpursuit
