// Little-endian byte writing and checked reading for the .tmv container, and
// the CRC-32 of its segments. Every read checks the bytes left first.
// Private to the codec (not installed).
#pragma once

#include "tempomesh/core/error.h"

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace tempomesh {

namespace codec {

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    put(bits, 8);
  }
  void bytes(const std::uint8_t* data, std::size_t size) { out_.insert(out_.end(), data, data + size); }
  void bytes(const std::vector<std::uint8_t>& data) { bytes(data.data(), data.size()); }
  /// A string as a u16 length and its bytes (at most 65535).
  void str(const std::string& s) {
    const std::size_t n = s.size() < 65535 ? s.size() : 65535;
    u16(static_cast<std::uint16_t>(n));
    bytes(reinterpret_cast<const std::uint8_t*>(s.data()), n);
  }
  /// Overwrites 4 bytes at `offset` (a size patched in once known).
  void patch_u32(std::size_t offset, std::uint32_t v) {
    for (int i = 0; i < 4; ++i)
      out_[offset + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  [[nodiscard]] std::size_t size() const { return out_.size(); }
  [[nodiscard]] const std::vector<std::uint8_t>& data() const { return out_; }
  std::vector<std::uint8_t> take() { return std::move(out_); }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t> out_;
};

/// Reads a byte range; every read checks the bytes left and throws
/// `DecodeError("<what>: ...")` when they are too few.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size, std::string what)
      : data_(data), size_(size), what_(std::move(what)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::uint64_t u64() { return get(8); }
  double f64() {
    const std::uint64_t bits = get(8);
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  std::string str() {
    const std::size_t n = u16();
    need(n);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return s;
  }
  /// A view of the next `n` bytes, which are skipped.
  const std::uint8_t* view(std::size_t n) {
    need(n);
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  [[nodiscard]] std::size_t left() const { return size_ - pos_; }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[noreturn]] void fail(const std::string& problem) const { throw DecodeError(what_ + ": " + problem); }

 private:
  void need(std::size_t n) const {
    if (n > size_ - pos_)
      fail("truncated (" + std::to_string(n) + " bytes needed at offset " + std::to_string(pos_) + ", " +
           std::to_string(size_ - pos_) + " left)");
  }
  std::uint64_t get(int n) {
    need(static_cast<std::size_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(data_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::string what_;
};

/// CRC-32 (IEEE 802.3, reflected, as zlib's crc32).
inline std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

}  // namespace codec
}  // namespace tempomesh
