// The texture track's codec ids (docs/FORMAT.md, "Texture track"): the values a stream's texture
// block and a package's manifest name, defined here alone. The video stage (video/video.h) codes
// them; the web player reads the ids through the WebAssembly decoder (web/wasm), never its own
// copy; tests/web/wasm_decoder_test.mjs checks the JavaScript side against `texture_codec_name`.
#pragma once

#include <cstdint>
#include <string_view>

namespace tempomesh {

inline constexpr std::uint32_t kTextureCodecAv1 = 1, kTextureCodecVp9 = 2;

/// "av1" or "vp9" for a codec id; empty for any other.
constexpr std::string_view texture_codec_name(std::uint32_t id) {
  return id == kTextureCodecAv1 ? "av1" : id == kTextureCodecVp9 ? "vp9" : "";
}

/// The id of the codec named `name` ("av1", "vp9"); 0 for any other name.
constexpr std::uint32_t texture_codec_id(std::string_view name) {
  return name == "av1" ? kTextureCodecAv1 : name == "vp9" ? kTextureCodecVp9 : 0;
}

}  // namespace tempomesh
