// Deterministic parallel-for over [0, n): each index is processed exactly once by some thread; results must
// be written to per-index slots, so the outcome never depends on the thread count or scheduling.
//
// Why hand-written (reviewed for issue 14, "libraries where they exist"): C++17 has no thread pool, and the
// Debian candidates are not clearly better here.
// - Determinism does not come from the scheduler: indices are claimed dynamically (an atomic counter), and
//   callers make results independent of thread count by writing per-index slots from per-index seeds
//   (DeriveSeed). Any pool would do; none adds anything to that.
// - OpenMP (`omp parallel for`) would share libgomp with the OpenMP build of OpenBLAS that LibTorch uses, whose
//   thread count is per thread: nn::SetComputeThreadsHere runs on every thread we start (AsyncWorker's `init`,
//   each experiment run, a thread_local in rl/policy_file.cc for eval workers) and nested OpenMP regions would
//   fight over the same runtime; docs/performance.md records the oversubscription and the thread-dependent
//   GEMM rounding that this per-thread setting fixed.
// - oneTBB (libtbb-dev) or Boost.Asio's thread_pool would add a dependency for ~150 lines, and TBB's work
//   stealing would need a task_scheduler_observer for that per-thread init and this_task_arena indices for
//   the per-thread scratch (evaluator's policy clones) that `thread_id` gives here.
// - The persistent ThreadPool exists for VecEnv's 20-500 us steps and MAPPO's minibatch parts, the
//   AsyncWorker for the overlapped learner and MAPPO's rollout values; both hand over by spinning briefly
//   before they sleep (a futex wake-up costs as much as a 16-env step; docs/performance.md). The first
//   exception of any task is rethrown on the calling thread after all tasks stop, as std::async would.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <ctime>
#include <thread>
#include <vector>

#include "uavpursuit/common/error.h"

namespace uavpursuit {

/// The most threads a command or API call takes (--threads, VecEnv's threads): a thread each, billions
/// exhausted memory before anything failed.
inline constexpr int kMaxThreads = 1024;

/// Runs fn(index, thread_id) for index in [0, n) on `threads` threads (dynamic, in increasing index order
/// per claim). The first exception thrown by fn is rethrown after all threads join.
inline void ParallelFor(int n, int threads, const std::function<void(int, int)>& fn) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mu;
  auto worker = [&](int tid) {
    for (;;) {
      const int i = next.fetch_add(1);
      if (i >= n) return;
      try {
        fn(i, tid);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mu);
        if (!error) error = std::current_exception();
        next.store(n);
      }
    }
  };
  std::vector<std::thread> pool;
  const int t = std::min(threads, n);
  for (int k = 1; k < t; ++k) pool.emplace_back(worker, k);
  worker(0);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

/// CPU time this process has burnt spinning (every thread's SpinFor, in nanoseconds, since the start): a run's
/// own accounting subtracts it from the process's CPU time to tell useful work from watching for work
/// (`train`'s "cores" line). Each thread adds its spins here once they sum to 100 us (and at its exit), so a
/// reading lags by less than that per thread.
inline std::atomic<int64_t>& SpinNanoseconds() {
  static std::atomic<int64_t> ns{0};
  return ns;
}

namespace detail {
inline int64_t ThreadCpuNanoseconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

/// This thread's spin time not yet added to SpinNanoseconds(): a shared counter written at the end of every
/// hand-over would move its cache line between the cores on the hand-over's critical path.
struct SpinTally {
  int64_t pending = 0;
  void Add(int64_t ns) {
    pending += ns;
    if (pending >= 100000) Flush();
  }
  void Flush() {
    if (pending != 0) SpinNanoseconds().fetch_add(pending, std::memory_order_relaxed);
    pending = 0;
  }
  ~SpinTally() { Flush(); }
};
inline SpinTally& ThisThreadSpinTally() {
  thread_local SpinTally tally;
  return tally;
}

/// Spins up to `us` microseconds for pred(); true as soon as it holds, false when the budget ran out. The CPU
/// time spun goes to SpinNanoseconds(): the first kWallPartUs of a spin by the wall clock (25 ns a reading),
/// the rest by the thread's CPU clock, read only once a spin lasts that long (a reading is a system call, 1.3 us
/// on this VM: at both ends of every short hand-over it cost the two-thread env step several per cent,
/// docs/performance.md). A spin preempted within its first kWallPartUs is over-counted by at most that.
template <class Pred>
bool SpinFor(int us, const Pred& pred) {
  if (pred()) return true;
  if (us <= 0) return false;
  constexpr int kWallPartUs = 50;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::microseconds(us);
  const auto cpu_from = start + std::chrono::microseconds(kWallPartUs);
  int64_t cpu0 = -1;  // the thread's CPU clock once the spin passed kWallPartUs
  bool held = false;
  for (int k = 1;; ++k) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
    if (pred()) {
      held = true;
      break;
    }
    if ((k & 63) == 0) {
      const auto now = Clock::now();
      if (cpu0 < 0 && now >= cpu_from) cpu0 = ThreadCpuNanoseconds();
      if (now >= deadline) break;
    }
  }
  const int64_t wall_part = int64_t{kWallPartUs} * 1000;
  if (cpu0 < 0) {
    const int64_t wall = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
    ThisThreadSpinTally().Add(std::min(wall_part, wall));
  } else {
    ThisThreadSpinTally().Add(wall_part + (ThreadCpuNanoseconds() - cpu0));
    ThisThreadSpinTally().Flush();  // a long spin: before the thread may sleep
  }
  return held;
}
}  // namespace detail

