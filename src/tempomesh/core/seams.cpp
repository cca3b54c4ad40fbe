#include "tempomesh/core/seams.h"

#include "tempomesh/core/error.h"

#include <unordered_map>

namespace tempomesh {

SeamSplit split_uv_seams(const std::vector<Tri>& faces, const std::vector<Tri>& uv_faces) {
  const bool uvs = !uv_faces.empty();
  if (uvs && uv_faces.size() != faces.size())
    throw MeshError("split_uv_seams: a UV triangle per face, or none");
  SeamSplit s;
  std::unordered_map<std::uint64_t, std::uint32_t> seen;
  seen.reserve(faces.size() * 2);
  s.indices.reserve(faces.size() * 3);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t p = faces[f][c];
      const std::uint32_t t = uvs ? uv_faces[f][c] : 0;
      const auto [it, fresh] =
          seen.try_emplace((std::uint64_t{p} << 32) | t, static_cast<std::uint32_t>(s.position.size()));
      if (fresh) {
        s.position.push_back(p);
        s.uv.push_back(t);
      }
      s.indices.push_back(it->second);
    }
  }
  return s;
}

}  // namespace tempomesh
