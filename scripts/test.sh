#!/usr/bin/env bash
# Installs what is needed, builds with warnings as errors and runs every test;
# then builds again under AddressSanitizer + UBSan and runs the tests once more.
# Usage: scripts/test.sh            (both passes)
#        TEMPOMESH_SKIP_ASAN=1 scripts/test.sh   (release pass only)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/setup.sh

echo "== release build (-Werror)"
bash scripts/build.sh build -DTEMPOMESH_STRICT=ON
echo "== release tests"
ctest --test-dir build --output-on-failure -j2

if [ "${TEMPOMESH_SKIP_ASAN:-0}" != 1 ]; then
  echo "== sanitizer build (ASan + UBSan)"
  bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTEMPOMESH_STRICT=ON \
    -DTEMPOMESH_SANITIZE=ON -DTEMPOMESH_BUILD_BENCH=OFF
  echo "== sanitizer tests"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2
fi
