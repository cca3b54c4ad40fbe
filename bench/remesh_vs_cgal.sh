#!/usr/bin/env bash
# Side-by-side remeshing table: our remesher against CGAL's isotropic_remeshing on
# Liam frame 0, an elephant-gallop frame and TOSCA cat0 (target ratio 0.5, 5 rounds,
# medians of 5 runs in one process each). Needs the optional CGAL target:
#   cmake -S . -B build -DTEMPOMESH_BENCH_CGAL=ON && cmake --build build --target remesh_vs_cgal
# Usage: bash bench/remesh_vs_cgal.sh [BUILD_DIR] [DATA_DIR]
set -euo pipefail
build=${1:-build}
data=${2:-../shared/data}
bin="$build/bench/remesh_vs_cgal"
[[ -x $bin ]] || { echo "remesh_vs_cgal.sh: $bin not built (configure with -DTEMPOMESH_BENCH_CGAL=ON)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tar -xJf "$data/sumner2004_elephant_gallop/elephant-gallop.tar.xz" -C "$tmp" elephant-gallop/1.obj
inputs=("$data/liam_volumetric_uvol/geometry_draco/00000.drc" "$tmp/elephant-gallop/1.obj" "$data/tosca_cat_kernelmatching/cat0.off")
echo "| input | tool | seconds (median of 5) | vertices out | min angle >= 30 deg | below 30 deg | Hausdorff (of diagonal) | mean distance | peak heap / input |"
echo "|---|---|---|---|---|---|---|---|---|"
row() {
  python3 -c '
import json, sys
d = json.loads(sys.stdin.read())
name = {"00000.drc": "Liam frame 0", "1.obj": "elephant gallop frame 1", "cat0.off": "TOSCA cat0"}[d["input"].split("/")[-1]]
print("| %s (%d v) | %s | %.3f | %d | %.3f %% | %d | %.4g (%.3f %%) | %.4g | %.1fx |" % (name, d["vertices_in"], d["tool"], d["seconds"],
      d["vertices_out"], 100 * d["fraction_min_angle_30"], d["below_30"], d["hausdorff"], 100 * d["hausdorff_fraction"],
      d["mean_distance"], d["peak_bytes"] / d["input_bytes"]))'
}
for f in "${inputs[@]}"; do
  for tool in ours cgal; do "$bin" "$f" "$tool" | row; done
done
"$bin" "${inputs[0]}" ours-seams | row
