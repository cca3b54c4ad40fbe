// Closest-point queries on a real frame: unbounded, bounded by a face near the
// answer (`closest_bounded`, what the tracker's rounds do), and hinted (the
// face tried first). Queries: Liam frame 0's vertices moved by 0.07 mm, on
// frames 1 and 10; each bounded by its unmoved vertex's face. Run:
// build/bench/closest_bench --benchmark_repetitions=5
#include "tempomesh/io/io.h"
#include "tempomesh/spatial/bvh.h"

#include "support/data.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;
using namespace tempomesh;

const fs::path kLiam = tempomesh::test::data_dir() / "liam_volumetric_uvol/geometry_draco";

enum class Query { unbounded, bounded, hinted };

void BM_Closest(benchmark::State& state, const std::string& frame, Query query) {
  const fs::path target = kLiam / frame, source = kLiam / "00000.drc";
  if (!fs::exists(target) || !fs::exists(source)) {
    state.SkipWithError(("data not found: " + target.string()).c_str());
    return;
  }
  const Mesh m = read_mesh(target);
  const Mesh k = read_mesh(source);
  const TriangleBvh bvh(m, false);
  std::vector<Vec3> points(k.positions.size());
  std::vector<std::uint32_t> near(k.positions.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i] = k.positions[i] + Vec3(0.05, 0.05, 0.0);
    near[i] = bvh.closest(k.positions[i]).face;
    const ClosestPoint a = bvh.closest(points[i]), b = bvh.closest_bounded(points[i], near[i]);
    differ += a.face != b.face || a.distance != b.distance || a.barycentric != b.barycentric;
  }
  if (differ > 0) {
    state.SkipWithError((std::to_string(differ) + " bounded queries differ from unbounded ones").c_str());
    return;
  }
  for (auto _ : state) {
    double sum = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      switch (query) {
        case Query::unbounded:
          sum += bvh.closest(points[i]).distance;
          break;
        case Query::bounded:
          sum += bvh.closest_bounded(points[i], near[i]).distance;
          break;
        case Query::hinted:
          sum += bvh.closest(points[i], near[i]).distance;
          break;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["ns_per_query"] =
      benchmark::Counter(static_cast<double>(points.size()),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["faces"] = static_cast<double>(m.faces.size());
}
BENCHMARK_CAPTURE(BM_Closest, frame1_unbounded, "00001.drc", Query::unbounded)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Closest, frame1_bounded, "00001.drc", Query::bounded)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Closest, frame1_hinted, "00001.drc", Query::hinted)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Closest, frame10_unbounded, "00010.drc", Query::unbounded)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Closest, frame10_bounded, "00010.drc", Query::bounded)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Closest, frame10_hinted, "00010.drc", Query::hinted)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
