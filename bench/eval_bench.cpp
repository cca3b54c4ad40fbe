// Evaluation speed on real pairs: C2M alone, and the full comparison with
// 1M surface samples per side. Run: build/bench/eval_bench
// (bench/cloudcompare_c2m.sh times CloudCompare on the same pairs.)
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"

#include "support/data.h"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

namespace {

namespace fs = std::filesystem;
using namespace tempomesh;

using tempomesh::test::data_dir;

bool load_pair(benchmark::State& state, const fs::path& a, const fs::path& b, Mesh* ma, Mesh* mb) {
  if (!fs::exists(a) || !fs::exists(b)) {
    state.SkipWithError(("data not found: " + a.string()).c_str());
    return false;
  }
  *ma = read_mesh(a);
  *mb = read_mesh(b);
  return true;
}

const fs::path kCat = data_dir() / "tosca_cat_kernelmatching";
const fs::path kLiam = data_dir() / "liam_volumetric_uvol/geometry_draco";

/// C2M of the test mesh's vertices against the reference, BVH construction included.
void BM_C2M(benchmark::State& state, const fs::path& test, const fs::path& ref) {
  Mesh t, r;
  if (!load_pair(state, test, ref, &t, &r)) return;
  for (auto _ : state) {
    const TriangleBvh bvh(r);
    benchmark::DoNotOptimize(cloud_to_mesh(t.positions, bvh).stats.mean);
  }
  state.counters["points"] = static_cast<double>(t.positions.size());
  state.counters["ref_faces"] = static_cast<double>(r.faces.size());
}
BENCHMARK_CAPTURE(BM_C2M, cat6_vs_cat0, kCat / "cat6.off", kCat / "cat0.off")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_C2M, liam10_vs_liam0, kLiam / "00010.drc", kLiam / "00000.drc")
    ->Unit(benchmark::kMillisecond);

/// Everything `tempomesh eval` computes per pair: C2M, 1M samples per side,
/// surface distance both ways, D1 and D2.
void BM_Compare1M(benchmark::State& state, const fs::path& test, const fs::path& ref) {
  Mesh t, r;
  if (!load_pair(state, test, ref, &t, &r)) return;
  CompareOptions o;
  o.sampling.count = 1000000;
  for (auto _ : state) benchmark::DoNotOptimize(compare(r, t, o).d1->psnr);
  state.counters["ref_faces"] = static_cast<double>(r.faces.size());
}
BENCHMARK_CAPTURE(BM_Compare1M, liam10_vs_liam0, kLiam / "00010.drc", kLiam / "00000.drc")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Compare1M, cat6_vs_cat0, kCat / "cat6.off", kCat / "cat0.off")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
