#include "uavpursuit/study/experiment_mpi.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "uavpursuit/common/error.h"

#ifdef UAVP_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only (no deprecated C++ bindings)
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "uavpursuit/common/atomic_file.h"
#include "uavpursuit/common/json_file.h"
#include "uavpursuit/study/study_report.h"
#endif

namespace uavpursuit::study {

namespace {

// A non-negative integer environment variable, or -1.
int EnvInt(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return -1;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return (*end != '\0' || x < 0 || x > 1 << 24) ? -1 : static_cast<int>(x);
}

}  // namespace

MpiLaunch DetectMpiLaunch() {
  MpiLaunch l;
  struct Vars {
    const char* size;
    const char* rank;
  };
  // OpenMPI's mpirun; MPICH/Hydra and SLURM's PMI-2; PMIx (srun --mpi=pmix) with SLURM's task count.
  for (const Vars& v : {Vars{"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK"}, Vars{"PMI_SIZE", "PMI_RANK"},
                        Vars{"SLURM_STEP_NUM_TASKS", "PMIX_RANK"}, Vars{"SLURM_NTASKS", "PMIX_RANK"}}) {
    const int size = EnvInt(v.size), rank = EnvInt(v.rank);
    if (size >= 1 && rank >= 0) {
      l.size = size;
      l.rank = rank;
      l.how = std::string(v.size) + "=" + std::to_string(size);
      return l;
    }
  }
  return l;
}

#ifndef UAVP_HAVE_MPI

bool MpiAvailable() { return false; }

std::string RunExperimentMpi(const ExperimentConfig&, const ExperimentOptions&,
                             const std::function<void(const ExperimentProgress&)>&) {
  throw InputError("experiment: started by an MPI launcher, but this build has no MPI (install libopenmpi-dev "
                   "with scripts/setup.sh and rebuild, or run without mpirun)");
}

#else

bool MpiAvailable() { return true; }

namespace {

using nlohmann::json;

enum Tag : int {
  kTagReady = 1,     // worker -> 0: idle; the result of the item it ran (item -1: first check-in)
  kTagProgress = 2,  // worker -> 0: a training item's episodes so far
  kTagWork = 3,      // 0 -> worker: run this item, or stop
};

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

void Check(int rc, const std::string& what) {
  if (rc == MPI_SUCCESS) return;
  char s[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(rc, s, &n);
  throw std::runtime_error("MPI " + what + ": " + std::string(s, static_cast<size_t>(n)));
}

void Send(const json& j, int dest, int tag) {
  const std::string s = DumpJson(j);
  Check(MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD),
        "send to rank " + std::to_string(dest));
}

// Waits for a message from `source` (MPI_ANY_SOURCE) without spinning a core: MPI's blocking receive polls
// at full speed, which on an oversubscribed node (mpirun --oversubscribe, rank 0 beside the workers) takes
// CPU from the training. Polls with sleeps growing from 50 us to 2 ms (the added latency per item is at
// most ~2 ms). `idle` runs between polls (rank 0's periodic progress).
json Receive(int source, int* from, int* tag, const std::function<void()>& idle = {}) {
  int sleep_us = 50;
  MPI_Status st;
  for (;;) {
    int flag = 0;
    Check(MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "probe");
    if (flag) break;
    if (idle) idle();
    std::this_thread::sleep_for(std::chrono::microseconds(sleep_us));
    sleep_us = std::min(2000, sleep_us * 2);
  }
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  std::string s(static_cast<size_t>(n), '\0');
  Check(MPI_Recv(s.data(), n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
        "receive from rank " + std::to_string(st.MPI_SOURCE));
  *from = st.MPI_SOURCE;
  *tag = st.MPI_TAG;
  return json::parse(s);
}

// MPI_Init / MPI_Finalize for the study. MPI is called from the main thread only (the trainer's and the
// evaluator's threads never touch it): MPI_THREAD_FUNNELED.
struct MpiSession {
  MpiSession() {
    int provided = 0;
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw std::runtime_error("MPI_Init_thread failed");
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);  // errors reach us (Check) instead of aborting
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  ~MpiSession() { MPI_Finalize(); }
  int rank = 0, size = 0;
};

// A fingerprint of the plan: every rank must compute the same items from the same resolved configuration
// (a node with another binary or other config files would run other items under the same indices).
std::string PlanFingerprint(const ExperimentConfig& cfg, const std::vector<WorkItem>& items) {
  std::string s = cfg.Resolved();
  for (const WorkItem& w : items) s += w.label + "|" + std::to_string(w.episodes) + "\n";
  return std::to_string(std::hash<std::string>{}(s)) + ":" + std::to_string(items.size());
}

// What rank 0 prints if it is terminated (mpirun sends SIGTERM to every rank when one dies): the items in
// flight. Two buffers, swapped atomically, so the handler never reads one being written.
char g_lost[2][8192];
std::atomic<int> g_lost_cur{0};

void OnTerminate(int sig) {
  const char* m = g_lost[g_lost_cur.load()];
  if (*m) {
    ssize_t w = ::write(2, m, std::strlen(m));
    (void)w;
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void SetLostMessage(const std::string& text) {
  const int next = 1 - g_lost_cur.load();
  std::snprintf(g_lost[next], sizeof g_lost[next], "%s", text.c_str());
  g_lost_cur.store(next);
}

// ---- worker ranks ----

std::string RunWorker(const ExperimentConfig& cfg, const ExperimentOptions& opt, const std::vector<WorkItem>& items,
                      const std::string& fingerprint) {
  Send({{"item", -1}, {"plan", fingerprint}}, 0, kTagReady);
  for (;;) {
    int from = 0, tag = 0;
    const json msg = Receive(0, &from, &tag);
    if (tag != kTagWork) continue;
    if (msg.value("stop", false)) {
      const int code = msg.value("code", 0);
      if (code != 0) throw MpiQuietExit(code);
      return "";
    }
    const int i = msg.at("item").get<int>();
    const WorkItem& w = items.at(static_cast<size_t>(i));
    json reply{{"item", i}, {"ok", true}};
    const double t0 = Now();
    try {
      if (w.kind == WorkItem::Kind::kTrain) {
        double last = 0;
        const TrainItemResult r = RunTrainItem(cfg, opt, w, [&](int64_t episodes) {
          const double t = Now();
          if (t - last < 0.5) return;  // a progress message at most every 0.5 s
          last = t;
          Send({{"item", i}, {"episodes", episodes}}, 0, kTagProgress);
        });
        reply["episodes"] = r.episodes_done;
        reply["finished"] = r.finished;
      } else {
        RunEvalItem(cfg, opt, w);
      }
    } catch (const InputError& e) {
      reply = {{"item", i}, {"ok", false}, {"input", true}, {"error", e.what()}};
    } catch (const std::exception& e) {
      reply = {{"item", i}, {"ok", false}, {"input", false}, {"error", e.what()}};
    }
    reply["seconds"] = Now() - t0;
    Send(reply, 0, kTagReady);
  }
}

// ---- rank 0: the scheduler ----

struct Failure {
  int code = 0;  // 2: bad input (InputError), 1: anything else
  std::string message;
};

// Tells every worker to stop once each has checked in or finished its item (`idle` of them already have).
void StopWorkers(int workers, std::vector<int> idle, int code) {
  while (static_cast<int>(idle.size()) < workers) {
    int from = 0, tag = 0;
    Receive(MPI_ANY_SOURCE, &from, &tag);
    if (tag == kTagReady) idle.push_back(from);
  }
  for (int r : idle) Send({{"stop", true}, {"code", code}}, r, kTagWork);
}

std::string RunScheduler(const ExperimentConfig& cfg, const ExperimentOptions& opt, const std::vector<WorkItem>& items,
                         const std::string& fingerprint, int workers,
                         const std::function<void(const ExperimentProgress&)>& progress) {
  const std::string& dir = opt.out_dir;
  std::unique_ptr<StudyLock> lock;
  try {
    MakeDirs(dir);
    lock = std::make_unique<StudyLock>(dir);
    PrepareStudyDir(cfg, opt);
  } catch (const InputError&) {
    StopWorkers(workers, {}, kExitBadInput);
    throw;
  } catch (const std::exception&) {
    StopWorkers(workers, {}, 1);
    throw;
  }

  StudyProgressTracker tracker(cfg, items, workers);
  std::vector<char> complete(items.size(), 0);  // done before, skipped, or run here (successfully or not)
  std::vector<int> pending;                     // in schedule order
  for (size_t i = 0; i < items.size(); ++i) {
    const WorkItem& w = items[i];
    if (WorkItemDone(cfg, dir, w)) {
      complete[i] = 1;
      if (w.kind == WorkItem::Kind::kTrain) tracker.TrainOver(static_cast<int>(i), w.episodes, true);
      else tracker.EvalOver(static_cast<int>(i), 0);
    } else if (opt.partial && w.kind == WorkItem::Kind::kTrain) {
      complete[i] = 1;  // --report-partial: no training
    } else {
      pending.push_back(static_cast<int>(i));
    }
  }
  std::map<int, int> running;  // rank -> item
  std::vector<int> idle;
  Failure failure;
  bool interrupted = false;  // --stop-after left runs unfinished: no evaluations, no report
  std::string stage = "train";
  double last_report = 0;
  auto report = [&](bool force) {
    const double t = Now();
    if (!progress || (!force && t - last_report < 0.5)) return;
    last_report = t;
    progress(tracker.Snapshot(stage));
  };
  bool flight_dirty = false;  // DIR/.inflight is rewritten after the hand-out, off the path to the next item
  auto flight_changed = [&] {
    flight_dirty = false;
    std::vector<std::string> lines;
    std::string lost;
    for (const auto& [rank, i] : running) {
      lines.push_back(items[i].label + "\trank " + std::to_string(rank));
      lost += (lost.empty() ? "" : ", ") + items[i].label + " on rank " + std::to_string(rank);
    }
    RecordInFlight(dir, lines);
    SetLostMessage(lost.empty() ? std::string()
                                : "\nexperiment: stopped with work items in flight (lost): " + lost +
                                      "; rerun the same command (any -np, or without mpirun) to resume them from "
                                      "their last checkpoints\n");
  };
  auto training_left = [&] {
    for (int i : pending)
      if (items[i].kind == WorkItem::Kind::kTrain) return true;
    for (const auto& [rank, i] : running)
      if (items[i].kind == WorkItem::Kind::kTrain) return true;
    return false;
  };
  auto runnable = [&](int i) {
    const WorkItem& w = items[i];
    if (w.kind == WorkItem::Kind::kTrain) return true;
    if (opt.stop_after_episodes > 0 && training_left()) return false;  // evaluate only when all runs finished
    return w.depends_on < 0 || complete[w.depends_on];
  };
  int checked_in = 0;
  // What ran where and how long (DIR/mpi_schedule.json): the scheduling overhead is measured from it.
  const double t_start = Now();
  std::map<int, double> sent_at;  // item -> seconds since t_start
  json schedule_items = json::array();
  report(true);
  for (;;) {
    if (opt.stop_after_episodes > 0 && !interrupted && !training_left()) {
      for (const WorkItem& w : items)
        if (w.kind == WorkItem::Kind::kTrain && !WorkItemDone(cfg, dir, w)) interrupted = true;
      if (interrupted) pending.clear();  // interrupted on purpose (tests): as the single-process runner
    }
    while (!idle.empty() && failure.code == 0) {
      auto it = pending.begin();
      while (it != pending.end() && !runnable(*it)) ++it;
      if (it == pending.end()) break;
      const int i = *it, r = idle.back();
      pending.erase(it);
      idle.pop_back();
      if (items[i].kind == WorkItem::Kind::kEval && stage == "train") {
        stage = "eval";
        report(true);
      }
      Send({{"item", i}}, r, kTagWork);
      sent_at[i] = Now() - t_start;
      running[r] = i;
      flight_dirty = true;
    }
    if (flight_dirty) flight_changed();
    const bool nothing_to_hand = pending.empty() || failure.code != 0;
    if (running.empty() && checked_in == workers && (nothing_to_hand || idle.size() == static_cast<size_t>(workers)))
      break;
    int from = 0, tag = 0;
    const json msg = Receive(MPI_ANY_SOURCE, &from, &tag, [&] { report(false); });
    if (tag == kTagProgress) {
      const int i = msg.at("item").get<int>();
      tracker.Train(i, msg.at("episodes").get<int64_t>());
      report(false);
      continue;
    }
    if (tag != kTagReady) continue;
    const int i = msg.at("item").get<int>();
    if (i < 0) {  // check-in
      ++checked_in;
      if (msg.value("plan", std::string()) != fingerprint && failure.code == 0)
        failure = {kExitBadInput, "rank " + std::to_string(from) +
                                      " planned another study from the same command (another binary or other "
                                      "config/scenario files on its node?); every rank must see the same files"};
    } else {
      running.erase(from);
      complete[i] = 1;
      schedule_items.push_back({{"item", items[i].label}, {"rank", from}, {"sent_s", sent_at[i]},
                                {"done_s", Now() - t_start}, {"seconds", msg.value("seconds", 0.0)},
                                {"ok", msg.at("ok").get<bool>()}});
      if (msg.at("ok").get<bool>()) {
        if (items[i].kind == WorkItem::Kind::kTrain)
          tracker.TrainOver(i, msg.value("episodes", int64_t{0}), msg.value("finished", false));
        else
          tracker.EvalOver(i, msg.value("seconds", 0.0));
      } else if (failure.code == 0) {
        failure = {msg.value("input", false) ? kExitBadInput : 1,
                   items[i].label + " (rank " + std::to_string(from) + "): " + msg.value("error", std::string())};
      }
      flight_dirty = true;
      report(true);
    }
    idle.push_back(from);
  }
  std::string out;
  {
    double busy = 0;
    for (const json& e : schedule_items) busy += e.at("seconds").get<double>();
    const double wall = Now() - t_start;
    // ideal: the items' own seconds spread evenly over the workers (no waiting, no messages).
    const json sched{{"workers", workers}, {"wall_s", wall}, {"items_s", busy},
                     {"ideal_s", busy / workers}, {"overhead", busy > 0 ? wall / (busy / workers) : 0.0},
                     {"items", schedule_items}};
    try {
      WriteFileAtomic(dir + "/mpi_schedule.json", DumpJson(sched, 1) + "\n");
    } catch (const std::exception&) {
      // A record only: the study's results do not depend on it.
    }
  }
  if (failure.code == 0 && !interrupted) {
    if (!pending.empty()) failure = {1, "internal: work items left that can never run"};
    else {
      stage = "report";
      report(true);
      try {
        out = WriteStudyReport(dir, opt.figures);
      } catch (const InputError& e) {
        failure = {kExitBadInput, e.what()};
      } catch (const std::exception& e) {
        failure = {1, e.what()};
      }
    }
  }
  StopWorkers(workers, idle, 0);
  if (failure.code == kExitBadInput) throw InputError(failure.message);
  if (failure.code != 0) throw std::runtime_error(failure.message);
  return out;
}

}  // namespace

std::string RunExperimentMpi(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                             const std::function<void(const ExperimentProgress&)>& progress) {
  const std::vector<WorkItem> items = PlanStudy(cfg);
  const std::string fingerprint = PlanFingerprint(cfg, items);
  MpiSession mpi;
  if (mpi.size < 2) {
    throw InputError("experiment under MPI with 1 rank: rank 0 only schedules, so use mpirun -np K with K >= 2 "
                     "(K-1 workers), or run without mpirun for one process");
  }
  if (mpi.rank != 0) {
    try {
      return RunWorker(cfg, opt, items, fingerprint);
    } catch (const MpiQuietExit&) {
      throw;
    } catch (const std::exception& e) {  // MPI itself failed: nothing to report to
      std::fprintf(stderr, "experiment rank %d: %s\n", mpi.rank, e.what());
      MPI_Abort(MPI_COMM_WORLD, 1);
      throw;
    }
  }
  struct sigaction sa {};
  sa.sa_handler = OnTerminate;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  return RunScheduler(cfg, opt, items, fingerprint, mpi.size - 1, progress);
}

#endif  // UAVP_HAVE_MPI

}  // namespace uavpursuit::study
