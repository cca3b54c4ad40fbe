// The key-frame coder of the .tmv bitstream (docs/FORMAT.md, "Key block"):
// connectivity by region growing over the faces (each face reached across an
// edge of a decoded one: boundary / new vertex / the front's next or previous
// vertex / an explicit vertex), UV corners (same as across the gate, a UV the
// vertex already has, or a new one), positions on an integer grid predicted
// by the parallelogram across the gate, UVs from the triangle's shape; all in
// one range-coded chunk. Vertices are numbered in the order the decoder meets
// them. Encoder and decoder run one traversal (detail/coder.h).
#pragma once

#include "tempomesh/core/mesh.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tempomesh::codec {

using IVec3 = std::array<std::int32_t, 3>;
using IVec2 = std::array<std::int32_t, 2>;

/// Positions are origin + step * integer.
struct Grid3 {
  Vec3 origin = Vec3::Zero();
  double step = 1.0;
  [[nodiscard]] IVec3 quantize(const Vec3& p) const;
  [[nodiscard]] Vec3 point(const IVec3& q) const;
};
struct Grid2 {
  Vec2 origin = Vec2::Zero();
  double step = 1.0;
  [[nodiscard]] IVec2 quantize(const Vec2& p) const;
  [[nodiscard]] Vec2 point(const IVec2& q) const;
};

/// Limits every decoder checks before it allocates.
inline constexpr std::uint32_t kMaxVertices = 1u << 24;
inline constexpr std::uint32_t kMaxFaces = 1u << 25;
/// Grid coordinates stay within +-2^30.
inline constexpr std::int64_t kMaxCoordinate = std::int64_t{1} << 30;
/// Largest lattice shift (cells of 2^20 grid units).
inline constexpr std::uint32_t kMaxLatticeShift = 20;
/// Largest inter-frame residual step, in grid units.
inline constexpr std::uint32_t kMaxQuant = 1u << 16;

/// A key frame on its integer grids, as encoder and decoder both hold it:
/// vertices in the coded order, grid coordinates, the parameters of the
/// segment's inter frames.
struct QuantizedKey {
  std::vector<IVec3> positions;
  std::vector<Tri> faces;
  std::vector<IVec2> uvs;
  std::vector<Tri> uv_faces;  ///< Empty without UVs.
  Grid3 grid;
  Grid2 uv_grid;
  /// The key's positions are coded in units of `quant` grid steps (so they are
  /// multiples of it); the inter frames' lattice motion in units of quant / 4.
  std::uint32_t quant = 1;
  /// Inter-frame corrections are multiples of this many grid units.
  std::uint32_t residual_step = 1;
  /// Inter frames predict motion from a lattice of cells 2^lattice_shift grid
  /// units wide (0: no lattice).
  std::uint32_t lattice_shift = 0;
  std::string texture, material;
};

/// A coded key frame: the key block's bytes and what the encoder keeps of it.
struct KeyBlock {
  std::vector<std::uint8_t> bytes;   ///< The key block (docs/FORMAT.md).
  std::vector<std::uint32_t> order;  ///< order[coded vertex] = the input's vertex index.
  QuantizedKey decoded;              ///< Exactly what `decode_key` returns for `bytes`.
};

/// How a key frame and its inter frames are quantized (`encode_key`).
struct KeyParameters {
  std::uint32_t quant = 1;          ///< The key's positions are coded on a grid of quant * grid.step.
  std::uint32_t residual_step = 1;  ///< Inter-frame corrections are multiples of this many grid units.
  std::uint32_t lattice_shift = 0;  ///< Motion lattice cells of 2^shift grid units (0: none).
  int uv_bits = 12;                 ///< UVs on this many bits over their range (1..20).
};

/// Codes `mesh` (any triangle mesh: several components, boundaries and
/// non-manifold edges fall back to seed faces) on `grid` as `parameters` say.
KeyBlock encode_key(const Mesh& mesh, const Grid3& grid, const KeyParameters& parameters);

/// Decodes a key block. Throws DecodeError("<what>: ...") on damage.
QuantizedKey decode_key(const std::uint8_t* data, std::size_t size, const std::string& what);
/// The texture reference of a key block alone (its header read, the chunk not decoded); checked
/// as `decode_key` checks it. Throws DecodeError starting with `what`.
std::string key_texture_reference(const std::uint8_t* data, std::size_t size, const std::string& what);

/// The key's connectivity, UVs and material with the given grid positions.
Mesh to_mesh(const QuantizedKey& key, const std::vector<IVec3>& positions);

}  // namespace tempomesh::codec
