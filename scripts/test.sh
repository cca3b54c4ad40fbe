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
#                                                  default 40; 0: skip)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# Each pass's wall time, printed at the end (and when a pass fails): CI's budget is 60 minutes.
phase_name="setup" phase_start=$SECONDS timings=""
phase() {
  timings+=$(printf '%6d s  %s\n' $((SECONDS - phase_start)) "$phase_name")$'\n'
  phase_name=$1 phase_start=$SECONDS
  echo "== $1"
}
report_timings() {
  timings+=$(printf '%6d s  %s\n' $((SECONDS - phase_start)) "$phase_name")$'\n'
  printf '== wall time per pass\n%s%6d s  in all\n' "$timings" "$SECONDS"
}
trap report_timings EXIT
bash scripts/setup.sh

phase "formatting (clang-format)"
bash scripts/format.sh --check

phase "release build (-Werror)"
bash scripts/build.sh build -DTEMPOMESH_STRICT=ON
phase "web player (emscripten, esbuild)"
bash scripts/build_web.sh build-wasm
phase "layering"
bash scripts/check_layers.sh build
phase "release tests (TMPDIR apart from the checkout)"
# The tests must not care where the checkout, the build tree or TMPDIR lie: this pass runs them
# with TMPDIR a fresh folder apart from the checkout, the sanitizer pass with the checkout (and
# its build tree) inside TMPDIR, as a clone under /tmp has it.
release_tmp=$(mktemp -d)
TMPDIR=$release_tmp ctest --test-dir build --output-on-failure -j2
rm -rf "$release_tmp"
phase "the installed library"
bash scripts/check_install.sh build

if [ "${TEMPOMESH_SKIP_TIDY:-0}" != 1 ]; then
  phase "clang-tidy (.clang-tidy)"
  bash scripts/tidy.sh build
fi

if [ "${TEMPOMESH_SKIP_ASAN:-0}" != 1 ]; then
  phase "sanitizer build (ASan + UBSan, clang)"
  # -O1 -g1 (line tables: stack traces keep files and lines), as ASan's docs advise: a heavy
  # file compiles in a third of -O2 -g's time (deform.cpp 13.7 s against 40.6 s). Built with
  # clang (the release tree is gcc's, so both compilers build with -Werror): gcc's UBSan
  # instrumentation of header-heavy code (CLI11, nlohmann::json) is slow to compile, the
  # tree took 10.7 min with g++ against 7.0 with clang++ on the 2-core VM.
  CC=clang CXX=clang++ bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DTEMPOMESH_STRICT=ON -DTEMPOMESH_SANITIZE=ON \
    -DTEMPOMESH_BUILD_BENCH=OFF
  phase "sanitizer tests (the checkout inside TMPDIR)"
  # Every test but five of the tracker's on the whole sample capture, which were a fifth of
  # the pass's time (193 of 980 CPU seconds): their figures are checked in the release tree,
  # and the code they run (key rules, centred groups, deformation both ways) runs under the
  # sanitizers in the other Track tests and in every Pipeline and Cli encode.
  TMPDIR=$root ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2 \
    -E '^Track\.(FollowsTheSamplesFastSwingWithoutAKeyFrame|TheDefaultRemeshesEachGroupsMiddleFrameAndDeformsItBothWays|OtherRulesFire|FollowsTheSampleWithinTheIssueTargets|KeyFramesComeByInterval)$'
fi

fuzz_seconds=${TEMPOMESH_FUZZ_SECONDS:-40}
if [ "$fuzz_seconds" != 0 ]; then
  phase "fuzzing the stream decoder (${fuzz_seconds} s) and the mesh readers ($((fuzz_seconds / 2)) s each)"
  bash scripts/fuzz.sh "$fuzz_seconds"
fi
