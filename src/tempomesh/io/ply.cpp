// Stanford PLY reader (ASCII and binary, both byte orders) and binary writer.
//
// Every element count from the header is checked against the bytes left in
// the file before anything is allocated, so a lying header fails cleanly.
#include "tempomesh/core/error.h"
#include "tempomesh/io/detail/formats.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace tempomesh::detail {
namespace {

enum class Type : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

std::optional<Type> parse_type(const std::string& s) {
  static const std::unordered_map<std::string, Type> types = {
      {"char", Type::i8},   {"int8", Type::i8},     {"uchar", Type::u8},   {"uint8", Type::u8},
      {"short", Type::i16}, {"int16", Type::i16},   {"ushort", Type::u16}, {"uint16", Type::u16},
      {"int", Type::i32},   {"int32", Type::i32},   {"uint", Type::u32},   {"uint32", Type::u32},
      {"float", Type::f32}, {"float32", Type::f32}, {"double", Type::f64}, {"float64", Type::f64}};
  const auto it = types.find(s);
  if (it == types.end()) return std::nullopt;
  return it->second;
}

std::size_t type_size(Type t) {
  switch (t) {
    case Type::i8:
    case Type::u8:
      return 1;
    case Type::i16:
    case Type::u16:
      return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32:
      return 4;
    case Type::f64:
      return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::f32;
  bool is_list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
};

enum class Format { ascii, binary_le, binary_be };

/// Reads values from the body of a PLY file, ASCII or binary.
class BodyReader {
 public:
  BodyReader(std::string_view body, Format format, std::string file)
      : body_(body), format_(format), file_(std::move(file)) {}

  void set_context(const Element* e, std::size_t index) {
    element_ = e;
    index_ = index;
  }
  [[nodiscard]] std::size_t remaining() const { return body_.size() - pos_; }

  /// A list's length, read as `t`: a whole number no larger than the bytes
  /// left (every value takes at least one). An ASCII count is not bounded by
  /// its declared type ("uchar" may say 4e102), so it is checked as read,
  /// before it becomes a size (found by fuzzing).
  std::size_t read_list_length(Type t) {
    const double n = read(t);
    if (!(n >= 0) || n != std::floor(n)) fail("bad list length");
    if (n > static_cast<double>(remaining()))
      fail(fmt::format("file is truncated (list of {:.0f} values, {} bytes left)", n, remaining()));
    return static_cast<std::size_t>(n);
  }

  double read(Type t) {
    if (format_ == Format::ascii) return read_ascii(t);
    const std::size_t n = type_size(t);
    if (pos_ + n > body_.size()) fail("file is truncated");
    unsigned char b[8];
    std::memcpy(b, body_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == Format::binary_be) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case Type::i8:
        return static_cast<std::int8_t>(b[0]);
      case Type::u8:
        return b[0];
      case Type::i16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Type::u16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Type::i32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::u32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::f32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::f64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
    }
    return 0.0;
  }

  [[noreturn]] void fail(const std::string& what) const {
    if (element_) {
      throw IoError(fmt::format("{}: element '{}' {}: {}", file_, element_->name, index_, what));
    }
    throw IoError(fmt::format("{}: {}", file_, what));
  }

 private:
  double read_ascii(Type t) {
    while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
    if (pos_ >= body_.size()) fail("unexpected end of file (the header promises more data)");
    double v = 0.0;
    const std::size_t used = parse_number(body_.substr(pos_), &v);
    if (used == 0) fail("expected a number");
    pos_ += used;
    if (t != Type::f32 && t != Type::f64 && v != std::floor(v)) fail("expected an integer");
    return v;
  }

  std::string_view body_;
  std::size_t pos_ = 0;
  Format format_;
  std::string file_;
  const Element* element_ = nullptr;
  std::size_t index_ = 0;
};

int find_property(const Element& e, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      if (e.properties[i].name == name) return static_cast<int>(i);
    }
  }
  return -1;
}

/// Smallest number of body bytes one entry of `e` can take.
std::size_t min_entry_bytes(const Element& e, Format format) {
  std::size_t n = 0;
  for (const Property& p : e.properties) {
    if (format == Format::ascii)
      n += 2;  // a digit and a separator
    else
      n += p.is_list ? type_size(p.count_type) : type_size(p.type);
  }
  return n;
}

/// What a PLY header says.
struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  std::string texture_path;  ///< A TextureFile comment's, resolved beside the file.
};

