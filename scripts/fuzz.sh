#!/usr/bin/env bash
# Builds the decoder's libFuzzer target (clang, ASan + UBSan) and runs it for a
# bounded time over a corpus seeded with tests/codec/streams/. It compiles the
# decoder's sources alone (no encoder, no Eigen sparse solver): what the decoder
# needs is exactly these files and the core.
# Usage: scripts/fuzz.sh [SECONDS]   (default 60; TEMPOMESH_FUZZ_SECONDS too)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-${TEMPOMESH_FUZZ_SECONDS:-60}}
out=$root/build-fuzz
mkdir -p "$out/corpus"
src=$root/src/tempomesh
clang++ -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I "$root/src" -I /usr/include/eigen3 \
  "$root/tests/codec/fuzz_decode.cpp" "$src/codec/key_coder.cpp" "$src/codec/detail/inter_state.cpp" \
  "$src/codec/inter_decoder.cpp" "$src/codec/detail/container.cpp" "$src/codec/stream_reader.cpp" \
  "$src/core/mesh.cpp" "$src/core/geometry.cpp" "$src/core/topology.cpp" "$src/core/files.cpp" -lfmt -o "$out/fuzz_decode"
# Seeds: every test stream whole (mode 0) and from its first key block on (mode 1).
for f in "$root"/tests/codec/streams/v*/*.tmv; do
  name=$(basename "$f" .tmv)
  { printf '\x00'; cat "$f"; } > "$out/corpus/0_$name"
  if [ "$(stat -c %s "$f")" -gt 200 ]; then
    { printf '\x01'; tail -c +145 "$f"; } > "$out/corpus/1_$name"
  fi
done
printf '\x02\x00\x00\x00\x00' > "$out/corpus/2_zero"
cd "$out"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ./fuzz_decode corpus -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 \
  -print_final_stats=1 2>&1 | tail -n 25
