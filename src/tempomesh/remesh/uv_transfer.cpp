#include "tempomesh/remesh/detail/uv_transfer.h"

#include "tempomesh/core/parallel.h"
#include "tempomesh/core/topology.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace tempomesh::detail {

void transfer_uvs(const Mesh& in, const TriangleBvh& bvh, Mesh& out,
                  const std::vector<std::uint64_t>& constrained, const std::vector<std::uint32_t>& origin,
                  bool seams_kept) {
  Mesh uv_mesh;
  uv_mesh.positions.resize(in.uvs.size());
  uv_mesh.faces = in.uv_faces;
  std::size_t n_charts = 0;
  const std::vector<std::uint32_t> chart_of = face_components(uv_mesh, &n_charts);
  uv_mesh = Mesh{};
  const auto nf = static_cast<std::uint32_t>(out.faces.size());
  // Regions of the output: faces joined across unconstrained edges.
  std::vector<std::uint32_t> parent(nf);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> half;
    half.reserve(3 * std::size_t{nf});
    for (std::uint32_t f = 0; f < nf; ++f)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint64_t a = out.faces[f][k], b = out.faces[f][(k + 1) % 3];
        half.emplace_back((std::min(a, b) << 32) | std::max(a, b), f);
      }
    std::sort(half.begin(), half.end());
    for (std::size_t i = 0; i + 1 < half.size(); ++i) {
      if (half[i].first != half[i + 1].first) continue;
      if (std::binary_search(constrained.begin(), constrained.end(), half[i].first)) continue;
      parent[find(half[i].second)] = find(half[i + 1].second);
    }
  }
  for (std::uint32_t f = 0; f < nf; ++f) parent[f] = find(f);  // flatten: read-only from here on
  auto centroid = [&](const Tri& t) {
    return Vec3((out.positions[t[0]] + out.positions[t[1]] + out.positions[t[2]]) / 3.0);
  };
  // Each face's nearest input face, and each region's chart by majority of its faces' votes.
  std::vector<std::uint32_t> nearest(nf);
  parallel_for(nf, [&](std::size_t b, std::size_t e) {
    for (std::size_t f = b; f < e; ++f)
      nearest[f] = bvh.closest(centroid(out.faces[f]), origin.empty() ? UINT32_MAX : origin[f]).face;
  });
  std::vector<std::pair<std::uint32_t, std::uint32_t>> votes(nf);  // (region, chart)
  for (std::uint32_t f = 0; f < nf; ++f) votes[f] = {parent[f], chart_of[nearest[f]]};
  std::sort(votes.begin(), votes.end());
  std::vector<std::uint32_t> region_chart(nf, 0);
  for (std::size_t i = 0; i < votes.size();) {
    std::size_t best_count = 0, j = i;
    std::uint32_t best = votes[i].second;
    while (j < votes.size() && votes[j].first == votes[i].first) {
      std::size_t k = j;
      while (k < votes.size() && votes[k] == votes[j]) ++k;
      if (k - j > best_count) {
        best_count = k - j;
        best = votes[j].second;
      }
      j = k;
    }
    region_chart[votes[i].first] = best;
    i = j;
  }
  // Corner UVs, looked up within the region's chart.
  std::vector<Vec2> corner_uv(3 * std::size_t{nf});
  parallel_for(nf, [&](std::size_t b, std::size_t e) {
    for (std::size_t of = b; of < e; ++of) {
      const Tri& t = out.faces[of];
      const Vec3 c = centroid(t);
      // With the seams kept, a region lies in one chart; without, a region is a
      // whole component and each face keeps the chart of its nearest input
      // face (a lookup near it, not across the atlas: 10 s on a Liam frame).
      const std::uint32_t chart = seams_kept ? region_chart[parent[of]] : chart_of[nearest[of]];
      for (std::size_t k = 0; k < 3; ++k) {
        const Vec3& p = out.positions[t[k]];
        const std::uint32_t f = bvh.closest_in_group(p + 1e-3 * (c - p), nearest[of], chart_of, chart).face;
        const Tri& pt = in.faces[f];
        const Vec3 bary =
            closest_point_on_triangle(p, in.positions[pt[0]], in.positions[pt[1]], in.positions[pt[2]]);
        const Tri& ut = in.uv_faces[f];
        corner_uv[3 * of + k] = bary[0] * in.uvs[ut[0]] + bary[1] * in.uvs[ut[1]] + bary[2] * in.uvs[ut[2]];
      }
    }
  });
  // One UV index per (vertex, chart, UV up to rounding).
  struct Corner {
    std::uint32_t vertex, chart;
    std::int64_t u, v;
    std::uint32_t corner;
    auto key() const { return std::tie(vertex, chart, u, v); }
  };
  std::vector<Corner> corners(3 * std::size_t{nf});
  for (std::uint32_t f = 0; f < nf; ++f)
    for (std::uint32_t k = 0; k < 3; ++k) {
      const Vec2& uv = corner_uv[3 * f + k];
      corners[3 * f + k] = {out.faces[f][k], seams_kept ? region_chart[parent[f]] : chart_of[nearest[f]],
                            std::llround(uv.x() * 1e7), std::llround(uv.y() * 1e7), 3 * f + k};
    }
  std::sort(corners.begin(), corners.end(),
            [](const Corner& a, const Corner& b) { return a.key() < b.key(); });
  out.uvs.clear();
  out.uv_faces.assign(nf, Tri{0, 0, 0});
  for (std::size_t i = 0; i < corners.size(); ++i) {
    if (i == 0 || corners[i].key() != corners[i - 1].key()) out.uvs.push_back(corner_uv[corners[i].corner]);
    out.uv_faces[corners[i].corner / 3][corners[i].corner % 3] =
        static_cast<std::uint32_t>(out.uvs.size() - 1);
  }
}

}  // namespace tempomesh::detail
