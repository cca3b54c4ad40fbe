#!/usr/bin/env bash
# Builds the web player into web/dist: the WebAssembly decoder (emscripten,
# web/wasm), the decoding worker, the three.js module tempomesh-three.mjs (three.js
# left to the host: imported by its bare name) with its TypeScript declarations, and
# the player page's script bundled by esbuild (three.js from npm), so that
# `tempomesh serve` serves everything from this machine, nothing from a CDN.
#   scripts/build_web.sh [BUILD_DIR]   (default build-wasm)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
wasm=${1:-$root/build-wasm}
command -v emcc >/dev/null || { echo "emscripten not installed (apt-get install emscripten)" >&2; exit 1; }
[ -d "$root/node_modules/esbuild" ] || { echo "npm packages missing (npm ci)" >&2; exit 1; }
# Debian's emscripten runs its optimizer under Node with acorn, from our npm packages.
export NODE_PATH=$root/node_modules${NODE_PATH:+:$NODE_PATH}
emcmake cmake -S "$root/web/wasm" -B "$wasm" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$wasm"
dist=$root/web/dist
mkdir -p "$dist"
cp "$wasm/tempomesh_decoder.mjs" "$wasm/tempomesh_decoder.wasm" "$dist/"
esbuild=$root/node_modules/.bin/esbuild
"$esbuild" "$root/web/src/main.mjs" --bundle --format=esm --minify --sourcemap --outfile="$dist/main.js" \
  --log-level=warning
# The worker imports the decoder module as a file beside it (it loads its .wasm by URL).
"$esbuild" "$root/web/src/worker.mjs" --bundle --format=esm --minify --sourcemap --outfile="$dist/worker.js" \
  --external:./tempomesh_decoder.mjs --log-level=warning
# The three.js module (web/package.json's export): three.js is the host's.
"$esbuild" "$root/web/src/tempomesh-three.mjs" --bundle --format=esm --minify --sourcemap \
  --external:three --outfile="$dist/tempomesh-three.mjs" --log-level=warning
cp "$root/web/src/tempomesh-three.d.ts" "$dist/"
echo "web player: $dist"
