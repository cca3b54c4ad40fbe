// The one code path both directions of the frame coders run: Coder<true>
// writes the value it is given, Coder<false> reads it into the same reference,
// so a traversal written once over a Coder<Encode> is mirrored by the decoder
// by construction. Private to the codec (not installed).
#pragma once

#include "tempomesh/codec/detail/entropy.h"

#include <cstddef>
#include <cstdint>
#include <limits>

namespace tempomesh::codec {

/// "No index" in the coders' tables.
inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// Rounded integer mean: s / k, halves away from zero (k > 0).
inline std::int64_t div_round(std::int64_t s, std::int64_t k) {
  return s >= 0 ? (s + k / 2) / k : -((-s + k / 2) / k);
}

template <bool Encode>
struct Coder;

template <>
struct Coder<true> {
  RangeEncoder rc;
  template <int B>
  void symbol(SymbolModel<B>& m, unsigned& s) {
    m.encode(rc, s);
  }
  void bit(BitModel& m, unsigned& b) { rc.bit(m, b); }
  void uint(UintModel& m, std::uint32_t& v) { m.encode(rc, v); }
  bool sint(IntModel& m, std::int64_t& v) {
    m.encode(rc, v);
    return true;
  }
};

template <>
struct Coder<false> {
  RangeDecoder rc;
  Coder(const std::uint8_t* d, std::size_t n) : rc(d, n) {}
  template <int B>
  void symbol(SymbolModel<B>& m, unsigned& s) {
    s = m.decode(rc);
  }
  void bit(BitModel& m, unsigned& b) { b = rc.bit(m); }
  void uint(UintModel& m, std::uint32_t& v) { v = m.decode(rc); }
  bool sint(IntModel& m, std::int64_t& v) { return m.decode(rc, v); }
};

}  // namespace tempomesh::codec
