// Writes the crafted binary files of tests/hostile/files/ that cannot be
// written by hand (the text ones are). Run once when a defect class is added;
// the files are committed and the tests read them, never this program.
// Usage: make_hostile_files DIR
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

/// One triangle whose POSITION attribute has `components` values of `type`.
bool write_draco(const std::filesystem::path& path, int components, draco::DataType type) {
  draco::TriangleSoupMeshBuilder b;
  b.Start(1);
  const int pos =
      b.AddAttribute(draco::GeometryAttribute::POSITION, static_cast<std::int8_t>(components), type);
  std::vector<float> f(static_cast<std::size_t>(components) * 3, 0.0F);
  std::vector<double> d(f.size(), 0.0);
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < components; ++c) {
      const float v = (k == c % 3 + 1 || (k == 1 && c == 0) || (k == 2 && c == 1)) ? 1.0F : 0.0F;
      f[static_cast<std::size_t>(k * components + c)] = v;
      d[static_cast<std::size_t>(k * components + c)] = v;
    }
  const draco::FaceIndex face(0);
  if (type == draco::DT_FLOAT64)
    b.SetAttributeValuesForFace(pos, face, &d[0], &d[static_cast<std::size_t>(components)],
                                &d[static_cast<std::size_t>(2 * components)]);
  else
    b.SetAttributeValuesForFace(pos, face, &f[0], &f[static_cast<std::size_t>(components)],
                                &f[static_cast<std::size_t>(2 * components)]);
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  if (!mesh) return false;
  draco::Encoder enc;
  enc.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer out;
  const draco::Status s = enc.EncodeMeshToBuffer(*mesh, &out);
  if (!s.ok()) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), s.error_msg());
    return false;
  }
  std::ofstream(path, std::ios::binary).write(out.data(), static_cast<std::streamsize>(out.size()));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_hostile_files DIR\n");
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  bool ok = true;
  // GetValue copies the attribute's whole stride: 64 floats (768 bytes) or 8
  // doubles into a float[3] overflowed the reader's stack; 4 floats overwrote it.
  ok &= write_draco(dir / "draco_position_64_floats.drc", 64, draco::DT_FLOAT32);
  ok &= write_draco(dir / "draco_position_8_doubles.drc", 8, draco::DT_FLOAT64);
  ok &= write_draco(dir / "draco_position_4_floats.drc", 4, draco::DT_FLOAT32);
  ok &= write_draco(dir / "draco_position_3_doubles.drc", 3, draco::DT_FLOAT64);
  return ok ? 0 : 1;
}
