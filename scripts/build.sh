#!/usr/bin/env bash
# Configures and builds one tree: scripts/build.sh DIR [--target NAME]... [extra cmake args...]
# (every target without --target; the demo builds only the command line it runs).
set -euo pipefail
dir=$1
shift
targets=()
while [ $# -gt 0 ] && [ "$1" = "--target" ]; do
  targets+=(--target "$2")
  shift 2
done
cmake -S "$(dirname "$0")/.." -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$dir" "${targets[@]}"