Header read_header(const std::string& data, std::size_t header_end, const std::filesystem::path& path) {
  const std::string file = path.string();
  Header h;
  std::optional<Format> format;
  std::vector<Element>& elements = h.elements;
  std::istringstream header(data.substr(0, header_end));
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    auto bad = [&](const std::string& what) {
      return IoError(fmt::format("{}: header line {}: {}", file, line_no, what));
    };
    if (word == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii")
        format = Format::ascii;
      else if (f == "binary_little_endian")
        format = Format::binary_le;
      else if (f == "binary_big_endian")
        format = Format::binary_be;
      else
        throw bad("unknown format '" + f + "'");
    } else if (word == "element") {
      Element e;
      long long count = -1;
      ls >> e.name >> count;
      if (!ls || count < 0) throw bad("bad element line");
      e.count = static_cast<std::size_t>(count);
      elements.push_back(std::move(e));
    } else if (word == "property") {
      if (elements.empty()) throw bad("property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        const auto c = parse_type(ct);
        const auto i = parse_type(it);
        if (!c || !i) throw bad(fmt::format("unknown list types '{} {}'", ct, it));
        if (*c == Type::f32 || *c == Type::f64) throw bad("list count type must be an integer");
        p.is_list = true;
        p.count_type = *c;
        p.type = *i;
      } else {
        const auto ty = parse_type(t);
        if (!ty) throw bad("unknown property type '" + t + "'");
        p.type = *ty;
        ls >> p.name;
      }
      if (p.name.empty()) throw bad("property without a name");
      elements.back().properties.push_back(p);
    } else if (word == "comment") {
      std::string key, value;
      ls >> key;
      std::getline(ls, value);
      const auto b = value.find_first_not_of(" \t");
      if ((key == "TextureFile" || key == "texturefile") && b != std::string::npos) {
        std::string v = value.substr(b);
        while (!v.empty() && (v.back() == '\r' || v.back() == ' ')) v.pop_back();
        h.texture_path = (path.parent_path() / v).lexically_normal().string();
      }
    } else if (word == "ply" || word == "obj_info" || word.empty()) {
      // nothing to do
    } else {
      throw bad("unknown header keyword '" + word + "'");
    }
  }
  if (!format) throw IoError(fmt::format("{}: PLY header has no format line", file));
  h.format = *format;
  return h;
}

/// The vertex element: positions, and the normals, colours and UVs it has.
void read_vertices(BodyReader& in, const Element& e, const ReadOptions& options, Mesh& mesh) {
  const int ix = find_property(e, {"x"}), iy = find_property(e, {"y"}), iz = find_property(e, {"z"});
  if (ix < 0 || iy < 0 || iz < 0) in.fail("vertex element lacks x, y or z");
  const int inx = find_property(e, {"nx"}), iny = find_property(e, {"ny"}), inz = find_property(e, {"nz"});
  const int ir = find_property(e, {"red", "r", "diffuse_red"});
  const int ig = find_property(e, {"green", "g", "diffuse_green"});
  const int ib = find_property(e, {"blue", "b", "diffuse_blue"});
  const int iu = find_property(e, {"u", "s", "texture_u", "texture_s"});
  const int iv = find_property(e, {"v", "t", "texture_v", "texture_t"});
  const bool normals = options.read_normals && inx >= 0 && iny >= 0 && inz >= 0;
  const bool colors = ir >= 0 && ig >= 0 && ib >= 0;
  const bool uvs = iu >= 0 && iv >= 0;
  const bool float_color =
      colors && (e.properties[ir].type == Type::f32 || e.properties[ir].type == Type::f64);
  mesh.positions.resize(e.count);
  if (normals) mesh.normals.resize(e.count);
  if (colors) mesh.colors.resize(e.count);
  if (uvs) mesh.uvs.resize(e.count);
  std::vector<double> row(e.properties.size());
  for (std::size_t i = 0; i < e.count; ++i) {
    in.set_context(&e, i);
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      if (p.is_list) {
        const std::size_t n = in.read_list_length(p.count_type);
        for (std::size_t j = 0; j < n; ++j) in.read(p.type);
        row[k] = 0.0;
      } else {
        row[k] = in.read(p.type);
      }
    }
    mesh.positions[i] = Vec3(row[ix], row[iy], row[iz]);
    if (!mesh.positions[i].allFinite()) in.fail("non-finite coordinate");
    if (normals) mesh.normals[i] = Vec3(row[inx], row[iny], row[inz]);
    if (uvs) mesh.uvs[i] = Vec2(row[iu], row[iv]);
    if (colors) {
      auto c8 = [&](double x) {
        if (float_color) x *= 255.0;
        return static_cast<std::uint8_t>(std::lround(std::clamp(x, 0.0, 255.0)));
      };
      mesh.colors[i] = {c8(row[ir]), c8(row[ig]), c8(row[ib])};
    }
  }
}

