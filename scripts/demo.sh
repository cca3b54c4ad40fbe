#!/usr/bin/env bash
# Installs what is needed, builds, and runs the main job on the built-in sample
# capture: write the sample sequence, describe it, track it (key frames remeshed,
# the other frames the key deformed onto them), and measure the tracked frames
# against the input. (encode -> decode join this script as those verbs land.)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/build.sh build
tm=build/apps/tempomesh/tempomesh
out=${1:-out/sample}
"$tm" sample -o "$out"
"$tm" info "$out/frames/%05d.obj"
"$tm" track "$out/frames" -o "$out/tracked"
"$tm" eval --ref "$out/frames/%05d.obj" --test "$out/tracked/%05d.obj" --no-surface --plot "$out/tracked_error.svg"
echo "demo: sample capture in $out (frames/, ground truth in rest/), tracked frames in $out/tracked/, error plot $out/tracked_error.svg"
