// Deterministic random sampling of a mesh's surface.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstdint>
#include <vector>

namespace tempomesh {

/// Most samples `sample_surface` takes (a comparison needs about 150 bytes per
/// sample and side: 2e7 samples, 3 GB).
inline constexpr double kMaxSurfaceSamples = 2e7;

/// Options for `sample_surface`.
struct SamplingOptions {
  /// Number of samples over the whole surface, in proportion to area. Default 200 000.
  std::size_t count = 200000;
  /// When > 0, samples per unit area (mesh units squared) instead of `count`.
  double density = 0.0;
  /// Seed of the generator: equal seeds give equal samples. Default 1.
  std::uint64_t seed = 1;
};

/// Points on a surface with the normal and face they come from.
struct SurfaceSamples {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;         ///< Unit normal of the face each point lies on.
  std::vector<std::uint32_t> faces;  ///< Face of each point.
};

/// Samples uniformly by area: each face gets floor(n * area / total) points
/// plus one more with the probability of the remainder, at uniform random
/// positions inside it. Degenerate faces get none. The result depends only
/// on the mesh and the options (not on threads or platform). Throws MeshError,
/// with the memory it would need, for more than kMaxSurfaceSamples.
SurfaceSamples sample_surface(const Mesh& mesh, const SamplingOptions& options = {});

}  // namespace tempomesh