/// The face element: polygons (fanned into triangles) and their per-corner texcoords.
void read_faces(BodyReader& in, const Element& e, Mesh& mesh) {
  const int ii = find_property(e, {"vertex_indices", "vertex_index"});
  const int it = find_property(e, {"texcoord", "texcoords"});
  if (ii < 0 || !e.properties[ii].is_list) in.fail("face element lacks a vertex_indices list");
  if (it >= 0 && !e.properties[it].is_list) in.fail("face texcoord is not a list");
  std::vector<std::uint32_t> poly;
  std::vector<Vec2> corner_uv;
  std::vector<Vec2> face_uvs;  // per-corner UVs from a texcoord list
  std::vector<Tri> face_uv_tris;
  for (std::size_t i = 0; i < e.count; ++i) {
    in.set_context(&e, i);
    poly.clear();
    corner_uv.clear();
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      if (!p.is_list) {
        in.read(p.type);
        continue;
      }
      const std::size_t count = in.read_list_length(p.count_type);
      for (std::size_t j = 0; j < count; ++j) {
        const double x = in.read(p.type);
        if (static_cast<int>(k) == ii) {
          if (x < 0 || x >= static_cast<double>(mesh.positions.size())) {
            in.fail(fmt::format("vertex index {} out of range (have {})", x, mesh.positions.size()));
          }
          poly.push_back(static_cast<std::uint32_t>(x));
        } else if (static_cast<int>(k) == it) {
          if (j % 2 == 0)
            corner_uv.emplace_back(x, 0.0);
          else
            corner_uv.back().y() = x;
        }
      }
    }
    if (poly.size() < 3) in.fail(fmt::format("face has {} vertices, at least 3 needed", poly.size()));
    const bool with_uv = it >= 0 && corner_uv.size() == poly.size();
    if (it >= 0 && !corner_uv.empty() && !with_uv) in.fail("texcoord list does not match the face's corners");
    const std::size_t base = face_uvs.size();
    if (with_uv) face_uvs.insert(face_uvs.end(), corner_uv.begin(), corner_uv.end());
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      mesh.faces.push_back({poly[0], poly[k], poly[k + 1]});
      if (with_uv) {
        face_uv_tris.push_back({static_cast<std::uint32_t>(base), static_cast<std::uint32_t>(base + k),
                                static_cast<std::uint32_t>(base + k + 1)});
      }
    }
  }
  if (!face_uv_tris.empty() && face_uv_tris.size() == mesh.faces.size()) {
    // Per-face texcoords: merge equal corner UVs so charts stay connected.
    std::unordered_map<std::uint64_t, std::uint32_t> seen;
    std::vector<std::uint32_t> remap(face_uvs.size());
    std::vector<Vec2> unique;
    for (std::size_t c = 0; c < face_uvs.size(); ++c) {
      const float u = static_cast<float>(face_uvs[c].x());
      const float v = static_cast<float>(face_uvs[c].y());
      std::uint64_t key =
          (std::uint64_t{std::bit_cast<std::uint32_t>(u)} << 32) | std::bit_cast<std::uint32_t>(v);
      const auto [pos, inserted] = seen.emplace(key, static_cast<std::uint32_t>(unique.size()));
      if (inserted) unique.push_back(face_uvs[c]);
      remap[c] = pos->second;
    }
    for (Tri& t : face_uv_tris)
      for (auto& i : t) i = remap[i];
    mesh.uvs = std::move(unique);
    mesh.uv_faces = std::move(face_uv_tris);
  }
}

/// An element the reader does not use, read past.
void skip_element(BodyReader& in, const Element& e) {
  for (std::size_t i = 0; i < e.count; ++i) {
    in.set_context(&e, i);
    for (const Property& p : e.properties) {
      if (!p.is_list) {
        in.read(p.type);
        continue;
      }
      const std::size_t n = in.read_list_length(p.count_type);
      for (std::size_t j = 0; j < n; ++j) in.read(p.type);
    }
  }
}

}  // namespace

