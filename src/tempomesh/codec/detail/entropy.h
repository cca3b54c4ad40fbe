// Entropy coding for the .tmv bitstream: an adaptive binary range coder (the
// LZMA design: 11-bit probabilities, carry propagation through a byte cache)
// and the integer and symbol codes built on it. Header-only so that a decoder
// build needs nothing else; every operation is integer arithmetic, so any
// port (the browser decoder) reproduces it bit for bit.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tempomesh::codec {

/// One adaptive binary probability: P(bit = 0) in units of 1/2048.
struct BitModel {
  std::uint16_t p = 1024;
};

inline constexpr int kProbBits = 11;
inline constexpr std::uint32_t kProbOne = 1u << kProbBits;
inline constexpr int kAdaptShift = 5;
inline constexpr std::uint32_t kTop = 1u << 24;

/// The smallest cost of one binary decision is -log2(2017/2048) = 0.022 bits
/// (the probability never leaves [31, 2017]), so a chunk of B bytes holds at
/// most 8 B / 0.022 < 364 B decisions. Decoders bound counts with this before
/// allocating.
inline constexpr std::uint64_t kMaxDecisionsPerByte = 364;

class RangeEncoder {
 public:
  void bit(BitModel& m, unsigned b) {
    const std::uint32_t bound = (range_ >> kProbBits) * m.p;
    if (b == 0) {
      range_ = bound;
      m.p = static_cast<std::uint16_t>(m.p + ((kProbOne - m.p) >> kAdaptShift));
    } else {
      low_ += bound;
      range_ -= bound;
      m.p = static_cast<std::uint16_t>(m.p - (m.p >> kAdaptShift));
    }
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }

  /// `count` (<= 32) bits of `value`, most significant first, each with probability 1/2.
  void direct(std::uint32_t value, int count) {
    for (int i = count - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1u) low_ += range_;
      while (range_ < kTop) {
        range_ <<= 8;
        shift_low();
      }
    }
  }

  /// Flushes and returns the coded bytes; the encoder is reset.
  std::vector<std::uint8_t> finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    std::vector<std::uint8_t> out;
    out.swap(out_);
    *this = RangeEncoder{};
    return out;
  }

  [[nodiscard]] std::size_t bytes_so_far() const { return out_.size() + cache_size_ + 4; }

 private:
  void shift_low() {
    if (static_cast<std::uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const auto carry = static_cast<std::uint8_t>(low_ >> 32);
      std::uint8_t temp = cache_;
      do {
        out_.push_back(static_cast<std::uint8_t>(temp + carry));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<std::uint8_t>(static_cast<std::uint32_t>(low_) >> 24);
    }
    ++cache_size_;
    low_ = static_cast<std::uint32_t>(low_) << 8;
  }

  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint8_t cache_ = 0;
  std::uint64_t cache_size_ = 1;
  std::vector<std::uint8_t> out_;
};

/// Decodes what `RangeEncoder` wrote. Reading past the end yields zero bytes
/// and sets `overrun()`; callers check it (and their own limits) and report
/// damage instead of trusting what follows.
class RangeDecoder {
 public:
  RangeDecoder(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next();
  }

  [[gnu::always_inline]] unsigned bit(BitModel& m) {
    const std::uint32_t bound = (range_ >> kProbBits) * m.p;
    unsigned b;
    if (code_ < bound) {
      range_ = bound;
      m.p = static_cast<std::uint16_t>(m.p + ((kProbOne - m.p) >> kAdaptShift));
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      m.p = static_cast<std::uint16_t>(m.p - (m.p >> kAdaptShift));
      b = 1;
    }
    // One decision leaves range >= (2^24 >> 11) * 31 > 2^16: one byte restores it.
    if (range_ < kTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
    return b;
  }

  std::uint32_t direct(int count) {
    std::uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      unsigned b = 0;
      if (code_ >= range_) {
        code_ -= range_;
        b = 1;
      }
      v = (v << 1) | b;
      while (range_ < kTop) {
        range_ <<= 8;
        code_ = (code_ << 8) | next();
      }
    }
    return v;
  }

