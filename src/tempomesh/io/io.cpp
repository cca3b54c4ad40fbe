#include "tempomesh/io/io.h"

#include "tempomesh/core/error.h"
#include "tempomesh/io/detail/formats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace tempomesh {
namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

const std::vector<std::string>& readable_extensions() {
  static const std::vector<std::string> exts = {".obj", ".ply", ".off", ".gltf", ".glb", ".drc"};
  return exts;
}

bool is_mesh_file(const std::filesystem::path& path) {
  const auto& exts = readable_extensions();
  return std::find(exts.begin(), exts.end(), lower_extension(path)) != exts.end();
}

Mesh read_mesh(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string ext = lower_extension(path);
  if (!is_mesh_file(path)) {
    throw IoError(
        fmt::format("{}: unknown mesh format '{}' (expected one of .obj .ply .off "
                    ".gltf .glb .drc)",
                    path.string(), ext));
  }
  check_regular_file(path);  // a folder, FIFO or device is refused before any reader opens it
  Mesh mesh;
  if (ext == ".obj")
    mesh = detail::read_obj(path, options);
  else if (ext == ".ply")
    mesh = detail::read_ply(path, options);
  else if (ext == ".off")
    mesh = detail::read_off(path, options);
  else if (ext == ".drc")
    mesh = detail::read_draco(path, options);
  else
    mesh = detail::read_gltf_scene(path, options);
  if (options.uv_from_top && ext != ".gltf" && ext != ".glb") {
    for (Vec2& uv : mesh.uvs) uv.y() = 1.0 - uv.y();
  }
  detail::drop_index_degenerate_faces(mesh);
  try {
    validate(mesh, path.string());
  } catch (const MeshError& e) {
    throw IoError(e.what());
  }
  return mesh;
}

void check_writable_mesh_path(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".obj" && ext != ".ply" && ext != ".off") {
    throw IoError(
        fmt::format("{}: cannot write format '{}' (expected .obj, .ply or .off)", path.string(), ext));
  }
}

std::vector<FileContent> format_mesh(const std::filesystem::path& path, const Mesh& mesh,
                                     const WriteOptions& options) {
  check_writable_mesh_path(path);
  const std::string ext = lower_extension(path);
  if (ext == ".obj") return detail::format_obj(path, mesh, options);
  std::vector<FileContent> files;
  files.push_back(
      {path, ext == ".ply" ? detail::format_ply(path, mesh, options) : detail::format_off(mesh, options)});
  return files;
}

std::vector<std::filesystem::path> mesh_files(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".obj") return {path};
  std::filesystem::path mtl = path;
  mtl.replace_extension(".mtl");
  return {path, mtl};
}

std::vector<std::filesystem::path> write_mesh(const std::filesystem::path& path, const Mesh& mesh,
                                              const WriteOptions& options) {
  std::vector<std::filesystem::path> written;
  for (const FileContent& f : format_mesh(path, mesh, options)) {
    write_file_atomically(f.path, f.bytes);
    written.push_back(f.path);
  }
  return written;
}

namespace detail {

std::string read_file(const std::filesystem::path& path, std::uint64_t max_bytes) {
  return read_regular_file(path, max_bytes);
}

int decimals_for(double resolution) {
  if (!(resolution > 0) || !std::isfinite(resolution)) return -1;
  const double d = std::ceil(std::log10(0.5 / resolution));
  if (d > 17) return -1;  // finer than fixed notation's useful digits: exact
  return static_cast<int>(std::max(d, 0.0));
}

void append_number(std::string& out, double x, int decimals) {
  char buf[400];  // fixed notation of the largest double with 17 decimals fits
  std::to_chars_result r;
  if (decimals >= 0 && decimals <= 17 && std::isfinite(x)) {
    r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, decimals);
    if (r.ec != std::errc{}) throw IoError("number too long to write");  // cannot happen: 400 bytes
    char* end = r.ptr;
    if (decimals > 0) {
      while (end[-1] == '0') --end;
      if (end[-1] == '.') --end;
    }
    if (end - buf == 2 && buf[0] == '-' && buf[1] == '0') {  // -0.0001 to 3 decimals: "0"
      out += '0';
      return;
    }
    out.append(buf, end);
    return;
  }
  const float xf = static_cast<float>(x);
  if (static_cast<double>(xf) == x)
    r = std::to_chars(buf, buf + sizeof buf, xf);
  else
    r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

std::size_t parse_number(std::string_view s, double* value) {
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  const char* p = begin;
  if (p != end && *p == '+') ++p;
  const auto r = std::from_chars(p, end, *value);
  if (r.ec == std::errc::invalid_argument) return 0;
  if (r.ec == std::errc::result_out_of_range) *value = HUGE_VAL;  // caught as non-finite
  return static_cast<std::size_t>(r.ptr - begin);
}

std::size_t parse_integer(std::string_view s, long long* value) {
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  const char* p = begin;
  if (p != end && *p == '+') ++p;
  const auto r = std::from_chars(p, end, *value);
  if (r.ec != std::errc()) return 0;
  return static_cast<std::size_t>(r.ptr - begin);
}

std::size_t drop_index_degenerate_faces(Mesh& mesh) {
  std::size_t kept = 0;
  const bool uv = mesh.uv_faces.size() == mesh.faces.size();
  const bool nrm = mesh.normal_faces.size() == mesh.faces.size();
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Tri& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    mesh.faces[kept] = t;
    if (uv) mesh.uv_faces[kept] = mesh.uv_faces[f];
    if (nrm) mesh.normal_faces[kept] = mesh.normal_faces[f];
    ++kept;
  }
  const std::size_t dropped = mesh.faces.size() - kept;
  mesh.faces.resize(kept);
  if (uv) mesh.uv_faces.resize(kept);
  if (nrm) mesh.normal_faces.resize(kept);
  return dropped;
}

}  // namespace detail
}  // namespace tempomesh
