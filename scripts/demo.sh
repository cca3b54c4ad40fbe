#!/usr/bin/env bash
# Installs what is needed, builds the command line, and runs the main job on the built-in
# sample capture: write the sample sequence (a texture per frame, and its sound: a click at
# each foot strike), describe it, encode it with its sound (key frames remeshed, the other
# frames the key deformed onto them, coded as residuals; every frame's texture re-baked onto
# its key's atlas and coded as AV1; each group's sound as Opus), describe the stream, decode it
# (frames, textures and audio.wav), and measure the decoded frames against the input (geometry
# and colour), with a picture of both side by side; then package it for streaming and build
# the web player that plays it, sound and picture in step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh
bash scripts/build.sh build --target tempomesh  # the command line alone (the tests build the rest)
tm=build/apps/tempomesh/tempomesh
out=${1:-out/sample}
"$tm" sample -o "$out" --frame-textures -y  # -y: a re-run replaces its own earlier outputs
"$tm" info "$out/frames/%05d.obj"
"$tm" encode "$out/frames" -o "$out/sample.tmv" --audio "$out/audio.wav" -y
"$tm" info "$out/sample.tmv"
"$tm" decode "$out/sample.tmv" -o "$out/decoded" -y
"$tm" eval --ref "$out/frames/%05d.obj" --test "$out/decoded/%05d.obj" --plot "$out/decoded_error.svg" \
  --key-frames-from "$out/sample.tmv" \
  --picture "$out/side_by_side.png" --picture-frame 20 -y
# The same sequence packaged for streaming (a ladder of renditions sharing its key frames), and the
# web player (the WASM decoder and three.js bundled, all served from this machine).
"$tm" package "$out/frames" -o "$out/package" --audio "$out/audio.wav" -y
bash scripts/build_web.sh
echo "demo: sample capture in $out (frames/ with a texture per frame, ground truth in rest/, audio.wav)," \
  "stream $out/sample.tmv (geometry, texture and sound tracks), decoded frames, their textures and" \
  "their sound in $out/decoded/, error plot" \
  "$out/decoded_error.svg, input and decoded frame 20 side by side in $out/side_by_side.png," \
  "packaged stream in $out/package/"
echo "demo: to watch it, run   $tm serve $out/package   and open http://127.0.0.1:8080/"