  /// True once the decoder wanted more bytes than the chunk has.
  [[nodiscard]] bool overrun() const { return pos_ > size_; }
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  std::uint32_t next() {
    if (pos_ < size_) return data_[pos_++];
    ++pos_;
    return 0;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::uint32_t code_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
};

/// A symbol of an alphabet of 2^Bits letters, coded as a binary tree of
/// adaptive decisions.
template <int Bits>
struct SymbolModel {
  std::array<BitModel, (1u << Bits)> tree{};

  void encode(RangeEncoder& rc, unsigned s) {
    unsigned node = 1;
    for (int i = Bits - 1; i >= 0; --i) {
      const unsigned b = (s >> i) & 1u;
      rc.bit(tree[node], b);
      node = (node << 1) | b;
    }
  }
  unsigned decode(RangeDecoder& rc) {
    unsigned node = 1;
    for (int i = 0; i < Bits; ++i) node = (node << 1) | rc.bit(tree[node]);
    return node - (1u << Bits);
  }
};

/// Signed integers: a zero flag, a sign, then the magnitude in Elias-gamma
/// form with an adaptive unary length (one model per length step) and
/// adaptive leading mantissa bits. Magnitudes up to 2^31 - 1.
struct IntModel {
  static constexpr int kMaxLength = 32;
  BitModel zero, sign;
  std::array<BitModel, kMaxLength> length{};
  std::array<std::array<BitModel, 4>, kMaxLength> mantissa{};  // the top two bits after the leading one

  void encode(RangeEncoder& rc, std::int64_t v) {
    rc.bit(zero, v == 0 ? 0u : 1u);
    if (v == 0) return;
    rc.bit(sign, v < 0 ? 1u : 0u);
    const auto mag = static_cast<std::uint32_t>(v < 0 ? -v : v);  // >= 1
    int len = 0;
    while ((mag >> (len + 1)) != 0) ++len;  // mag in [2^len, 2^(len+1))
    for (int i = 0; i < len; ++i) rc.bit(length[static_cast<std::size_t>(i)], 1);
    if (len < kMaxLength - 1) rc.bit(length[static_cast<std::size_t>(len)], 0);
    // Mantissa: the len bits below the leading one; the first two adaptive.
    unsigned node = 1;
    int i = len - 1;
    for (; i >= 0 && i >= len - 2; --i) {
      const unsigned b = (mag >> i) & 1u;
      rc.bit(mantissa[static_cast<std::size_t>(len)][node], b);
      node = (node << 1) | b;
    }
    if (i >= 0) rc.direct(mag & ((1u << (i + 1)) - 1u), i + 1);
  }

  /// Returns false on a length beyond the limit (damaged data).
  bool decode(RangeDecoder& rc, std::int64_t& v) {
    v = 0;
    if (rc.bit(zero) == 0) return true;
    const bool negative = rc.bit(sign) != 0;
    int len = 0;
    while (len < kMaxLength - 1 && rc.bit(length[static_cast<std::size_t>(len)]) != 0) ++len;
    if (len > 30) return false;
    std::uint32_t mag = 1;
    unsigned node = 1;
    int i = len - 1;
    for (; i >= 0 && i >= len - 2; --i) {
      const unsigned b = rc.bit(mantissa[static_cast<std::size_t>(len)][node]);
      node = (node << 1) | b;
      mag = (mag << 1) | b;
    }
    if (i >= 0) mag = (mag << (i + 1)) | rc.direct(i + 1);
    v = negative ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
    return true;
  }
};

/// Unsigned integers below 2^32 without adaptation of the value itself: the bit
/// length in 5 adaptive bits, then the bits. For counts and explicit indices.
struct UintModel {
  SymbolModel<5> length;
  void encode(RangeEncoder& rc, std::uint32_t v) {
    int len = 0;
    while (len < 32 && (v >> len) != 0) ++len;  // v < 2^len
    if (len == 32) len = 31, v = 0x7FFFFFFFu;   // never reached by the coders (counts are bounded)
    length.encode(rc, static_cast<unsigned>(len));
    if (len > 1) rc.direct(v & ((1u << (len - 1)) - 1u), len - 1);
  }
  std::uint32_t decode(RangeDecoder& rc) {
    const unsigned len = length.decode(rc);
    if (len == 0) return 0;
    if (len == 1) return 1;
    return (1u << (len - 1)) | rc.direct(static_cast<int>(len - 1));
  }
};

}  // namespace tempomesh::codec
