// SHA-256 (FIPS 180-4), for the hashes a packaged stream's manifest gives each
// segment file (a player or CDN checks what it fetched).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace tempomesh {

/// Incremental SHA-256: `update` with the bytes in order, then `digest`.
class Sha256 {
 public:
  Sha256();
  void update(const std::uint8_t* data, std::size_t size);
  /// The 32-byte digest; the hasher is then spent (a new one starts over).
  [[nodiscard]] std::array<std::uint8_t, 32> digest();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;  // bytes hashed
};

/// The SHA-256 of `size` bytes as 64 lower-case hex digits.
std::string sha256_hex(const std::uint8_t* data, std::size_t size);

}  // namespace tempomesh
