// Smoothing a key-frame group's vertex trajectories over time before they are coded: the
// capture's per-frame triangulation noise, which the tracked vertices follow, would otherwise
// cost a correction per vertex and frame, and shows as jitter.
#pragma once

#include "tempomesh/core/mesh.h"

#include <vector>

namespace tempomesh {

/// How far smoothing may move a vertex across the surface, as a share of the stream's tolerance.
inline constexpr double kSmoothNormalShare = 0.5;

/// Smooths the vertex trajectories of one group (`frames[k]` is frame k + 1 after the key,
/// `normals[k]` its unit vertex normals) with a binomial window of five frames, truncated at
/// the group's ends (there the weighted least-squares line's value, so that a part moving at a
/// steady speed is not held back): freely along the surface, by at most `normal_limit` across
/// it. The key is a sample of the window but is not moved.
void smooth_along_surface(const std::vector<Vec3>& key, std::vector<std::vector<Vec3>>& frames,
                          const std::vector<std::vector<Vec3>>& normals, double normal_limit);

}  // namespace tempomesh
