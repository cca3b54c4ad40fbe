// Wavefront OBJ (+ MTL) reader and writer.
//
// The reader is a single pass over the file held in memory, with
// std::from_chars for numbers: a 5 MB capture frame parses in a few tens of
// milliseconds (bench/io_bench.cpp compares it with tinyobjloader).
#include "tempomesh/core/error.h"
#include "tempomesh/core/log.h"
#include "tempomesh/io/detail/formats.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <set>
#include <string_view>

namespace tempomesh::detail {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view skip_space(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  return s.substr(i);
}

std::string_view trim(std::string_view s) {
  s = skip_space(s);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Reads the lines of a text buffer, tracking the 1-based line number.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  bool next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    *line = text_.substr(pos_, stop - pos_);
    pos_ = stop + 1;
    ++line_;
    return true;
  }
  [[nodiscard]] std::size_t line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

/// Where in the file a statement is; formatted only when an error is reported.
struct Where {
  const std::string& file;
  std::size_t line;
};

}  // namespace
}  // namespace tempomesh::detail

template <>
struct fmt::formatter<tempomesh::detail::Where> : fmt::formatter<std::string_view> {
  auto format(const tempomesh::detail::Where& w, fmt::format_context& ctx) const {
    return fmt::format_to(ctx.out(), "{}: line {}", w.file, w.line);
  }
};

