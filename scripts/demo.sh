#!/usr/bin/env bash
# Installs what is needed, builds, and runs the main job on the built-in sample
# capture: write the sample sequence, then describe it.
# (encode -> decode -> eval join this script as those verbs land.)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/build.sh build
tm=build/apps/tempomesh/tempomesh
out=${1:-out/sample}
"$tm" sample -o "$out"
"$tm" info "$out/frames/%05d.obj"
echo "demo: sample capture in $out (frames/, ground truth in rest/)"
