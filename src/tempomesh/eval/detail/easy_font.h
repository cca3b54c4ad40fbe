// Text as axis-aligned rectangles (stb_easy_font), for the PNG plots (internal).
#pragma once

#include <string>
#include <vector>

namespace tempomesh::detail {

struct TextRect {
  float x0, y0, x1, y1;  ///< In font units: a capital letter is about 7 high, a glyph 6 wide.
};

/// The rectangles that draw `text` with its top-left corner at (0, 0).
std::vector<TextRect> text_rects(const std::string& text);
/// Width of `text` in font units.
float text_width(const std::string& text);

}  // namespace tempomesh::detail