Mesh read_ply(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string data = read_file(path);
  const std::string file = path.string();
  if (!data.starts_with("ply")) throw IoError(fmt::format("{}: not a PLY file (no 'ply' magic)", file));
  const std::size_t header_end = data.find("end_header");
  if (header_end == std::string::npos) throw IoError(fmt::format("{}: PLY header has no end_header", file));
  std::size_t body_start = data.find('\n', header_end);
  body_start = body_start == std::string::npos ? data.size() : body_start + 1;
  const Header h = read_header(data, header_end, path);
  Mesh mesh;
  mesh.texture_path = h.texture_path;
  BodyReader in(std::string_view(data).substr(body_start), h.format, file);
  bool have_vertices = false;
  for (const Element& e : h.elements) {
    in.set_context(&e, 0);
    const std::size_t min_bytes = min_entry_bytes(e, h.format);
    if (min_bytes > 0 && e.count > in.remaining() / min_bytes) {
      in.fail(fmt::format("header says {} entries but only {} bytes remain", e.count, in.remaining()));
    }
    // An element without properties holds no bytes, whatever its count: nothing
    // to read (and a count of 2^63 must not be counted through).
    if (e.properties.empty() && e.name != "vertex") continue;
    if (e.name == "vertex") {
      have_vertices = true;
      read_vertices(in, e, options, mesh);
    } else if (e.name == "face") {
      if (!have_vertices) in.fail("faces come before the vertex element");
      read_faces(in, e, mesh);
    } else {
      skip_element(in, e);
    }
  }
  if (!have_vertices) throw IoError(fmt::format("{}: PLY file has no vertex element", file));
  if (mesh.uv_faces.empty() && !mesh.uvs.empty()) mesh.uv_faces = mesh.faces;  // per-vertex UVs
  if (!mesh.normals.empty()) mesh.normal_faces = mesh.faces;
  return mesh;
}

std::string format_ply(const std::filesystem::path& path, const Mesh& mesh, const WriteOptions& options) {
  const bool colors = options.write_colors && mesh.has_colors();
  const bool uvs = options.write_uvs && mesh.has_uvs();
  // Normals are written per vertex; per-corner normals that differ are averaged.
  const bool normals = options.write_normals && mesh.has_normals();
  const bool quality = !options.vertex_quality.empty();
  if (quality && options.vertex_quality.size() != mesh.positions.size())
    throw IoError(fmt::format("{}: {} vertex quality values for {} vertices", path.string(),
                              options.vertex_quality.size(), mesh.positions.size()));
  const std::string& name = options.vertex_quality_name;
  if (quality && (name.empty() || !std::all_of(name.begin(), name.end(), [](char c) {
                    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
                  })))
    throw IoError(fmt::format("{}: bad vertex quality name '{}'", path.string(), name));
  std::vector<Vec3> vnormals;
  if (normals) {
    vnormals.assign(mesh.positions.size(), Vec3::Zero());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f)
      for (int k = 0; k < 3; ++k) vnormals[mesh.faces[f][k]] += mesh.normals[mesh.normal_faces[f][k]];
    for (Vec3& n : vnormals)
      if (n.norm() > 0) n.normalize();
  }
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment written by tempomesh\n";
  if (uvs && !mesh.texture_path.empty()) {
    std::error_code ec;
    auto rel = std::filesystem::proximate(std::filesystem::absolute(mesh.texture_path, ec),
                                          std::filesystem::absolute(path, ec).parent_path(), ec);
    out += fmt::format("comment TextureFile {}\n", ec ? mesh.texture_path : rel.string());
  }
  out += fmt::format("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
                     mesh.positions.size());
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (quality) out += fmt::format("property float quality\nproperty float scalar_{}\n", name);
  out += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", mesh.faces.size());
  if (uvs) out += "property list uchar float texcoord\n";
  out += "end_header\n";
  auto put = [&out](auto v) {
    static_assert(std::endian::native == std::endian::little, "big-endian hosts are not supported");
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    out.append(b, sizeof v);
  };
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) put(static_cast<float>(mesh.positions[i][k]));
    if (normals)
      for (int k = 0; k < 3; ++k) put(static_cast<float>(vnormals[i][k]));
    if (colors)
      for (int k = 0; k < 3; ++k) put(mesh.colors[i][k]);
    if (quality) {
      put(options.vertex_quality[i]);
      put(options.vertex_quality[i]);
    }
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    put(std::uint8_t{3});
    for (int k = 0; k < 3; ++k) put(static_cast<std::int32_t>(mesh.faces[f][k]));
    if (uvs) {
      put(std::uint8_t{6});
      for (int k = 0; k < 3; ++k) {
        const Vec2& t = mesh.uvs[mesh.uv_faces[f][k]];
        put(static_cast<float>(t.x()));
        put(static_cast<float>(t.y()));
      }
    }
  }
  return out;
}

}  // namespace tempomesh::detail
