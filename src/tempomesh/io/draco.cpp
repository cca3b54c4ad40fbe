// Draco (.drc) reader through libdraco.
//
// Draco indexes every attribute per point; positions and UVs are kept on
// their own indices here (attribute value indices) so that UV seams do not
// split the surface.
#include "tempomesh/core/error.h"
#include "tempomesh/io/detail/formats.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <fmt/format.h>

namespace tempomesh::detail {
namespace {

/// Value indices of `att` for the three corners of `face`.
Tri corner_values(const draco::PointAttribute& att, const draco::Mesh::Face& face) {
  return {att.mapped_index(face[0]).value(), att.mapped_index(face[1]).value(),
          att.mapped_index(face[2]).value()};
}

const char* type_name(draco::DataType t) {
  static constexpr const char* kNames[] = {"invalid", "int8",  "uint8",  "int16",   "uint16",  "int32",
                                           "uint32",  "int64", "uint64", "float32", "float64", "bool"};
  const auto i = static_cast<std::size_t>(t);
  return i < std::size(kNames) ? kNames[i] : "unknown";
}

/// Whether the attribute holds numbers that ConvertValue can convert.
bool numeric(const draco::PointAttribute& att) {
  const draco::DataType t = att.data_type();
  return t != draco::DT_INVALID && t != draco::DT_TYPES_COUNT;
}

}  // namespace

Mesh read_draco(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string data = read_file(path);
  const std::string file = path.string();
  draco::DecoderBuffer buffer;
  buffer.Init(data.data(), data.size());
  const auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
  if (!type.ok()) {
    throw IoError(fmt::format("{}: not a readable Draco file: {}", file, type.status().error_msg_string()));
  }
  if (type.value() != draco::TRIANGULAR_MESH) {
    throw IoError(fmt::format("{}: Draco file holds a point cloud, not a mesh", file));
  }
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) {
    throw IoError(fmt::format("{}: cannot decode Draco mesh: {}", file, decoded.status().error_msg_string()));
  }
  const std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
  const draco::PointAttribute* pos = dm->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pos) throw IoError(fmt::format("{}: Draco mesh has no positions", file));
  if (pos->num_components() != 3 || !numeric(*pos))
    throw IoError(fmt::format("{}: Draco positions have {} components of type {} (expected 3 numbers)", file,
                              static_cast<int>(pos->num_components()), type_name(pos->data_type())));
  const draco::PointAttribute* tex = dm->GetNamedAttribute(draco::GeometryAttribute::TEX_COORD);
  const draco::PointAttribute* nrm =
      options.read_normals ? dm->GetNamedAttribute(draco::GeometryAttribute::NORMAL) : nullptr;
  const draco::PointAttribute* col = dm->GetNamedAttribute(draco::GeometryAttribute::COLOR);

  Mesh mesh;
  mesh.positions.resize(pos->size());
  for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(pos->size()); ++i) {
    float v[3];
    // ConvertValue writes exactly the 3 requested components whatever the
    // attribute's stride (GetValue would copy the whole stride into v).
    if (!pos->ConvertValue<float>(i, 3, v))
      throw IoError(fmt::format("{}: Draco position {} cannot be read", file, i.value()));
    mesh.positions[i.value()] = Vec3(v[0], v[1], v[2]);
  }
  if (tex && tex->num_components() >= 2 && numeric(*tex)) {
    mesh.uvs.resize(tex->size());
    for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(tex->size()); ++i) {
      float v[2];
      if (!tex->ConvertValue<float>(i, 2, v))
        throw IoError(fmt::format("{}: Draco UV {} cannot be read", file, i.value()));
      mesh.uvs[i.value()] = Vec2(v[0], v[1]);
    }
  }
  if (nrm && nrm->num_components() >= 3 && numeric(*nrm)) {
    mesh.normals.resize(nrm->size());
    for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(nrm->size()); ++i) {
      float v[3];
      if (!nrm->ConvertValue<float>(i, 3, v))
        throw IoError(fmt::format("{}: Draco normal {} cannot be read", file, i.value()));
      mesh.normals[i.value()] = Vec3(v[0], v[1], v[2]);
    }
  }
  mesh.faces.reserve(dm->num_faces());
  for (draco::FaceIndex f(0); f < dm->num_faces(); ++f) {
    const auto& face = dm->face(f);
    mesh.faces.push_back(corner_values(*pos, face));
    if (!mesh.uvs.empty()) mesh.uv_faces.push_back(corner_values(*tex, face));
    if (!mesh.normals.empty()) mesh.normal_faces.push_back(corner_values(*nrm, face));
  }
  if (col && col->num_components() >= 3 && numeric(*col)) {
    // Colours belong to points; a position shared by points takes the last one's colour.
    std::vector<Rgb> colors(mesh.positions.size(), Rgb{200, 200, 200});
    for (draco::PointIndex p(0); p < dm->num_points(); ++p) {
      std::uint8_t c[4] = {0, 0, 0, 255};
      if (!col->ConvertValue<std::uint8_t>(col->mapped_index(p), col->num_components() >= 4 ? 4 : 3, c))
        throw IoError(fmt::format("{}: Draco colour {} cannot be read", file, p.value()));
      colors[pos->mapped_index(p).value()] = {c[0], c[1], c[2]};
    }
    mesh.colors = std::move(colors);
  }
  return mesh;
}

}  // namespace tempomesh::detail
