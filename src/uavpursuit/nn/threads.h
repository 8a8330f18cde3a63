// LibTorch's intra-op thread count, set once by an app without the app including LibTorch's headers (they
// dominate a translation unit's compile time).
#pragma once

namespace uavpursuit::nn {

/// Sets `threads` (at least 1) compute threads for tensor work issued from the calling thread. OpenMP keeps
/// the thread count per thread: a thread started by us (experiment runs, eval workers, the overlapped
/// learner) otherwise lets OpenBLAS use every core inside each of its GEMMs, oversubscribing the machine.
void SetComputeThreadsHere(int threads);

}  // namespace uavpursuit::nn
