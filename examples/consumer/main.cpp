// Uses tempomesh as a library: read a mesh, remesh it to half its vertices,
// write a short .tmv stream of it turning about its vertical axis, decode the
// stream and measure every decoded frame against what was encoded.
//   remesh_and_stream INPUT_MESH OUTPUT.tmv
#include <tempomesh/codec/stream.h>
#include <tempomesh/core/error.h>
#include <tempomesh/core/geometry.h>
#include <tempomesh/core/version.h>
#include <tempomesh/eval/metrics.h>
#include <tempomesh/io/io.h>
#include <tempomesh/remesh/remesh.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: remesh_and_stream INPUT_MESH OUTPUT.tmv\n");
    return 2;
  }
  try {
    using namespace tempomesh;
    const Mesh input = read_mesh(argv[1]);
    const RemeshResult key = remesh(input);
    const BoundingBox box = bounding_box(key.mesh);

    constexpr int kFrames = 10;
    std::vector<std::vector<Vec3>> frames;
    for (int t = 0; t < kFrames; ++t) {
      const Eigen::AngleAxisd turn(0.05 * t, Vec3::UnitY());
      std::vector<Vec3> p;
      for (const Vec3& x : key.mesh.positions) p.push_back(turn * (x - box.center()) + box.center());
      frames.push_back(std::move(p));
    }

    StreamWriterOptions options;
    options.tolerance = 2.5e-4 * box.diagonal();
    StreamWriter writer(argv[2], options);
    writer.add_key(key.mesh);
    for (int t = 1; t < kFrames; ++t) writer.add_frame(frames[static_cast<std::size_t>(t)]);
    writer.finish();

    const StreamReader reader = StreamReader::open(argv[2]);
    double worst = 0.0;
    reader.decode([&](std::size_t frame, const Mesh& decoded) {
      Mesh expected = key.mesh;
      expected.positions = frames[frame];
      CompareOptions compare_options;
      compare_options.surface = false;  // the vertices' distance to the encoded surface is enough here
      worst = std::max(worst, compare(expected, decoded, compare_options).c2m.stats.max_abs);
    });
    std::printf(
        "tempomesh %s: %zu -> %zu vertices, %u frames in %llu bytes, worst decoded vertex %.3g from the "
        "encoded surface (tolerance %.3g)\n",
        kVersion, input.positions.size(), key.mesh.positions.size(), reader.info().frames,
        static_cast<unsigned long long>(writer.bytes_written()), worst, options.tolerance);
    return worst <= options.tolerance ? 0 : 1;
  } catch (const tempomesh::Error& e) {
    std::fprintf(stderr, "remesh_and_stream: %s\n", e.what());
    return 1;
  }
}
