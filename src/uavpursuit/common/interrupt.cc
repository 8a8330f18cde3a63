#include "uavpursuit/common/interrupt.h"

#include <csignal>
#include <initializer_list>
#include <cstring>

#include <unistd.h>

namespace uavpursuit {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

extern "C" void OnStopSignal(int sig) {
  // A second signal: the default action (the process ends as it would have without the handler).
  std::signal(sig, SIG_DFL);
  if (g_stop.load()) {
    std::raise(sig);
    return;
  }
  g_signal.store(sig);  // before the flag: whoever sees the flag sees the signal
  g_stop.store(true);
  static const char kMsg[] = "\ninterrupted: stopping at the next safe point (a training: the next episode "
                             "boundary, with a checkpoint); press Ctrl-C again to stop at once\n";
  const ssize_t n = write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
  (void)n;
}

}  // namespace

void InstallStopOnSignal() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (const int sig : {SIGINT, SIGTERM}) {
    // A signal the process was started ignoring stays ignored (a background job of a script ignores SIGINT:
    // the script's Ctrl-C is not meant for it), as Python and most shells do.
    struct sigaction old;
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &sa, nullptr);
  }
}

const std::atomic<bool>& StopRequested() { return g_stop; }

void SetStopRequested(bool stop) {
  g_stop.store(stop);
  if (!stop) g_signal.store(0);
}

int StopSignal() { return g_signal.load(); }

}  // namespace uavpursuit
