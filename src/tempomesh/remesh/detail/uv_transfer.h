// UVs for a remeshed surface, from the input's charts (remesh's last step).
// Private to the remesh stage (not installed).
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"

#include <cstdint>
#include <vector>

namespace tempomesh::detail {

/// Interpolates the input's UVs onto `out`.
///
/// The output's constrained edges cut it into regions; each region takes the
/// input UV chart most of its face centroids are nearest to, so no output
/// triangle mixes charts. A corner takes the UV of its nearest point among
/// that chart's faces, searched from a point nudged towards its face's
/// centroid: on a seam inside one chart (where the input has two UVs for one
/// point) that picks the side the face is on. Corners of one vertex with
/// equal UVs (to 1e-7) share one UV index. `origin` (an input face per output
/// face, near it) seeds the searches.
/// `bvh` is the input's (no signs needed); `constrained` lists the output's
/// constrained edges as (min vertex << 32 | max vertex), sorted. Without
/// `seams_kept` the seams cut nothing, so each face takes the chart of its own
/// nearest input face instead of its region's.
void transfer_uvs(const Mesh& in, const TriangleBvh& bvh, Mesh& out,
                  const std::vector<std::uint64_t>& constrained, const std::vector<std::uint32_t>& origin,
                  bool seams_kept = true);

}  // namespace tempomesh::detail
