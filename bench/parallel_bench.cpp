// The thread pool against what it replaced (new std::threads on every loop),
// side by side in one run: loops of the sizes the tracker and the remesher run
// thousands of times per sequence (a few thousand elements of light work).
#include "tempomesh/core/parallel.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace {

/// The loop before the pool: new threads on every call (as core/parallel.h was).
template <typename Fn>
void spawn_for(std::size_t n, Fn&& fn, std::size_t min_chunk = 1024) {
  const std::size_t hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min(hw, std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_chunk)));
  if (threads <= 1) {
    fn(std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (n + threads - 1) / threads;
  for (std::size_t t = 0; t < threads; ++t) {
    const std::size_t b = t * chunk, e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back([&, b, e] { fn(b, e); });
  }
  for (auto& th : pool) th.join();
}

void work(std::vector<double>& out, std::size_t b, std::size_t e) {
  for (std::size_t i = b; i < e; ++i) out[i] = std::sqrt(static_cast<double>(i) * 1.5 + out[i]);
}

void BM_Pool(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> out(n, 1.0);
  for (auto _ : state) {
    tempomesh::parallel_for(n, [&](std::size_t b, std::size_t e) { work(out, b, e); });
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["threads"] = static_cast<double>(tempomesh::thread_count());
}

void BM_SpawnThreads(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> out(n, 1.0);
  for (auto _ : state) {
    spawn_for(n, [&](std::size_t b, std::size_t e) { work(out, b, e); });
    benchmark::DoNotOptimize(out.data());
  }
}

BENCHMARK(BM_Pool)->Arg(4096)->Arg(65536)->Arg(1 << 20);
BENCHMARK(BM_SpawnThreads)->Arg(4096)->Arg(65536)->Arg(1 << 20);

}  // namespace

BENCHMARK_MAIN();