namespace tempomesh::detail {
namespace {

/// Parses up to `max` numbers separated by spaces; returns how many were read.
int parse_numbers(std::string_view s, double* out, int max, const Where& where) {
  int n = 0;
  s = skip_space(s);
  while (!s.empty() && n < max) {
    const std::size_t used = parse_number(s, &out[n]);
    if (used == 0) {
      throw IoError(fmt::format("{}: expected a number, found '{}'", where,
                                std::string(s.substr(0, s.find_first_of(" \t\r")))));
    }
    if (!std::isfinite(out[n])) throw IoError(fmt::format("{}: non-finite number", where));
    ++n;
    s = skip_space(s.substr(used));
  }
  return n;
}

/// Resolves a 1-based or negative (relative) OBJ index against `count` defined elements.
std::uint32_t resolve_index(long long i, std::size_t count, const char* what, const Where& where) {
  long long r = i > 0 ? i - 1 : static_cast<long long>(count) + i;
  if (i == 0 || r < 0 || r >= static_cast<long long>(count)) {
    throw IoError(fmt::format("{}: {} index {} out of range ({} defined so far)", where, what, i, count));
  }
  return static_cast<std::uint32_t>(r);
}

/// The base-colour textures (`map_Kd`) of an MTL file's materials, by name, and the first one.
struct MtlTextures {
  std::map<std::string, std::string> by_name;
  std::string first;
  /// Material `name`'s texture; with no name, the file's first (empty when absent).
  [[nodiscard]] std::string of(const std::string& name) const {
    if (name.empty()) return first;
    const auto it = by_name.find(name);
    return it == by_name.end() ? std::string() : it->second;
  }
};

MtlTextures mtl_textures(const std::filesystem::path& mtl_path) {
  MtlTextures out;
  std::error_code ec;
  if (!std::filesystem::exists(mtl_path, ec)) return out;
  const std::string text = read_file(mtl_path, kMaxMtlBytes);
  LineCursor lines(text);
  std::string_view line;
  std::string current;
  while (lines.next(&line)) {
    line = trim(line);
    if (line.starts_with("newmtl")) {
      current = std::string(trim(line.substr(6)));
    } else if (line.starts_with("map_Kd")) {
      // Options (-s 1 1 1, -bm 2, ...) may precede the file name; the name is last.
      std::string_view rest = trim(line.substr(6));
      const std::size_t sp = rest.find_last_of(" \t");
      const std::string file(sp == std::string_view::npos ? rest : rest.substr(sp + 1));
      std::string resolved = (mtl_path.parent_path() / file).lexically_normal().string();
      if (out.first.empty()) out.first = resolved;
      out.by_name.emplace(current, std::move(resolved));  // the first map_Kd of a material counts
    }
  }
  return out;
}

}  // namespace

Mesh read_obj(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string text = read_file(path);
  const std::string file = path.string();
  Mesh mesh;
  std::string mtllib;
  // The materials the faces name (the first is the mesh's; a few are enough to tell one from several).
  constexpr std::size_t kMaxMaterialsNamed = 256;
  std::set<std::string> materials;
  LineCursor lines(text);
  std::string_view line;
  bool any_face_uv = false;
  bool any_face_without_uv = false;
  std::vector<std::uint32_t> pv, pt, pn;  // one polygon's corners
  auto where = [&] { return Where{file, lines.line()}; };

  while (lines.next(&line)) {
    line = skip_space(line);
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == 'v' && line.size() > 1 && is_space(line[1])) {
      double c[7];
      const int n = parse_numbers(line.substr(2), c, 7, where());
      if (n < 3) throw IoError(fmt::format("{}: vertex has {} coordinates, expected 3", where(), n));
      mesh.positions.emplace_back(c[0], c[1], c[2]);
      if (n >= 6) {
        auto to8 = [](double x) {
          return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255.0));
        };
        if (mesh.colors.size() + 1 < mesh.positions.size())
          mesh.colors.resize(mesh.positions.size() - 1, Rgb{200, 200, 200});
        mesh.colors.push_back({to8(c[3]), to8(c[4]), to8(c[5])});
      }
    } else if (line.starts_with("vt") && line.size() > 2 && is_space(line[2])) {
      double c[3];
      const int n = parse_numbers(line.substr(3), c, 3, where());
      if (n < 2) throw IoError(fmt::format("{}: texture coordinate has {} values, expected 2", where(), n));
      mesh.uvs.emplace_back(c[0], c[1]);
    } else if (line.starts_with("vn") && line.size() > 2 && is_space(line[2])) {
      double c[3];
      const int n = parse_numbers(line.substr(3), c, 3, where());
      if (n < 3) throw IoError(fmt::format("{}: normal has {} values, expected 3", where(), n));
      if (options.read_normals) mesh.normals.emplace_back(c[0], c[1], c[2]);
    } else if (line[0] == 'f' && line.size() > 1 && is_space(line[1])) {
      pv.clear();
      pt.clear();
      pn.clear();
      std::string_view s = skip_space(line.substr(2));
      while (!s.empty()) {
        long long iv = 0, it = 0, in = 0;
        std::size_t used = parse_integer(s, &iv);
        if (used == 0) {
          throw IoError(fmt::format("{}: bad face corner '{}'", where(),
                                    std::string(s.substr(0, s.find_first_of(" \t\r")))));
        }
        pv.push_back(resolve_index(iv, mesh.positions.size(), "vertex", where()));
        s = s.substr(used);
        bool has_t = false, has_n = false;
        if (!s.empty() && s[0] == '/') {
          s = s.substr(1);
          if (!s.empty() && s[0] != '/') {
            used = parse_integer(s, &it);
            if (used == 0) throw IoError(fmt::format("{}: bad texture index in face", where()));
            s = s.substr(used);
            has_t = true;
          }
          if (!s.empty() && s[0] == '/') {
            s = s.substr(1);
            used = parse_integer(s, &in);
            if (used == 0) throw IoError(fmt::format("{}: bad normal index in face", where()));
            s = s.substr(used);
            has_n = true;
          }
        }
        if (!s.empty() && !is_space(s[0])) {
          throw IoError(fmt::format("{}: bad face corner (unexpected '{}')", where(), s[0]));
        }
        if (has_t) pt.push_back(resolve_index(it, mesh.uvs.size(), "texture", where()));
        if (has_n && options.read_normals) {
          pn.push_back(resolve_index(in, mesh.normals.size(), "normal", where()));
        }
        s = skip_space(s);
      }
      if (pv.size() < 3) {
        throw IoError(fmt::format("{}: face has {} vertices, at least 3 needed", where(), pv.size()));
      }
      const bool face_uv = pt.size() == pv.size();
      if (!pt.empty() && !face_uv) {
        throw IoError(fmt::format("{}: face gives texture indices for some corners only", where()));
      }
      (face_uv ? any_face_uv : any_face_without_uv) = true;
      if (any_face_uv && any_face_without_uv) {
        throw IoError(fmt::format("{}: some faces have texture indices and others not", where()));
      }
      const bool face_n = pn.size() == pv.size();
      for (std::size_t k = 1; k + 1 < pv.size(); ++k) {
        mesh.faces.push_back({pv[0], pv[k], pv[k + 1]});
        if (face_uv) mesh.uv_faces.push_back({pt[0], pt[k], pt[k + 1]});
        if (face_n) mesh.normal_faces.push_back({pn[0], pn[k], pn[k + 1]});
      }
    } else if (line.starts_with("mtllib") && mtllib.empty()) {
      mtllib = std::string(trim(line.substr(6)));
    } else if (line.starts_with("usemtl")) {
      std::string name(trim(line.substr(6)));
      if (name.empty()) continue;  // a bare usemtl names nothing
      if (mesh.material_name.empty()) mesh.material_name = name;
      if (materials.size() < kMaxMaterialsNamed) materials.insert(std::move(name));
    }
    // o, g, s, l, p and other statements do not affect a triangle mesh.
  }
  if (!mesh.colors.empty()) mesh.colors.resize(mesh.positions.size(), Rgb{200, 200, 200});
  if (mesh.uv_faces.size() != mesh.faces.size()) {
    mesh.uvs.clear();
    mesh.uv_faces.clear();
  }
  if (mesh.normal_faces.size() != mesh.faces.size()) {
    mesh.normals.clear();
    mesh.normal_faces.clear();
  }
  if (!mtllib.empty()) {
    MtlTextures textures;
    try {
      textures = mtl_textures(path.parent_path() / mtllib);
    } catch (const IoError& e) {
      throw IoError(fmt::format("{}: mtllib {}: {}", file, mtllib, e.what()));
    }
    mesh.texture_path = textures.of(mesh.material_name);
    // One texture per mesh: say so when the faces use materials with different ones.
    std::set<std::string> distinct;
    for (const std::string& m : materials)
      if (const std::string t = textures.of(m); !t.empty()) distinct.insert(t);
    // Several textures, or one that is not the mesh's (its first material has none): faces lose theirs.
    if (distinct.size() > 1 || (distinct.size() == 1 && *distinct.begin() != mesh.texture_path))
      warn_once("obj-materials:" + path.parent_path().string(),  // once per folder: a sequence's frames
                fmt::format(
                    "{}: its faces use {} materials and {} texture{} between them; only the first "
                    "material's texture ({}) is kept, for every face (tempomesh reads one texture per mesh: "
                    "bake them into one atlas first)",
                    file, materials.size(), distinct.size(), distinct.size() == 1 ? "" : "s",
                    mesh.texture_path.empty() ? "none" : mesh.texture_path));
  }
  return mesh;
}

