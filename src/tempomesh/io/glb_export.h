// Decoded frames as one glTF 2.0 binary (.glb) that Blender, three.js and Unity
// play: per key-frame group, the group's connectivity and UVs once, its frames
// as morph targets with a STEP animation of the weights (or as one mesh per
// frame shown in turn), quantized with KHR_mesh_quantization and optionally
// compressed with EXT_meshopt_compression.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

/// An encoded texture image to embed.
struct GlbImage {
  std::shared_ptr<const std::string> bytes;  ///< PNG or JPEG file contents.
  std::string mime_type;                     ///< "image/png" or "image/jpeg".
};

/// Frames that share one connectivity and UV layout (a key-frame group).
struct GlbGroup {
  /// Faces, and UVs with their `uv_faces` (written only with a picture); its
  /// positions are not used (the frames give them).
  Mesh mesh;
  /// Each frame's positions, indexed as `mesh.faces` index them (at least one frame).
  std::vector<std::vector<Vec3>> frames;
  /// The input's number of each frame (node and morph target names); may be
  /// empty (then 0, 1, ...).
  std::vector<std::size_t> frame_numbers;
  /// None (untextured), one for every frame, or one per frame (the frames
  /// layout only).
  std::vector<GlbImage> pictures;
};

/// How the frames of a group are laid out.
enum class GlbLayout {
  /// The first frame as the mesh and every later frame as a morph target (its
  /// offsets from the first), one weight at a time switched on by a STEP animation.
  morph,
  /// One mesh per frame (sharing indices and UVs), each shown for its frame by
  /// a STEP animation of its node's scale (0 or 1); the only layout with a
  /// texture per frame.
  frames,
};

/// Options for `encode_glb`.
struct GlbOptions {
  GlbLayout layout = GlbLayout::morph;
  /// Frames per second of the animation. Default 30.
  double fps = 30.0;
  /// Metres per unit of the positions (glTF is in metres): 0.001 for millimetres.
  /// Applied by the groups' node transforms, the vertex data are unchanged. Default 1.
  double metres_per_unit = 1.0;
  /// KHR_mesh_quantization: positions as integers on a grid of 2^position_bits - 1
  /// steps over each group's bounding box's longest side (the node transform
  /// scales them back; error at most sqrt(3)/2 of a step), morph offsets on the
  /// same grid as bytes or shorts (whichever holds them), UVs as 16-bit
  /// normalized integers (clamped into [0, 1] when they stray out by less than
  /// 1/2048; floats when further). Off: 32-bit floats. Default on.
  bool quantize = true;
  /// Bits of the position grid, 8..16 (gltfpack's default is 14). Default 16.
  int position_bits = 16;
  /// EXT_meshopt_compression of the vertex and index data (needs a build with
  /// meshoptimizer, `glb_meshopt_available()`), triangles and vertices first put
  /// in meshoptimizer's cache and fetch order; three.js and Babylon.js decode it,
  /// Blender's importer does not). Default off.
  bool meshopt = false;
  /// Textured materials as KHR_materials_unlit (a capture's texture carries its
  /// lighting); untextured ones stay lit. Default on.
  bool unlit = true;
  /// The asset's `generator`; empty: "tempomesh VERSION".
  std::string generator;
};

/// What `encode_glb` wrote.
struct GlbResult {
  std::string bytes;  ///< The .glb file.
  std::size_t groups = 0, frames = 0;
  std::size_t vertices = 0;  ///< glTF vertices of all groups (split at UV seams), counted once per group.
  std::size_t morph_targets = 0;  ///< Over all groups.
  std::size_t images = 0;
  std::size_t image_bytes = 0;      ///< Of the embedded images.
  std::size_t geometry_bytes = 0;   ///< Of the vertex, index and animation data in the file.
  double max_position_error = 0.0;  ///< Largest distance of a written vertex from its input (input units).
  double animation_seconds = 0.0;   ///< The animation's length: frames / fps.
};

/// Whether this build writes EXT_meshopt_compression (was built with meshoptimizer).
bool glb_meshopt_available();

/// One .glb holding every group on one timeline: group g starts where the
/// frames of the groups before it end, and is shown only for its own frames.
/// Throws MeshError on no group, a group without frames or faces, a frame whose
/// size differs from the others', a non-finite position, pictures that are
/// neither none, one nor one per frame (or one per frame in the morph layout),
/// an fps or metres_per_unit that is not positive, position_bits out of range, or meshopt in a build
/// without it.
GlbResult encode_glb(const std::vector<GlbGroup>& groups, const GlbOptions& options = {});

}  // namespace tempomesh
