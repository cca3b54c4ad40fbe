#!/usr/bin/env bash
# The web player's decoder, WebAssembly (under Node) against the same C++ built
# natively, on one stream, one after the other, best of REPEATS each.
#   bench/wasm_vs_native.sh STREAM.tmv [REPEATS] [BUILD_DIR]   (after scripts/build_web.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
stream=${1:?usage: wasm_vs_native.sh STREAM.tmv [REPEATS] [BUILD_DIR]}
repeats=${2:-5}
build=${3:-$root/build}
native=$("$build/bench/decode_speed" "$stream" "$repeats")
wasm=$(node "$root/bench/wasm_speed.mjs" "$stream" "$repeats")
echo "$native"
echo "$wasm"
n=$(echo "$native" | sed 's/.*ms_per_frame //')
w=$(echo "$wasm" | sed 's/.*ms_per_frame //')
echo "wasm speed / native speed: $(echo "$n / $w" | bc -l | cut -c1-5)"
