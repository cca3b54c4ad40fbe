// Side by side: our remesher against CGAL's Polygon_mesh_processing::isotropic_remeshing
// (GPL: this optional benchmark is the only target that includes CGAL; the product never does).
// Usage: remesh_vs_cgal INPUT ours|ours-seams|cgal [--ratio 0.5] [--iterations 5] [--repeat 5] [--out
// OUT.ply] Prints one JSON line: median (and fastest) remeshing seconds over the repeats, counts, share of
// triangles with min angle >= 30 degrees, Hausdorff and mean distance to the input (both measured by our eval
// stage), and the peak heap bytes the remeshing call added. `ours` is the geometry-only remesher with its
// defaults; `ours-seams` also keeps UV seams and transfers the UVs.
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"
#include "tempomesh/remesh/remesh.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <numbers>
#include <string>
#include <vector>

// Heap accounting for the peak-memory figure: every allocation of the process
// goes through these (CGAL's and ours alike).
std::atomic<std::size_t> g_current{0}, g_peak{0};

void* counted_alloc(std::size_t n) {
  void* p = std::malloc(n + 16);
  if (!p) throw std::bad_alloc();
  *static_cast<std::size_t*>(p) = n;
  const std::size_t now = g_current.fetch_add(n) + n;
  std::size_t peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
  return static_cast<char*>(p) + 16;
}
void counted_free(void* p) {
  if (!p) return;
  char* base = static_cast<char*>(p) - 16;
  g_current.fetch_sub(*reinterpret_cast<std::size_t*>(base));
  std::free(base);
}

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }

namespace {

using namespace tempomesh;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

Mesh cgal_remesh(const Mesh& in, double edge, int iterations, std::size_t* skipped) {
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> vh;
  vh.reserve(in.positions.size());
  for (const Vec3& p : in.positions) vh.push_back(sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  for (const Tri& t : in.faces) {
    if (sm.add_face(vh[t[0]], vh[t[1]], vh[t[2]]) == SurfaceMesh::null_face()) ++*skipped;
  }
  CGAL::Polygon_mesh_processing::isotropic_remeshing(
      faces(sm), edge, sm, CGAL::parameters::number_of_iterations(static_cast<unsigned>(iterations)));
  sm.collect_garbage();
  Mesh out;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.positions.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : sm.faces()) {
    Tri t;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm))
      t[static_cast<std::size_t>(k++)] = static_cast<std::uint32_t>(v.idx());
    out.faces.push_back(t);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: %s INPUT ours|ours-seams|cgal [--ratio R] [--iterations N] [--repeat N] [--feature-angle D]\n"
        "       [--max-error E] [--out OUT]\n",
        argv[0]);
    return 2;
  }
  const std::string input = argv[1], tool = argv[2];
  double ratio = 0.5;
  int iterations = 5, repeat = 5;
  std::string out_path;
  RemeshOptions o;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--ratio"))
      ratio = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--iterations"))
      iterations = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeat"))
      repeat = std::max(1, std::stoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--out"))
      out_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--feature-angle"))
      o.feature_angle = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--max-error"))
      o.max_collapse_error = std::stod(argv[i + 1]);
  }
  try {
    const Mesh in = read_mesh(input);
    // Geometry only unless seams are asked for: CGAL carries no UVs either.
    Mesh geometry;
    geometry.positions = in.positions;
    geometry.faces = in.faces;
    // The same target edge for both: equilateral triangles, two per vertex.
    const double edge = std::sqrt(2.0 * surface_area(in) /
                                  (std::sqrt(3.0) * ratio * static_cast<double>(in.positions.size())));
    o.target_edge = edge;
    o.iterations = iterations;
    o.keep_uv_seams = tool == "ours-seams";
    std::size_t skipped = 0;
    Mesh out;
    std::vector<double> seconds;
    std::size_t peak_bytes = 0;
    for (int r = 0; r < repeat; ++r) {
      out = Mesh{};
      const std::size_t base = g_current.load();
      g_peak.store(base);
      const auto start = std::chrono::steady_clock::now();
      if (tool == "cgal") {
        skipped = 0;
        out = cgal_remesh(geometry, edge, iterations, &skipped);
      } else {
        out = remesh(tool == "ours-seams" ? in : geometry, o).mesh;
      }
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      peak_bytes = std::max(peak_bytes, g_peak.load() - base);
    }
    std::sort(seconds.begin(), seconds.end());
    const std::size_t input_bytes = in.positions.size() * sizeof(Vec3) + in.faces.size() * sizeof(Tri);
    std::size_t ok = 0;
    for (const Tri& t : out.faces) {
      ok += triangle_angle_range(out.positions[t[0]], out.positions[t[1]], out.positions[t[2]]).first >=
            30.0 * std::numbers::pi / 180.0;
    }
    CompareOptions co;
    co.sampling.count = 500000;
    const Comparison c = compare(in, out, co);
    if (!out_path.empty()) write_mesh(out_path, out);
    std::printf(
        "{\"input\": \"%s\", \"tool\": \"%s\", \"iterations\": %d, \"target_edge\": %.6g, \"repeat\": %d, "
        "\"seconds\": %.4f, \"seconds_min\": %.4f, \"vertices_in\": %zu, \"vertices_out\": %zu, "
        "\"faces_out\": %zu, "
        "\"fraction_min_angle_30\": %.6f, \"below_30\": %zu, \"hausdorff\": %.6g, \"hausdorff_fraction\": "
        "%.6g, "
        "\"mean_distance\": %.6g, \"peak_bytes\": %zu, \"input_bytes\": %zu, \"skipped_faces\": %zu}\n",
        input.c_str(), tool.c_str(), iterations, edge, repeat, seconds[seconds.size() / 2], seconds.front(),
        in.positions.size(), out.positions.size(), out.faces.size(),
        out.faces.empty() ? 0.0 : static_cast<double>(ok) / static_cast<double>(out.faces.size()),
        out.faces.size() - ok, c.surface->hausdorff(), c.surface->hausdorff() / c.ref_diagonal,
        c.surface->mean(), peak_bytes, input_bytes, skipped);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "remesh_vs_cgal: %s\n", e.what());
    return 1;
  }
  return 0;
}
