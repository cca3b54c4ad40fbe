// Interpolating subdivision (pure geometry; `decode --subdivide` refines decoded frames). The
// stream is unchanged; the output has four times the faces and follows the
// captured surface more closely between the coded vertices.
#pragma once

#include "tempomesh/core/mesh.h"

#include <string>

namespace tempomesh {

/// One level of the butterfly scheme (Dyn, Levin and Gregory): every edge gets
/// a midpoint 1/2 (a + b) + 1/8 (c + d) - 1/16 (e + f + g + h) from its two
/// faces and their four neighbours across the other edges; each face becomes
/// four. Edges without the full stencil (boundaries, non-manifold parts) get
/// their plain midpoint. The coded vertices keep their place (the scheme
/// interpolates). UVs are split at the midpoints of their own edges (linear in
/// the texture, so a chart stays a chart); normals and colours are dropped.
Mesh subdivide_butterfly(const Mesh& mesh);

/// `levels` levels of `subdivide_butterfly` (0: the mesh as it is; each level
/// has four times the faces of the one before). Throws Error beyond
/// kMaxSubdivisionLevels.
Mesh subdivide_butterfly(const Mesh& mesh, int levels);

/// The deepest refinement `subdivide_butterfly` makes (64 times the faces).
inline constexpr int kMaxSubdivisionLevels = 3;

}  // namespace tempomesh
