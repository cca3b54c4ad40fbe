#!/usr/bin/env bash
# Checks tempomesh as a library other projects use: installs BUILD_DIR into
# BUILD_DIR/install, compiles every installed header on its own, builds
# examples/consumer against the installed CMake package and again through
# pkg-config, runs both on a generated mesh, and configures the consumer with
# tempomesh as a subproject (which must bring no tests, benchmarks or CLI).
#   scripts/check_install.sh [BUILD_DIR]   (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "$root/${1:-build}" && pwd)
prefix=$build/install
work=$build/install-check
rm -rf "$prefix" "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$prefix" >/dev/null

# 1. Every installed header compiles alone (no detail/ header is installed, none is needed).
if find "$prefix/include" -path '*/detail/*' | grep -q .; then
  echo "install: a private detail/ header was installed" >&2
  exit 1
fi
headers=$(cd "$prefix/include" && find tempomesh -name '*.h' | sort)
export prefix
# shellcheck disable=SC2016
if ! xargs -P "$(nproc)" -I{} sh -c 'echo "#include <{}>" | g++ -std=c++20 -fsyntax-only -Wall -Wextra -Werror \
    -I "$prefix/include" -isystem /usr/include/eigen3 -x c++ - || { echo "install: {} does not compile on its own" >&2; exit 1; }' \
    <<<"$headers"; then
  exit 1
fi

# 2. A consumer through find_package(tempomesh CONFIG), and through pkg-config.
"$prefix/bin/tempomesh" sample -o "$work/sample" --frames 1 --faces 3000 >/dev/null
mesh=$work/sample/frames/00000.obj
cmake -S "$root/examples/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/remesh_and_stream" "$mesh" "$work/cmake.tmv"
export PKG_CONFIG_PATH=$prefix/lib/pkgconfig
# shellcheck disable=SC2046
g++ -std=c++20 -O1 "$root/examples/consumer/main.cpp" $(pkg-config --cflags --libs tempomesh) -o "$work/pc_consumer"
"$work/pc_consumer" "$mesh" "$work/pkgconfig.tmv"
cmp "$work/cmake.tmv" "$work/pkgconfig.tmv"

# 3. As a subproject: the libraries and nothing else.
cmake -S "$root/examples/consumer" -B "$work/subproject" -G Ninja -DTEMPOMESH_SOURCE_DIR="$root" >/dev/null
targets=$(cmake --build "$work/subproject" --target help)
for unwanted in codec_test cli_test io_bench codec_vs_draco "tempomesh:"; do
  if grep -q "^$unwanted" <<<"$targets"; then
    echo "install: as a subproject tempomesh still defines $unwanted" >&2
    exit 1
  fi
done
grep -q "^tempomesh_core" <<<"$targets"
echo "install: $(wc -w <<<"$headers") headers compile alone; examples/consumer builds and runs through the CMake package and pkg-config; as a subproject only the libraries"
