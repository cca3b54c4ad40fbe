#!/usr/bin/env bash
# clang-tidy over the library's and the CLI's sources with the checks that
# .clang-tidy names (every finding an error), using BUILD_DIR's compile
# commands. Findings that are deliberate carry a NOLINT with the reason.
#   scripts/tidy.sh [BUILD_DIR]   (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "$root/${1:-build}" && pwd)
cd "$root"
jobs=$(nproc)
if ! run-clang-tidy-14 -p "$build" -j "$jobs" -quiet "$root/(src|apps)/.*\.cpp$" >"$build/clang-tidy.log" 2>&1; then
  grep -E "(warning|error):" "$build/clang-tidy.log" | sort -u >&2 || tail -20 "$build/clang-tidy.log" >&2
  echo "tidy: clang-tidy found problems (full log: $build/clang-tidy.log)" >&2
  exit 1
fi
echo "tidy: $(grep -cE '^(src|apps)/.*\.cpp$' <(git ls-files) ) source files clean"