/// A persistent pool for short, repeated parallel loops (one VecEnv step of 16-256 envs is 30-500 us:
/// starting threads per step would cost a large share of it). Run() and RunOwned() block until every task is
/// done; the calling thread works too. Run's tasks are claimed dynamically, RunOwned's by their own thread
/// first; either way results must go to per-task slots (deterministic by design).
///
/// Hand-over: waking a sleeping thread through a futex costs 20-30 us on this machine, which is as long as a
/// 16-env step. So a worker that finished its tasks first spins for `spin_us` microseconds watching for the
/// next Run() before it sleeps, and Run() spins as long for the workers to finish before it sleeps; loops
/// that follow each other closely (the envs' steps of a training, a benchmark) then hand over in well under a
/// microsecond, and a pool left idle costs at most `spin_us` of CPU per worker before it sleeps. The spin
/// changes when work starts, never which task computes what.
class ThreadPool {
 public:
  /// Default spin budget: about two 16-env steps, so consecutive steps stay hot while an idle pool stops
  /// spinning quickly (docs/performance.md, "Both cores").
  static constexpr int kDefaultSpinUs = 50;

  /// `threads` total workers including the caller (>= 1); `spin_us` >= 0 (0: sleep at once, as a plain
  /// condition-variable pool).
  explicit ThreadPool(int threads, int spin_us = kDefaultSpinUs)
      : spin_us_(spin_us < 0 ? 0 : spin_us), claimed_(std::max(1, threads)) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_.store(true, std::memory_order_release);
    }
    cv_.notify_all();
    for (auto& w : workers_) w.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  int spin_us() const { return spin_us_; }

  /// Runs fn(task, thread_id) for task in [0, n), each task claimed by whichever thread is free first.
  /// Rethrows the first exception after all tasks stop.
  void Run(int n, const std::function<void(int, int)>& fn) { Start(n, fn, false, 0); }

  /// The same for n <= size() tasks that each keep their own data (VecEnv's chunks of envs): task i runs on
  /// thread i (the caller is thread 0), so in loops that follow each other closely a task's data stays in one
  /// core's caches. A thread that is free may take another's task that is still unclaimed `steal_after_us`
  /// after the start (a descheduled or sleeping thread then holds the others up by at most that); -1: never
  /// (the data a task allocates is then always its thread's own, e.g. VecEnv's construction).
  void RunOwned(int n, const std::function<void(int, int)>& fn, int steal_after_us = kDefaultStealAfterUs) {
    UAVP_CHECK(n <= size());
    Start(n, fn, true, steal_after_us);
  }
  /// RunOwned's default: longer than a spinning thread takes to start its task (< 2 us here), shorter than
  /// a futex wake-up plus a chunk (ThreadPool's hand-over, below).
  static constexpr int kDefaultStealAfterUs = 20;

 private:
  void Start(int n, const std::function<void(int, int)>& fn, bool owned, int steal_after_us) {
    if (workers_.empty() || n <= 1) {
      for (int i = 0; i < n; ++i) fn(i, 0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      fn_ = &fn;
      n_ = n;
      owned_ = owned;
      steal_after_us_ = steal_after_us;
      if (owned) {
        for (int i = 0; i < n; ++i) claimed_[i].v.store(0, std::memory_order_relaxed);
        started_ = std::chrono::steady_clock::now();
      }
      next_.store(0, std::memory_order_relaxed);
      busy_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
      error_ = nullptr;
      generation_.fetch_add(1, std::memory_order_release);  // publishes fn_, n_, next_ to spinning workers
    }
    cv_.notify_all();  // no system call when every worker is still spinning
    Work(0);
    if (!SpinUntil([this] { return busy_.load(std::memory_order_acquire) == 0; })) {
      std::unique_lock<std::mutex> lock(mu_);
      done_cv_.wait(lock, [this] { return busy_.load(std::memory_order_acquire) == 0; });
    }
    fn_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

  template <class Pred>
  bool SpinUntil(const Pred& pred) const { return detail::SpinFor(spin_us_, pred); }
  void Work(int tid) {
    if (owned_) {
      auto claim = [&](int i) { return claimed_[i].v.exchange(1, std::memory_order_acq_rel) == 0; };
      if (tid < n_ && claim(tid)) RunTask(tid, tid);
      if (steal_after_us_ < 0) return;
      // Then any other task its thread has not claimed by the deadline.
      const auto deadline = started_ + std::chrono::microseconds(steal_after_us_);
      for (int i = 0; i < n_; ++i) {
        if (i == tid) continue;
        const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
        auto taken = [&] { return claimed_[i].v.load(std::memory_order_acquire) != 0; };
        if (left.count() > 0 && detail::SpinFor(static_cast<int>(left.count()) + 1, taken)) continue;
        if (claim(i)) RunTask(i, tid);
      }
      return;
    }
    for (;;) {
      const int i = next_.fetch_add(1);
      if (i >= n_) return;
      RunTask(i, tid);
    }
  }
  void RunTask(int i, int tid) {
    try {
      (*fn_)(i, tid);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      if (!error_) error_ = std::current_exception();
      next_.store(n_);
      if (owned_)
        for (int k = 0; k < n_; ++k) claimed_[k].v.store(1, std::memory_order_relaxed);
    }
  }
  void WorkerLoop(int tid) {
    uint64_t seen = 0;
    for (;;) {
      auto ready = [&] {
        return stop_.load(std::memory_order_acquire) || generation_.load(std::memory_order_acquire) != seen;
      };
      if (!SpinUntil(ready)) {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, ready);
      }
      if (stop_.load(std::memory_order_acquire)) return;
      seen = generation_.load(std::memory_order_acquire);
      Work(tid);
      if (busy_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        std::lock_guard<std::mutex> lock(mu_);  // the caller tests busy_ under mu_ before it sleeps
        done_cv_.notify_one();
      }
    }
  }

  const int spin_us_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(int, int)>* fn_ = nullptr;
  int n_ = 0;
  bool owned_ = false;
  int steal_after_us_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::exception_ptr error_;
  // What the threads write during a Run, each on its own cache line: the caller publishing a generation, the
  // workers claiming and finishing, must not invalidate the line another thread is spinning on.
  struct alignas(64) Flag {
    std::atomic<int> v{0};
  };
  alignas(64) std::atomic<int> next_{0};
  alignas(64) std::atomic<int> busy_{0};
  alignas(64) std::atomic<uint64_t> generation_{0};
  alignas(64) std::atomic<bool> stop_{false};
  std::vector<Flag> claimed_;  ///< RunOwned: per task, 1 once a thread took it
};

