// LibTorch's intra-op thread count, set once by an app without the app including LibTorch's headers (they
// dominate a translation unit's compile time).
#pragma once

#include <functional>

#include "uavpursuit/common/parallel.h"

namespace uavpursuit::nn {

/// Sets `threads` (at least 1) compute threads for tensor work issued from the calling thread. OpenMP keeps
/// the thread count per thread: a thread started by us (experiment runs, eval workers, the overlapped
/// learner) otherwise lets OpenBLAS use every core inside each of its GEMMs, oversubscribing the machine.
void SetComputeThreadsHere(int threads);

/// A learner's update tasks fn(0), ..., fn(n - 1): on `shared` (this thread and any thread helping meanwhile),
/// else two at a time on `pool`, else here in order. On a pool or shared, each task runs with one compute
/// thread. Tasks write to their own slots, so the result does not depend on which thread ran which; the first
/// exception is rethrown after all end (rl/mappo.cc, rl/learner.cc).
inline void RunUpdateTasks(int n, const std::function<void(int)>& fn, ThreadPool* pool, SharedTasks* shared = nullptr) {
  const auto one_compute_thread = [&fn](int k) {
    static thread_local const bool once = (SetComputeThreadsHere(1), true);
    (void)once;
    fn(k);
  };
  if (shared != nullptr) {
    shared->Run(n, one_compute_thread);
  } else if (pool != nullptr) {
    pool->Run(n, [&](int k, int) { one_compute_thread(k); });
  } else {
    for (int k = 0; k < n; ++k) fn(k);
  }
}

}  // namespace uavpursuit::nn
