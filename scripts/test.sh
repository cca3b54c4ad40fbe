#!/usr/bin/env bash
# Installs what is needed, then: checks the formatting; builds with warnings as
# errors; checks the layering; runs every test; checks the installed library
# (headers alone, examples/consumer through the CMake package and pkg-config,
# the subproject build); runs clang-tidy; builds again under AddressSanitizer +
# UBSan and runs the tests once more; fuzzes the stream decoder and each mesh
# reader for a bounded time (scripts/fuzz.sh).
# Usage: scripts/test.sh            (all passes)
#        TEMPOMESH_SKIP_ASAN=1 scripts/test.sh   (no sanitizer pass)
#        TEMPOMESH_SKIP_TIDY=1 scripts/test.sh   (no clang-tidy pass)
#        TEMPOMESH_FUZZ_SECONDS=N scripts/test.sh (the decoder N seconds, each reader N/2;
#                                                  default 60; 0: skip)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh

echo "== formatting (clang-format)"
bash scripts/format.sh --check

echo "== release build (-Werror)"
bash scripts/build.sh build -DTEMPOMESH_STRICT=ON
echo "== web player (emscripten, esbuild)"
bash scripts/build_web.sh build-wasm
echo "== layering"
bash scripts/check_layers.sh build
echo "== release tests"
ctest --test-dir build --output-on-failure -j2
echo "== the installed library"
bash scripts/check_install.sh build

if [ "${TEMPOMESH_SKIP_TIDY:-0}" != 1 ]; then
  echo "== clang-tidy (.clang-tidy)"
  bash scripts/tidy.sh build
fi

if [ "${TEMPOMESH_SKIP_ASAN:-0}" != 1 ]; then
  echo "== sanitizer build (ASan + UBSan)"
  # -O1 -g1 (line tables: stack traces keep files and lines), as ASan's docs advise: a heavy
  # file compiles in a third of -O2 -g's time (deform.cpp 13.7 s against 40.6 s).
  bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    -DTEMPOMESH_STRICT=ON -DTEMPOMESH_SANITIZE=ON -DTEMPOMESH_BUILD_BENCH=OFF
  echo "== sanitizer tests"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2
fi

fuzz_seconds=${TEMPOMESH_FUZZ_SECONDS:-60}
if [ "$fuzz_seconds" != 0 ]; then
  echo "== fuzzing the stream decoder (${fuzz_seconds} s) and the mesh readers ($((fuzz_seconds / 2)) s each)"
  bash scripts/fuzz.sh "$fuzz_seconds"
fi