/// One background thread that runs submitted jobs in order, one at a time (the trainer's overlapped learner:
/// the caller keeps stepping envs while a block of updates runs). Wait() blocks until the submitted job is
/// done and rethrows its exception. Determinism is the caller's: a job must not touch what the caller
/// changes before the matching Wait().
class AsyncWorker {
 public:
  /// `init` runs once on the worker thread before any job (e.g. per-thread compute settings). `spin_us`: how
  /// long the worker watches for the next job, and Wait() for the job's end, before sleeping (ThreadPool's
  /// hand-over; 0 for jobs of milliseconds, where a futex wake-up does not matter).
  explicit AsyncWorker(std::function<void()> init = {}, int spin_us = 0)
      : spin_us_(spin_us), thread_([this, init] {
          if (init) init();
          Loop();
        }) {}
  ~AsyncWorker() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_.store(true, std::memory_order_release);
    }
    cv_.notify_all();
    thread_.join();
  }
  AsyncWorker(const AsyncWorker&) = delete;
  AsyncWorker& operator=(const AsyncWorker&) = delete;

  /// Starts `job`; the previous one must have been waited for.
  void Submit(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      job_ = std::move(job);
      error_ = nullptr;
      pending_.store(true, std::memory_order_release);
    }
    cv_.notify_all();  // no system call while the worker spins
  }
  /// Blocks until the submitted job (if any) finished; rethrows its exception once.
  void Wait() {
    auto done = [this] { return !pending_.load(std::memory_order_acquire); };
    if (!detail::SpinFor(spin_us_, done)) {
      std::unique_lock<std::mutex> lock(mu_);
      done_cv_.wait(lock, done);
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }
  bool busy() const { return pending_.load(std::memory_order_acquire); }

 private:
  void Loop() {
    auto ready = [this] {
      return stop_.load(std::memory_order_acquire) || pending_.load(std::memory_order_acquire);
    };
    for (;;) {
      std::function<void()> job;
      detail::SpinFor(spin_us_, ready);
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [this] { return stop_.load() || (pending_.load() && job_); });
        if (stop_.load()) return;
        job = std::move(job_);
        job_ = nullptr;
      }
      std::exception_ptr err;
      try {
        job();
      } catch (...) {
        err = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mu_);
        error_ = err;
        pending_.store(false, std::memory_order_release);
      }
      done_cv_.notify_all();
    }
  }

  const int spin_us_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  std::function<void()> job_;
  std::atomic<bool> pending_{false}, stop_{false};
  std::exception_ptr error_;
  std::thread thread_;  // last: starts after the members it uses exist
};

