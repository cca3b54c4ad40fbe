// A small software rasterizer for pictures of textured frames: the input and
// the decoded frame side by side from one camera (the paper's Figure 14).
#pragma once

#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"

#include <string>

namespace tempomesh {

/// Where the camera looks from (orthographic, +Y up; "front" looks along -Z).
enum class RenderView { front, back, left, right };

/// "front", "back", "left", "right", or throws Error.
RenderView parse_render_view(const std::string& name);

/// Options for `render_textured`.
struct RenderOptions {
  RenderView view = RenderView::front;
  int height = 768;  ///< Picture height, pixels; the width follows the framed box.
  /// The box to frame (the mesh's own when empty: min > max). Frame two
  /// pictures with the same box to compare them.
  Vec3 box_min = Vec3::Constant(1.0), box_max = Vec3::Constant(-1.0);
  Rgb background = {255, 255, 255};
};

/// The mesh as seen from `options.view`: per pixel the nearest face's texture
/// colour (bilinear at the pixel's UV, unlit: what a volumetric player shows);
/// a mesh without UVs or texture is shaded grey by its normals. Nothing is
/// read from disk.
Image render_textured(const Mesh& mesh, const Image& texture, const RenderOptions& options = {});

/// Two pictures of the same height side by side with a gap of `gap` pixels.
Image side_by_side(const Image& left, const Image& right, int gap = 8,
                   const Rgb& background = {255, 255, 255});

}  // namespace tempomesh
