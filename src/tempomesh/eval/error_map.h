// Meshes coloured by signed distance, as CloudCompare shows C2M results.
#pragma once

#include "tempomesh/core/mesh.h"

#include <filesystem>
#include <vector>

namespace tempomesh {

/// Colour of signed distance `d` on a blue - green - yellow - red ramp:
/// green at 0, red at +scale and beyond, blue at -scale and beyond.
Rgb error_color(double d, double scale);

/// `mesh` (positions and faces) with vertex colours that show `distances` (one
/// per vertex) on the `error_color` ramp, saturating at +-`scale`. Throws
/// MeshError when the counts differ.
Mesh error_map(const Mesh& mesh, const std::vector<double>& distances, double scale);

/// Writes `error_map(mesh, distances, scale)` as a binary PLY (or by the
/// extension of `path`).
void write_error_map(const std::filesystem::path& path, const Mesh& mesh,
                     const std::vector<double>& distances, double scale);

}  // namespace tempomesh
