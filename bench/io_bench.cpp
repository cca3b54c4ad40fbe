// Reading one capture frame, per format, and our OBJ reader against
// tinyobjloader on the same file. Run: build/bench/io_bench
#include "tempomesh/io/io.h"

#include "support/data.h"

#include <benchmark/benchmark.h>
#include <tiny_obj_loader.h>

#include <cstdlib>
#include <filesystem>
#include <map>

namespace {

namespace fs = std::filesystem;
using tempomesh::Mesh;

using tempomesh::test::data_dir;

const fs::path kLiam = data_dir() / "liam_volumetric_uvol/geometry_draco/00000.drc";
const fs::path kCat = data_dir() / "tosca_cat_kernelmatching/cat0.off";

/// Liam frame 0 converted once to OBJ (v/vt/vn, ~5 MB) and binary PLY in a temp folder.
const fs::path& liam_as(const std::string& ext) {
  static const fs::path dir = fs::temp_directory_path() / "tempomesh_io_bench";
  static const bool made = [] {
    fs::create_directories(dir);
    const Mesh m = tempomesh::read_mesh(kLiam);
    tempomesh::write_mesh(dir / "liam0.obj", m);
    tempomesh::write_mesh(dir / "liam0.ply", m);
    tempomesh::write_mesh(dir / "liam0.off", m);
    return true;
  }();
  (void)made;
  static std::map<std::string, fs::path> paths;
  return paths.emplace(ext, dir / ("liam0" + ext)).first->second;
}

bool need(benchmark::State& state, const fs::path& p) {
  if (fs::exists(p)) return true;
  state.SkipWithError(("data not found: " + p.string()).c_str());
  return false;
}

void read_bytes(benchmark::State& state, const fs::path& p) {
  state.counters["MB"] = static_cast<double>(fs::file_size(p)) / 1e6;
}

void BM_Read(benchmark::State& state, const std::string& ext) {
  if (!need(state, kLiam)) return;
  const fs::path p = ext == ".drc" ? kLiam : liam_as(ext);
  std::size_t faces = 0;
  for (auto _ : state) {
    const Mesh m = tempomesh::read_mesh(p);
    faces = m.faces.size();
    benchmark::DoNotOptimize(m.positions.data());
  }
  state.counters["faces"] = static_cast<double>(faces);
  read_bytes(state, p);
}
BENCHMARK_CAPTURE(BM_Read, liam_drc, std::string(".drc"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, liam_obj, std::string(".obj"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, liam_ply, std::string(".ply"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Read, liam_off, std::string(".off"))->Unit(benchmark::kMillisecond);

void BM_TinyObjLoader_LiamObj(benchmark::State& state) {
  if (!need(state, kLiam)) return;
  const fs::path p = liam_as(".obj");
  for (auto _ : state) {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    const bool ok =
        tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, p.c_str(), p.parent_path().c_str());
    if (!ok) state.SkipWithError(err.c_str());
    benchmark::DoNotOptimize(attrib.vertices.data());
  }
  read_bytes(state, p);
}
BENCHMARK(BM_TinyObjLoader_LiamObj)->Unit(benchmark::kMillisecond);

void BM_Read_ToscaCatOff(benchmark::State& state) {
  if (!need(state, kCat)) return;
  for (auto _ : state) benchmark::DoNotOptimize(tempomesh::read_mesh(kCat).positions.data());
  read_bytes(state, kCat);
}
BENCHMARK(BM_Read_ToscaCatOff)->Unit(benchmark::kMillisecond);

void BM_WriteObj_Liam(benchmark::State& state) {
  if (!need(state, kLiam)) return;
  const Mesh m = tempomesh::read_mesh(kLiam);
  const fs::path out = fs::temp_directory_path() / "tempomesh_io_bench" / "write.obj";
  for (auto _ : state) tempomesh::write_mesh(out, m);
}
BENCHMARK(BM_WriteObj_Liam)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
