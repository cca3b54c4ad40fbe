// The shared thread pool: loops, background work, and what a waiting thread takes up.
#include "tempomesh/core/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace tempomesh {
namespace {

/// Sets the pool's threads for one test, and back to the default after.
struct Threads {
  explicit Threads(std::size_t n) { set_thread_count(n); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;
  ~Threads() { set_thread_count(0); }
};

TEST(Parallel, LoopsCoverTheRangeOnceWhateverTheThreads) {
  for (std::size_t threads : {1u, 2u, 3u, 7u}) {
    const Threads t(threads);
    EXPECT_EQ(thread_count(), threads);
    std::vector<int> hits(10007, 0);
    std::atomic<int> chunks{0};
    parallel_for(
        hits.size(),
        [&](std::size_t b, std::size_t e) {
          ++chunks;
          for (std::size_t i = b; i < e; ++i) ++hits[i];
        },
        100);
    EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 10007) << threads;
    EXPECT_EQ(*std::min_element(hits.begin(), hits.end()), 1) << threads;
    EXPECT_EQ(chunks.load(), static_cast<int>(threads)) << threads;
    // Fewer elements than a chunk's least: one chunk, on the calling thread.
    const std::thread::id self = std::this_thread::get_id();
    parallel_for(50, [&](std::size_t b, std::size_t e) {
      EXPECT_EQ(b, 0u);
      EXPECT_EQ(e, 50u);
      EXPECT_EQ(std::this_thread::get_id(), self);
    });
  }
}

TEST(Parallel, ALoopRethrowsWhatAChunkThrew) {
  const Threads t(3);
  EXPECT_THROW(parallel_for(
                   3000,
                   [](std::size_t b, std::size_t) {
                     if (b > 0) throw std::runtime_error("chunk");
                   },
                   1000),
               std::runtime_error);
  BackgroundTask task([] { throw std::runtime_error("background"); });
  EXPECT_THROW(task.wait(), std::runtime_error);
}

TEST(Parallel, NestedLoopsInBackgroundWorkFinish) {
  const Threads t(2);
  std::vector<long> sums(4, 0);
  std::vector<std::unique_ptr<BackgroundTask>> tasks;
  for (std::size_t k = 0; k < 4; ++k)
    tasks.push_back(std::make_unique<BackgroundTask>([&sums, k] {
      std::vector<long> part(8, 0);
      parallel_for(
          8000,
          [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) part[i / 1000] += static_cast<long>(i);
          },
          1000);
      sums[k] = std::accumulate(part.begin(), part.end(), 0L);
    }));
  for (auto& task : tasks) task->wait();
  for (long s : sums) EXPECT_EQ(s, 7999L * 8000L / 2);
}

/// Holds the pool's one worker until released.
class BusyWorker {
 public:
  BusyWorker()
      : task_([this] {
          running_ = true;
          while (!release_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }) {
    while (!running_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  BusyWorker(const BusyWorker&) = delete;
  BusyWorker& operator=(const BusyWorker&) = delete;
  /// Lets the worker go on, without waiting for it (the worker alone then takes up the queue).
  void let_go() { release_ = true; }
  void release() {
    let_go();
    task_.wait();
  }
  ~BusyWorker() { release_ = true; }

 private:
  std::atomic<bool> running_{false}, release_{false};
  BackgroundTask task_;  // last: started once the flags exist
};

TEST(Parallel, AThreadWaitingForItsLoopStartsNoBackgroundWork) {
  const Threads t(2);  // one worker, and this thread
  BusyWorker worker;
  std::atomic<bool> ran{false};
  BackgroundTask queued([&] { ran = true; });
  // The loop's second chunk is queued behind `queued`; this thread runs it itself
  // and does not take up the background work (which may run for long).
  std::atomic<int> chunks{0};
  parallel_for(
      2000, [&](std::size_t, std::size_t) { ++chunks; }, 1000);
  EXPECT_EQ(chunks.load(), 2);
  EXPECT_FALSE(ran.load());
  worker.release();
  queued.wait();
  EXPECT_TRUE(ran.load());
}

TEST(Parallel, AThreadWaitingForBackgroundWorkStartsNoReadingAhead) {
  const Threads t(2);
  BusyWorker worker;
  std::atomic<bool> idle_ran{false};
  BackgroundTask idle([&] { idle_ran = true; }, BackgroundTask::Priority::when_idle);
  std::atomic<bool> ran{false};
  BackgroundTask normal([&] { ran = true; });
  normal.wait();  // runs it here (the worker is busy), and not the idle work queued before it
  EXPECT_TRUE(ran.load());
  EXPECT_FALSE(idle_ran.load());
  worker.release();
  idle.wait();
  EXPECT_TRUE(idle_ran.load());
}

TEST(Parallel, OneThreadRunsBackgroundWorkWhenWaitedFor) {
  const Threads t(1);
  std::atomic<int> runs{0};
  BackgroundTask task([&] { ++runs; });
  task.wait();
  EXPECT_EQ(runs.load(), 1);
}

TEST(Parallel, WorkForIdleThreadsComesAfterOtherBackgroundWork) {
  const Threads t(2);
  BusyWorker worker;
  std::mutex m;
  std::vector<std::string> order;
  auto log = [&](const char* what) {
    return [&, what] {
      const std::lock_guard<std::mutex> lock(m);
      order.emplace_back(what);
    };
  };
  BackgroundTask idle(log("idle"), BackgroundTask::Priority::when_idle);
  BackgroundTask normal(log("normal"));
  worker.let_go();  // the worker alone takes up the queue: the normal work first
  for (int i = 0; i < 10000; ++i) {
    {
      const std::lock_guard<std::mutex> lock(m);
      if (order.size() == 2) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  normal.wait();
  idle.wait();
  EXPECT_EQ(order, (std::vector<std::string>{"normal", "idle"}));
}

}  // namespace
}  // namespace tempomesh
