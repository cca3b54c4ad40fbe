#include "tempomesh/core/subdivide.h"

#include "tempomesh/core/error.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace tempomesh {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) { return (std::uint64_t{a} << 32) | b; }

/// Midpoints of the undirected edges of `faces`, each added once to `points`
/// by `make(a, b)`; returns per face the three midpoint indices (edge k: corners k, k+1).
template <typename Point, typename Make>
std::vector<Tri> split_edges(const std::vector<Tri>& faces, std::vector<Point>& points, Make make) {
  std::unordered_map<std::uint64_t, std::uint32_t> mid;
  mid.reserve(faces.size() * 2);
  std::vector<Tri> out(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t a = faces[f][k], b = faces[f][(k + 1) % 3];
      const std::uint64_t key = edge_key(std::min(a, b), std::max(a, b));
      auto [it, fresh] = mid.try_emplace(key, 0);
      if (fresh) {
        it->second = static_cast<std::uint32_t>(points.size());
        points.push_back(make(a, b));
      }
      out[f][k] = it->second;
    }
  return out;
}

std::vector<Tri> four_faces(const std::vector<Tri>& faces, const std::vector<Tri>& mids) {
  std::vector<Tri> out;
  out.reserve(4 * faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Tri& t = faces[f];
    const Tri& m = mids[f];  // m[0] on (t0, t1), m[1] on (t1, t2), m[2] on (t2, t0)
    out.push_back({t[0], m[0], m[2]});
    out.push_back({t[1], m[1], m[0]});
    out.push_back({t[2], m[2], m[1]});
    out.push_back({m[0], m[1], m[2]});
  }
  return out;
}

}  // namespace

Mesh subdivide_butterfly(const Mesh& mesh) {
  // Directed edge -> the third vertex of its face (kNone where a directed
  // edge occurs twice: a non-manifold or inconsistently oriented part).
  std::unordered_map<std::uint64_t, std::uint32_t> apex;
  apex.reserve(mesh.faces.size() * 3);
  for (const Tri& t : mesh.faces)
    for (std::size_t k = 0; k < 3; ++k) {
      auto [it, fresh] = apex.try_emplace(edge_key(t[k], t[(k + 1) % 3]), t[(k + 2) % 3]);
      if (!fresh) it->second = kNone;
    }
  auto across = [&](std::uint32_t a, std::uint32_t b) {  // the apex of the face holding a -> b
    const auto it = apex.find(edge_key(a, b));
    return it == apex.end() ? kNone : it->second;
  };
  Mesh out;
  out.positions = mesh.positions;
  const auto& p = mesh.positions;
  const std::vector<Tri> mids =
      split_edges(mesh.faces, out.positions, [&](std::uint32_t a, std::uint32_t b) -> Vec3 {
        Vec3 half = 0.5 * (p[a] + p[b]);  // not const: returned by move
        // Faces (a, b, c) and (b, a, d); wings across (c, a), (b, c), (d, b), (a, d).
        const std::uint32_t c = across(a, b), d = across(b, a);
        if (c == kNone || d == kNone) return half;
        const std::uint32_t e = across(a, c), f = across(c, b), g = across(b, d), h = across(d, a);
        if (e == kNone || f == kNone || g == kNone || h == kNone) return half;
        return half + 0.125 * (p[c] + p[d]) - 0.0625 * (p[e] + p[f] + p[g] + p[h]);
      });
  out.faces = four_faces(mesh.faces, mids);
  if (mesh.has_uvs() && mesh.uv_faces.size() == mesh.faces.size()) {
    out.uvs = mesh.uvs;
    const std::vector<Tri> uv_mids = split_edges(
        mesh.uv_faces, out.uvs,
        [&](std::uint32_t a, std::uint32_t b) -> Vec2 { return 0.5 * (mesh.uvs[a] + mesh.uvs[b]); });
    out.uv_faces = four_faces(mesh.uv_faces, uv_mids);
  }
  out.texture_path = mesh.texture_path;
  out.material_name = mesh.material_name;
  return out;
}

Mesh subdivide_butterfly(const Mesh& mesh, int levels) {
  if (levels < 0 || levels > kMaxSubdivisionLevels)
    throw Error("subdivision: " + std::to_string(levels) + " levels (0.." +
                std::to_string(kMaxSubdivisionLevels) + ")");
  if (levels == 0) return mesh;
  Mesh fine = subdivide_butterfly(mesh);
  for (int level = 1; level < levels; ++level) fine = subdivide_butterfly(fine);
  return fine;
}

}  // namespace tempomesh
