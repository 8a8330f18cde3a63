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
// - The persistent ThreadPool exists for VecEnv's ~1 ms steps (two threads measured 1.55x, docs/performance.md);
//   the first exception of any task is rethrown on the calling thread after all tasks stop, as std::async would.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace uavpursuit {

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

/// A persistent pool for short, repeated parallel loops (one VecEnv step is ~1 ms: starting threads per
/// step would cost a large share of it). Run() blocks until every task is done; the calling thread works
/// too. Tasks are claimed dynamically, so results must go to per-task slots (deterministic by design).
class ThreadPool {
 public:
  /// `threads` total workers including the caller (>= 1).
  explicit ThreadPool(int threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (auto& w : workers_) w.join();
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Runs fn(task, thread_id) for task in [0, n). Rethrows the first exception after all tasks stop.
  void Run(int n, const std::function<void(int, int)>& fn) {
    if (workers_.empty() || n <= 1) {
      for (int i = 0; i < n; ++i) fn(i, 0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      fn_ = &fn;
      n_ = n;
      next_.store(0);
      busy_ = static_cast<int>(workers_.size());
      error_ = nullptr;
      ++generation_;
    }
    cv_.notify_all();
    Work(0);
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return busy_ == 0; });
    fn_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void Work(int tid) {
    for (;;) {
      const int i = next_.fetch_add(1);
      if (i >= n_) return;
      try {
        (*fn_)(i, tid);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!error_) error_ = std::current_exception();
        next_.store(n_);
      }
    }
  }
  void WorkerLoop(int tid) {
    int seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      Work(tid);
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (--busy_ == 0) done_cv_.notify_one();
      }
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(int, int)>* fn_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;
  int generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

/// One background thread that runs submitted jobs in order, one at a time (the trainer's overlapped learner:
/// the caller keeps stepping envs while a block of updates runs). Wait() blocks until the submitted job is
/// done and rethrows its exception. Determinism is the caller's: a job must not touch what the caller
/// changes before the matching Wait().
class AsyncWorker {
 public:
  /// `init` runs once on the worker thread before any job (e.g. per-thread compute settings).
  explicit AsyncWorker(std::function<void()> init = {}) : thread_([this, init] {
    if (init) init();
    Loop();
  }) {}
  ~AsyncWorker() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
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
      pending_ = true;
      error_ = nullptr;
    }
    cv_.notify_all();
  }
  /// Blocks until the submitted job (if any) finished; rethrows its exception once.
  void Wait() {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return !pending_; });
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }
  bool busy() {
    std::lock_guard<std::mutex> lock(mu_);
    return pending_;
  }

 private:
  void Loop() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [this] { return stop_ || (pending_ && job_); });
        if (stop_) return;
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
        pending_ = false;
      }
      done_cv_.notify_all();
    }
  }

  std::mutex mu_;
  std::condition_variable cv_, done_cv_;
  std::function<void()> job_;
  bool pending_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: starts after the members it uses exist
};

/// Number of hardware threads (>= 1).
inline int HardwareThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

}  // namespace uavpursuit
