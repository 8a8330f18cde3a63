// Process-wide heap settings for programs that run LibTorch (the CLI, the benchmarks, the Python module).
#pragma once

#include <malloc.h>

namespace uavpursuit {

/// Keeps freed tensor memory in the heap. With glibc's defaults a free at the heap's top returns it to the
/// system (and a large block is a fresh mmap), so code that allocates and frees the same temporaries every
/// call re-faults their pages each time: ~10 % of a training run (perf), and 3.4x the time of the decentralized
/// actor's worst case in bench/comm_bench (10.9x the single pass without, 3.2x with: docs/performance.md).
/// Blocks of 64 MB and more are still mmapped (replay buffers), and up to 1 GB of freed heap is kept.
/// Call once, first thing in main() (or at a module's import); results do not depend on it.
inline void TuneAllocator() {
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_THRESHOLD, 1 << 26);
}

}  // namespace uavpursuit
