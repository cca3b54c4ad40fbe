#include "tempomesh/codec/inter_coder.h"

#include "tempomesh/codec/detail/inter_state.h"
#include "tempomesh/core/error.h"

#include <string>

namespace tempomesh::codec {

InterDecoder::InterDecoder(const QuantizedKey& key) : state_(std::make_unique<InterState>(key)) {}
InterDecoder::~InterDecoder() = default;
InterDecoder::InterDecoder(InterDecoder&&) noexcept = default;
InterDecoder& InterDecoder::operator=(InterDecoder&&) noexcept = default;

const std::vector<IVec3>& InterDecoder::current() const { return state_->prev; }

const std::vector<IVec3>& InterDecoder::decode(const std::uint8_t* data, std::size_t size,
                                               const std::string& what) {
  InterState& s = *state_;
  if (size < 1) throw DecodeError(what + ": empty frame block");
  const int predictor = data[0];
  if (predictor > 1) throw DecodeError(what + ": unknown predictor " + std::to_string(predictor));
  Coder<false> c(data + 1, size - 1);
  InterModels models;
  const std::int64_t lim = kMaxLatticeValue / s.lattice_unit;
  bool changed = false;
  for (IVec3& corner : s.corner_motion)
    for (std::size_t a = 0; a < 3; ++a) {
      std::int64_t d = 0;
      if (!models.lattice[a].decode(c.rc, d))
        throw DecodeError(what + ": lattice motion out of range (damaged)");
      const std::int64_t value = corner[a] + d;
      if (value < -lim || value > lim) throw DecodeError(what + ": lattice motion out of range (damaged)");
      corner[a] = static_cast<std::int32_t>(value);
      changed = changed || d != 0;
    }
  if (c.rc.overrun()) throw DecodeError(what + ": truncated frame block");
  if (changed) s.blend_lattice(s.corner_motion);  // else vertex_motion already holds this motion's blend
  s.next.resize(s.prev.size());
  s.moved.resize(s.prev.size());
  s.residual.resize(s.prev.size());
  if (!inter_pass<false>(c, models, predictor, s.quant, 0, s.nbr_start, s.nbrs, s.prev, s.vertex_motion,
                         nullptr, s.next, s.moved, s.residual, s.dev))
    throw DecodeError(what + ": residual out of range (damaged)");
  if (c.rc.overrun()) throw DecodeError(what + ": truncated frame block");
  s.prev.swap(s.next);
  return s.prev;
}

}  // namespace tempomesh::codec
