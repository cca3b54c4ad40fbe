// The one translation unit that compiles stb_easy_font (public domain).
#include "tempomesh/eval/detail/easy_font.h"

#include <stb_easy_font.h>

namespace tempomesh::detail {

std::vector<TextRect> text_rects(const std::string& text) {
  // Each quad is 64 bytes; a glyph has at most a dozen segments.
  std::vector<char> buf(text.size() * 64 * 16 + 64);
  std::string copy = text;
  unsigned char color[4] = {0, 0, 0, 255};
  const int quads = stb_easy_font_print(0, 0, copy.data(), color, buf.data(), static_cast<int>(buf.size()));
  std::vector<TextRect> out;
  out.reserve(static_cast<std::size_t>(quads));
  const float* v = reinterpret_cast<const float*>(buf.data());
  for (int q = 0; q < quads; ++q) {
    // Each vertex is x, y, z and 4 colour bytes (16 bytes); a quad is 4 vertices.
    const float* p = v + static_cast<std::ptrdiff_t>(q) * 16;
    out.push_back({p[0], p[1], p[8], p[9]});
  }
  return out;
}

float text_width(const std::string& text) {
  std::string copy = text;
  return static_cast<float>(stb_easy_font_width(copy.data()));
}

}  // namespace tempomesh::detail
