#include "uavpursuit/common/dir_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "uavpursuit/common/error.h"

namespace uavpursuit {

DirectoryLock::DirectoryLock(const std::string& dir, const std::string& command) {
  const std::string path = dir + "/.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path + ": cannot open the directory's lock (" + std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::string holder(256, '\0');
    const ssize_t n = ::pread(fd_, holder.data(), holder.size(), 0);
    holder.resize(n > 0 ? static_cast<size_t>(n) : 0);
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\0')) holder.pop_back();
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      // The note is "COMMAND: pid N on HOST since TIME" (an older one: "pid ..."): name the holder's command.
      std::string who = command, held_by = holder;
      if (const size_t colon = holder.find(": pid "); colon != std::string::npos && colon > 0) {
        who = holder.substr(0, colon);
        held_by = holder.substr(colon + 2);
      }
      throw InputError(dir + ": another `uavpursuit " + who + "` is running on this directory (" + path + " held by " +
                       (held_by.empty() ? std::string("another process") : held_by) +
                       "); wait for it to end or use another --out");
    }
    throw InputError(path + ": cannot lock (" + std::strerror(err) + ")");
  }
  // Who holds it (for the refusal above): written in place, the lock is on this inode.
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const std::string who = command + ": pid " + std::to_string(::getpid()) + " on " + host + " since " + when + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, who.data(), who.size(), 0) < 0) {
    // The lock holds without the note; the refusal then says "another process".
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace uavpursuit
