// One writer per output directory: DIR/.lock held with flock(2) for as long as a command writes there.
#pragma once

#include <string>

namespace uavpursuit {

/// Holds DIR/.lock (flock) for as long as it lives: one `uavpursuit <command>` per directory (a study, a training
/// run, an evader training, a robustness grid). The kernel releases the lock when the process dies however it
/// dies, so a killed run never blocks the next. Refuses (InputError, one line naming the command and the holder's
/// pid, host and start time) when another process holds it. DIR must exist.
class DirectoryLock {
 public:
  DirectoryLock(const std::string& dir, const std::string& command);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace uavpursuit
