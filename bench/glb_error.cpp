// How far a .glb's frames are from a stream's decoded frames: each frame of the
// glTF's animation baked by tempomesh's glTF reader (`GltfAnimation`, which
// applies node animation and morph targets) in the middle of the frame's time,
// (k + 1/2) / fps, so that a file whose keys sit a rounding after k / fps (or
// before) is not read a frame early or late; each vertex of the shown meshes
// measured to the decoded frame's surface (TriangleBvh). A vertex's distance to
// the surface is a lower bound of how far it moved from its place. Points that
// several vertices share (a hidden mesh, scaled to a point) are left out.
//   glb_error STREAM.tmv FILE.glb [METRES_PER_UNIT] [FPS]
// Prints per frame the mean and largest distance (stream units) and the totals.
// Files with EXT_meshopt_compression are not read (export them without it).
#include "tempomesh/codec/stream.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/spatial/bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

using namespace tempomesh;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: glb_error STREAM.tmv FILE.glb [METRES_PER_UNIT (0.001)] [FPS (stream's)]\n");
    return 2;
  }
  try {
    const StreamReader reader = StreamReader::open(argv[1]);
    const double metres = argc > 3 ? std::stod(argv[3]) : 0.001;
    GltfAnimationOptions o;
    o.weld_positions = false;
    o.fps = 2 * (argc > 4 ? std::stod(argv[4]) : reader.info().fps);  // frame 2k + 1: the middle of frame k
    const GltfAnimation glb(argv[2], o);
    double worst = 0, sum = 0;
    std::size_t count = 0;
    reader.decode([&](std::size_t frame, const Mesh& decoded) {
      if (2 * frame >= glb.frame_count()) return;
      const TriangleBvh bvh(decoded, false);
      const Mesh baked = glb.frame(std::min(2 * frame + 1, glb.frame_count() - 1));
      std::map<std::array<double, 3>, int> seen;
      for (const Vec3& p : baked.positions) ++seen[{p.x(), p.y(), p.z()}];
      double frame_worst = 0, frame_sum = 0;
      std::size_t n = 0;
      for (const Vec3& p : baked.positions) {
        if (seen[{p.x(), p.y(), p.z()}] > 8) continue;  // a hidden mesh's point
        const double d = bvh.closest(p / metres).distance;
        frame_worst = std::max(frame_worst, d);
        frame_sum += d;
        ++n;
      }
      std::printf("%s\n", fmt::format("frame {:5}: {:7} vertices, mean {:.4f}, max {:.4f}", frame, n,
                                      n ? frame_sum / static_cast<double>(n) : 0.0, frame_worst)
                              .c_str());
      worst = std::max(worst, frame_worst);
      sum += frame_sum;
      count += n;
    });
    std::printf("%s\n",
                fmt::format("all: {} vertices, mean {:.4f}, max {:.4f} ({})", count,
                            count ? sum / static_cast<double>(count) : 0.0, worst, reader.info().units)
                    .c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "glb_error: %s\n", e.what());
    return 1;
  }
  return 0;
}
