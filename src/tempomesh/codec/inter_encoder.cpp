#include "tempomesh/codec/inter_coder.h"

#include "tempomesh/codec/detail/inter_state.h"
#include "tempomesh/codec/detail/lattice_fit.h"
#include "tempomesh/core/error.h"

#include <algorithm>

namespace tempomesh::codec {

InterEncoder::InterEncoder(const QuantizedKey& key)
    : state_(std::make_unique<InterState>(key)), dead_zone_(key.residual_step / 2) {}
InterEncoder::~InterEncoder() = default;
InterEncoder::InterEncoder(InterEncoder&&) noexcept = default;
InterEncoder& InterEncoder::operator=(InterEncoder&&) noexcept = default;

const std::vector<IVec3>& InterEncoder::current() const { return state_->prev; }

std::vector<std::uint8_t> InterEncoder::encode_predictor(const std::vector<IVec3>& positions, int predictor,
                                                         const std::vector<IVec3>& corners,
                                                         std::vector<std::uint8_t>& moved,
                                                         std::vector<IVec3>& decoded) const {
  const InterState& s = *state_;
  Coder<true> c;
  InterModels models;
  for (std::size_t i = 0; i < corners.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a)
      models.lattice[a].encode(c.rc, std::int64_t{corners[i][a]} - s.corner_motion[i][a]);
  decoded.assign(s.prev.size(), IVec3{});
  moved.assign(s.prev.size(), 0);
  std::vector<IVec3> residual(s.prev.size(), IVec3{}), dev;
  if (!inter_pass<true>(c, models, predictor, s.quant, dead_zone_, s.nbr_start, s.nbrs, s.prev,
                        s.vertex_motion, &positions, decoded, moved, residual, dev))
    throw Error("inter frame coder: position out of range");
  return c.rc.finish();
}

std::vector<std::uint8_t> InterEncoder::encode(const std::vector<IVec3>& positions, InterStats* stats) {
  InterState& s = *state_;
  if (positions.size() != s.prev.size())
    throw Error("inter frame coder: vertex count differs from the key's");
  // Candidates: the lattice fitted to this frame's motion, the last frame's
  // lattice motion kept (constant velocity), no motion; each with both
  // predictors. The cheapest wins.
  std::vector<std::vector<IVec3>> lattices;
  if (!s.corner_pos.empty()) {
    if (!fit_) fit_ = std::make_unique<LatticeFit>(s);
    lattices.push_back(fit_->fit(s, positions));
    lattices.push_back(s.corner_motion);
    lattices.emplace_back(s.corner_motion.size(), IVec3{});
  } else {
    lattices.emplace_back();
  }
  std::vector<std::uint8_t> best, bytes, moved, best_moved;
  std::vector<IVec3> decoded, best_decoded, best_lattice;
  int best_predictor = 0;
  for (const auto& corners : lattices) {
    s.blend_lattice(corners);
    for (int predictor = 0; predictor < 2; ++predictor) {
      bytes = encode_predictor(positions, predictor, corners, moved, decoded);
      if (best.empty() || bytes.size() < best.size()) {
        best.swap(bytes);
        best_moved.swap(moved);
        best_decoded.swap(decoded);
        best_lattice = corners;
        best_predictor = predictor;
      }
    }
  }
  if (stats) {
    stats->predictor = best_predictor;
    stats->residual_vertices = static_cast<std::size_t>(std::count(best_moved.begin(), best_moved.end(), 1));
    std::size_t faces = 0;
    for (const Tri& t : s.faces) faces += (best_moved[t[0]] | best_moved[t[1]] | best_moved[t[2]]) ? 1 : 0;
    stats->residual_faces = faces;
  }
  std::vector<std::uint8_t> out;
  out.reserve(best.size() + 1);
  out.push_back(static_cast<std::uint8_t>(best_predictor));
  out.insert(out.end(), best.begin(), best.end());
  s.corner_motion = std::move(best_lattice);
  s.prev = std::move(best_decoded);
  return out;
}

}  // namespace tempomesh::codec
