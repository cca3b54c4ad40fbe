#!/usr/bin/env bash
# Installs every Debian 12 package tempomesh needs to build, test and
# benchmark. Idempotent: quiet and quick when everything is already there.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config git xz-utils
  libeigen3-dev libnanoflann-dev libdraco-dev draco libtinygltf-dev nlohmann-json3-dev
  libcli11-dev libfmt-dev libstb-dev
  libgtest-dev libgmock-dev libbenchmark-dev libtinyobjloader-dev
  cloudcompare clang libclang-rt-14-dev clang-format clang-tidy
)
# cloudcompare is the reference the eval stage is checked against (tests/eval);
# its tests skip with a message if it is missing. clang-format and clang-tidy
# check the sources (scripts/format.sh, scripts/tidy.sh). clang and its runtime build
# the decoder's libFuzzer target (scripts/fuzz.sh).

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
