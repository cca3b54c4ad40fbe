// Object File Format (OFF, with the C/N/ST variants) reader and writer.
#include "tempomesh/core/error.h"
#include "tempomesh/io/detail/formats.h"

#include <fmt/format.h>

#include <cmath>

namespace tempomesh::detail {
namespace {

/// Splits OFF text into whitespace-separated tokens, line by line, skipping comments.
class Tokens {
 public:
  Tokens(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  /// Next token on any line; empty at end of file.
  std::string_view next() {
    for (;;) {
      while (pos_ < text_.size() && is_space(text_[pos_])) {
        if (text_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ < text_.size() && text_[pos_] == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
        continue;
      }
      break;
    }
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '#') ++pos_;
    return text_.substr(b, pos_ - b);
  }
  /// Skips the rest of the current line (face colours and the like).
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  double number(const char* what) {
    const std::string_view t = next();
    if (t.empty()) fail(fmt::format("unexpected end of file reading {}", what));
    double v = 0.0;
    if (parse_number(t, &v) != t.size()) fail(fmt::format("bad {} '{}'", what, std::string(t)));
    if (!std::isfinite(v)) fail(fmt::format("non-finite {}", what));
    return v;
  }
  long long integer(const char* what) {
    const std::string_view t = next();
    if (t.empty()) fail(fmt::format("unexpected end of file reading {}", what));
    long long v = 0;
    if (parse_integer(t, &v) != t.size()) fail(fmt::format("bad {} '{}'", what, std::string(t)));
    return v;
  }
  [[nodiscard]] std::size_t remaining() const { return text_.size() - pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(fmt::format("{}: line {}: {}", file_, line_, what));
  }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

}  // namespace

Mesh read_off(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string text = read_file(path);
  Tokens in(text, path.string());
  std::string head(in.next());
  // [ST][C][N][4][n]OFF; only 3-D ASCII variants are supported.
  bool st = false, color = false, normal = false;
  std::size_t i = 0;
  if (head.compare(i, 2, "ST") == 0) {
    st = true;
    i += 2;
  }
  if (i < head.size() && head[i] == 'C') {
    color = true;
    ++i;
  }
  if (i < head.size() && head[i] == 'N') {
    normal = true;
    ++i;
  }
  if (head.substr(i) != "OFF") in.fail(fmt::format("not an OFF file (header '{}')", head));
  const long long nv = in.integer("vertex count");
  const long long nf = in.integer("face count");
  in.integer("edge count");
  if (nv <= 0 || nf <= 0) in.fail(fmt::format("bad counts: {} vertices, {} faces", nv, nf));
  // Each vertex needs at least 6 characters of text, each face 8.
  if (static_cast<std::size_t>(nv) > in.remaining() / 6 ||
      static_cast<std::size_t>(nf) > in.remaining() / 8) {
    in.fail(fmt::format("header claims {} vertices and {} faces, more than the file holds", nv, nf));
  }
  Mesh mesh;
  mesh.positions.resize(static_cast<std::size_t>(nv));
  if (normal && options.read_normals) mesh.normals.resize(mesh.positions.size());
  if (color) mesh.colors.resize(mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int k = 0; k < 3; ++k) mesh.positions[v][k] = in.number("coordinate");
    if (normal) {
      Vec3 n;
      for (int k = 0; k < 3; ++k) n[k] = in.number("normal");
      if (!mesh.normals.empty()) mesh.normals[v] = n;
    }
    if (color) {
      double c[4];
      for (double& x : c) x = in.number("colour");
      const double scale = (c[0] <= 1.0 && c[1] <= 1.0 && c[2] <= 1.0) ? 255.0 : 1.0;
      for (int k = 0; k < 3; ++k) {
        mesh.colors[v][k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k] * scale, 0.0, 255.0)));
      }
    }
    if (st) {
      in.number("texture coordinate");
      in.number("texture coordinate");
    }
  }
  mesh.faces.reserve(static_cast<std::size_t>(nf));
  std::vector<std::uint32_t> poly;
  for (long long f = 0; f < nf; ++f) {
    const long long n = in.integer("face size");
    if (n < 3) in.fail(fmt::format("face {} has {} vertices, at least 3 needed", f, n));
    if (static_cast<std::size_t>(n) > in.remaining()) in.fail(fmt::format("face {} is truncated", f));
    poly.clear();
    for (long long k = 0; k < n; ++k) {
      const long long idx = in.integer("vertex index");
      if (idx < 0 || idx >= nv) {
        in.fail(fmt::format("face {}: vertex index {} out of range (have {})", f, idx, nv));
      }
      poly.push_back(static_cast<std::uint32_t>(idx));
    }
    in.skip_line();  // optional face colour
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
  }
  if (!mesh.normals.empty()) mesh.normal_faces = mesh.faces;
  return mesh;
}

std::string format_off(const Mesh& mesh, const WriteOptions& options) {
  std::string out = fmt::format("OFF\n{} {} 0\n", mesh.positions.size(), mesh.faces.size());
  out.reserve(out.size() + mesh.positions.size() * 36 + mesh.faces.size() * 24);
  const int decimals = decimals_for(options.position_resolution);
  for (const Vec3& p : mesh.positions) append_line(out, "", p, decimals);
  for (const Tri& t : mesh.faces) out += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
  return out;
}

}  // namespace tempomesh::detail
