// The two frame coders of the .tmv bitstream (docs/FORMAT.md).
//
// Key frame: connectivity by region growing over the faces (each face reached
// across an edge of a decoded one: boundary / new vertex / the front's next or
// previous vertex / an explicit vertex), UV corners (same as across the gate,
// a UV the vertex already has, or a new one), positions on an integer grid
// predicted by the parallelogram across the gate, UVs likewise; all in one
// range-coded chunk. Vertices are numbered in the order the decoder meets them.
//
// Inter frame: every vertex's position, predicted from the previous decoded
// frame plus the mean motion of its already-decoded neighbours (or, mode 1,
// constant velocity corrected by the neighbours' acceleration), then
// corrected by the residual rounded to `quant` grid units (closed loop: the
// prediction uses decoded values only, so a decoded vertex is never farther
// than half a residual step per axis from the encoder's input and errors never
// accumulate). A vertex whose prediction stays within that bound needs no
// correction and costs a fraction of a bit.
#pragma once

#include "tempomesh/core/mesh.h"

#include <array>
#include <cstdint>
#include <memory>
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

/// A key frame as the decoder holds it: coded vertex order, grid coordinates.
struct KeyFrame {
  std::vector<IVec3> positions;
  std::vector<Tri> faces;
  std::vector<IVec2> uvs;
  std::vector<Tri> uv_faces;  ///< Empty without UVs.
  Grid3 grid;
  Grid2 uv_grid;
  /// Residual step of the inter frames, in grid units; the key's own positions
  /// are multiples of it (coded on the coarse grid).
  std::uint32_t quant = 1;
  /// Inter-frame corrections are multiples of this many grid units.
  std::uint32_t residual_step = 1;
  /// Inter frames predict motion from a lattice of cells 2^lattice_shift grid
  /// units wide (0: no lattice).
  std::uint32_t lattice_shift = 0;
  std::string texture, material;
};

/// What the encoder keeps of a coded key frame.
struct KeyEncoding {
  std::vector<std::uint8_t> bytes;   ///< The key block.
  std::vector<std::uint32_t> order;  ///< order[coded vertex] = the input's vertex index.
  KeyFrame decoded;                  ///< Exactly what `decode_key` returns for `bytes`.
};

/// How a key frame and its inter frames are quantized.
struct KeyCoding {
  std::uint32_t quant = 1;          ///< The key's positions are coded on a grid of quant * grid.step.
  std::uint32_t residual_step = 1;  ///< Inter-frame corrections are multiples of this many grid units.
  std::uint32_t lattice_shift = 0;  ///< Motion lattice cells of 2^shift grid units (0: none).
  int uv_bits = 12;                 ///< UVs on this many bits over their range (1..20).
};

/// Codes `mesh` (any triangle mesh: several components, boundaries and
/// non-manifold edges fall back to seed faces) as `coding` says.
KeyEncoding encode_key(const Mesh& mesh, const Grid3& grid, const KeyCoding& coding);

/// Decodes a key block. Throws DecodeError("<what>: ...") on damage.
KeyFrame decode_key(const std::uint8_t* data, std::size_t size, const std::string& what);

/// The key's connectivity, UVs and material with the given grid positions.
Mesh to_mesh(const KeyFrame& key, const std::vector<IVec3>& positions);

/// What one coded inter frame holds.
struct InterStats {
  std::size_t residual_vertices = 0;  ///< Vertices whose prediction needed a correction.
  std::size_t residual_faces = 0;     ///< Faces with at least one such vertex.
  int mode = 0;                       ///< Predictor chosen (0 spatial motion, 1 constant velocity).
};

/// Codes or decodes the inter frames that follow one key frame. The state (the
/// last two decoded frames) is what both sides share; encoder and decoder
/// each run one.
class InterCoder {
 public:
  explicit InterCoder(const KeyFrame& key);
  ~InterCoder();
  InterCoder(InterCoder&&) noexcept;
  InterCoder(const InterCoder&) = delete;
  InterCoder& operator=(const InterCoder&) = delete;

  /// Codes the next frame (grid positions in the key's coded order) and makes
  /// its decoded positions the reference for the next one.
  std::vector<std::uint8_t> encode(const std::vector<IVec3>& positions, InterStats* stats = nullptr);
  /// Decodes the next frame. Throws DecodeError("<what>: ...") on damage (the
  /// state is then unusable).
  const std::vector<IVec3>& decode(const std::uint8_t* data, std::size_t size, const std::string& what);
  /// The last frame coded or decoded.
  [[nodiscard]] const std::vector<IVec3>& current() const { return prev_; }
  [[nodiscard]] std::size_t lattice_corners() const { return corner_pos_.size(); }
  /// Encoder: a vertex is corrected only where its prediction is farther than
  /// this (grid units, per axis) from the input; default half the residual step.
  void set_dead_zone(std::int64_t units) { dead_zone_ = units; }

 private:
  struct LatticeFit;
  std::vector<IVec3> fit_lattice(const std::vector<IVec3>& positions);
  void blend_lattice(const std::vector<IVec3>& corners);
  std::vector<std::uint8_t> encode_mode(const std::vector<IVec3>& positions, int mode,
                                        const std::vector<IVec3>& corners, std::vector<std::uint8_t>& moved,
                                        std::vector<IVec3>& decoded) const;

  std::int64_t quant_ = 1, dead_zone_ = 0;
  std::uint32_t lattice_shift_ = 0;
  std::int64_t lattice_unit_ = 1;
  std::vector<std::uint32_t> nbr_start_, nbrs_;  // earlier neighbours (index < vertex), CSR
  std::vector<Tri> faces_;
  std::vector<IVec3> prev_;
  std::vector<IVec3> next_, residual_, dev_;  // scratch, reused frame to frame
  std::vector<std::uint8_t> moved_;
  // The motion lattice: its corners' positions in the dense box (ascending;
  // the coded order), the box's size, each vertex's cell (the dense position
  // of its lowest corner) and its eight corners' weights, the offsets of a
  // cell's corners, the corners' motion of the last frame (lattice units,
  // coded order), the motion being blended laid out in the dense box (grid
  // units), and its blend at every vertex (grid units).
  std::vector<std::uint64_t> corner_pos_;
  std::array<std::int64_t, 3> lattice_dim_{};
  std::vector<std::uint32_t> cell_;
  std::vector<std::array<std::int32_t, 8>> weight_;
  std::array<std::uint32_t, 8> corner_offset_{};
  std::vector<IVec3> lattice_, dense_, lat_;
  std::unique_ptr<LatticeFit> fit_;
};

}  // namespace tempomesh::codec
