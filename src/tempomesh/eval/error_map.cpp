#include "tempomesh/eval/error_map.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/io/io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace tempomesh {

Rgb error_color(double d, double scale) {
  const double t = scale > 0 ? std::clamp(d / scale, -1.0, 1.0) : 0.0;
  auto mix = [](const Vec3& a, const Vec3& b, double u) { return Vec3(a + u * (b - a)); };
  const Vec3 blue(0, 0, 255), green(0, 200, 0), yellow(255, 230, 0), red(230, 0, 0);
  Vec3 c;
  if (t < 0)
    c = mix(green, blue, -t);
  else if (t < 0.5)
    c = mix(green, yellow, 2 * t);
  else
    c = mix(yellow, red, 2 * t - 1);
  return {static_cast<std::uint8_t>(std::lround(c.x())), static_cast<std::uint8_t>(std::lround(c.y())),
          static_cast<std::uint8_t>(std::lround(c.z()))};
}

Mesh error_map(const Mesh& mesh, const std::vector<double>& distances, double scale) {
  if (distances.size() != mesh.positions.size())
    throw MeshError(fmt::format("{} distances for {} vertices", distances.size(), mesh.positions.size()));
  Mesh out;
  out.positions = mesh.positions;
  out.faces = mesh.faces;
  out.colors.resize(mesh.positions.size());
  for (std::size_t i = 0; i < distances.size(); ++i) out.colors[i] = error_color(distances[i], scale);
  return out;
}

std::vector<FileContent> format_error_map(const std::filesystem::path& path, const Mesh& mesh,
                                          const std::vector<double>& distances, double scale,
                                          const std::string& name) {
  Mesh out;
  try {
    out = error_map(mesh, distances, scale);
  } catch (const MeshError& e) {
    throw MeshError(fmt::format("{}: {}", path.string(), e.what()));
  }
  WriteOptions options;
  options.vertex_quality.assign(distances.begin(), distances.end());
  options.vertex_quality_name = name;
  return format_mesh(path, out, options);
}

void write_error_map(const std::filesystem::path& path, const Mesh& mesh,
                     const std::vector<double>& distances, double scale) {
  for (const FileContent& file : format_error_map(path, mesh, distances, scale))
    write_file_atomically(file.path, file.bytes);
}

}  // namespace tempomesh