std::vector<FileContent> format_obj(const std::filesystem::path& path, const Mesh& mesh,
                                    const WriteOptions& options) {
  std::string out;
  out.reserve(mesh.positions.size() * 40 + mesh.faces.size() * 40);
  out += "# written by tempomesh\n";
  const bool uv = options.write_uvs && mesh.has_uvs();
  const bool nrm = options.write_normals && mesh.has_normals();
  const bool material = uv && !mesh.texture_path.empty();
  std::filesystem::path mtl_path = path;
  mtl_path.replace_extension(".mtl");
  const std::string material_name = mesh.material_name.empty() ? "material0" : mesh.material_name;
  if (material) out += fmt::format("mtllib {}\nusemtl {}\n", mtl_path.filename().string(), material_name);
  const int decimals = decimals_for(options.position_resolution);
  for (const Vec3& p : mesh.positions) append_line(out, "v", p, decimals);
  const int uv_decimals = decimals_for(options.uv_resolution);
  if (uv)
    for (const Vec2& t : mesh.uvs) append_line(out, "vt", t, uv_decimals);
  if (nrm)
    for (const Vec3& n : mesh.normals) append_line(out, "vn", n);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      out += std::to_string(mesh.faces[f][k] + 1);
      if (uv || nrm) {
        out += '/';
        if (uv) out += std::to_string(mesh.uv_faces[f][k] + 1);
        if (nrm) {
          out += '/';
          out += std::to_string(mesh.normal_faces[f][k] + 1);
        }
      }
    }
    out += '\n';
  }
  std::vector<FileContent> files;
  files.push_back({path, std::move(out)});
  if (!material) return files;
  // texture_path is relative to the working directory; the MTL names it
  // relative to its own folder so the output folder can be moved whole.
  std::error_code ec;
  const std::filesystem::path texture = std::filesystem::absolute(mesh.texture_path, ec);
  std::filesystem::path ref =
      std::filesystem::proximate(texture, std::filesystem::absolute(path, ec).parent_path(), ec);
  if (ec) ref = texture;
  files.push_back({mtl_path, fmt::format("# written by tempomesh\nnewmtl {}\nKa 1 1 1\nKd 1 1 1\n"
                                         "Ks 0 0 0\nd 1\nillum 1\nmap_Kd {}\n",
                                         material_name, ref.string())});
  return files;
}

}  // namespace tempomesh::detail
