#include "tempomesh/io/frame_writer.h"

#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"

#include <cmath>
#include <set>
#include <system_error>

namespace tempomesh {
namespace {

/// How a decoded frame is written: each coordinate to a hundredth of the stream's tolerance
/// (a vertex moves by at most 1.7 % of what the codec already may; Liam at its default
/// tolerance, 0.48 mm: 3 decimals, a frame's OBJ 1.59 MB instead of 2.31 MB with every
/// double's 17 digits), texture coordinates to a quarter of the finest UV grid the codec
/// codes over the frame's UV range (20 bits; 7 decimals over [0, 1]).
WriteOptions decoded_write_options(double tolerance, const Mesh& mesh) {
  WriteOptions o;
  o.position_resolution = tolerance > 0 ? tolerance / 100 : 0.0;
  if (!mesh.uvs.empty()) {
    Vec2 lo = mesh.uvs[0], hi = mesh.uvs[0];
    for (const Vec2& t : mesh.uvs) {
      lo = lo.cwiseMin(t);
      hi = hi.cwiseMax(t);
    }
    const double range = (hi - lo).maxCoeff();
    o.uv_resolution = range > 0 ? range * std::ldexp(1.0, -22) : 0.0;
  }
  return o;
}

}  // namespace

MeshFramesWriter::MeshFramesWriter(MeshFramesOptions options, OutputSet& outputs)
    : o_(std::move(options)), outputs_(outputs) {
  outputs_.make_folder(o_.folder);
  for (const auto& [from, to] : o_.texture_copies) outputs_.write(to, read_regular_file(from));
}

void MeshFramesWriter::frame(std::size_t frame, const Mesh& decoded, const Image* picture) {
  Mesh mesh = decoded;
  if (picture && o_.pictures && o_.format == FrameFormat::obj) {
    const std::filesystem::path png = o_.folder / texture_file_name(frame);
    outputs_.write(png, encode_png(*picture));
    mesh.texture_path = png.string();
  } else if (const auto copy = o_.texture_copies.find(mesh.texture_path); copy != o_.texture_copies.end()) {
    mesh.texture_path = copy->second.string();
  }
  const std::filesystem::path path = o_.folder / frame_file_name(frame, o_.format);
  for (const FileContent& f : format_mesh(path, mesh, decoded_write_options(tolerance_, mesh)))
    outputs_.write(f.path, f.bytes);
}

std::map<std::string, std::filesystem::path> texture_copies(
    const std::vector<std::filesystem::path>& textures, const std::filesystem::path& folder) {
  std::map<std::string, std::filesystem::path> copies;
  std::set<std::string> names;
  for (const std::filesystem::path& from : textures) {
    if (copies.count(from.string())) continue;
    const std::filesystem::path file = from.filename();
    std::error_code ec;
    if (std::filesystem::equivalent(from, folder / file, ec)) continue;  // decoding beside the stream
    std::string name = file.string();
    for (int k = 2; names.count(name); ++k)
      name = file.stem().string() + "_" + std::to_string(k) + file.extension().string();
    names.insert(name);
    copies[from.string()] = folder / name;
  }
  return copies;
}

std::vector<std::filesystem::path> mesh_frame_files(const std::filesystem::path& folder, std::size_t frame,
                                                    FrameFormat format, bool picture) {
  std::vector<std::filesystem::path> files = mesh_files(folder / frame_file_name(frame, format));
  if (picture && format == FrameFormat::obj) files.push_back(folder / texture_file_name(frame));
  return files;
}

}  // namespace tempomesh