/// Tasks shared between the thread that posts them (Run) and threads that would otherwise wait and offer
/// help meanwhile (HelpUntil): the overlapped replay learner's actor and critic halves, which the training loop's acting
/// thread takes up once its envs have stepped and it waits for the update (rl/learner.cc, rl/trainer.cc). It
/// owns no thread, so it adds none to a busy machine. Tasks are claimed one at a time in index order and must
/// write to per-task slots: the result does not depend on which thread ran which.
class SharedTasks {
 public:
  /// Runs fn(0), ..., fn(n - 1), each once, on this thread and on any thread inside HelpUntil meanwhile;
  /// returns when all have ended (spinning for a helper's last task); rethrows the first exception.
  void Run(int n, const std::function<void(int)>& fn) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      fn_ = &fn;
      n_ = n;
      next_ = 0;
      error_ = nullptr;
      left_.store(n, std::memory_order_relaxed);
      claimable_.store(n > 0, std::memory_order_release);
    }
    while (RunOne()) {
    }
    while (!detail::SpinFor(1000, [this] { return left_.load(std::memory_order_acquire) == 0; })) {
    }
    std::exception_ptr err;
    {
      std::lock_guard<std::mutex> lock(mu_);
      fn_ = nullptr;
      err = error_;
      error_ = nullptr;
    }
    if (err) std::rethrow_exception(err);
  }
  /// Runs one unclaimed task of a Run in progress; false if there is none.
  bool RunOne() {
    if (!claimable_.load(std::memory_order_acquire)) return false;
    const std::function<void(int)>* fn = nullptr;
    int i = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (fn_ == nullptr || next_ >= n_) return false;
      i = next_++;
      if (next_ >= n_) claimable_.store(false, std::memory_order_relaxed);
      fn = fn_;
    }
    try {
      (*fn)(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      if (!error_) error_ = std::current_exception();
    }
    left_.fetch_sub(1, std::memory_order_acq_rel);
    return true;
  }
  /// Runs posted tasks until done() holds; the time spent watching for tasks (not in them) counts as spinning.
  template <class Pred>
  void HelpUntil(const Pred& done) {
    while (!done()) {
      if (RunOne()) continue;
      detail::SpinFor(1000, [&] { return claimable_.load(std::memory_order_acquire) || done(); });
    }
  }

 private:
  std::mutex mu_;
  const std::function<void(int)>* fn_ = nullptr;  // the Run in progress, or null
  int n_ = 0, next_ = 0;
  std::atomic<int> left_{0};           // tasks of the Run not yet ended
  std::atomic<bool> claimable_{false};  // a task of the Run is unclaimed
  std::exception_ptr error_;
};

/// Number of hardware threads (>= 1).
inline int HardwareThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

}  // namespace uavpursuit
