#!/usr/bin/env bash
# glTF export against gltfpack (meshoptimizer's packer, Debian's gltfpack), one
# after the other in one run on the same frames: `tempomesh export` in both
# layouts, 16- and 14-bit positions, with and without EXT_meshopt_compression,
# and gltfpack (-vp 16 and its default
# 14 bits, with -c) on tempomesh's float morph file (--no-quantize, so that it
# quantizes once, as ours does); each file's size, time, and how far its frames are from
# the stream's decoded frames (bench/glb_error, on the files without meshopt:
# gltfpack's quantization is the same with -c, which only adds compression).
# Usage: bench/glb_vs_gltfpack.sh STREAM.tmv [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
stream=${1:?usage: glb_vs_gltfpack.sh STREAM.tmv [BUILD_DIR]}
build=${2:-$root/build}
tm=$build/apps/tempomesh/tempomesh
err=$build/bench/glb_error
command -v gltfpack >/dev/null || { echo "gltfpack not installed (apt-get install gltfpack)" >&2; exit 1; }
[ -x "$err" ] || { echo "$err not built" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

timed() {  # timed NAME COMMAND...: runs it, prints its size and seconds
  local name=$1 out=$tmp/$1.glb start end
  shift
  start=$(date +%s.%N)
  "$@" >/dev/null 2>&1
  end=$(date +%s.%N)
  printf '%-34s %11d bytes %6.2f s' "$name" "$(stat -c %s "$out")" "$(awk "BEGIN { print $end - $start }")"
}
error() { "$err" "$stream" "$1" | tail -1 | sed 's/^all: //'; }

echo "stream: $stream ($(stat -c %s "$stream") bytes)"
for layout in ${LAYOUTS-morph frames}; do  # LAYOUTS= runs the peer part alone
  for bits in 16 14; do
    timed "tempomesh $layout $bits-bit" "$tm" export "$stream" --glb-layout $layout --position-bits $bits \
      -o "$tmp/tempomesh $layout $bits-bit.glb" -y
    echo "  error: $(error "$tmp/tempomesh $layout $bits-bit.glb")"
    timed "tempomesh $layout $bits-bit meshopt" "$tm" export "$stream" --glb-layout $layout --position-bits $bits \
      --meshopt -o "$tmp/tempomesh $layout $bits-bit meshopt.glb" -y
    echo
  done
done
timed "tempomesh morph float" "$tm" export "$stream" --glb-layout morph --no-quantize \
  -o "$tmp/tempomesh morph float.glb" -y
echo "  error: $(error "$tmp/tempomesh morph float.glb")"
src="$tmp/tempomesh morph float.glb"
for bits in 16 14; do
  timed "gltfpack -vp $bits" gltfpack -i "$src" -o "$tmp/gltfpack -vp $bits.glb" -vp $bits
  echo "  error: $(error "$tmp/gltfpack -vp $bits.glb")"
  timed "gltfpack -vp $bits -c" gltfpack -i "$src" -o "$tmp/gltfpack -vp $bits -c.glb" -vp $bits -c
  echo
done
