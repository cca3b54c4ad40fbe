// Deformation across a large pose change (issue 5's TOSCA benchmark): fits a key
// mesh onto a target in another pose with `fit_pose` (geodesic landmarks, coarse
// then fine graph) and reports the signed C2M of the deformed key's vertices on
// the target, as CloudCompare would, with the time.
// With --index-truth (meshes whose vertex i corresponds, e.g. TOSCA cat0 and cat6),
// also the mean distance of each deformed vertex to its true partner.
// Usage: pose_fit KEY TARGET [OUT] [--index-truth] [--candidates N] [--coarse-nodes N] [--fine-nodes N]
//        [--coarse-pairs N] [--fine-pairs N] [--coarse-rounds N] [--fine-rounds N] [--vertex-rounds N]
//        e.g. cat0_5k.off cat6_5k.off (PoseFitOptions' defaults otherwise)
#include "tempomesh/deform/pose_fit.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"

#include <cstdio>
#include <cstring>
#include <string>

using namespace tempomesh;

int main(int argc, char** argv) {
  std::vector<std::string> args;
  bool index_truth = false;
  PoseFitOptions options;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--index-truth") == 0)
      index_truth = true;
    else if (std::strcmp(argv[i], "--candidates") == 0 && i + 1 < argc)
      options.candidates = std::stoul(argv[++i]);
    else if (std::strcmp(argv[i], "--coarse-nodes") == 0 && i + 1 < argc)
      options.coarse_nodes = std::stoul(argv[++i]);
    else if (std::strcmp(argv[i], "--fine-nodes") == 0 && i + 1 < argc)
      options.fine_nodes = std::stoul(argv[++i]);
    else if (std::strcmp(argv[i], "--coarse-pairs") == 0 && i + 1 < argc)
      options.coarse_pairs = std::stoul(argv[++i]);
    else if (std::strcmp(argv[i], "--fine-pairs") == 0 && i + 1 < argc)
      options.fine_pairs = std::stoul(argv[++i]);
    else if (std::strcmp(argv[i], "--coarse-rounds") == 0 && i + 1 < argc)
      options.coarse_rounds = std::stoi(argv[++i]);
    else if (std::strcmp(argv[i], "--fine-rounds") == 0 && i + 1 < argc)
      options.fine_rounds = std::stoi(argv[++i]);
    else if (std::strcmp(argv[i], "--vertex-rounds") == 0 && i + 1 < argc)
      options.vertex_rounds = std::stoi(argv[++i]);
    else
      args.emplace_back(argv[i]);
  }
  if (args.size() < 2) {
    std::fprintf(stderr, "usage: %s KEY TARGET [OUT] [--index-truth]\n", argv[0]);
    return 2;
  }
  try {
    const Mesh key = read_mesh(args[0]), target = read_mesh(args[1]);
    const PoseFit fit = fit_pose(key, target, options);
    const TriangleBvh bvh(target);
    const DistanceStats s = cloud_to_mesh(fit.positions, bvh).stats;
    std::printf(
        "%s -> %s: %zu vertices; landmark matching %zu (cost %.4f); coarse %d rounds, fine %d rounds; %.2f "
        "s\n",
        args[0].c_str(), args[1].c_str(), fit.positions.size(), fit.candidate, fit.landmarks.cost,
        fit.coarse.iterations, fit.fine.iterations, fit.seconds);
    std::printf("the winner's coarse fit %.2f s, fine fit %.2f s\n", fit.coarse.seconds, fit.fine.seconds);
    std::printf("C2M signed mean %.4f, std %.4f, mean |d| %.4f, max |d| %.3f; symmetric mean distance %.4f\n",
                s.mean, s.stddev, s.mean_abs, s.max_abs, fit.distance);
    if (index_truth) {
      if (target.positions.size() != key.positions.size())
        throw MeshError("--index-truth: the vertex counts differ");
      const BoundingBox box = bounding_box(target);
      double e = 0.0;
      for (std::size_t v = 0; v < key.positions.size(); ++v)
        e += (fit.positions[v] - target.positions[v]).norm();
      e /= static_cast<double>(key.positions.size());
      std::printf("correspondence (vertex i to vertex i): mean %.4f (%.3f %% of the diagonal)\n", e,
                  100 * e / (box.max - box.min).norm());
    }
    if (args.size() > 2) {
      Mesh out = key;
      out.positions = fit.positions;
      write_mesh(args[2], out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pose_fit: %s\n", e.what());
    return 1;
  }
  return 0;
}
