// Parallel loops on one shared pool of threads (no dependency on OpenMP or TBB).
//
// The pool has thread_count() - 1 workers, started once and reused by every
// loop; the calling thread takes part. Results never depend on the thread
// count: loops write per-element results, and every reduction over them is
// serial. Workers block the asynchronous signals, so that SIGINT and SIGTERM
// are handled on the thread that started the work (core/files.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <functional>
#include <memory>

namespace tempomesh {

/// CPUs this process may run on (its affinity mask: `taskset -c 0` gives 1).
std::size_t available_cpus();

/// Threads the loops use: set_thread_count's value when set, else the
/// environment's TEMPOMESH_THREADS (a positive integer), else available_cpus().
std::size_t thread_count();

/// Sets the threads the loops use (0: back to the default). Resizes the pool
/// when no loop is running; call it before the work, not from inside a loop.
void set_thread_count(std::size_t threads);

namespace detail {
/// Runs chunk(0) .. chunk(chunks - 1) on the pool and the calling thread;
/// returns when all are done and rethrows the first exception one threw.
void run_chunks(std::size_t chunks, const std::function<void(std::size_t)>& chunk);
}  // namespace detail

/// Calls fn(begin, end) on contiguous chunks of [0, n), one chunk per thread
/// (at most thread_count(), at least min_chunk elements each); rethrows the
/// first exception a chunk threw.
template <typename Fn>
void parallel_for(std::size_t n, Fn&& fn, std::size_t min_chunk = 1024) {
  const std::size_t chunks =
      std::min(thread_count(), std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_chunk)));
  if (chunks <= 1) {
    fn(std::size_t{0}, n);
    return;
  }
  const std::size_t size = (n + chunks - 1) / chunks;
  detail::run_chunks(chunks, [&](std::size_t c) {
    const std::size_t b = c * size, e = std::min(n, b + size);
    if (b < e) fn(b, e);
  });
}

/// Work started on the pool that the caller collects later (a tree built while
/// other work goes on). With one thread it runs when `wait` is called.
class BackgroundTask {
 public:
  /// How soon the pool takes the work up: before any other queued background
  /// work (`normal`, in the order queued), or only when nothing else is queued
  /// (`when_idle`: reading ahead that must not delay the work it feeds).
  enum class Priority { normal, when_idle };
  explicit BackgroundTask(std::function<void()> work, Priority priority = Priority::normal);
  BackgroundTask(const BackgroundTask&) = delete;
  BackgroundTask& operator=(const BackgroundTask&) = delete;
  /// Waits for the work (helping meanwhile with queued work at least as
  /// urgent as this one, its own included) and rethrows what it threw.
  void wait();
  ~BackgroundTask();  ///< Waits; what the work threw is dropped.

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace tempomesh
