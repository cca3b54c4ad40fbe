// tempomesh remesh: isotropic, angle-controlled remeshing of one mesh.
#include "commands.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/log.h"
#include "tempomesh/eval/metrics.h"
#include "tempomesh/io/io.h"
#include "tempomesh/pipeline/report.h"
#include "tempomesh/remesh/remesh.h"
#include "tempomesh/spatial/distance.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>

namespace tempomesh::cli {
namespace {

struct RemeshArgs {
  std::string input, output;
  RemeshOptions options;
  /// The distance report: 0 measures each mesh's vertices against the other's surface
  /// (both ways, a few tens of milliseconds on a Liam frame); N > 0 samples both surfaces
  /// with N points each (`compare`, as `eval` does: 200 000 cost 0.6 s there).
  std::size_t samples = 0;
  bool distance = true;
  bool json = false;
  OverwritePolicy overwrite;
};

void run_remesh(RemeshArgs& args) {
  check_writable_mesh_path(args.output);  // before reading and remeshing
  const Sequence input = Sequence::from_files({args.input});
  check_outputs(mesh_files(args.output), {{&input}, {}}, args.overwrite);
  const Mesh in = read_mesh(args.input);
  RemeshResult result;
  try {
    result = remesh(in, args.options);
  } catch (const MeshError& e) {
    throw Error(fmt::format("{}: {}", args.input, e.what()));
  }
  const RemeshReport& report = result.report;
  note(
      fmt::format("remesh: {} -> {} vertices in {:.3f} s (setup {:.3f}, split {:.3f}, collapse {:.3f}, flip "
                  "{:.3f}, relax and project {:.3f}, angle pass {:.3f}, UVs {:.3f})",
                  report.vertices_in, report.vertices_out, report.seconds, report.phases.setup,
                  report.phases.split, report.phases.collapse, report.phases.flip, report.phases.relax,
                  report.phases.angle, report.phases.uv));
  write_mesh(args.output, result.mesh);
  note(fmt::format("remesh: wrote {}", args.output));
  std::optional<TwoWayDistance> distance;
  if (args.distance) distance = two_way_distance(in, result.mesh, args.samples);
  const std::string units = guess_units(bounding_box(in).diagonal()), u = unit_suffix(units);
  nlohmann::json j = remesh_json(report, args.options.min_angle);
  j.update({{"input", args.input}, {"output", args.output}, {"units", units}});
  if (distance) j.update(distance_json(*distance, args.samples));
  if (args.json) return print_json(j);
  print_text(
      fmt::format("{} -> {}: {} -> {} vertices, {} -> {} faces (target edge {:.4g}{}) in {:.2f} s\n"
                  "  angles {:.1f}..{:.1f} deg, {:.1f} % of triangles with min angle >= {:.0f} deg, edge "
                  "spread {:.3f}\n",
                  args.input, args.output, report.vertices_in, report.vertices_out, report.faces_in,
                  report.faces_out, report.target_edge, u, report.seconds, report.min_angle, report.max_angle,
                  100 * report.fraction_min_angle_ok, args.options.min_angle,
                  report.edge_mean > 0 ? report.edge_stddev / report.edge_mean : 0.0));
  if (distance)
    print_text(fmt::format(
        "  distance to input ({}): mean {:.4g}{}, Hausdorff {:.4g}{} ({:.4f} % of the "
        "diagonal)\n",
        args.samples ? fmt::format("{} surface samples per side", args.samples)
                     : std::string("vertices to surfaces, both ways"),
        distance->mean, u, distance->hausdorff, u, 100 * distance->hausdorff / distance->diagonal));
}

}  // namespace

void add_remesh(CLI::App& app) {
  auto args = std::make_shared<RemeshArgs>();
  CLI::App* cmd = app.add_subcommand(
      "remesh",
      "Remesh IN to well-shaped, near-equilateral triangles (split, collapse, flip, relax,\n"
      "project), keeping boundaries, sharp features and UV seams; write OUT (.obj .ply .off).");
  cmd->add_option("input", args->input, "Input mesh")->required();
  cmd->add_option("-o,--output", args->output, "Output mesh")->required();
  auto* edge = cmd->add_option("--target-edge", args->options.target_edge, "Target edge length (mesh units)")
                   ->check(CLI::PositiveNumber);
  auto* ratio = cmd->add_option("--target-ratio", args->options.target_ratio,
                                "Target vertex count as a fraction of the input's")
                    ->capture_default_str()
                    ->check(CLI::Range(0.001, 100.0));
  auto* verts = cmd->add_option("--target-vertices", args->options.target_vertices, "Target vertex count")
                    ->check(CLI::Range(4, 100000000));
  edge->excludes(ratio)->excludes(verts);
  ratio->excludes(verts);
  cmd->add_option("--iterations", args->options.iterations, "Remeshing rounds")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  cmd->add_option("--min-angle", args->options.min_angle, "Smallest wanted angle, degrees")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--max-angle", args->options.max_angle, "Largest wanted angle, degrees")
      ->capture_default_str()
      ->check(CLI::Range(60.0, 180.0));
  cmd->add_option("--feature-angle", args->options.feature_angle,
                  "Dihedral angle above which an edge is kept (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 180.0));
  cmd->add_option(
         "--collapse-error", args->options.max_collapse_error,
         "Largest distance a collapse may put between a removed vertex and the surface, as a share of the "
         "target edge (encode's and track's --max-error is a length)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("!--no-uv-seams", args->options.keep_uv_seams, "Do not constrain UV seams");
  cmd->add_option(
         "--samples", args->samples,
         "Distance to the input: 0 measures each mesh's vertices against the other's surface (its "
         "Hausdorff a lower bound); N samples both surfaces with N points each (as eval does, slower)")
      ->capture_default_str();
  cmd->add_flag("!--no-distance", args->distance, "Skip the distance report");
  cmd->add_flag("--json", args->json, "Print a JSON report on stdout");
  add_overwrite_flags(cmd, args->overwrite);
  cmd->callback([args] { run_remesh(*args); });
}

}  // namespace tempomesh::cli
