#include "tempomesh/spatial/sampling.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"

#include <fmt/format.h>

#include <cmath>

namespace tempomesh {
namespace {

/// SplitMix64: a small, portable generator (std distributions differ between libraries).
class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t s_;
};

}  // namespace

SurfaceSamples sample_surface(const Mesh& mesh, const SamplingOptions& options) {
  const double total = surface_area(mesh);
  if (!(total > 0.0)) throw MeshError("cannot sample a surface of zero area");
  const double n = options.density > 0.0 ? options.density * total : static_cast<double>(options.count);
  if (!(n >= 1.0) || n > kMaxSurfaceSamples)
    // About 150 bytes per sample and side in a comparison (measured: eval, 1M vs 4M samples).
    throw MeshError(
        fmt::format("sample count {:.3g} out of range (1 to {:.0e}: a comparison needs about {:.3g} GB "
                    "for it)",
                    n, kMaxSurfaceSamples, n * 150e-9));
  const double per_area = n / total;
  const std::vector<Vec3> fn = face_normals(mesh);
  SurfaceSamples s;
  s.points.reserve(static_cast<std::size_t>(n * 1.01) + 16);
  s.normals.reserve(s.points.capacity());
  s.faces.reserve(s.points.capacity());
  SplitMix rng(options.seed);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    const Vec3& a = mesh.positions[t[0]];
    const Vec3 ab = mesh.positions[t[1]] - a, ac = mesh.positions[t[2]] - a;
    const double expected = 0.5 * ab.cross(ac).norm() * per_area;
    auto k = static_cast<std::size_t>(expected);
    if (rng.uniform() < expected - static_cast<double>(k)) ++k;
    for (std::size_t i = 0; i < k; ++i) {
      double u = rng.uniform(), v = rng.uniform();
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      s.points.push_back(a + u * ab + v * ac);
      s.normals.push_back(fn[f]);
      s.faces.push_back(static_cast<std::uint32_t>(f));
    }
  }
  return s;
}

}  // namespace tempomesh
