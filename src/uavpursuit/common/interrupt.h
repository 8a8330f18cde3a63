// Ctrl-C (SIGINT) and SIGTERM as a request to stop at the next safe point: `train` and `experiment` then
// write a checkpoint at the next episode boundary and exit, so an interrupted run resumes exactly where it
// stopped instead of at its last periodic checkpoint (2500 episodes apart by default). A second signal ends
// the process as it would have without the handler.
#pragma once

#include <atomic>

namespace uavpursuit {

/// Installs the handler for SIGINT and SIGTERM (idempotent), except for a signal the process inherited as
/// ignored (SIG_IGN: a background job of a script keeps ignoring SIGINT). The flag it sets is StopRequested().
void InstallStopOnSignal();

/// The flag a signal sets (async-signal-safe: a lock-free atomic). Code that can stop at a safe point polls it.
const std::atomic<bool>& StopRequested();

/// Sets or clears the flag as a signal would (tests).
void SetStopRequested(bool stop);

/// The signal that set the flag (SIGINT, SIGTERM), 0 when none; the exit code to report is 128 + it.
int StopSignal();

}  // namespace uavpursuit
