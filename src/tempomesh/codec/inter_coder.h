// The inter-frame coder of the .tmv bitstream (docs/FORMAT.md, "Frame block").
//
// Every vertex of an inter frame is predicted from the previous decoded frame
// plus a smooth motion: the trilinear blend of a coarse lattice's corner
// motions, sent first in the frame (predictor 0); predictor 1 adds the mean
// deviation of the vertex's already-decoded neighbours from that motion.
// A vertex is corrected only where the prediction is farther than the dead
// zone from the encoder's input, by a residual in units of the key's residual
// step (closed loop: predictions use decoded values only, so a decoded vertex
// never strays beyond the tolerance and errors never accumulate). A vertex
// whose prediction holds costs a fraction of a bit.
//
// The decoder (`InterDecoder`) is integer arithmetic only; the encoder
// (`InterEncoder`) also fits the lattice motion by least squares (Eigen).
#pragma once

#include "tempomesh/codec/key_coder.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh::codec {

struct InterState;  // detail/inter_state.h
struct LatticeFit;  // detail/lattice_fit.h

/// What one coded inter frame holds.
struct InterStats {
  std::size_t residual_vertices = 0;  ///< Vertices whose prediction needed a correction.
  std::size_t residual_faces = 0;     ///< Faces with at least one such vertex.
  int predictor = 0;                  ///< 0: lattice motion; 1: plus the neighbours' deviation.
};

/// Decodes the inter frames that follow one key frame, in order.
class InterDecoder {
 public:
  /// Throws DecodeError when the key's motion lattice exceeds the format's limit.
  explicit InterDecoder(const QuantizedKey& key);
  ~InterDecoder();
  InterDecoder(InterDecoder&&) noexcept;
  InterDecoder& operator=(InterDecoder&&) noexcept;

  /// Decodes the next frame block: grid positions in the key's coded order.
  /// Throws DecodeError("<what>: ...") on damage (the decoder is then unusable).
  const std::vector<IVec3>& decode(const std::uint8_t* data, std::size_t size, const std::string& what);
  /// The last frame decoded (the key's positions before the first).
  [[nodiscard]] const std::vector<IVec3>& current() const;

 private:
  std::unique_ptr<InterState> state_;
};

/// Codes the inter frames that follow one key frame, in order; it keeps the
/// decoder's state, so its reference is what a decoder will have decoded.
class InterEncoder {
 public:
  explicit InterEncoder(const QuantizedKey& key);
  ~InterEncoder();
  InterEncoder(InterEncoder&&) noexcept;
  InterEncoder& operator=(InterEncoder&&) noexcept;

  /// Codes the next frame (grid positions in the key's coded order) and makes
  /// its decoded positions the reference for the next one. Of three lattice
  /// motions (fitted to this frame, the last frame's, none) and both
  /// predictors it keeps the smallest block.
  std::vector<std::uint8_t> encode(const std::vector<IVec3>& positions, InterStats* stats = nullptr);
  /// The last frame coded, as a decoder decodes it.
  [[nodiscard]] const std::vector<IVec3>& current() const;
  /// A vertex is corrected only where its prediction is farther than this
  /// (grid units, per axis) from the input; default half the residual step.
  void set_dead_zone(std::int64_t units) { dead_zone_ = units; }

 private:
  std::vector<std::uint8_t> encode_predictor(const std::vector<IVec3>& positions, int predictor,
                                             const std::vector<IVec3>& corners,
                                             std::vector<std::uint8_t>& moved,
                                             std::vector<IVec3>& decoded) const;
  std::unique_ptr<InterState> state_;
  std::unique_ptr<LatticeFit> fit_;
  std::int64_t dead_zone_ = 0;
};

}  // namespace tempomesh::codec
