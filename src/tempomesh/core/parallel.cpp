#include "tempomesh/core/parallel.h"

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace tempomesh {
namespace {

/// Workers and a queue of tasks; the threads that wait on a loop help run it.
class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  /// Makes sure there are `workers` threads (stops extra ones). A loop nested
  /// in a worker's task never resizes (it would wait for itself).
  void resize(std::size_t workers) {
    if (in_worker_) return;
    std::lock_guard<std::mutex> resizing(resize_mutex_);
    if (workers == threads_.size()) return;
    stop_all();
    // Workers inherit a mask that blocks the asynchronous signals.
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    for (std::size_t i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }

  /// What a queued task is, most urgent first: a loop's chunk, background
  /// work (BackgroundTask), background work for idle threads.
  enum Kind : int { kChunk = 0, kBackground = 1, kIdle = 2 };

  /// Queues a task.
  void submit(std::function<void()> task, Kind kind = kChunk) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back({std::move(task), kind});
    }
    wake_.notify_one();
  }

  /// Runs the most urgent queued task (the first queued of its kind) of a kind
  /// up to `least` urgent on the calling thread; false when none is queued. A
  /// thread waiting for some work helps with work as urgent, never with less:
  /// one waiting for its loop runs only loops' chunks (never background work
  /// that may run for long, a tracker's whole run of frames, while its loop's
  /// callers wait), one waiting for background work never starts reading ahead.
  bool run_one(Kind least) {
    std::function<void()> task;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!take(least, task)) return false;
    }
    task();
    return true;
  }

  ~Pool() { stop_all(); }

 private:
  Pool() = default;

  void work() {
    in_worker_ = true;
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, nothing left
        take(kIdle, task);
      }
      task();
    }
  }

  void stop_all() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
    threads_.clear();
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = false;
  }

  static thread_local bool in_worker_;
  std::mutex resize_mutex_, mutex_;
  std::condition_variable wake_;
  struct Task {
    std::function<void()> run;
    Kind kind = kChunk;
  };
  /// Moves the most urgent queued task of a kind up to `least` into `task` (mutex_ held).
  bool take(Kind least, std::function<void()>& task) {
    auto best = queue_.end();
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->kind <= least && (best == queue_.end() || it->kind < best->kind)) best = it;
      if (best != queue_.end() && best->kind == kChunk) break;
    }
    if (best == queue_.end()) return false;
    task = std::move(best->run);
    queue_.erase(best);
    return true;
  }
  std::deque<Task> queue_;
  std::vector<std::thread> threads_;
  bool stop_ = false;
};

thread_local bool Pool::in_worker_ = false;

std::atomic<std::size_t> g_threads{0};  // 0: not set

std::size_t default_threads() {
  if (const char* env = std::getenv("TEMPOMESH_THREADS")) {
    char* end = nullptr;
    const unsigned long n = std::strtoul(env, &end, 10);
    if (end != env && *end == '\0' && n > 0 && n <= 1024) return n;
  }
  return available_cpus();
}

/// Completion of one set of tasks, waited on by the thread that started them.
struct Completion {
  std::mutex mutex;
  std::condition_variable done;
  std::size_t left = 0;
  std::exception_ptr error;

  void finish(const std::exception_ptr& e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (e && !error) error = e;
    if (--left == 0) done.notify_all();
  }
  /// Helps with the pool's queue until every task has finished (with tasks up
  /// to `least` urgent: Pool::run_one).
  void wait(Pool::Kind least) {
    Pool& pool = Pool::instance();
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (left == 0) return;
      }
      if (pool.run_one(least)) continue;
      std::unique_lock<std::mutex> lock(mutex);
      done.wait(lock, [&] { return left == 0; });
      return;
    }
  }
};

}  // namespace

std::size_t available_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return static_cast<std::size_t>(n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

std::size_t thread_count() {
  std::size_t n = g_threads.load(std::memory_order_relaxed);
  if (n == 0) {
    static const std::size_t fallback = default_threads();
    n = fallback;
  }
  return n;
}

void set_thread_count(std::size_t threads) { g_threads.store(threads, std::memory_order_relaxed); }

namespace detail {

void run_chunks(std::size_t chunks, const std::function<void(std::size_t)>& chunk) {
  Pool& pool = Pool::instance();
  pool.resize(thread_count() - 1);
  Completion completion;
  completion.left = chunks - 1;
  for (std::size_t c = 1; c < chunks; ++c) {
    pool.submit([&completion, &chunk, c] {
      std::exception_ptr error;
      try {
        chunk(c);
      } catch (...) {
        error = std::current_exception();
      }
      completion.finish(error);
    });
  }
  std::exception_ptr first;
  try {
    chunk(0);
  } catch (...) {
    first = std::current_exception();
  }
  completion.wait(Pool::kChunk);  // the others reference `chunk`: wait for them even after an exception
  if (first) std::rethrow_exception(first);
  if (completion.error) std::rethrow_exception(completion.error);
}

}  // namespace detail

struct BackgroundTask::State {
  Completion completion;
  Pool::Kind kind = Pool::kBackground;
};

BackgroundTask::BackgroundTask(std::function<void()> work, Priority priority)
    : state_(std::make_shared<State>()) {
  state_->completion.left = 1;
  state_->kind = priority == Priority::when_idle ? Pool::kIdle : Pool::kBackground;
  if (thread_count() > 1) Pool::instance().resize(thread_count() - 1);
  Pool::instance().submit(
      [state = state_, work = std::move(work)] {
        std::exception_ptr error;
        try {
          work();
        } catch (...) {
          error = std::current_exception();
        }
        state->completion.finish(error);
      },
      state_->kind);
}

void BackgroundTask::wait() {
  state_->completion.wait(state_->kind);
  if (state_->completion.error) std::rethrow_exception(std::exchange(state_->completion.error, nullptr));
}

BackgroundTask::~BackgroundTask() { state_->completion.wait(state_->kind); }

}  // namespace tempomesh
