// tempomesh remesh: isotropic, angle-controlled remeshing of one mesh.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"
#include "tempomesh/remesh/remesh.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

namespace tempomesh::cli {
namespace {

struct RemeshArgs {
  std::string input, output;
  RemeshOptions options;
  std::size_t samples = 200000;
  bool json = false;
};

void run_remesh(RemeshArgs& a) {
  check_writable_mesh_path(a.output);  // before reading and remeshing
  const Mesh in = read_mesh(a.input);
  RemeshResult r;
  try {
    r = remesh(in, a.options);
  } catch (const MeshError& e) {
    throw Error(fmt::format("{}: {}", a.input, e.what()));
  }
  write_mesh(a.output, r.mesh);
  CompareOptions co;
  co.sampling.count = a.samples;
  const Comparison c = compare(in, r.mesh, co);
  const RemeshReport& p = r.report;
  const nlohmann::json j = {{"input", a.input},
                            {"output", a.output},
                            {"vertices_in", p.vertices_in},
                            {"faces_in", p.faces_in},
                            {"vertices_out", p.vertices_out},
                            {"faces_out", p.faces_out},
                            {"target_edge", p.target_edge},
                            {"min_angle_deg", p.min_angle},
                            {"max_angle_deg", p.max_angle},
                            {"fraction_min_angle_ok", p.fraction_min_angle_ok},
                            {"min_angle_threshold_deg", a.options.min_angle},
                            {"edge_mean", p.edge_mean},
                            {"edge_stddev", p.edge_stddev},
                            {"edge_spread", p.edge_mean > 0 ? p.edge_stddev / p.edge_mean : 0.0},
                            {"constrained_edges", p.feature_edges},
                            {"short_features_dropped", p.short_features_dropped},
                            {"repaired",
                             {{"degenerate_faces_dropped", p.degenerate_faces_dropped},
                              {"non_manifold_edges_opened", p.non_manifold_edges_opened},
                              {"non_manifold_vertices_split", p.non_manifold_vertices_split},
                              {"small_component_faces_dropped", p.small_component_faces_dropped}}},
                            {"hausdorff", c.surface->hausdorff()},
                            {"mean_distance", c.surface->mean()},
                            {"hausdorff_fraction_of_diagonal", c.surface->hausdorff() / c.ref_diagonal},
                            {"seconds", p.seconds},
                            {"phase_seconds",
                             {{"setup", p.phases.setup},
                              {"split", p.phases.split},
                              {"collapse", p.phases.collapse},
                              {"flip", p.phases.flip},
                              {"relax_project", p.phases.relax},
                              {"angle_pass", p.phases.angle},
                              {"uv_transfer", p.phases.uv}}}};
  if (a.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf(
      "%s",
      fmt::format("{} -> {}: {} -> {} vertices, {} -> {} faces (target edge {:.4g}) in {:.2f} s\n"
                  "  angles {:.1f}..{:.1f} deg, {:.1f} % of triangles with min angle >= {:.0f} deg, edge "
                  "spread {:.3f}\n"
                  "  distance to input: mean {:.4g}, Hausdorff {:.4g} ({:.4f} % of the diagonal)\n",
                  a.input, a.output, p.vertices_in, p.vertices_out, p.faces_in, p.faces_out, p.target_edge,
                  p.seconds, p.min_angle, p.max_angle, 100 * p.fraction_min_angle_ok, a.options.min_angle,
                  p.edge_mean > 0 ? p.edge_stddev / p.edge_mean : 0.0, c.surface->mean(),
                  c.surface->hausdorff(), 100 * c.surface->hausdorff() / c.ref_diagonal)
          .c_str());
}

}  // namespace

void add_remesh(CLI::App& app) {
  auto a = std::make_shared<RemeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "remesh",
      "Remesh IN to well-shaped, near-equilateral triangles (split, collapse, flip, relax,\n"
      "project), keeping boundaries, sharp features and UV seams; write OUT (.obj .ply .off).");
  cmd->add_option("input", a->input, "Input mesh")->required();
  cmd->add_option("-o,--output", a->output, "Output mesh")->required();
  auto* edge = cmd->add_option("--target-edge", a->options.target_edge, "Target edge length (mesh units)")
                   ->check(CLI::PositiveNumber);
  auto* ratio = cmd->add_option("--target-ratio", a->options.target_ratio,
                                "Target vertex count as a fraction of the input's")
                    ->capture_default_str()
                    ->check(CLI::Range(0.001, 100.0));
  auto* verts = cmd->add_option("--target-vertices", a->options.target_vertices, "Target vertex count")
                    ->check(CLI::Range(4, 100000000));
  edge->excludes(ratio)->excludes(verts);
  ratio->excludes(verts);
  cmd->add_option("--iterations", a->options.iterations, "Remeshing rounds")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--min-angle", a->options.min_angle, "Smallest wanted angle, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--max-angle", a->options.max_angle, "Largest wanted angle, degrees")
      ->capture_default_str()
      ->check(CLI::Range(60.0, 180.0));
  cmd->add_option("--feature-angle", a->options.feature_angle,
                  "Dihedral angle above which an edge is kept (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option(
         "--max-error", a->options.max_collapse_error,
         "Largest distance a collapse may put between a removed vertex and the surface, in target edges")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("!--no-uv-seams", a->options.keep_uv_seams, "Do not constrain UV seams");
  cmd->add_option("--samples", a->samples, "Surface samples for the distance report")->capture_default_str();
  cmd->add_flag("--json", a->json, "Print a JSON report on stdout");
  cmd->callback([a] { run_remesh(*a); });
}

}  // namespace tempomesh::cli
