#!/usr/bin/env bash
# Times CloudCompare's C2M (-c2m_dist) and ours on the same real pairs, in one run.
# Usage: bench/cloudcompare_c2m.sh [BUILD_DIR]   (needs Debian's cloudcompare)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
data=${TEMPOMESH_DATA:-$root/../shared/data}
tm=$build/apps/tempomesh/tempomesh
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
command -v CloudCompare >/dev/null || { echo "CloudCompare not installed (apt-get install cloudcompare)" >&2; exit 1; }

# CloudCompare reads no Draco: the Liam frames go to both tools as PLY.
cp "$data/tosca_cat_kernelmatching/cat0.off" "$data/tosca_cat_kernelmatching/cat6.off" "$tmp/"
"$tm" eval --ref "$data/liam_volumetric_uvol/geometry_draco/00000.drc" --test "$data/liam_volumetric_uvol/geometry_draco/00000.drc" \
  --no-surface --error-map "$tmp/l0.ply" --map-scale 1 >/dev/null
"$tm" eval --ref "$data/liam_volumetric_uvol/geometry_draco/00010.drc" --test "$data/liam_volumetric_uvol/geometry_draco/00010.drc" \
  --no-surface --error-map "$tmp/l10.ply" --map-scale 1 >/dev/null

printf "%-16s %12s %12s %14s %14s %8s\n" pair "CC c2m s" "CC total s" "ours c2m s" "ours total s" ratio
for pair in "cat6.off cat0.off" "l10.ply l0.ply"; do
  set -- $pair
  start=$(date +%s.%N)
  cc=$(cd "$tmp" && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -AUTO_SAVE OFF -O "$1" -O "$2" -c2m_dist 2>&1)
  cc_total=$(echo "$(date +%s.%N) - $start" | bc)
  cc_time=$(echo "$cc" | sed -n 's/.*\[ComputeDistances\] Time: \([0-9.]*\) s.*/\1/p' | tail -1)
  start=$(date +%s.%N)
  ours=$("$tm" eval --no-surface --json --ref "$tmp/$2" --test "$tmp/$1" | sed -n 's/.*"seconds": \([0-9.e-]*\).*/\1/p' | head -1)
  ours_total=$(echo "$(date +%s.%N) - $start" | bc)
  printf "%-16s %12s %12.3f %14.3f %14.3f %7.1fx\n" "$1/$2" "$cc_time" "$cc_total" "$ours" "$ours_total" "$(echo "$cc_total / $ours_total" | bc -l)"
done
