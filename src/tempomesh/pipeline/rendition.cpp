#include "tempomesh/pipeline/rendition.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/spatial/bvh.h"

#include <fmt/format.h>

#include <algorithm>

namespace tempomesh {

RenditionMap::RenditionMap(const Mesh& fine_key, const RemeshOptions& options) {
  if (fine_key.faces.empty()) throw MeshError("rendition: the key frame has no faces");
  RemeshResult r = remesh(fine_key, options);
  key_ = std::move(r.mesh);
  report_ = r.report;
  fine_vertices_ = fine_key.positions.size();
  const TriangleBvh bvh(fine_key, /*signs=*/false);
  corners_.resize(key_.positions.size());
  weights_.resize(key_.positions.size());
  std::vector<double> distance(key_.positions.size(), 0.0);
  parallel_for(key_.positions.size(), [&](std::size_t b, std::size_t e) {
    std::uint32_t hint = UINT32_MAX;
    for (std::size_t v = b; v < e; ++v) {
      const ClosestPoint c = bvh.closest(key_.positions[v], hint);
      hint = c.face;
      corners_[v] = fine_key.faces[c.face];
      weights_[v] = c.barycentric;
      distance[v] = c.distance;
    }
  });
  max_distance_ = distance.empty() ? 0.0 : *std::max_element(distance.begin(), distance.end());
}

std::vector<Vec3> RenditionMap::positions(const std::vector<Vec3>& fine_positions) const {
  if (fine_positions.size() != fine_vertices_)
    throw MeshError(fmt::format("rendition: {} positions for a key of {} vertices", fine_positions.size(),
                                fine_vertices_));
  std::vector<Vec3> out(corners_.size());
  for (std::size_t v = 0; v < corners_.size(); ++v) {
    const Tri& t = corners_[v];
    const Vec3& w = weights_[v];
    out[v] = w[0] * fine_positions[t[0]] + w[1] * fine_positions[t[1]] + w[2] * fine_positions[t[2]];
  }
  return out;
}

}  // namespace tempomesh
