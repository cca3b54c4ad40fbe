#!/usr/bin/env bash
# Installs what is needed, builds, and runs the main job on the built-in sample
# capture: write the sample sequence, describe it, encode it (key frames
# remeshed, the other frames the key deformed onto them, coded as residuals),
# describe the stream, decode it, and measure the decoded frames against the input.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/build.sh build
tm=build/apps/tempomesh/tempomesh
out=${1:-out/sample}
"$tm" sample -o "$out" -y  # -y: a re-run replaces its own earlier outputs
"$tm" info "$out/frames/%05d.obj"
"$tm" encode "$out/frames" -o "$out/sample.tmv" -y
"$tm" info "$out/sample.tmv"
"$tm" decode "$out/sample.tmv" -o "$out/decoded" -y
"$tm" eval --ref "$out/frames/%05d.obj" --test "$out/decoded/%05d.obj" --plot "$out/decoded_error.svg" -y
echo "demo: sample capture in $out (frames/, ground truth in rest/), stream $out/sample.tmv, decoded frames in $out/decoded/, error plot $out/decoded_error.svg"
