// Meshes coloured by signed distance, as CloudCompare shows C2M results.
#pragma once

#include "tempomesh/core/mesh.h"

#include <filesystem>
#include <vector>

namespace tempomesh {

/// Colour of signed distance `d` on a blue - green - yellow - red ramp:
/// green at 0, red at +scale and beyond, blue at -scale and beyond.
Rgb error_color(double d, double scale);

/// Writes `mesh` as a binary PLY whose vertex colours show `distances` (one
/// per vertex) on the `error_color` ramp, saturating at +-`scale`.
void write_error_map(const std::filesystem::path& path, const Mesh& mesh,
                     const std::vector<double>& distances, double scale);

}  // namespace tempomesh
